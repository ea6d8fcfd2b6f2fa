#!/usr/bin/env bash
# make bench-pbrt (docs/pbrt.md): pbrt's render time with "fpgray" on the
# in-process card, one ray per library call (the thesis' usage) and batched
# (each tile's camera rays in one call), against "kdtree", both thesis
# scenes at the thesis' settings, 1 and 2 threads; "fpgray" as a user
# writes it ("emu": one in-process card per render thread) and on one
# in-process card for all threads ("integer cards" 1); then the library's
# per-call overhead of the one-ray path from fpgray-synthbench on pbrt's own
# rays (batch 1 against batch 65536).
# Two times per render, both without scene loading and tree builds: the
# wall time of pbrt's "Rendering" progress bar (0.1 s resolution), and the
# render's CPU time: the process' user + system time times the share of
# pbrt's own profiler samples (SIGPROF, which ticks with CPU time) that fall
# in "Integrator::Render()", the card model's traversal included (it runs
# in the calling thread). (The profiler's printed times are that share of
# the wall time, not CPU time.) On a machine loaded by other work the wall
# time mostly measures the load; the CPU time much less, so at 1 thread it
# is the headline. Best of RUNS (default 3), the three accelerators taking turns
# within each run so that a change of the machine's load hits them alike;
# the pixel samples are the thesis' times SPP_SCALE (default 4) so that the
# renders last seconds; THREADS (default "1 2") the thread counts.
# Rows of make bench's summary (scripts/bench-row.sh, group pbrt): render
# wall and CPU time in s of each "fpgray" mode with "kdtree" as the
# baseline (ratio = fpgray time / kdtree time: 1.25 is 0.8x kdtree's
# speed), and the per-call overhead in us.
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
threads_list=${THREADS:-1 2}
scene_list=("bathroom bathroom/bathroom.pbrt 120x76 1 -"
            "coffee-splash coffee-splash/splash.pbrt 100x80 2 path")
accels=(kdtree one-ray batched one-ray-1card batched-1card)
modes=("${accels[@]:1}")
mkdir -p "$out"
rm -f "$bench/rows/pbrt.csv"
row() { "$repo/scripts/bench-row.sh" "$bench" pbrt pbrt-v3 "$@"; }

render_seconds() {  # FILE THREADS: one run's "WALL CPU" render seconds
  local log=${1%.pbrt}.log wall cpu
  local TIMEFORMAT='%U %S' usr_sys
  usr_sys=$( { time "$pbrt" --nthreads "$2" "$1" > "$log" 2>&1; } 2>&1 ) ||
    { tail -n 5 "$log" >&2; exit 1; }
  wall=$(tr '\r' '\n' < "$log" | sed -n 's/^Rendering: .*(\([0-9.]*\)s).*/\1/p' | tail -n 1)
  # the profile's first (hierarchical) "Integrator::Render()" line: its share
  cpu=$(sed -n 's/^    Integrator::Render()  *\([0-9.]*\)% .*/\1/p' "$log" | head -n 1 |
        awk -v t="$usr_sys" '{ split(t, a, " "); printf "%.2f", $1 / 100 * (a[1] + a[2]) }')
  [ -n "$wall" ] && [ -n "$cpu" ] || { echo "bench-pbrt: no render time in $log" >&2; exit 1; }
  echo "$wall $cpu"
}
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (b == "" || a < b) ? a : b }'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }

echo "bench-pbrt: load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo "render time in s, wall / CPU (pbrt's profiler); speed = kdtree's time / fpgray's"
printf '%-14s %7s %13s' scene threads kdtree
for m in "${modes[@]}"; do printf ' %15s' "$m"; done
for m in "${modes[@]}"; do printf ' %15s' "$m speed"; done
echo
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
  # one in-process card for every render thread: one card takes one
  # transfer at a time, as the hardware does, so the threads take turns
  "${gen[@]}" --name one-ray-1card --image "$dir/one-ray-1card.pfm" --accel fpgray \
    --accel-param '"string device" "emu" "integer cards" 1' 2> /dev/null
  "${gen[@]}" --name batched-1card --image "$dir/batched-1card.pfm" --accel fpgray \
    --accel-param '"string device" "emu" "integer cards" 1 "string mode" "batched"' 2> /dev/null
  for threads in $threads_list; do
    declare -A wall=() cpu=()
    for _ in $(seq "$runs"); do
      for a in "${accels[@]}"; do
        read -r w c < <(render_seconds "$dir/$a.pbrt" "$threads")
        wall[$a]=$(min "$w" "${wall[$a]:-}")
        cpu[$a]=$(min "$c" "${cpu[$a]:-}")
      done
    done
    # speed: kdtree time / fpgray time (1.0 = as fast as pbrt's kdtree)
    printf '%-14s %7s %13s' "$name" "$threads" "${wall[kdtree]} / ${cpu[kdtree]}"
    for m in "${modes[@]}"; do printf ' %15s' "${wall[$m]} / ${cpu[$m]}"; done
    for m in "${modes[@]}"; do
      printf ' %15s' "$(ratio "${wall[kdtree]}" "${wall[$m]}")x / $(ratio "${cpu[kdtree]}" "${cpu[$m]}")x"
    done
    echo
    case_="$name ${size} $((spp * spp_scale))spp ${threads}thr"
    for m in "${modes[@]}"; do
      row "$case_" "render wall time fpgray $m" "${wall[$m]}" s "pbrt kdtree" "${wall[kdtree]}"
      row "$case_" "render CPU time fpgray $m" "${cpu[$m]}" s "pbrt kdtree" "${cpu[kdtree]}"
    done
    # a card per thread answers as one card does: the same image to the
    # bit (bdpt, the bathroom's, sums its light-path splats in thread order,
    # so there only at one thread)
    if [ "$threads" = 1 ] || [ "$integ" = path ]; then
      for m in batched one-ray-1card batched-1card; do
        cmp -s "$dir/one-ray.pfm" "$dir/$m.pfm" ||
          { echo "bench-pbrt: $name: $m rendered another image than one-ray" >&2; exit 1; }
      done
    fi
    unset wall cpu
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
