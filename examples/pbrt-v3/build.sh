#!/usr/bin/env bash
# Build pbrt-v3 with Accelerator "fpgray" (docs/pbrt.md): two executables,
#   BUILD/pbrt/bin/pbrt       stock pbrt-v3 + the fpgray accelerator
#   BUILD/pbrt/bin/pbrt-card  the same with Triangle::Intersect computing
#                             e0..e2 in double as the card does
# usage: examples/pbrt-v3/build.sh BUILD_DIR   (libfpgray in BUILD_DIR/release)
#
# pbrt itself (libpbrt.a, its bundled libraries, main() and the card
# triangle object) is built once per input and kept in
# ~/.cache/fpgray/pbrt-<key>, key = hash of the tarball, the patch, the
# accelerator's header (pbrt's hooks include it), the flags and this
# script; a fresh clone with the same inputs only links. The accelerator
# itself (fpgray.cpp) is not in that key: it is compiled here on its own
# against the cached pbrt headers and flags (seconds) and linked before
# libpbrt.a, so a change of the accelerator never rebuilds pbrt. libpbrt.a
# keeps the accelerator object of its own build: pbrt's api.o needs its
# symbol, so programs that link only some of pbrt (the kd bench, mk/kd.mk)
# link through api.o to it, never calling it; pbrt and pbrt-card take the
# current one, which comes first, and the linker then takes none from the
# archive. The executables are linked against this
# checkout's libfpgray.so (RPATH to it), so a changed library needs a
# relink only.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(mkdir -p "${1:-build}" && cd "${1:-build}" && pwd)
tarball=${PBRT_TARBALL:-$repo/../shared/third_party/pbrt-v3-13d871f.tar.xz}
release=$build/release
work=${PBRT_WORK:-$build/pbrt-work}   # incremental build tree (source + obj)
out=$build/pbrt/bin
jobs=${JOBS:-2}
cmake_flags=(-G Ninja -DCMAKE_BUILD_TYPE=Release)

die() { echo "pbrt build: $*" >&2; exit 1; }
[ -f "$tarball" ] || die "no pbrt-v3 tarball at $tarball"
[ -f "$release/api/libfpgray.so" ] || die "no libfpgray in $release (make build first)"

