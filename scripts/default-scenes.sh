#!/bin/sh
# The default scenes of fpgray-render and the hello programs on a machine
# without ../shared: DIR/cornell_box.obj, written by scripts/cornell-box.sh,
# and DIR/stanford-bunny.obj, a link to the Stanford bunny Debian's
# glmark2-data ships (scripts/setup-deps.sh host installs it).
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
ln -sfn "$bunny" "$dir/stanford-bunny.obj"
