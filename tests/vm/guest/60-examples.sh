# the examples on the kernel backend
export FPGRAY_DEVICE=/dev/fpgray0
hello_thesis | tee /tmp/hello
grep -q "ray 100: hit triangle" /tmp/hello || exit 1
hello_modern | grep -q "kernel driver" || exit 1
fpgray-info | tee /tmp/info
grep -q "driver: fpgray, device node /dev/fpgray0" /tmp/info || exit 1
grep -q "functions 0x3f, RAM 256 MiB" /tmp/info || exit 1
fpgray-render --size 48x48 --spp 1 --quiet --out /tmp/r.png | grep -q "kernel\|/dev/fpgray0" || exit 1
# a dump made here (Embree reference), verified through the driver
teapot=$(find / -xdev -name teapot.obj -path '*shared/scenes*' 2>/dev/null | head -n 1)
fpgray-dump --mesh "$teapot" --out /tmp/dump --size 32x32 || exit 1
fpgray-synthbench --mesh /tmp/dump/mesh.bin --rays /tmp/dump/primary.rays --device /dev/fpgray0 \
  --sweep 1,64,1024 --batches 50 --runs 1 --csv /tmp/s.csv --plot /tmp/s.png | tee /tmp/sb
grep -q " 0 failed" /tmp/sb || exit 1
