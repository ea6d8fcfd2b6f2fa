#!/usr/bin/env bash
# The guest's test runner on the host, under busybox sh as in the guest: a
# failing test must fail, also with fpgray.show=1 (the output goes through
# tee then). Prints "stage guest-runner: N passed, N failed".
set -uo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/tests"
echo 'echo fine; exit 0' > "$tmp/tests/01-pass.sh"
echo 'echo broken; exit 3' > "$tmp/tests/02-fail.sh"
pass=0 fail=0
for cmd in "quiet" "quiet fpgray.show=1"; do
  echo "$cmd" > "$tmp/cmdline"
  out=$(FPGRAY_CMDLINE=$tmp/cmdline FPGRAY_TESTS=$tmp/tests TMPDIR=$tmp \
        busybox sh "$root/tests/vm/guest/run-tests.sh")
  if echo "$out" | grep -qx 'GUEST-RESULT 1 passed, 1 failed' &&
     echo "$out" | grep -qx 'GUEST-FAIL 02-fail' && echo "$out" | grep -qx 'GUEST-PASS 01-pass'; then
    pass=$((pass + 1))
  else
    echo "runner with '$cmd':"; echo "$out"
    fail=$((fail + 1))
  fi
done
echo "stage guest-runner: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
