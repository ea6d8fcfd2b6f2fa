# the library's whole GoogleTest suite on the kernel backend, but for the
# two suites that never open the test device (the scene compiler, the
# in-process timed card): they run on the host in every make test
# (test-host, test-api-asan, test-api-tsan), and under TCG they would only
# cost the guest minutes
FPGRAY_TEST_DEVICE=/dev/fpgray0 test_api --gtest_brief=1 --gtest_filter='-Builder.*:TimingApi.*'
