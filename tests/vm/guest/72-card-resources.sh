# The driver's card resources (FPGRAY_IOC_ALLOC/FREE, released on close)
# on the debug kernel: KASAN, lockdep and kmemleak watch the allocator
# while two processes and two files share the card
FPGRAY_TEST_DEVICE=/dev/fpgray0 test_api --gtest_brief=1 --gtest_filter='CardResources.*'
