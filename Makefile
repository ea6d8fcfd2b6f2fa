# FPGRay: top-level build. `make demo` is the main job, `make test` runs
# every test; both install what they need first (scripts/setup-deps.sh).
BUILD   ?= build
RELEASE := $(BUILD)/release
ASAN    := $(BUILD)/asan
CMAKE_FLAGS ?=
JOBS    ?= $(shell nproc)

.PHONY: all deps build qemu test test-host test-asan test-qemu test-vm vm vm-prepare demo bench install clean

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
	cmake --build $(ASAN) -j $(JOBS) --target test_core
	cd $(ASAN) && ctest -L core --output-on-failure -j $(JOBS)

test-host: build
	cd $(RELEASE) && ctest --output-on-failure -j $(JOBS)

# QEMU with -device fpgray, from Debian's qemu source package
qemu: deps
	emulator/qemu/build.sh $(BUILD)/qemu

test-qemu: build qemu
	tests/qemu/run-qtest.sh $(BUILD)

# the guest: the archive's Debian kernel under QEMU with the card(s)
GUEST_TOOLS = $(RELEASE)/examples/tools/fpgray-info
vm-prepare: build qemu
	tests/vm/prepare.sh $(BUILD) > /dev/null

test-vm: vm-prepare
	FPGRAY_VM_APPEND=fpgray.cards=1 tests/vm/boot.sh $(BUILD) one-card "-device fpgray" \
	  tests/vm/guest/sees-cards.sh -- $(GUEST_TOOLS)
	FPGRAY_VM_APPEND=fpgray.cards=2 tests/vm/boot.sh $(BUILD) two-cards \
	  "-device fpgray -device fpgray" tests/vm/guest/sees-cards.sh -- $(GUEST_TOOLS)

# an interactive guest with one card, for driver work (leave: poweroff -f)
vm: vm-prepare
	FPGRAY_VM_INTERACTIVE=1 tests/vm/boot.sh $(BUILD) interactive "-device fpgray" -- \
	  $(GUEST_TOOLS) $(wildcard $(RELEASE)/examples/hello/hello_*) $(wildcard driver/fpgray.ko)

test: test-host test-asan test-qemu test-vm

demo: build
	$(RELEASE)/examples/render/fpgray-render --out $(BUILD)/demo/cornell-bunny.png --compare

bench: build
	$(RELEASE)/tests/bench/fpgray-bench

install: build
	cmake --install $(RELEASE) $(if $(PREFIX),--prefix $(PREFIX),)

clean:
	rm -rf $(BUILD)
