# pbrt-v3 with Accelerator "fpgray" (examples/pbrt-v3, docs/pbrt.md).
# make pbrt             build $(BUILD)/pbrt/bin/pbrt and pbrt-card (pbrt itself
#                       cached in ~/.cache/fpgray/pbrt-<key>, then only linked)
# make test-pbrt        the thesis scenes on the in-process card against pbrt
# make test-pbrt-guest  a small render in a guest through fpgray.ko and
#                       /dev/fpgray0, against the in-process card's image
# make bench-pbrt       render-time ratios "fpgray" / "kdtree" (also in make bench)
.PHONY: pbrt test-pbrt test-pbrt-guest bench-pbrt deps-pbrt

deps-pbrt:
	@scripts/setup-deps.sh pbrt

pbrt: build deps-pbrt
	JOBS=$(JOBS) examples/pbrt-v3/build.sh $(BUILD)

test-pbrt: pbrt
	examples/pbrt-v3/test-pbrt.sh $(BUILD)

test-pbrt-guest: pbrt driver
	examples/pbrt-v3/test-pbrt-guest.sh $(BUILD)

bench-pbrt: pbrt
	examples/pbrt-v3/bench-pbrt.sh $(BUILD)

bench: bench-pbrt

TEST_STAGES += test-pbrt test-pbrt-guest
