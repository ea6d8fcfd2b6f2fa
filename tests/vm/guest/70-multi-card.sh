# Several cards as one Device (issue 12 target 5) and card resources
# handed out by the driver across processes (issue 14 item 4): the
# library's group and resource suites on the guest's two cards
[ -c /dev/fpgray1 ] || { echo "needs two cards"; exit 1; }
FPGRAY_TEST_DEVICE=/dev/fpgray0 FPGRAY_TEST_GROUP=all test_api --gtest_brief=1 \
  --gtest_filter='DeviceGroup.*:*GroupMeshes*stanford_bunny*:CardResources.*'
