#!/bin/sh
# The default scenes of fpgray-render and the hello programs on a machine
# without ../shared: DIR/cornell_box.obj, written by scripts/cornell-box.sh,
# and DIR/stanford-bunny.obj, the Stanford bunny Debian's glmark2-data ships
# (scripts/setup-deps.sh host installs it), scaled and moved from glmark2's
# unit box into the frame of the scanning repository's bun_zipper, the
# bunny of ../shared: the hello programs' rays are aimed in that frame.
# usage: scripts/default-scenes.sh DIR
set -eu
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:?usage: default-scenes.sh DIR}
bunny=${FPGRAY_BUNNY:-/usr/share/glmark2/models/bunny.obj}
if [ ! -r "$bunny" ]; then
  echo "default-scenes.sh: $bunny: cannot open (install glmark2-data: scripts/setup-deps.sh host)" >&2
  exit 1
fi
mkdir -p "$dir"
"$here/cornell-box.sh" > "$dir/cornell_box.obj.part"
mv "$dir/cornell_box.obj.part" "$dir/cornell_box.obj"
# bun_zipper's bounding box: x -0.094690 .. 0.061009, y 0.032987 .. 0.187321,
# z -0.061874 .. 0.058800; one scale for all axes (the shapes agree), from
# the heights, and the centres made to coincide
awk -v ylo=0.032987 -v yhi=0.187321 -v cx=-0.0168405 -v cz=-0.001537 '
  NR == FNR { if ($1 == "v") for (k = 2; k <= 4; k++) {
                if (!(k in lo) || $k < lo[k]) lo[k] = $k
                if (!(k in hi) || $k > hi[k]) hi[k] = $k }
              next }
  FNR == 1 { s = (yhi - ylo) / (hi[3] - lo[3])
             ox = cx - s * (lo[2] + hi[2]) / 2; oy = (ylo + yhi) / 2 - s * (lo[3] + hi[3]) / 2
             oz = cz - s * (lo[4] + hi[4]) / 2
             print "# " src " in the frame of bun_zipper (scripts/default-scenes.sh)" }
  $1 == "v" { printf "v %.6f %.6f %.6f\n", ox + s * $2, oy + s * $3, oz + s * $4; next }
  { print }' src="$bunny" "$bunny" "$bunny" > "$dir/stanford-bunny.obj.part"
rm -f "$dir/stanford-bunny.obj"
mv "$dir/stanford-bunny.obj.part" "$dir/stanford-bunny.obj"
