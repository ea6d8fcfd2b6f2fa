# a slow card (fault-delay-us): named by fpgray.card_delay=N when the VM
# has several cards
n=$(sed -n 's/.*fpgray\.card_delay=\([0-9]*\).*/\1/p' /proc/cmdline)
fpgray-drvtest -d "/dev/fpgray${n:-0}" signal
