# make bench in the guest: the in-process card and the kernel driver on the
# same rays, then the driver's pass-through and latency
fpgray-stack-bench emu:threads=1 /dev/fpgray0
fpgray-drvtest bench
