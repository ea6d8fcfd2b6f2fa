#!/usr/bin/env bash
# make bench-pbrt (docs/pbrt.md): pbrt's render time with "fpgray" (one ray
# per library call, the thesis' usage, on the in-process card) against
# "kdtree", both thesis scenes at the thesis' settings, 1 and 2 threads;
# then the library's per-call overhead of the one-ray path from
# fpgray-synthbench on pbrt's own rays (batch 1 against batch 65536).
# The render time is pbrt's own "Rendering" progress time (scene loading
# and the tree builds excluded; 0.1 s resolution), best of RUNS (default 3);
# the pixel samples are the thesis' times SPP_SCALE (default 4) so that the
# renders last seconds.
# usage: examples/pbrt-v3/bench-pbrt.sh BUILD_DIR
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "${1:-build}" && pwd)
scenes=${FPGRAY_PBRT_SCENES:-$repo/../shared/scenes/pbrt-v3}
pbrt=$build/pbrt/bin/${PBRT_BIN:-pbrt}
out=$build/pbrt/bench
runs=${RUNS:-3}
spp_scale=${SPP_SCALE:-4}
scene_list=("bathroom bathroom/bathroom.pbrt 120x76 1 -"
            "coffee-splash coffee-splash/splash.pbrt 100x80 2 path")

render_seconds() {  # FILE THREADS: best "Rendering" time of $runs runs
  local best="" s
  for _ in $(seq "$runs"); do
    s=$("$pbrt" --nthreads "$2" "$1" 2>/dev/null | tr '\r' '\n' |
        sed -n 's/^Rendering: .*(\([0-9.]*\)s).*/\1/p' | tail -n 1)
    [ -n "$s" ] || { echo "bench-pbrt: no render time from $1" >&2; exit 1; }
    best=$(awk -v a="$s" -v b="$best" 'BEGIN { print (b == "" || a < b) ? a : b }')
  done
  echo "$best"
}

printf '%-14s %7s %10s %10s %12s\n' scene threads "kdtree s" "fpgray s" "speed ratio"
for s in "${scene_list[@]}"; do
  read -r name main size spp integ <<< "$s"
  dir=$out/$name
  mkdir -p "$dir"
  gen=("$here/make-scene-variant.py" --scene "$scenes/$main" --out "$dir" --size "$size"
       --spp "$((spp * spp_scale))")
  [ "$integ" = - ] || gen+=(--integrator "$integ")
  "${gen[@]}" --name kdtree --image "$dir/kdtree.pfm" --accel kdtree 2> /dev/null
  "${gen[@]}" --name fpgray --image "$dir/fpgray.pfm" --accel fpgray \
    --accel-param '"string device" "emu"' 2> /dev/null
  for threads in 1 2; do
    kd=$(render_seconds "$dir/kdtree.pbrt" "$threads")
    fp=$(render_seconds "$dir/fpgray.pbrt" "$threads")
    # speed ratio: kdtree time / fpgray time (1.0 = as fast as pbrt's kdtree)
    printf '%-14s %7s %10s %10s %11.2fx\n' "$name" "$threads" "$kd" "$fp" \
      "$(awk -v a="$kd" -v b="$fp" 'BEGIN { print a / b }')"
  done
done

# per-call overhead of the one-ray path, on pbrt's rays (make test-pbrt's
# pbrt-card dumps, which verify to the bit)
for name in bathroom coffee-splash; do
  dump=$build/pbrt/dumps/pbrt-card/$name
  [ -f "$dump/intersect.rays" ] || continue
  "$build/release/examples/tools/fpgray-synthbench" --mesh "$dump/mesh.bin" \
    --rays "$dump/intersect.rays" --sweep 1,65536 --batches 20000 --ray-budget 1000000 \
    --runs 3 --quiet --csv "$out/$name-calls.csv" --plot "$out/$name-calls.png" > "$out/$name-calls.log"
  awk -F, -v n="$name" 'NR == 2 { one = $3 } NR == 3 { many = $3 }
    END { printf "%s: one-ray calls %.1f krays/s, batches of 65536 %.1f krays/s: " \
                 "per-call overhead %.2f us\n", n, one, many, 1e3 / one - 1e3 / many }' \
    "$out/$name-calls.csv"
done
