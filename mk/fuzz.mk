# Fuzzing (tests/fuzz, docs/reliability.md): four libFuzzer targets over the
# card model, kdintersect, the scene compiler and the mesh loaders, and
# QEMU's generic-fuzz over -device fpgray.
#   make fuzz FUZZ_S=N      every target N seconds (default 60), at nice 10
#   make qemu-fuzz          build (or find cached) the fuzzing QEMU
#   make test-fuzz          the make test stage: FUZZ_TEST_S seconds each
FUZZ_S      ?= 60
FUZZ_TEST_S ?= 20

.PHONY: fuzz qemu-fuzz test-fuzz

fuzz: deps
	tests/fuzz/run-fuzz.sh $(BUILD) $(FUZZ_S)

qemu-fuzz: deps
	tests/fuzz/build-qemu-fuzz.sh $(BUILD)

# generic-fuzz needs the fuzzing QEMU (~30 min to build cold on 2 cores):
# make test runs it when the cache has it, and says so when it does not
test-fuzz: deps
	@if tests/fuzz/build-qemu-fuzz.sh --cached $(BUILD) > /dev/null 2>&1; then \
	  tests/fuzz/run-fuzz.sh $(BUILD) $(FUZZ_TEST_S); \
	else \
	  echo "fuzz generic-fuzz: skipped, the fuzzing QEMU is not built (make qemu-fuzz)"; \
	  tests/fuzz/run-fuzz.sh $(BUILD) $(FUZZ_TEST_S) card kdintersect scene_compiler mesh_loader; \
	fi

TEST_STAGES += test-fuzz
