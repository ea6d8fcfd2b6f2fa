#!/usr/bin/env bash
# The end of make bench: every benchmark wrote its rows to BENCH_DIR/rows/*.csv
# (one file per benchmark, rewritten by each run of it); this joins them into
# BENCH_DIR/bench.csv with a header and prints them as one table, with the
# machine the run was on.
# usage: bench-collect.sh BENCH_DIR
set -euo pipefail
dir=${1:?usage: $0 BENCH_DIR}
out=$dir/bench.csv
header=target,case,metric,value,unit,baseline,baseline_value,ratio
machine="$(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)"
{
  echo "# machine: $machine; guests under ${FPGRAY_VM_ACCEL:-tcg}"
  echo "$header"
  cat "$dir"/rows/*.csv 2>/dev/null || true
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "make bench summary ($out; machine: $machine)"
grep -v '^#' "$out" | column -s, -t
