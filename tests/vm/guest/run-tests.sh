# The guest's test runner, sourced by init (and run on the host by
# tests/vm/runner-test.sh): every $tests/*.sh in order, each passing by
# exit 0; prints GUEST-PASS/GUEST-FAIL and GUEST-TIME per test and one
# GUEST-RESULT line.
# With fpgray.show=1 on the command line the output is shown as it comes;
# the status is still the test's own, never that of the pipe's last command.
cmdline=${FPGRAY_CMDLINE:-/proc/cmdline}
tests=${FPGRAY_TESTS:-/tests}
tmp=${TMPDIR:-/tmp}
pass=0
fail=0
for t in "$tests"/*.sh; do
  [ -f "$t" ] || continue
  name=$(basename "$t" .sh)
  t0=$(date +%s)
  if grep -q fpgray.show=1 "$cmdline"; then
    { sh "$t" 2>&1; echo $? > "$tmp/status"; } | tee "$tmp/out"
    st=$(cat "$tmp/status")
  else
    sh "$t" > "$tmp/out" 2>&1
    st=$?
  fi
  if [ "$st" -eq 0 ]; then
    echo "GUEST-PASS $name"
    pass=$((pass + 1))
  else
    echo "GUEST-FAIL $name"
    sed 's/^/    /' "$tmp/out"
    fail=$((fail + 1))
  fi
  # where a guest's minutes go (guest clock: under TCG close to the host's)
  echo "GUEST-TIME $name $(( $(date +%s) - t0 )) s"
done
echo "GUEST-RESULT $pass passed, $fail failed"
