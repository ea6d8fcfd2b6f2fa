# make bench-multi in the guest: both cards as one Device against one card
# on the same rays; prints "BENCH-ROW ..." lines for the host to collect
[ -c /dev/fpgray1 ] || { echo "needs two cards"; exit 1; }
echo "guest: $(nproc) vCPUs"
# 15 rounds: a round of either side is a few tens of milliseconds, and the
# host's two cores run both cards' QEMU threads and the two TCG vCPUs
FPGRAY_BENCH_ROUNDS=${FPGRAY_BENCH_ROUNDS:-15} FPGRAY_BENCH_RES=${FPGRAY_BENCH_RES:-192} \
  fpgray-multi-bench /dev/fpgray0 all - guest
