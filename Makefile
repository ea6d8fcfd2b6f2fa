# FPGRay: top-level build. `make demo` is the main job, `make test` runs
# every test; both install what they need first (scripts/setup-deps.sh).
BUILD   ?= build
RELEASE := $(BUILD)/release
ASAN    := $(BUILD)/asan
CMAKE_FLAGS ?=
JOBS    ?= $(shell nproc)
# make test runs these stages in order; each mk/*.mk file adds its own
# targets and appends its stage (TEST_STAGES += test-foo)
TEST_STAGES := test-host test-asan test-qemu test-vm test-driver

.PHONY: all deps build qemu test test-host test-asan test-qemu test-vm driver vm vm-debug vm-prepare demo bench bench-core install clean

all: build

deps:
	@scripts/setup-deps.sh host

$(RELEASE)/build.ninja: | deps
	cmake -S . -B $(RELEASE) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo $(CMAKE_FLAGS)

build: deps $(RELEASE)/build.ninja
	cmake --build $(RELEASE) -j $(JOBS)

# The card model's tests again under AddressSanitizer and UBSan.
$(ASAN)/build.ninja: | deps
	cmake -S . -B $(ASAN) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	      -DFPGRAY_SANITIZE=ON -DFPGRAY_BUILD_EXAMPLES=OFF $(CMAKE_FLAGS)

test-asan: deps $(ASAN)/build.ninja
	cmake --build $(ASAN) -j $(JOBS) --target test_core test_kd_fast
	cd $(ASAN) && ctest -L core --output-on-failure -j $(JOBS)

test-host: build
	cd $(RELEASE) && ctest --output-on-failure -j $(JOBS)

# QEMU with -device fpgray, from Debian's qemu source package
qemu: deps
	emulator/qemu/build.sh $(BUILD)/qemu

test-qemu: build qemu
	tests/qemu/run-qtest.sh $(BUILD)

# the guest: Debian's kernel (what users run) or the debug kernel (KASAN,
# lockdep, DMA-API debugging, kmemleak: mk/kernel.mk) under QEMU with the
# card(s); every run but one full-stack run boots the debug kernel
GUEST_TOOLS = $(RELEASE)/examples/tools/fpgray-info
vm-prepare: build qemu
	tests/vm/prepare.sh $(BUILD) > /dev/null

# the cards on the bus (IDs, BAR, MSI through sysfs and libpci): two cards on
# the debug kernel in guest-two-cards below, one on Debian's in
# guest-full-stack-stock
test-vm: guest-two-cards

KDIR_GUEST = /usr/src/linux-headers-$(shell tests/vm/prepare.sh $(BUILD) 2>/dev/null)
DRIVER_KO  = driver/fpgray.ko
SCENES_DIR = $(CURDIR)/../shared/scenes
GUEST_ALL  = $(DRIVER_KO) $(GUEST_TOOLS) $(RELEASE)/tests/vm/fpgray-drvtest \
             $(RELEASE)/tests/api/test_api $(RELEASE)/examples/hello/hello_thesis \
             $(RELEASE)/examples/hello/hello_modern $(RELEASE)/examples/render/fpgray-render \
             $(RELEASE)/examples/tools/fpgray-dump $(RELEASE)/examples/tools/fpgray-synthbench
GUEST_DBG  = $(DRIVER_KO_DEBUG) $(filter-out $(DRIVER_KO),$(GUEST_ALL))
G = tests/vm/guest
DBG = FPGRAY_VM_KERNEL=debug

driver: vm-prepare
	$(MAKE) -C driver KDIR=$(KDIR_GUEST)

# the driver in the guest: the full stack (stock and debug kernel, both data
# paths), the faulty cards, two cards, device_del (pciehp and SHPC), the
# library's suite on the debug kernel. Every VM is a target of its own, so
# that make test runs two at a time (scripts/run-tests.sh, mk/kernel.mk);
# make test-driver alone runs them one after the other, as before.
DRIVER_VMS = guest-library-debug guest-full-stack guest-full-stack-stock guest-faults \
             guest-two-cards guest-device-del guest-device-del-shpc
