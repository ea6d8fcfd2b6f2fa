#!/usr/bin/env bash
# make bench-pbrt (docs/pbrt.md): pbrt's render time with "fpgray" on the
# in-process card, one ray per library call (the thesis' usage) and batched
# (each tile's camera rays in one call), against "kdtree", both thesis
# scenes at the thesis' settings, 1 and 2 threads; "fpgray" as a user
# writes it ("emu": one in-process card per render thread) and on one
# in-process card for all threads ("integer cards" 1); then the library's
# per-call overhead of the one-ray path from fpgray-synthbench on pbrt's own
# rays (batch 1 against batch 65536).
# Two times per render, both without scene loading and tree builds, both
# as differences of two whole runs of pbrt: the scene at the thesis' pixel
# samples times SPP_SCALE (the render measured) and the same scene at the
# thesis' own pixel samples (the base: parsing, the tree build, the card
# upload and a render of those few samples). The render's time is the
# first minus the second, i.e. the time of the (SPP_SCALE - 1) x thesis
# samples per pixel the first run traces more: its wall time (the
# process', in ms) and its CPU time (the process' user + system time,
# getrusage's ms, the card model's traversal included: it runs in the
# calling thread). Before, the CPU time was the process' time times the
# share of pbrt's profiler samples in Integrator::Render(): at 100 Hz over
# renders of a few seconds that share has a sampling error of about 6 %
# (a few hundred samples), as large as the differences measured, and pbrt's
# progress bar gives the wall time in 0.5 s steps. On a machine loaded by
# other work the wall time mostly measures the load, the CPU time much
# less. Best of RUNS (default 3) for each of the two runs, the
# accelerators taking turns within each run so that a change of the
# machine's load hits them alike; SPP_SCALE (default 4, at least 2) makes
# the renders last seconds; THREADS (default "1 2") the thread counts.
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

run_seconds() {  # FILE THREADS: one whole run's "WALL CPU" seconds (ms resolution)
  local log=${1%.pbrt}.log times
  local TIMEFORMAT='%R %U %S'
  times=$( { time "$pbrt" --nthreads "$2" "$1" > "$log" 2>&1; } 2>&1 ) ||
    { tail -n 5 "$log" >&2; exit 1; }
  awk -v t="$times" 'BEGIN { split(t, u, " "); printf "%.3f %.3f\n", u[1], u[2] + u[3] }'
}
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (b == "" || a < b) ? a : b }'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }
minus() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a - b }'; }
[ "$spp_scale" -ge 2 ] || { echo "bench-pbrt: SPP_SCALE must be at least 2 (the render is the difference to 1x)" >&2; exit 2; }

echo "bench-pbrt: load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo "render time in s, wall / CPU, of $((spp_scale - 1))x the thesis' pixel samples (a run at ${spp_scale}x minus one at 1x); speed = kdtree's time / fpgray's"
printf '%-14s %7s %13s' scene threads kdtree
for m in "${modes[@]}"; do printf ' %15s' "$m"; done
for m in "${modes[@]}"; do printf ' %15s' "$m speed"; done
echo
# NAME ACCEL [PARAM]: the scene of this iteration ($main, $size, $spp,
# $integ, $dir) twice: the render, and its base at the thesis' samples
variant() {
  local base_spp full_spp=$((spp * spp_scale)) suffix
  for base_spp in "$full_spp" "$spp"; do
    suffix=$([ "$base_spp" = "$full_spp" ] || echo -base)
    local gen=("$here/make-scene-variant.py" --scene "$scenes/$main" --out "$dir" --size "$size"
               --spp "$base_spp" --name "$1$suffix" --image "$dir/$1$suffix.pfm" --accel "$2")
    [ "$integ" = - ] || gen+=(--integrator "$integ")
    [ -z "${3:-}" ] || gen+=(--accel-param "$3")
    "${gen[@]}" 2> /dev/null
  done
}
for s in "${scene_list[@]}"; do
  read -r name main size spp integ <<< "$s"
  dir=$out/$name
  mkdir -p "$dir"
  variant kdtree kdtree
  variant one-ray fpgray '"string device" "emu"'
  variant batched fpgray '"string device" "emu" "string mode" "batched"'
  # one in-process card for every render thread: one card takes one
  # transfer at a time, as the hardware does, so the threads take turns
  variant one-ray-1card fpgray '"string device" "emu" "integer cards" 1'
  variant batched-1card fpgray \
    '"string device" "emu" "integer cards" 1 "string mode" "batched"'
  for threads in $threads_list; do
    declare -A wall=() cpu=() wall0=() cpu0=()
    for _ in $(seq "$runs"); do
      for a in "${accels[@]}"; do
        read -r w c < <(run_seconds "$dir/$a.pbrt" "$threads")
        wall[$a]=$(min "$w" "${wall[$a]:-}")
        cpu[$a]=$(min "$c" "${cpu[$a]:-}")
        read -r w c < <(run_seconds "$dir/$a-base.pbrt" "$threads")
        wall0[$a]=$(min "$w" "${wall0[$a]:-}")
        cpu0[$a]=$(min "$c" "${cpu0[$a]:-}")
      done
    done
    for a in "${accels[@]}"; do  # the render: the run at SPP_SCALE x minus the base
      wall[$a]=$(minus "${wall[$a]}" "${wall0[$a]}")
      cpu[$a]=$(minus "${cpu[$a]}" "${cpu0[$a]}")
      awk -v w="${wall[$a]}" -v c="${cpu[$a]}" 'BEGIN { exit !(w <= 0 || c <= 0) }' &&
        echo "bench-pbrt: $name, $a, THREADS=$threads: the render took no time beside its" \
             "base run (wall ${wall[$a]} s, CPU ${cpu[$a]} s): the machine's load is larger" \
             "than the render; take a larger SPP_SCALE" >&2
    done
    # speed: kdtree time / fpgray time (1.0 = as fast as pbrt's kdtree)
    printf '%-14s %7s %13s' "$name" "$threads" "${wall[kdtree]} / ${cpu[kdtree]}"
    for m in "${modes[@]}"; do printf ' %15s' "${wall[$m]} / ${cpu[$m]}"; done
    for m in "${modes[@]}"; do
      printf ' %15s' "$(ratio "${wall[kdtree]}" "${wall[$m]}")x / $(ratio "${cpu[kdtree]}" "${cpu[$m]}")x"
    done
    echo
    case_="$name ${size} $((spp * spp_scale))-${spp}spp ${threads}thr"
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
    unset wall cpu wall0 cpu0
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
