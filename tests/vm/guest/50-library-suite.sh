# the library's whole GoogleTest suite on the kernel backend
FPGRAY_TEST_DEVICE=/dev/fpgray0 test_api --gtest_brief=1
