# DMA through the driver and QEMU (issue 12, targets 2 and 3; docs/
# performance.md sections 2 and 3). make bench's guest (bench-core) runs
# tests/vm/guest/90-bench.sh, whose fpgray-drvtest bench measures NOP
# pass-through at 1 and 64 MiB and the one-unit round trip; this turns its
# console lines into rows of build/bench/bench.csv. Nothing of its own to
# build or boot: a few seconds on top of bench-core.
.PHONY: bench-dma
bench: bench-dma

bench-dma: bench-core
	scripts/dma-bench-rows.sh $(BUILD)/vm/bench.log $(BUILD)/bench
