#!/usr/bin/env bash
# Run the QEMU device's qtest (emulator/qemu/fpgray-test.c) against the
# QEMU built by emulator/qemu/build.sh, with a real scene checked against
# brute force. usage: tests/qemu/run-qtest.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
qemu_dir=$build/qemu
data=$build/qemu/qtest-teapot.bin
"$build/release/tests/qemu/fpgray-qtest-data" ../shared/scenes/teapot.obj "$data" >/dev/null
# the timing registers design=1ILs must show: the in-process card, same rays
timing=$build/qemu/qtest-teapot-1ILs.bin
"$build/release/tests/qemu/fpgray-qtest-timing" "$data" 1ILs "$timing" >/dev/null
log=$build/qemu/qtest.log
set +e
QTEST_QEMU_BINARY=$qemu_dir/qemu-system-x86_64 FPGRAY_QTEST_DATA=$data FPGRAY_QTEST_TIMING=$timing \
  timeout 600 "$qemu_dir/fpgray-test" --tap > "$log" 2>&1
rc=$?
set -e
grep -E '^(ok|not ok)' "$log" || true
pass=$(grep -c '^ok' "$log" || true)
fail=$(grep -c '^not ok' "$log" || true)
if [ "$rc" -ne 0 ] && [ "$fail" -eq 0 ]; then
  fail=1
  tail -n 20 "$log"
fi
echo "qtest: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
