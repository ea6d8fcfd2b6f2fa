#!/usr/bin/env bash
# One row of make bench's summary (build/bench/bench.csv, see
# scripts/bench-collect.sh): appended to BENCH_DIR/rows/GROUP.csv.
# The ratio is value / baseline_value, written as measured (whether higher
# is better depends on the metric: its unit says).
# usage: bench-row.sh BENCH_DIR GROUP TARGET CASE METRIC VALUE UNIT BASELINE BASELINE_VALUE
set -euo pipefail
[ $# -eq 9 ] || { echo "usage: $0 BENCH_DIR GROUP TARGET CASE METRIC VALUE UNIT BASELINE BASELINE_VALUE" >&2; exit 2; }
dir=$1/rows
mkdir -p "$dir"
ratio=$(awk -v a="$6" -v b="$9" 'BEGIN { if (b + 0 == 0) print ""; else printf "%.4g", a / b }')
printf '%s,%s,%s,%s,%s,%s,%s,%s\n' "$3" "$4" "$5" "$6" "$7" "$8" "$9" "$ratio" >> "$dir/$2.csv"