new_files=(src/accelerators/fpgray.h src/accelerators/fpgray.cpp)
headers=("$repo"/api/include/fpgray/*.h* "$repo"/include/fpgray/*.h)
# pbrt's objects: everything but the accelerator's source, which no pbrt
# object includes (its header, which the hooks include, is in the key)
key=$( { sha256sum "$tarball" "$here/pbrt-hooks.patch" "$0" "$here/src/accelerators/fpgray.h" |
           awk '{print $1}'; echo "${cmake_flags[*]}"; } |
       sha256sum | cut -c1-16)
cache=${FPGRAY_CACHE:-$HOME/.cache/fpgray}/pbrt-$key

# pbrt's objects and libraries as the link needs them, relative to obj/
artifacts=(libpbrt.a CMakeFiles/pbrt_exe.dir/src/main/pbrt.cpp.o
  CMakeFiles/pbrt_card_triangle.dir/src/shapes/triangle.cpp.o
  src/ext/openexr/OpenEXR/IlmImf/libIlmImf.a src/ext/openexr/IlmBase/Imath/libImath.a
  src/ext/openexr/IlmBase/Half/libHalf.a src/ext/glog/libglog.a
  src/ext/ptex/src/ptex/libPtex.a src/ext/openexr/IlmBase/IlmThread/libIlmThread.a
  src/ext/openexr/IlmBase/Iex/libIex.a)

# Copy src to dst only if the contents differ, so that ninja rebuilds only
# what the patch really changed.
sync_file() {
  if ! cmp -s "$1" "$2"; then
    mkdir -p "$(dirname "$2")"
    cp "$1" "$2"
  fi
}

build_pbrt() {
  local tar_sum stage f
  tar_sum=$(sha256sum "$tarball" | awk '{print $1}')
  if [ "$(cat "$work/.tarball" 2>/dev/null)" != "$tar_sum" ]; then
    echo "pbrt build: unpacking $(basename "$tarball") into $work"
    rm -rf "$work"
    mkdir -p "$work"
    tar -xJf "$tarball" -C "$work"
    echo "$tar_sum" > "$work/.tarball"
  fi
  # a pristine patched copy of the files the patch touches, synced in
  stage=$(mktemp -d "$build/pbrt-stage.XXXXXX")
  trap 'rm -rf "$stage"' RETURN
  mkdir -p "$stage/pbrt-v3"
  for f in $(sed -n 's|^+++ b/||p' "$here/pbrt-hooks.patch"); do
    mkdir -p "$stage/pbrt-v3/$(dirname "$f")"
    tar -xJf "$tarball" -C "$stage" "pbrt-v3/$f"
  done
  patch -s -d "$stage/pbrt-v3" -p1 < "$here/pbrt-hooks.patch" ||
    die "pbrt-hooks.patch does not apply to $(basename "$tarball")"
  for f in $(sed -n 's|^+++ b/||p' "$here/pbrt-hooks.patch"); do
    sync_file "$stage/pbrt-v3/$f" "$work/pbrt-v3/$f"
  done
  for f in "${new_files[@]}"; do
    sync_file "$here/$f" "$work/pbrt-v3/$f"
  done
  if [ ! -f "$work/obj/build.ninja" ]; then
    cmake -S "$work/pbrt-v3" -B "$work/obj" "${cmake_flags[@]}" \
      "-DFPGRAY_INCLUDE_DIRS=$repo/api/include;$release/api/include;$repo/include" > "$work/cmake.log" ||
      die "cmake failed, see $work/cmake.log"
  else
    # new sources under a glob and the include path need a fresh configure
    cmake "$work/obj" "-DFPGRAY_INCLUDE_DIRS=$repo/api/include;$release/api/include;$repo/include" \
      > "$work/cmake.log" || die "cmake failed, see $work/cmake.log"
  fi
  echo "pbrt build: compiling pbrt (about 6 minutes on 2 idle cores)"
  cmake --build "$work/obj" -j "$jobs" --target libpbrt.a pbrt_card_triangle glog IlmImf \
    Ptex_static CMakeFiles/pbrt_exe.dir/src/main/pbrt.cpp.o > "$work/build.log" 2>&1 ||
    { tail -n 30 "$work/build.log" >&2; die "compile failed, see $work/build.log"; }
  # into the cache atomically: a half-copied cache is never seen
  local tmp="$cache.tmp.$$"
  rm -rf "$tmp"
  mkdir -p "$tmp"
  for f in "${artifacts[@]}"; do
    mkdir -p "$tmp/$(dirname "$f")"
    cp "$work/obj/$f" "$tmp/$f"
  done
  # what a program needs to compile against these objects (the kd bench,
  # mk/kd.mk): pbrt's patched headers, glog's generated ones, pbrt's -D flags
  mkdir -p "$tmp/include/glog"
  (cd "$work/pbrt-v3/src" && find . -name '*.h' -not -path './ext/*' -exec cp --parents {} "$tmp/include" \;)
  cp "$work/obj/src/ext/glog/glog/"*.h "$work/pbrt-v3/src/ext/glog/src/glog/log_severity.h" "$tmp/include/glog/"
  ninja -C "$work/obj" -t commands libpbrt.a | python3 -c 'import shlex, sys
cmd = [l for l in sys.stdin.read().splitlines() if "accelerators/kdtreeaccel.cpp" in l][0]
a = shlex.split(cmd)
for i, x in enumerate(a):
    if x == "-D": print(a[i + 1])
    elif x.startswith("-D"): print(x[2:])' > "$tmp/defines"
  [ -s "$tmp/defines" ] || die "no compile flags found for kdtreeaccel.cpp"
  mv -T "$tmp" "$cache" 2>/dev/null || rm -rf "$tmp"  # another build won the race
}

if [ ! -d "$cache" ]; then
  # one build per key at a time (two in one work tree would undo each
  # other's steps): a second caller waits here, then finds the cache
  mkdir -p "$(dirname "$cache")"
  exec 8> "$cache.lock"
  if ! flock -n 8; then
    echo "pbrt build: waiting for the pbrt build already running ($cache.lock)"
    flock 8
  fi
fi
if [ ! -d "$cache" ]; then
  build_pbrt
else
  echo "pbrt build: pbrt from the cache $cache"
fi

# The accelerator, against the cached pbrt headers with pbrt's own flags
# (CMakeLists.txt: -std=gnu++11 -Wno-conversion-null, Release -O3, its -D
# list; C++17 for this file, as the patch sets it), recompiled when its
# sources, libfpgray's headers or those flags change.
accel_obj=$build/pbrt/obj/fpgray.o
mapfile -t defines < "$cache/defines"
accel_cxx=(c++ -O3 -Wno-conversion-null -std=c++17 "${defines[@]/#/-D}" -I"$cache/include"
  -I"$cache/include/core" -I"$repo/api/include" -I"$release/api/include" -I"$repo/include")
accel_key=$( { sha256sum "${new_files[@]/#/$here/}" "${headers[@]}" "$release"/api/include/fpgray/*.h* |
                 awk '{print $1}'; echo "$cache ${accel_cxx[*]}"; } | sha256sum | cut -c1-16)
mkdir -p "$build/pbrt/obj"
if [ "$(cat "$accel_obj.key" 2>/dev/null)" != "$accel_key" ] || [ ! -f "$accel_obj" ]; then
  echo "pbrt build: compiling the accelerator (src/accelerators/fpgray.cpp)"
  "${accel_cxx[@]}" -c "$here/src/accelerators/fpgray.cpp" -o "$accel_obj.tmp" ||
    die "the accelerator does not compile"
  mv "$accel_obj.tmp" "$accel_obj"
  echo "$accel_key" > "$accel_obj.key"
fi

link() {  # link NAME [extra objects]
  local name=$1
  shift
  c++ -O3 -rdynamic -o "$out/$name.tmp" "$@" "$cache/CMakeFiles/pbrt_exe.dir/src/main/pbrt.cpp.o" \
    "$cache/libpbrt.a" "$cache/src/ext/openexr/OpenEXR/IlmImf/libIlmImf.a" \
    "$cache/src/ext/openexr/IlmBase/Imath/libImath.a" "$cache/src/ext/openexr/IlmBase/Half/libHalf.a" \
    "$cache/src/ext/glog/libglog.a" "$cache/src/ext/ptex/src/ptex/libPtex.a" \
    "$cache/src/ext/openexr/IlmBase/IlmThread/libIlmThread.a" \
    "$cache/src/ext/openexr/IlmBase/Iex/libIex.a" -lz -lpthread \
    "$release/api/libfpgray.so" "-Wl,-rpath,$release/api"
  mv "$out/$name.tmp" "$out/$name"
}
mkdir -p "$out"
link pbrt "$accel_obj"
# the card triangle object first: the linker then takes no triangle.o from libpbrt.a
link pbrt-card "$accel_obj" "$cache/CMakeFiles/pbrt_card_triangle.dir/src/shapes/triangle.cpp.o"
echo "$cache" > "$build/pbrt/cache-dir"  # for the kd bench (mk/kd.mk)
echo "pbrt build: $out/pbrt and $out/pbrt-card (cache key $key)"
