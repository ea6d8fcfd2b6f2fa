# The debug guest kernel and the driver built against it (tests/vm/kernel).
# Cold: one kernel build (allnoconfig + tests/vm/kernel/debug.config), cached
# in ~/.cache/fpgray/kernel-debug-<key>; warm: a check of the cache.
.PHONY: kernel-debug driver-debug test-guest-runner

VM_DIR          = $(abspath $(BUILD))/vm
DRIVER_DEBUG    = $(abspath $(BUILD))/driver-debug
DRIVER_KO_DEBUG = $(DRIVER_DEBUG)/fpgray.ko

kernel-debug:
	@mkdir -p $(VM_DIR)
	@d=$$(tests/vm/kernel/build.sh) && ln -sfn $$d/bzImage $(VM_DIR)/bzImage-debug && \
	  ln -sfn $$d/kdir $(VM_DIR)/kdir-debug && echo "kernel-debug: $$d"

# kbuild writes its objects beside the sources: a copy of driver/ per kernel
driver-debug: kernel-debug
	@mkdir -p $(DRIVER_DEBUG)/include
	@cp -p driver/*.c driver/*.h driver/Kbuild driver/Makefile $(DRIVER_DEBUG)/
	@ln -sfn $(CURDIR)/include/fpgray $(DRIVER_DEBUG)/include/fpgray
	$(MAKE) -C $(DRIVER_DEBUG) KDIR=$(VM_DIR)/kdir-debug

# the guest's test runner fails a failing test, also with fpgray.show=1
test-guest-runner:
	tests/vm/runner-test.sh

TEST_STAGES += test-guest-runner

# guest ioctl fuzzing for longer: make fuzz-guest FUZZ_SEED=7 FUZZ_N=20000
FUZZ_SEED ?= 1
FUZZ_N    ?= 20000
.PHONY: fuzz-guest
fuzz-guest: driver-debug vm-prepare
	FPGRAY_VM_KERNEL=debug FPGRAY_VM_TIMEOUT=3600 FPGRAY_VM_APPEND=fpgray.fuzz=$(FUZZ_SEED),$(FUZZ_N) \
	  tests/vm/boot.sh $(BUILD) fuzz-guest "-device fpgray" $(G)/10-driver-load.sh \
	  $(G)/29-ioctl-fuzz.sh $(G)/50-library-suite.sh $(G)/99-dmesg-clean.sh -- $(GUEST_DBG)

# How make test shares the 2 cores (scripts/run-tests.sh; scheduling only,
# each stage's content is its own file's):
#   TEST_EARLY        the debug kernel, then the fuzzing QEMU, built at
#                     nice 10 from the start (the fuzzing QEMU lower
#                     still: mk/fuzz.mk)
#   TEST_AFTER_BUILD  pbrt, built at nice 10 once libfpgray is built
#   TEST_POOL         the guest stages (and test-pbrt and test-kd-pbrt,
#                     which need pbrt: as host stages they would build it
#                     beside the background's build), run after the host
#                     stages TEST_JOBS at a time, longest first;
#                     test-driver's VMs count one each
#   TEST_PREBUILT     what the pool takes as made: built before it
TEST_EARLY       := kernel-debug qemu-fuzz
TEST_AFTER_BUILD := pbrt
TEST_POOL        := test-driver test-multi test-pbrt test-pbrt-guest test-timing test-vm \
                    test-generic-fuzz test-kd-pbrt
TEST_PREBUILT    := deps build qemu vm-prepare deps-pbrt pbrt
TEST_JOBS        ?= 2
