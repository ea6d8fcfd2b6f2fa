#!/usr/bin/env bash
# make test-pbrt (docs/pbrt.md): pbrt-v3 on the in-process card.
# For both thesis scenes at the thesis' settings and both pbrt builds (stock
# pbrt, and pbrt-card whose triangle test computes e0..e2 in double as the
# card does):
#   1. render with "fpgray" "string dump": pbrt's own kdtree answers, every
#      ray and its result go to a DUMP-FORMAT dump (traced order), with the
#      tiles' first rays (tiles.txt, checked by check-tile-marks.py);
#   2. render with "fpgray" on the in-process card (one ray per call), and
#      for pbrt-card also in the batched mode (each tile's camera rays in one
#      call: every camera ray, width x height x spp, answered from a batch,
#      one batch per 16x16 tile);
#   3. the images: identical for pbrt-card (batched too), nearly identical for stock pbrt
#      (both renders on 1 thread: BDPT's light-tracing splats are summed
#      in thread order, so 2 threads alone change low bits of the image);
#   4. pbrt-dump-check: the card on every ray of the dump against pbrt, bit
#      for bit (--exact for pbrt-card: any difference fails), the rays in
#      one call and (pbrt-card) one ray per call;
#   5. fpgray-synthbench on the dump, every ray verified (pbrt-card; on stock
#      pbrt's dumps the verdict is reported: its float edge functions put a
#      few grazing hits beyond the thesis' 1e-5 tolerance, docs/pbrt.md).
# and a small mixed scene (examples/pbrt-v3/scenes/mixed.pbrt): what the card
# cannot answer stays with pbrt's kdtree, the image is kdtree's, in both
# modes, also with a sampler whose camera rays the batched mode cannot
# predict.
# usage: examples/pbrt-v3/test-pbrt.sh BUILD_DIR
# The dumps stay in BUILD_DIR/pbrt/dumps/{pbrt,pbrt-card}/{bathroom,coffee-splash}.
set -uo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "${1:-build}" && pwd)
scenes=${FPGRAY_PBRT_SCENES:-$repo/../shared/scenes/pbrt-v3}
bin=$build/pbrt/bin
tools=$build/release/examples
out=$build/pbrt/test
dumps=$build/pbrt/dumps
pass=0 fail=0

ok() { echo "PASS $*"; pass=$((pass + 1)); }
bad() { echo "FAIL $*"; fail=$((fail + 1)); }
run() {  # run NAME LOG command...: PASS/FAIL by exit status, log kept
  local name=$1 log=$2
  shift 2
  if "$@" > "$log" 2>&1; then ok "$name"; else bad "$name (see $log)"; tail -n 5 "$log"; fi
}

# scene name, main file, size, spp, integrator ("-" = the scene's own),
# camera (pinhole: each camera ray starts at the eye; lens: it does not)
scene_list=("bathroom bathroom/bathroom.pbrt 120x76 1 - lens"
            "coffee-splash coffee-splash/splash.pbrt 100x80 2 path pinhole")

