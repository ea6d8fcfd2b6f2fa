#!/usr/bin/env bash
# make bench-pbrt (docs/pbrt.md): pbrt's render time with "fpgray" on the
# in-process card, one ray per library call (the thesis' usage) and batched
# (each tile's camera rays in one call), against "kdtree", both thesis
# scenes at the thesis' settings, 1 and 2 threads; then the library's
# per-call overhead of the one-ray path from fpgray-synthbench on pbrt's own
# rays (batch 1 against batch 65536).
# The render time is pbrt's own "Rendering" progress time (scene loading
# and the tree builds excluded; 0.1 s resolution), best of RUNS (default 3),
# the three accelerators taking turns within each run so that a change of
# the machine's load hits them alike; the pixel samples are the thesis'
# times SPP_SCALE (default 4) so that the renders last seconds.
# Rows of make bench's summary (scripts/bench-row.sh, group pbrt): render
# time in s of each "fpgray" mode with "kdtree" as the baseline (ratio =
# fpgray time / kdtree time: 1.25 is 0.8x kdtree's speed), and the per-call
# overhead in us.
# usage: examples/pbrt-v3/bench-pbrt.sh BUILD_DIR
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "${1:-build}" && pwd)
scenes=${FPGRAY_PBRT_SCENES:-$repo/../shared/scenes/pbrt-v3}
pbrt=$build/pbrt/bin/${PBRT_BIN:-pbrt}
out=$build/pbrt/bench
bench=$build/bench
runs=${RUNS:-3}
spp_scale=${SPP_SCALE:-4}
scene_list=("bathroom bathroom/bathroom.pbrt 120x76 1 -"
            "coffee-splash coffee-splash/splash.pbrt 100x80 2 path")
accels=(kdtree one-ray batched)
mkdir -p "$out"
rm -f "$bench/rows/pbrt.csv"
row() { "$repo/scripts/bench-row.sh" "$bench" pbrt pbrt-v3 "$@"; }

render_seconds() {  # FILE THREADS: one run's "Rendering" time
  local s
  s=$("$pbrt" --nthreads "$2" "$1" 2>/dev/null | tr '\r' '\n' |
      sed -n 's/^Rendering: .*(\([0-9.]*\)s).*/\1/p' | tail -n 1)
  [ -n "$s" ] || { echo "bench-pbrt: no render time from $1" >&2; exit 1; }
  echo "$s"
}
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (b == "" || a < b) ? a : b }'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }

echo "bench-pbrt: load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
printf '%-14s %7s %9s %9s %9s %16s %16s\n' scene threads "kdtree s" "one-ray s" "batched s" \
  "one-ray speed" "batched speed"
for s in "${scene_list[@]}"; do
  read -r name main size spp integ <<< "$s"
  dir=$out/$name
  mkdir -p "$dir"
  gen=("$here/make-scene-variant.py" --scene "$scenes/$main" --out "$dir" --size "$size"
       --spp "$((spp * spp_scale))")
  [ "$integ" = - ] || gen+=(--integrator "$integ")
  "${gen[@]}" --name kdtree --image "$dir/kdtree.pfm" --accel kdtree 2> /dev/null
  "${gen[@]}" --name one-ray --image "$dir/one-ray.pfm" --accel fpgray \
    --accel-param '"string device" "emu"' 2> /dev/null
  "${gen[@]}" --name batched --image "$dir/batched.pfm" --accel fpgray \
    --accel-param '"string device" "emu" "string mode" "batched"' 2> /dev/null
  for threads in 1 2; do
    declare -A best=()
    for _ in $(seq "$runs"); do
      for a in "${accels[@]}"; do
        best[$a]=$(min "$(render_seconds "$dir/$a.pbrt" "$threads")" "${best[$a]:-}")
      done
    done
    kd=${best[kdtree]} one=${best[one-ray]} bat=${best[batched]}
    # speed: kdtree time / fpgray time (1.0 = as fast as pbrt's kdtree)
    printf '%-14s %7s %9s %9s %9s %15sx %15sx\n' "$name" "$threads" "$kd" "$one" "$bat" \
      "$(ratio "$kd" "$one")" "$(ratio "$kd" "$bat")"
    case_="$name ${size} $((spp * spp_scale))spp ${threads}thr"
    row "$case_" "render time fpgray one-ray" "$one" s "pbrt kdtree" "$kd"
    row "$case_" "render time fpgray batched" "$bat" s "pbrt kdtree" "$kd"
    unset best
  done
done

# per-call overhead of the one-ray path, on pbrt's rays (make test-pbrt's
# pbrt-card dumps, which verify to the bit)
for name in bathroom coffee-splash; do
  dump=$build/pbrt/dumps/pbrt-card/$name
  [ -f "$dump/intersect.rays" ] || { echo "bench-pbrt: no dump of $name (make test-pbrt makes it)"; continue; }
  "$build/release/examples/tools/fpgray-synthbench" --mesh "$dump/mesh.bin" \
    --rays "$dump/intersect.rays" --sweep 1,65536 --batches 20000 --ray-budget 1000000 \
    --runs 3 --quiet --csv "$out/$name-calls.csv" --plot "$out/$name-calls.png" > "$out/$name-calls.log"
  read -r one many < <(awk -F, 'NR == 2 { one = $3 } NR == 3 { many = $3 } END { print one, many }' \
                         "$out/$name-calls.csv")
  per_call=$(awk -v a="$one" -v b="$many" 'BEGIN { printf "%.3f", 1e3 / a - 1e3 / b }')
  echo "$name: one-ray calls $one krays/s, batches of 65536 $many krays/s: per-call overhead $per_call us"
  row "$name pbrt-card dump" "one-ray call overhead" "$per_call" us "" ""
done