.PHONY: test-driver driver-checkpatch $(DRIVER_VMS)
test-driver: driver-checkpatch $(DRIVER_VMS)

driver-checkpatch: driver
	scripts/checkpatch.sh $(BUILD)

# Debian's kernel: the driver's tests on the default data path (by size),
# the ioctl fuzzer, then the library's suite and the examples on the pinned
# path (zero-copy; the debug kernel's library-debug runs the suite on the
# default one), and the module out and in again. (The timeouts only catch
# a hung guest: two guests side by side under TCG on a loaded machine take
# several times what one takes on a quiet one.)
guest-full-stack-stock: driver
	FPGRAY_VM_TIMEOUT=1800 FPGRAY_VM_DIRS=$(SCENES_DIR) tests/vm/boot.sh $(BUILD) full-stack-stock "-device fpgray" \
	  $(G)/sees-cards.sh $(G)/10-driver-load.sh $(G)/20-driver-basic.sh $(G)/30-driver-concurrent.sh \
	  $(G)/40-driver-during.sh $(G)/29-ioctl-fuzz.sh $(G)/31-zerocopy-on.sh $(G)/50-library-suite.sh \
	  $(G)/60-examples.sh $(G)/80-rmmod-insmod.sh $(G)/99-dmesg-clean.sh -- $(GUEST_ALL)

# the driver's tests on the debug kernel, then again on the pinned path
# (zero-copy: 31-zerocopy-on.sh; in the same VM, as each boot of the debug
# kernel and its kmemleak scans cost most of a minute of CPU under TCG)
DRIVER_TESTS = $(G)/20-driver-basic.sh $(G)/28-driver-policy.sh $(G)/30-driver-concurrent.sh \
               $(G)/40-driver-during.sh
guest-full-stack: driver-debug
	$(DBG) FPGRAY_VM_TIMEOUT=1800 tests/vm/boot.sh $(BUILD) full-stack "-device fpgray" \
	  $(G)/10-driver-load.sh $(DRIVER_TESTS) $(G)/20-driver-basic.sh \
	  $(G)/26-sysfs-unbind.sh $(G)/27-probe-faults.sh $(G)/80-rmmod-insmod.sh \
	  $(G)/31-zerocopy-on.sh $(DRIVER_TESTS) $(G)/99-dmesg-clean.sh -- $(GUEST_DBG)

# the rest of the full stack on the debug kernel, in a VM of its own so
# that it runs beside the one above: the ioctl fuzzer, then on the same card
# the library's whole suite and the examples (KASAN, lockdep, DMA-API
# debugging all along, kmemleak after)
guest-library-debug: driver-debug
	$(DBG) FPGRAY_VM_TIMEOUT=1800 FPGRAY_VM_DIRS=$(SCENES_DIR) tests/vm/boot.sh $(BUILD) library-debug \
	  "-device fpgray" $(G)/10-driver-load.sh $(G)/29-ioctl-fuzz.sh $(G)/50-library-suite.sh \
	  $(G)/60-examples.sh $(G)/99-dmesg-clean.sh -- $(GUEST_DBG)

# the faults, one card each in one debug-kernel VM (fpgray.card_* on the
# command line tells each test its card): a card that never finishes, one
# that drops its first three interrupts, one that takes 3 ms per unit
# (signals and waiters during its transfers)
FAULT_CARDS = "-device fpgray,fault-hang=on -device fpgray,fault-drop-irqs=3 -device fpgray,fault-delay-us=3000"
guest-faults: driver-debug
	$(DBG) FPGRAY_VM_APPEND="fpgray.card_hang=0 fpgray.card_dropirq=1 fpgray.card_delay=2" \
	  tests/vm/boot.sh $(BUILD) faults $(FAULT_CARDS) $(G)/10-driver-load.sh \
	  $(G)/21-driver-timeout.sh $(G)/22-driver-dropirq.sh $(G)/23-driver-signal.sh \
	  $(G)/25-driver-waiters.sh $(G)/99-dmesg-clean.sh -- $(GUEST_DBG)

