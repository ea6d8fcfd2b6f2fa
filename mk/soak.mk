# make soak: issue 11's long runs, for a time you choose (docs/reliability.md,
# "Soak"). Not part of make test, which runs short versions of each part.
#   make soak SOAK_S=3600          every fuzz target SOAK_S seconds: the four
#                                  libFuzzer targets and generic-fuzz (builds
#                                  the fuzzing QEMU if the cache lacks it)
#             SOAK_IOCTLS=100000   guest ioctl fuzzer calls on the debug kernel,
#                                  then the library's suite on the same card
#             SOAK_UNPLUGS=10      device_del during a transfer, one VM each
#             SOAK_SEED=1          the ioctl fuzzer's seed
# Each part prints its counts and a `stage NAME: N passed, N failed` line;
# make -k soak runs every part even when one fails.
SOAK_S       ?= 3600
SOAK_IOCTLS  ?= 100000
SOAK_UNPLUGS ?= 10
SOAK_SEED    ?= 1

.PHONY: soak soak-fuzz soak-guest soak-device-del

soak: soak-fuzz soak-guest soak-device-del

soak-fuzz: deps
	tests/fuzz/run-fuzz.sh $(BUILD) $(SOAK_S)

soak-guest:
	$(MAKE) fuzz-guest FUZZ_SEED=$(SOAK_SEED) FUZZ_N=$(SOAK_IOCTLS)

soak-device-del: driver-debug vm-prepare
	$(DBG) tests/vm/device-del-loop.sh $(BUILD) $(SOAK_UNPLUGS) $(GUEST_DBG)
