# the examples on the kernel backend
export FPGRAY_DEVICE=/dev/fpgray0
hello_thesis | tee /tmp/hello
grep -q "ray 100: hit triangle" /tmp/hello || exit 1
hello_modern | grep -q "kernel driver" || exit 1
fpgray-info | tee /tmp/info
grep -q "driver: fpgray, device node /dev/fpgray0" /tmp/info || exit 1
grep -q "functions 0x3f, RAM 256 MiB" /tmp/info || exit 1
fpgray-render --size 48x48 --spp 1 --quiet --out /tmp/r.png | grep -q "kernel\|/dev/fpgray0" || exit 1
