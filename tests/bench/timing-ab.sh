#!/bin/bash
# SPDX-License-Identifier: MIT
# The cycle model of git revision BASE against the worktree's, side by side
# in one process (tests/bench/timing_ab.cpp): BASE's emulator/core
# timing_model.c, timing_cache.c, timing_ddr3.c (with their internal
# headers) are compiled with the release build's own flags, their symbols
# renamed base_*, and linked beside the worktree's model. For speed work on
# the model that must not change one cycle (docs/timing.md "Speed").
#
# usage: tests/bench/timing-ab.sh RELEASE_DIR BASE [ROUNDS]
#   RELEASE_DIR  the release build (built: libfpgray_core.a, the bench)
#   BASE         a git revision, e.g. HEAD or HEAD~3
set -euo pipefail

rel=$(cd "${1:?usage: timing-ab.sh RELEASE_DIR BASE [ROUNDS]}" && pwd)
base=${2:?usage: timing-ab.sh RELEASE_DIR BASE [ROUNDS]}
rounds=${3:-5}
src=$(cd "$(dirname "$0")/../.." && pwd)
core=emulator/core

git -C "$src" rev-parse --verify -q "$base^{commit}" > /dev/null ||
	{ echo "timing-ab: $base is not a revision of $src" >&2; exit 2; }
# the harness calls both models through one header: it must not differ
if ! git -C "$src" diff --quiet "$base" -- "$core/timing_model.h" \
	"$core/timing_design.h" "$core/kdintersect.h"; then
	echo "timing-ab: timing_model.h, timing_design.h or kdintersect.h differ from $base:" \
	     "the two models cannot share one harness" >&2
	exit 2
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for f in timing_model.c timing_cache.c timing_ddr3.c timing_cache.h timing_ddr3.h; do
	git -C "$src" show "$base:$core/$f" > "$work/$f"
done

# a compile command of the build (for the file matching $2 of target $1)
# with another input, output and include directory first: the flags the
# worktree's model and bench were built with (eval: the build's quoting)
compile_like() {
	local cmd
	cmd=$(cd "$rel" && ninja -t commands "$1" | grep -F -- "$2" | tail -n 1)
	[ -n "$cmd" ] || { echo "timing-ab: no compile command for $2 in $rel" >&2; exit 2; }
	cmd=$(sed -e 's/ -MD / /' -e 's/ -MT [^ ]*//' -e 's/ -MF [^ ]*//' \
		  -e 's/ -o [^ ]*//' -e 's/ -c [^ ]*//' <<< "$cmd")
	cmd=${cmd/ / -I$5 }
	(cd "$rel" && eval "$cmd -c $3 -o $4")
}

for f in timing_model timing_cache timing_ddr3; do
	# the base's own headers first
	compile_like "$core/libfpgray_core.a" "$core/timing_model.c" "$work/$f.c" "$work/$f.o" "$work"
done
ld -r "$work/timing_model.o" "$work/timing_cache.o" "$work/timing_ddr3.o" -o "$work/base.o"
nm --defined-only -g "$work/base.o" | awk '{ print $3 " base_" $3 }' > "$work/rename"
objcopy --redefine-syms="$work/rename" "$work/base.o" "$work/base_renamed.o"

compile_like tests/bench/fpgray-timing-bench tests/bench/timing_bench.cpp \
	"$src/tests/bench/timing_ab.cpp" "$work/timing_ab.o" "$src/tests/bench"
# the bench's link line, with the harness and the base model for its object
link=$(cd "$rel" && ninja -t commands tests/bench/fpgray-timing-bench | tail -n 1)
link=${link#: && }
link=${link% && :}
link=${link//tests\/CMakeFiles\/fpgray-timing-bench.dir\/bench\/timing_bench.cpp.o/$work/timing_ab.o $work/base_renamed.o}
link=${link//-o tests\/bench\/fpgray-timing-bench/-o $work/fpgray-timing-ab}
(cd "$rel" && eval "$link")
"$work/fpgray-timing-ab" "$rounds"
