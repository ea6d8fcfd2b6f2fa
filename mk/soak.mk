# The soaks of issue 11 (docs/reliability.md, "Soak").
#   make soak SOAK_RAYS=N SOAK_SEED=S   the ray soak: 4 processes on 2 cards
#                      in a guest (SOAK_KERNEL=stock: Debian's kernel, or
#                      debug: KASAN, lockdep...), batches of 1 .. 65536
#                      rays of KdINT/KdOCC/KdINTB, scene replacement, both
#                      cards reset between phases; every result checked by
#                      ray id and every batch against the in-process card on
#                      the host (tests/soak/run-soak.sh). Default 10^8 rays.
#   make test-soak     make test's stage: the same with 10^7 rays on the
#                      debug kernel (KASAN, lockdep, DMA-API debugging,
#                      kmemleak after the run: 99-dmesg-clean.sh), in the
#                      guest pool beside the other VMs (docs/reliability.md)
#   make soak-long     the long versions of the other stages, for a time or
#                      a count you choose:
#     SOAK_S=3600          every fuzz target SOAK_S seconds: the four
#                          libFuzzer targets and generic-fuzz (builds the
#                          fuzzing QEMU if the cache lacks it)
#     SOAK_IOCTLS=100000   guest ioctl fuzzer calls on the debug kernel,
#                          then the library's suite on the same card
#     SOAK_UNPLUGS=10      device_del during a transfer, one VM each
# Each part prints its counts and a `stage NAME: N passed, N failed` line
# (or boot.sh's `vm NAME` line); make -k runs every part even when one fails.
SOAK_RAYS      ?= 100000000
SOAK_TEST_RAYS ?= 10000000
SOAK_S         ?= 3600
SOAK_IOCTLS    ?= 100000
SOAK_UNPLUGS   ?= 10
SOAK_SEED      ?= 1
SOAK_KERNEL    ?= stock

.PHONY: soak test-soak soak-long soak-fuzz soak-guest soak-device-del

soak: build driver driver-debug vm-prepare
	FPGRAY_SOAK_KERNEL=$(SOAK_KERNEL) tests/soak/run-soak.sh $(BUILD) $(SOAK_SEED) $(SOAK_RAYS)

test-soak: build driver-debug vm-prepare
	FPGRAY_SOAK_KERNEL=debug tests/soak/run-soak.sh $(BUILD) $(SOAK_SEED) $(SOAK_TEST_RAYS)

TEST_STAGES += test-soak
# a guest stage: make test runs it with the other VMs, two at a time
# (scripts/run-tests.sh), and first, being among the longest
TEST_POOL := test-soak $(TEST_POOL)

soak-long: soak-fuzz soak-guest soak-device-del

soak-fuzz: deps
	tests/fuzz/run-fuzz.sh $(BUILD) $(SOAK_S)

soak-guest:
	$(MAKE) fuzz-guest FUZZ_SEED=$(SOAK_SEED) FUZZ_N=$(SOAK_IOCTLS)

soak-device-del: driver-debug vm-prepare
	$(DBG) tests/vm/device-del-loop.sh $(BUILD) $(SOAK_UNPLUGS) $(GUEST_DBG)