# two cards in one debug-kernel VM: seen on the bus, bound, used side by
# side, minors reused, and the card resources (FPGRAY_IOC_ALLOC/FREE) that
# two processes and two files share (one VM: each boot of the debug kernel
# and its kmemleak scans cost most of a minute of CPU under TCG)
guest-two-cards: driver-debug
	$(DBG) FPGRAY_VM_APPEND=fpgray.cards=2 tests/vm/boot.sh $(BUILD) two-cards "-device fpgray -device fpgray" \
	  $(G)/sees-cards.sh $(G)/10-driver-load.sh $(G)/24-two-cards.sh $(G)/24-minor-reuse.sh \
	  $(G)/72-card-resources.sh $(G)/99-dmesg-clean.sh -- $(GUEST_DBG)

# device_del during a transfer: behind a PCIe root port (pciehp) and behind
# a PCI bridge (SHPC, where lockdep stays on to the end: tests/vm/device-del.sh)
guest-device-del: driver-debug
	$(DBG) FPGRAY_VM_HOTPLUG=pciehp tests/vm/device-del.sh $(BUILD) $(GUEST_DBG)

guest-device-del-shpc: driver-debug
	$(DBG) FPGRAY_VM_HOTPLUG=shpc tests/vm/device-del.sh $(BUILD) $(GUEST_DBG)

# an interactive guest with one card, for driver work (leave: poweroff -f);
# FPGRAY_VM_KERNEL=debug boots the debug kernel (then: make vm-debug)
vm: driver
	FPGRAY_VM_DIRS=$(SCENES_DIR) FPGRAY_VM_INTERACTIVE=1 tests/vm/boot.sh $(BUILD) interactive "-device fpgray" -- \
	  $(GUEST_ALL)

vm-debug: driver-debug
	$(DBG) FPGRAY_VM_DIRS=$(SCENES_DIR) FPGRAY_VM_INTERACTIVE=1 tests/vm/boot.sh $(BUILD) interactive \
	  "-device fpgray" -- $(GUEST_DBG)

# run-tests.sh shares the cores out as mk/kernel.mk's TEST_* lists say
test:
	@FPGRAY_TEST_EARLY="$(TEST_EARLY)" FPGRAY_TEST_AFTER_BUILD="$(TEST_AFTER_BUILD)" \
	  FPGRAY_TEST_POOL="$(TEST_POOL)" FPGRAY_TEST_PREBUILT="$(TEST_PREBUILT)" \
	  FPGRAY_TEST_JOBS="$(TEST_JOBS)" scripts/run-tests.sh $(BUILD) $(TEST_STAGES)

demo: build
	$(RELEASE)/examples/render/fpgray-render --out $(BUILD)/demo/cornell-bunny.png --compare

# every benchmark is a prerequisite of bench (mk/*.mk add theirs) and writes
# its rows of build/bench/bench.csv (scripts/bench-row.sh, bench_rows.hpp)
bench: bench-core
	scripts/bench-collect.sh $(BUILD)/bench

bench-core: build driver
	mkdir -p $(BUILD)/bench
	nice -n -20 $(RELEASE)/tests/bench/fpgray-bench $(BUILD)/bench
	FPGRAY_VM_DIRS=$(SCENES_DIR) FPGRAY_VM_SHOW=1 tests/vm/boot.sh $(BUILD) bench "-device fpgray" \
	  $(G)/10-driver-load.sh $(G)/90-bench.sh -- $(GUEST_ALL) $(RELEASE)/tests/bench/fpgray-stack-bench

install: build
	cmake --install $(RELEASE) $(if $(PREFIX),--prefix $(PREFIX),)

clean:
	rm -rf $(BUILD)

# parts with targets of their own (pbrt, fuzzing, packages, ...)
include $(sort $(wildcard mk/*.mk))
