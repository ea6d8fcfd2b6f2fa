# Fuzzing (tests/fuzz, docs/reliability.md): four libFuzzer targets over the
# card model, kdintersect, the scene compiler and the mesh loaders, and
# QEMU's generic-fuzz over -device fpgray.
#   make fuzz FUZZ_S=N      every target N seconds (default 60), at nice 10
#   make qemu-fuzz          build (or find cached) the fuzzing QEMU
#   make test-fuzz          make test's stages: FUZZ_TEST_S seconds each
#   make test-generic-fuzz
FUZZ_S      ?= 60
FUZZ_TEST_S ?= 20

.PHONY: fuzz qemu-fuzz test-fuzz

fuzz: deps
	tests/fuzz/run-fuzz.sh $(BUILD) $(FUZZ_S)

# at nice 15 whoever asks for it: in a cold make test the pool's
# test-generic-fuzz may get to it before the background build does, and
# then it must not take the cores from the debug kernel (nice 10) and the
# guests, which everything else waits for
qemu-fuzz: deps
	nice -n 15 tests/fuzz/build-qemu-fuzz.sh $(BUILD)

# test-fuzz: the four libFuzzer targets, a host stage. test-generic-fuzz:
# QEMU's generic-fuzz, a stage of make test's pool: the fuzzing QEMU is
# built in make test's background from the start (mk/kernel.mk's
# TEST_EARLY, after the debug kernel, about 500 s of CPU cold), and this
# stage waits for that build (build-qemu-fuzz.sh's lock) or finds it cached
.PHONY: test-generic-fuzz
test-fuzz: deps
	tests/fuzz/run-fuzz.sh $(BUILD) $(FUZZ_TEST_S) card kdintersect scene_compiler mesh_loader

test-generic-fuzz: deps qemu-fuzz
	tests/fuzz/run-fuzz.sh $(BUILD) $(FUZZ_TEST_S) generic-fuzz

TEST_STAGES += test-fuzz test-generic-fuzz