for variant in pbrt-card pbrt; do
  for s in "${scene_list[@]}"; do
    read -r name main size spp integ camera <<< "$s"
    dir=$out/$variant/$name
    dump=$dumps/$variant/$name
    rm -rf "$dir" "$dump"
    mkdir -p "$dir" "$dump"
    gen=("$here/make-scene-variant.py" --scene "$scenes/$main" --out "$dir" --size "$size"
         --spp "$spp")
    [ "$integ" = - ] || gen+=(--integrator "$integ")
    "${gen[@]}" --name dump --image "$dir/kdtree.pfm" --accel fpgray \
      --accel-param "\"string dump\" \"$dump\"" 2> "$dir/variant.log" &&
    "${gen[@]}" --name card --image "$dir/fpgray.pfm" --accel fpgray \
      --accel-param '"string device" "emu"' 2>> "$dir/variant.log" ||
      { bad "$variant $name: scene variants"; continue; }

    run "$variant $name: render with pbrt's kdtree, dump the rays" "$dir/dump.log" \
      "$bin/$variant" --nthreads 1 "$dir/dump.pbrt"
    pin=(); [ "$camera" = pinhole ] && pin=(--pinhole)
    run "$variant $name: the dump's tile marks (tiles.txt) cut it at the tiles" \
      "$dir/tiles.log" "$here/check-tile-marks.py" --dump "$dump" --size "$size" \
      --spp "$spp" "${pin[@]}"
    run "$variant $name: render on the in-process card" "$dir/card.log" \
      "$bin/$variant" --nthreads 1 "$dir/card.pbrt"
    grep -h "^fpgray:" "$dir/dump.log" "$dir/card.log" | sed 's/^/  /'
    if [ "$variant" = pbrt-card ]; then
      "${gen[@]}" --name batched --image "$dir/batched.pfm" --accel fpgray \
        --accel-param '"string device" "emu" "string mode" "batched"' 2>> "$dir/variant.log"
      run "$variant $name: render in batched mode" "$dir/batched.log" \
        "$bin/$variant" --nthreads 1 "$dir/batched.pbrt"
      run "$variant $name: batched image identical to kdtree image" "$dir/compare-batched.log" \
        "$here/compare-images.py" --identical "$dir/kdtree.pfm" "$dir/batched.pfm"
      # every camera ray (one per pixel sample) traced ahead and used, one
      # library call per 16x16 tile
      w=${size%x*} h=${size#*x}
      want="$((w * h * spp)) camera rays traced ahead in $(( ((w + 15) / 16) * ((h + 15) / 16) )) calls, $((w * h * spp)) of them answered"
      if grep -q "^fpgray: batched: $want" "$dir/batched.log"; then
        ok "$variant $name: batched: $want"
      else
        bad "$variant $name: batched: want \"$want\", got: $(grep '^fpgray: batched' "$dir/batched.log")"
      fi
    fi

    if [ "$variant" = pbrt-card ]; then
      run "$variant $name: card image identical to kdtree image" "$dir/compare.log" \
        "$here/compare-images.py" --identical "$dir/kdtree.pfm" "$dir/fpgray.pfm"
      run "$variant $name: every ray bit-exact (intersect, occlusion)" "$dir/check.log" \
        "$tools/pbrt-v3/pbrt-dump-check" --exact --dump "$dump"
      run "$variant $name: every ray bit-exact, one ray per call" "$dir/check-one.log" \
        "$tools/pbrt-v3/pbrt-dump-check" --exact --batch 1 --dump "$dump"
    else
      # stock pbrt's float edge functions round t and b0..b2 differently
      # from the card's double ones on many hits: hit points move by ulps,
      # the paths after them by more; the image stays close on average
      run "$variant $name: card image nearly identical (mean |diff| < 1% of the mean)" \
        "$dir/compare.log" "$here/compare-images.py" --max-mean-diff 0.01 \
        "$dir/kdtree.pfm" "$dir/fpgray.pfm"
      run "$variant $name: differences against stock pbrt counted" "$dir/check.log" \
        "$tools/pbrt-v3/pbrt-dump-check" --dump "$dump"
    fi
    sed 's/^/  /' "$dir/compare.log" "$dir/check.log" | grep -v "^  *ray\|^    " | head -n 6
    n=$(sed -n 's/^intersect .*: \([0-9]*\) rays.*/\1/p' "$dir/check.log")
    synth=("$tools/tools/fpgray-synthbench" --mesh "$dump/mesh.bin" --rays "$dump/intersect.rays"
           --sweep "1,4096,${n:-1}" --batches 100 --ray-budget 400000 --runs 1 --quiet
           --csv "$dir/synthbench.csv" --plot "$dir/synthbench.png")
    if [ "$variant" = pbrt-card ]; then
      run "$variant $name: fpgray-synthbench verifies every ray" "$dir/synthbench.log" "${synth[@]}"
    else
      "${synth[@]}" > "$dir/synthbench.log" 2>&1 || true
    fi
    grep -h "^verified" "$dir/synthbench.log" | sed "s/^/  synthbench: /"
  done
done

# What the card cannot answer (a sphere, alpha-masked triangles, object
# instances) stays with pbrt's kdtree beside the card, and says so; the
# image is that of "kdtree"
dir=$out/mixed
mkdir -p "$dir"
mixed() {  # NAME SAMPLER ACCELERATOR...: render mixed.pbrt with them
  local name=$1 sampler=$2
  shift 2
  sed -e "s|\"OUT\"|\"$dir/$name.pfm\"|" -e "s|^# ACCELERATOR|Accelerator $*|" \
    -e "s|^Sampler \"halton\"|Sampler \"$sampler\"|" \
    "$here/scenes/mixed.pbrt" > "$dir/$name.pbrt"
  "$bin/pbrt-card" --nthreads 1 "$dir/$name.pbrt" > "$dir/$name.log" 2>&1
}
mixed kdtree halton '"kdtree"'
mixed fpgray halton '"fpgray"'
mixed batched halton '"fpgray" "string mode" "batched"'
if grep -q "fpgray: 5 primitive(s) stay with pbrt's kdtree (2 alpha-masked triangles, 3 other" \
     "$dir/fpgray.log" &&
   "$here/compare-images.py" --identical "$dir/kdtree.pfm" "$dir/fpgray.pfm" > "$dir/compare.log"; then
  ok "mixed scene: sphere, alpha mask, instances beside the card; image identical to kdtree"
else
  bad "mixed scene: fallback beside the card (see $dir)"
fi
# batched, a global sampler (halton): 64x48 pixels x 4 samples, 4x3 tiles
if grep -q "^fpgray: batched: 12288 camera rays traced ahead in 12 calls, 12288 of them" \
     "$dir/batched.log" &&
   "$here/compare-images.py" --identical "$dir/kdtree.pfm" "$dir/batched.pfm" > "$dir/compare.log"; then
  ok "mixed scene, batched: every camera ray from a batch; image identical to kdtree"
else
  bad "mixed scene, batched (see $dir/batched.log)"
fi
# batched, a pixel sampler (stratified): its later pixels depend on what the
# integrator drew, the predicted rays mostly miss and go one by one: the
# image is still kdtree's
mixed kdtree-strat stratified '"kdtree"'
mixed batched-strat stratified '"fpgray" "string mode" "batched"'
# (stratified: 4x4 samples per pixel)
read -r ahead used < <(sed -n 's/^fpgray: batched: \([0-9]*\) camera rays traced ahead in 12 calls, \([0-9]*\) of them.*/\1 \2/p' \
                         "$dir/batched-strat.log")
if [ "${ahead:-0}" = 49152 ] && [ "${used:-49152}" -lt 49152 ] &&
   "$here/compare-images.py" --identical "$dir/kdtree-strat.pfm" "$dir/batched-strat.pfm" \
     > "$dir/compare.log"; then
  ok "mixed scene, batched with a stratified sampler: $used of $ahead predicted rays used; image identical to kdtree"
else
  bad "mixed scene, batched with a stratified sampler (see $dir/batched-strat.log)"
fi
# two render threads on the in-process card: one card per thread, each
# thread on its own, the same image (the path tracer's tiles do not overlap
# with pbrt's box filter, so the thread order changes no pixel)
mixed2() {  # NAME ACCELERATOR...: mixed.pbrt with them on two threads
  local name=$1
  shift
  sed -e "s|\"OUT\"|\"$dir/$name.pfm\"|" -e "s|^# ACCELERATOR|Accelerator $*|" \
    "$here/scenes/mixed.pbrt" > "$dir/$name.pbrt"
  "$bin/pbrt-card" --nthreads 2 "$dir/$name.pbrt" > "$dir/$name.log" 2>&1
}
for m in one-ray batched; do
  mixed2 "threads2-$m" '"fpgray" "string device" "emu"' "$([ $m = batched ] && echo '"string mode" "batched"')"
  # one line per aggregate (the scene's and each instance's): every card
  # of each answered rays
  lines=$(grep -c "^fpgray: rays per card: " "$dir/threads2-$m.log" || true)
  both=$(grep -c "^fpgray: rays per card: [1-9][0-9]*, [1-9][0-9]*$" "$dir/threads2-$m.log" || true)
  if grep -q "; 2 in-process cards, one per render thread" "$dir/threads2-$m.log" &&
     [ "$lines" -ge 1 ] && [ "$both" = "$lines" ] &&
     "$here/compare-images.py" --identical "$dir/kdtree.pfm" "$dir/threads2-$m.pfm" > "$dir/compare.log"; then
    ok "mixed scene, 2 threads, $m: a card per render thread, each answered rays ($both aggregates); image identical to kdtree"
  else
    bad "mixed scene, 2 threads, $m: a card per render thread (see $dir/threads2-$m.log)"
  fi
done
# "integer cards" 1: both threads on one card, still kdtree's image
mixed2 threads2-1card '"fpgray" "string device" "emu" "integer cards" 1'
if ! grep -q "in-process cards, one per render thread\|^fpgray: rays per card" "$dir/threads2-1card.log" &&
   "$here/compare-images.py" --identical "$dir/kdtree.pfm" "$dir/threads2-1card.pfm" > "$dir/compare.log"; then
  ok "mixed scene, 2 threads, \"integer cards\" 1: one card for both; image identical to kdtree"
else
  bad "mixed scene, 2 threads, one card (see $dir/threads2-1card.log)"
fi
# a card count below 1: one line, exit status non-zero, no image
mixed2 bad-cards '"fpgray" "integer cards" -1'
if [ ! -e "$dir/bad-cards.pfm" ] && grep -q '^fpgray: "integer cards" -1: use 1 or more' "$dir/bad-cards.log" &&
   ! "$bin/pbrt-card" --nthreads 1 "$dir/bad-cards.pbrt" > /dev/null 2>&1; then
  ok "\"integer cards\" -1: one-line error, exit status non-zero, no image"
else
  bad "\"integer cards\" -1 (see $dir/bad-cards.log)"
fi

# an unknown mode: one line, exit status non-zero, no image
mixed bad-mode halton '"fpgray" "string mode" "fast"'
if [ ! -e "$dir/bad-mode.pfm" ] && grep -q '^fpgray: unknown "string mode" "fast"' "$dir/bad-mode.log" &&
   ! "$bin/pbrt-card" --nthreads 1 "$dir/bad-mode.pbrt" > /dev/null 2>&1; then
  ok "an unknown \"string mode\": one-line error, exit status non-zero, no image"
else
  bad "an unknown \"string mode\" (see $dir/bad-mode.log)"
fi

# a dump that cannot be written stops pbrt with one line, before rendering
sed -e "s|\"OUT\"|\"$dir/bad.pfm\"|" \
    -e "s|^# ACCELERATOR|Accelerator \"fpgray\" \"string dump\" \"$dir/missing/dir\"|" \
    "$here/scenes/mixed.pbrt" > "$dir/bad-dump.pbrt"
if ! timeout 120 "$bin/pbrt" --nthreads 1 "$dir/bad-dump.pbrt" > "$dir/bad-dump.log" 2>&1 &&
   grep -q "^fpgray: cannot dump to .*missing/dir.*No such file" "$dir/bad-dump.log" &&
   [ ! -e "$dir/bad.pfm" ]; then
  ok "an unwritable dump directory: one-line error, exit status non-zero, no image"
else
  bad "an unwritable dump directory (see $dir/bad-dump.log)"
fi

echo "stage pbrt: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
