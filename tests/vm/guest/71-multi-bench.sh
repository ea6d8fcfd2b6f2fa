# make bench-multi in the guest: both cards as one Device against one card
# on the same rays; prints "BENCH-ROW ..." lines for the host to collect
[ -c /dev/fpgray1 ] || { echo "needs two cards"; exit 1; }
echo "guest: $(nproc) vCPUs"
FPGRAY_BENCH_RES=${FPGRAY_BENCH_RES:-192} fpgray-multi-bench /dev/fpgray0 all - guest
