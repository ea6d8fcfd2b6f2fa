# kdintersect's speed (issue 12 targets 1 and 2 in-process, docs/performance.md
# sections 1 and 2): make bench runs fpgray-bench as part of bench-core; this
# runs it alone, without the guest (a few minutes: two SAH builds, Embree,
# both kdintersect paths, the library at seven batch sizes).
# Its rows: build/bench/rows/kdintersect.csv.
#
# bench-kd-fast: the fast path alone beside Embree rtcIntersect1 and the
#   reference path (fpgray-kd-bench, best of 5, under nice -n -20; about
#   4 s warm, measured at load 14): the quick
#   loop for working on kd_fast.c, and part of make bench (rows
#   build/bench/rows/kdintersect-fast.csv, target 1's headline ratios).
#   FPGRAY_KD_BENCH_ARGS adds options (--locality, --only, --pass, --reps).
# bench-kd-pbrt: pbrt-v3's own KdTreeAccel beside the fast path on the same
#   tree and rays (tests/bench/pbrt-kd-bench.sh, needs make pbrt; rows
#   build/bench/rows/kdintersect-pbrt*.csv); part of make bench.
.PHONY: bench-kd bench-kd-fast bench-kd-pbrt

bench-kd: build
	mkdir -p $(BUILD)/bench
	nice -n -20 $(RELEASE)/tests/bench/fpgray-bench $(BUILD)/bench
	scripts/bench-collect.sh $(BUILD)/bench

bench-kd-fast: build
	@echo "load: $$(cut -d' ' -f1-3 /proc/loadavg)"
	nice -n -20 $(RELEASE)/tests/bench/fpgray-kd-bench --rows $(BUILD)/bench $(FPGRAY_KD_BENCH_ARGS)
	@echo "load: $$(cut -d' ' -f1-3 /proc/loadavg)"

bench: bench-kd-fast

bench-kd-pbrt: build pbrt
	tests/bench/pbrt-kd-bench.sh $(BUILD)

bench: bench-kd-pbrt

# make test: pbrt's tree is the card's node for node, and pbrt's own
# KdTreeAccel with the card's triangle test answers every ray of the bench
# exactly as the fast path does (stock pbrt: rare differences only). Runs
# the bench above (its rows too); about 10 s warm, plus 20 s of CPU to
# compile it (its pbrt comes from make pbrt, built for test-pbrt anyway).
.PHONY: test-kd-pbrt
test-kd-pbrt: build pbrt
	tests/bench/pbrt-kd-bench.sh $(BUILD) test

TEST_STAGES += test-kd-pbrt
