# Several cards as one Device (issue 12 target 5) and the driver's card
# resources (issue 14 item 4), in the guest with two cards.
#   make test-multi   the library's DeviceGroup and CardResources suites on
#                     two cards through fpgray.ko (stock kernel); the
#                     CardResources suite again on the debug kernel (KASAN,
#                     lockdep, kmemleak) is in the Makefile's guest-two-cards
#   make bench-multi  a group of two against one card, in-process (two
#                     in-process cards on two threads) and in the guest
#                     (two cards through the driver): rows multi-in-process
#                     and multi-guest of build/bench/bench.csv; best of 5
#                     rounds each in-process, 15 in the guest, at nice -20
#                     (QEMU and its threads too);
#                     in-process on 512 x 512 camera rays (85k-262k bounce
#                     rays a call: a renderer's wavefront), in the guest 192^2
# The in-process group suites run in test-host with the rest of test_api.
MULTI_GUEST_BINS = $(DRIVER_KO) $(RELEASE)/tests/api/test_api $(RELEASE)/tests/bench/fpgray-multi-bench

.PHONY: test-multi bench-multi

test-multi: driver
	FPGRAY_VM_DIRS=$(SCENES_DIR) tests/vm/boot.sh $(BUILD) multi-card "-device fpgray -device fpgray" \
	  $(G)/10-driver-load.sh $(G)/70-multi-card.sh $(G)/99-dmesg-clean.sh -- $(MULTI_GUEST_BINS)

bench-multi: build driver
	mkdir -p $(BUILD)/bench
	FPGRAY_BENCH_RES=512 nice -n -20 $(RELEASE)/tests/bench/fpgray-multi-bench emu:threads=1 \
	  'emu:card=0,threads=1+emu:card=1,threads=1' $(BUILD)/bench in-process
	FPGRAY_VM_DIRS=$(SCENES_DIR) FPGRAY_VM_SHOW=1 nice -n -20 tests/vm/boot.sh $(BUILD) multi-bench \
	  "-device fpgray -device fpgray" $(G)/10-driver-load.sh $(G)/71-multi-bench.sh -- \
	  $(MULTI_GUEST_BINS)
	mkdir -p $(BUILD)/bench/rows
	sed -n 's/^BENCH-ROW //p' $(BUILD)/vm/multi-bench.log | tr -d '\r' > $(BUILD)/bench/rows/multi-guest.csv

bench: bench-multi
TEST_STAGES += test-multi
