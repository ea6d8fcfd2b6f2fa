#!/usr/bin/env bash
# make test: every stage in order, then one closing line with the totals
# (ctest suites, the qtest, the guest runs, and every stage that prints
# "stage NAME: N passed, N failed").
# usage: scripts/run-tests.sh BUILD_DIR STAGE...
set -uo pipefail
build=${1:-build}
shift || true
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(test-host test-asan test-qemu test-vm test-driver)
mkdir -p "$build"
log=$build/test.log
make --no-print-directory -k "${stages[@]}" 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
pass=0 fail=0
while read -r p f; do
  pass=$((pass + p)); fail=$((fail + f))
done < <(sed -n 's/^[0-9]*% tests passed, \([0-9]*\) tests\? failed out of \([0-9]*\)$/\2 \1/p' "$log" |
         awk '{print $1 - $2, $2}';
         grep -aE '^(qtest|vm [^ ]+ \([a-z]+\)|stage [A-Za-z0-9_.-]+): [0-9]+ passed, [0-9]+ failed' "$log" |
         sed 's/.*: \([0-9]*\) passed, \([0-9]*\) failed.*/\1 \2/')
if [ "$rc" -ne 0 ] && [ "$fail" -eq 0 ]; then fail=1; fi
echo "total: $pass passed, $fail failed"
exit "$rc"
