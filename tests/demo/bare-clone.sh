#!/usr/bin/env bash
# A user's first hour: the checkout (as git sees it, committed or not)
# copied to a directory with nothing beside it, then `make demo` and every
# command of README's examples block run there, in order.
# usage: tests/demo/bare-clone.sh BUILD_DIR JOBS
#   -> "stage test-bare-clone: N passed, N failed"
# The copy is BUILD_DIR/bare-clone/fpgray, alone in its directory. Its
# sources are replaced on every run; its build/ is kept, so a warm run only
# recompiles what changed, but CMake configures it afresh every time. The
# copy's build leaves the test suites out (-DFPGRAY_BUILD_TESTS=OFF): make
# test builds and runs them already; this checks the user's path.
set -uo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
top=$(mkdir -p "$1/bare-clone" && cd "$1/bare-clone" && pwd)
jobs=${2:-2}
clone=$top/fpgray
mkdir -p "$clone"
find "$clone" -mindepth 1 -maxdepth 1 ! -name build -exec rm -rf {} +
find "$top" -mindepth 1 -maxdepth 1 ! -name fpgray -exec rm -rf {} +
rm -rf "$clone/build/release/CMakeCache.txt" "$clone/build/release/build.ninja" "$clone/build/demo"
(cd "$root" && git ls-files -z -co --exclude-standard) |
  while IFS= read -r -d '' f; do
    [ -e "$root/$f" ] || continue
    mkdir -p "$clone/$(dirname "$f")"
    cp -a "$root/$f" "$clone/$f"
  done
pass=0 fail=0
run() {  # run NAME COMMAND: in the clone, counted; the output stays in the log
  if (cd "$clone" && bash -c "$2") > "$logs/$1.log" 2>&1; then
    pass=$((pass + 1)); echo "  ok   $1"
  else
    fail=$((fail + 1)); echo "  FAIL $1: $2"; tail -n 15 "$logs/$1.log" | sed 's/^/       /'
  fi
}
logs=$top/logs.$$
mkdir -p "$logs"
trap 'rm -rf "$logs"' EXIT
[ ! -e "$top/shared" ] || { echo "bare-clone: $top/shared exists"; exit 1; }

# the main job: it renders, writes both images and prints the comparison
run make-demo "make demo JOBS=$jobs CMAKE_FLAGS=-DFPGRAY_BUILD_TESTS=OFF"
grep -E "image difference|differ|krays/s|Mrays/s" "$logs/make-demo.log" | tail -n 4 | sed 's/^/       /'
run demo-images "test -s build/demo/cornell-bunny.png && test -s build/demo/cornell-bunny-embree.png && grep -q '^FPGRAY_SCENES_DIR:PATH=.*/build/release/scenes\$' build/release/CMakeCache.txt"

# README's examples, as written
n=0
while IFS= read -r cmd; do
  n=$((n + 1))
  run "readme-example-$n" "${cmd%%#*}"
done < <(sed -n '/^## The examples/,/^## /p' "$root/README.md" | sed -n '/^```sh$/,/^```$/p' | grep -v '^```')
[ "$n" -gt 0 ] || { fail=$((fail + 1)); echo "  FAIL README has no examples block"; }
# the default bunny sits where the hello programs aim: the two rays at it
# hit at the distances they have on ../shared's bunny, the others miss
run hello-default-bunny "FPGRAY_DEVICE=emu build/release/examples/hello/hello_thesis | tr '\\n' ' ' | grep -q 'ray 100: hit triangle [0-9]* at t=0.88922.*ray 101: hit triangle [0-9]* at t=1.08073.*ray 102: miss.*ray 103: miss'"
run synthbench-plots "test -s synthbench.png && test -s synthbench.svg && test -s synthbench.csv"
echo "stage test-bare-clone: $pass passed, $fail failed"
[ "$fail" = 0 ]
