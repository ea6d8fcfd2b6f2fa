#!/usr/bin/env bash
# make test: every stage, then one closing line with the totals (ctest
# suites, the qtest, the guest runs, and every stage that prints
# "stage NAME: N passed, N failed").
# usage: scripts/run-tests.sh BUILD_DIR STAGE...
#
# How the stages share 2 cores (the top Makefile's test target sets these
# from mk/kernel.mk; without them every stage runs in order in one make -k):
#   FPGRAY_TEST_EARLY        built in the background from the start, at nice
#                            10 (the debug kernel: it needs nothing else)
#   FPGRAY_TEST_AFTER_BUILD  built in the background, at nice 10, once
#                            `make build` is done (pbrt links libfpgray)
#   FPGRAY_TEST_POOL         stages run after the others, FPGRAY_TEST_JOBS at
#                            a time (the guests: a TCG guest keeps about one
#                            core busy), by one make -k -j --output-sync=target
#                            so that each VM's output stays whole in the log
#   FPGRAY_TEST_PREBUILT     what the pool takes as made (make -o): built
#                            before it, by the host stages or here
# A background build a stage needs meanwhile is waited for (the debug
# kernel's build.sh holds a lock; the pool starts after the AFTER_BUILD
# builds). Every make runs with -k, and each make's failure counts, so a
# failing stage hides no other's result. Each step prints "time NAME: N s".
set -uo pipefail
build=${1:-build}
shift || true
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(test-host test-asan test-qemu test-vm test-driver)
mkdir -p "$build"
build=$(cd "$build" && pwd)
log=$build/test.log
steps=$build/test-steps
rm -rf "$steps"
mkdir -p "$steps"
: > "$steps/failed"

early=${FPGRAY_TEST_EARLY:-}
after_build=${FPGRAY_TEST_AFTER_BUILD:-}
pool_order=${FPGRAY_TEST_POOL:-}
prebuilt=${FPGRAY_TEST_PREBUILT:-}
jobs=${FPGRAY_TEST_JOBS:-2}

mk() { make --no-print-directory -k "$@"; }
. "$(dirname "$0")/children-cpu.sh"
# CPU seconds of every finished child of this shell so far, into $cpu
cpu_now() { children_cpu cpu "$steps/times.$BASHPID"; }
in_list() { local x=$1; shift; for y in "$@"; do [ "$x" = "$y" ] && return 0; done; return 1; }

# step NAME MAKE-ARGS...: one make in the foreground, timed, its failure kept
step() {
  local name=$1 s c r
  shift
  s=$(date +%s)
  cpu_now; c=$cpu
  mk "$@" 2>&1
  r=$?
  cpu_now
  echo "time $name: $(( $(date +%s) - s )) s, $(( cpu - c )) s CPU"
  [ "$r" -eq 0 ] || echo "$name" >> "$steps/failed"
}

# background NAME MAKE-ARGS...: one make at nice 10, its output kept apart
# and shown whole by finish NAME
background() {
  local name=$1
  shift
  (
    s=$(date +%s)
    nice -n 10 make --no-print-directory -k "$@" > "$steps/$name.out" 2>&1
    r=$?
    cpu_now
    echo "time $name (background, nice 10): $(( $(date +%s) - s )) s, $cpu s CPU" >> "$steps/$name.out"
    [ "$r" -eq 0 ] || echo "$name" >> "$steps/failed"
  ) &
  echo $! > "$steps/$name.pid"
}
finish() {
  local name=$1
  [ -f "$steps/$name.pid" ] || return 0
  wait "$(cat "$steps/$name.pid")" 2>/dev/null
  rm -f "$steps/$name.pid"
  echo "== background build $name =="
  cat "$steps/$name.out"
}

run_all() {
  local t0 s host=() pool=() o=()
  t0=$(date +%s)
  if [ -z "$pool_order$early$after_build" ]; then
    step stages "${stages[@]}"
  else
    for s in "${stages[@]}"; do
      in_list "$s" $pool_order || host+=("$s")
    done
    for s in $pool_order; do
      in_list "$s" "${stages[@]}" && pool+=("$s")
    done
    # every package first, in one apt-get: the background builds and the
    # host stages would otherwise meet at the dpkg lock on a fresh machine
    s=$(date +%s)
    scripts/setup-deps.sh all 2>&1 || echo deps >> "$steps/failed"
    echo "time deps: $(( $(date +%s) - s )) s, load $(cut -d' ' -f1-3 /proc/loadavg)"
    [ -z "$early" ] || background early $early
    if [ -n "$after_build" ]; then
      step build build
      background after-build -o build -o deps $after_build
    fi
    for s in "${host[@]}"; do
      step "$s" "$s"
    done
    if [ ${#pool[@]} -gt 0 ]; then
      # what the pool takes as made, less what the background builds make
      local need=()
      for s in $prebuilt; do
        in_list "$s" $after_build $early || need+=("$s")
      done
      [ ${#need[@]} -eq 0 ] || step prepare "${need[@]}"
      finish after-build
      for s in $prebuilt; do o+=(-o "$s"); done
      step "guests (${pool[*]}, $jobs at a time)" -j"$jobs" --output-sync=target "${o[@]}" "${pool[@]}"
    fi
    finish after-build
    finish early
  fi
  cpu_now
  echo "time make test: $(( $(date +%s) - t0 )) s, $cpu s CPU, load $(cut -d' ' -f1-3 /proc/loadavg) at the end"
}

run_all | tee "$log"
pass=0 fail=0
while read -r p f; do
  pass=$((pass + p)); fail=$((fail + f))
done < <(sed -n 's/^[0-9]*% tests passed, \([0-9]*\) tests\? failed out of \([0-9]*\)$/\2 \1/p' "$log" |
         awk '{print $1 - $2, $2}';
         grep -aE '^(qtest|vm [^ ]+ \([a-z]+\)|stage [A-Za-z0-9_.-]+): [0-9]+ passed, [0-9]+ failed' "$log" |
         sed 's/.*: \([0-9]*\) passed, \([0-9]*\) failed.*/\1 \2/')
rc=0
if [ -s "$steps/failed" ]; then
  rc=2
  echo "failed: $(tr '\n' ' ' < "$steps/failed")"
  [ "$fail" -ne 0 ] || fail=1
fi
echo "total: $pass passed, $fail failed"
exit "$rc"
