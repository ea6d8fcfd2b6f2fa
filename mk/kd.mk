# kdintersect's speed (issue 12 targets 1 and 2 in-process, docs/performance.md
# sections 1 and 2): make bench runs fpgray-bench as part of bench-core; this
# runs it alone, without the guest (a few minutes: two SAH builds, Embree,
# both kdintersect paths, the library at seven batch sizes).
# Its rows: build/bench/rows/kdintersect.csv.
.PHONY: bench-kd

bench-kd: build
	mkdir -p $(BUILD)/bench
	$(RELEASE)/tests/bench/fpgray-bench $(BUILD)/bench
	scripts/bench-collect.sh $(BUILD)/bench
