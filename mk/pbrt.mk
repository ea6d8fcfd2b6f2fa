# pbrt-v3 with Accelerator "fpgray" (examples/pbrt-v3, docs/pbrt.md).
# make pbrt         build $(BUILD)/pbrt/bin/pbrt and pbrt-card (pbrt itself
#                   cached in ~/.cache/fpgray/pbrt-<key>, then only linked)
# make test-pbrt    the thesis scenes on the in-process card against pbrt
# make bench-pbrt   render-time ratios "fpgray" / "kdtree" (also in make bench)
.PHONY: pbrt test-pbrt bench-pbrt deps-pbrt

deps-pbrt:
	@scripts/setup-deps.sh pbrt

pbrt: build deps-pbrt
	JOBS=$(JOBS) examples/pbrt-v3/build.sh $(BUILD)

test-pbrt: pbrt
	examples/pbrt-v3/test-pbrt.sh $(BUILD)

bench-pbrt: pbrt
	examples/pbrt-v3/bench-pbrt.sh $(BUILD)

bench: bench-pbrt

TEST_STAGES += test-pbrt
