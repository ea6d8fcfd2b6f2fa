# the library's whole GoogleTest suite on the kernel backend, but for the
# suites that never open the test device: the scene compiler, the
# in-process timed card, and the device groups, which without
# $FPGRAY_TEST_GROUP (a one-card guest) are groups of in-process cards (the
# two-card guest runs them on "all": 70-multi-card.sh). They run on the host
# in every make test (test-host, test-api-asan, test-api-tsan); under TCG
# they would only cost the guest minutes.
FPGRAY_TEST_DEVICE=/dev/fpgray0 test_api --gtest_brief=1 \
  --gtest_filter='-Builder.*:TimingApi.*:DeviceGroup.*:Meshes/GroupMeshes.*'
