# libfpgray's GoogleTest suites (label "api") under the sanitizers (issue
# 14): AddressSanitizer + UBSan in $(ASAN), the card model's sanitizer build
# of test-asan, over the whole library suite; ThreadSanitizer in $(TSAN)
# over the suites where threads meet (shared cards, jobs, resets, threads on
# one Device, the thesis API, device groups): the Embree comparisons add no
# concurrency and take ten times as long under TSan. The install check is left out: it
# builds outside programs without the sanitizer runtimes.
# Cold: the library and test_api built again (for TSan only the files of
# the suites it runs: test_api_tsan), a few minutes per build on 2 idle cores;
# warm: the runs alone, a few minutes each.
TSAN := $(BUILD)/tsan
# a 64 MiB in-process card: the sanitizers' allocators touch (TSan) or
# poison every page of the default 256 MiB card RAM at creation
API_SAN_CTEST = FPGRAY_TEST_DEVICE=emu:ram_mib=64 \
  ctest -L api -E install_consumers --output-on-failure -j $(JOBS)
API_TSAN_SUITES = 'Robustness|NoSilentWrongAnswers|ThesisApi|DeviceGroup'

.PHONY: test-api-asan test-api-tsan

test-api-asan: deps $(ASAN)/build.ninja
	cmake --build $(ASAN) -j $(JOBS) --target test_api
	cd $(ASAN) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 $(API_SAN_CTEST)

$(TSAN)/build.ninja: | deps
	cmake -S . -B $(TSAN) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	      -DFPGRAY_TSAN=ON -DFPGRAY_BUILD_EXAMPLES=OFF $(CMAKE_FLAGS)

test-api-tsan: deps $(TSAN)/build.ninja
	cmake --build $(TSAN) -j $(JOBS) --target test_api_tsan
	cd $(TSAN) && TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
	  $(API_SAN_CTEST) -R $(API_TSAN_SUITES)

TEST_STAGES += test-api-asan test-api-tsan
