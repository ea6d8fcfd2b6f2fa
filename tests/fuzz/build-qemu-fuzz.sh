#!/usr/bin/env bash
# Build QEMU's generic-fuzz target (qemu-fuzz-x86_64: --enable-fuzzing,
# clang, ASan+UBSan) with -device fpgray, from Debian's qemu source package.
#
# The finished binary is cached in ~/.cache/fpgray/qemu-fuzz-<key>, where
# the key hashes the source package version, the configure line, this script
# and every source file of the device (emulator/qemu, emulator/core,
# include/fpgray), so fresh clones reuse it. The incremental build tree lives
# in BUILD_DIR/qemu-fuzz, on its own copy of the source tree: the tree that
# emulator/qemu/build.sh shares between checkouts links the device sources of
# whichever checkout built last, which must not leak into this binary. The
# cache entry is filled in a temp dir and renamed into place, so a half-built
# cache is never used.
#
# Only what generic-fuzz needs is built: x86_64-softmmu without TCG, no
# tools, no docs, no default features, and of the devices only the pc machine (i440fx) and
# fpgray (--without-default-devices plus fuzz-devices.mak beside this script):
# about a third of the compile steps of a default device set.
#
# The build runs at the caller's nice value (it is long: start it with nice).
# A lock in the cache folder lets one build run at a time; a second caller
# waits for it and then finds the binary cached.
#
# usage: tests/fuzz/build-qemu-fuzz.sh [--cached] [BUILD_DIR]  (default: build)
# prints the path of qemu-fuzz-x86_64 on its last line; with --cached only
# looks it up (exit 1 if the cache does not have it).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
only_cached=""
if [ "${1:-}" = "--cached" ]; then only_cached=1; shift; fi
build=${1:-$root/build}
mkdir -p "$build"
build=$(cd "$build" && pwd)
cache_root=${FPGRAY_CACHE:-$HOME/.cache/fpgray}

ver=$(apt-cache showsrc qemu 2>/dev/null | sed -n 's/^Version: //p' | sort -V | tail -n 1)

# no TCG: generic-fuzz drives the machine through the qtest accelerator and
# never runs guest code, and TCG's translator is the costliest part of the
# build (KVM, a few files, stands in as the target's accelerator)
# -O1 (after meson's -O2, so it wins): what ASan's and libFuzzer's own docs
# build fuzzers with, and a cheaper compile of the ~900 files than -O2; a
# make test run fuzzes for 20 s, so the compile is most of what it costs
config=(--target-list=x86_64-softmmu --without-default-features --enable-kvm --disable-tcg
        --enable-fuzzing --enable-sanitizers --disable-docs --disable-tools
        --disable-werror --cc=clang --cxx=clang++ --disable-debug-info
        --extra-cflags=-O1
        --without-default-devices --with-devices-x86_64=fpgray-fuzz)
devices=$root/tests/fuzz/fuzz-devices.mak
# the key: the source package, the configure line, this script, the device
# set and every source file of the device
cache_key() {
  { echo "$ver"; echo "${config[*]}"; cat "$0" "$devices";
    cat "$root"/emulator/qemu/fpgray.c "$root"/emulator/qemu/build.sh \
        "$root"/emulator/core/*.[ch] "$root"/include/fpgray/*.h; } |
  sha256sum | cut -c1-16
}
key=$(cache_key)
cache="$cache_root/qemu-fuzz-$key"
if [ -n "$ver" ] && [ -x "$cache/qemu-fuzz-x86_64" ]; then
  echo "build-qemu-fuzz: cached $cache" >&2
  echo "$cache/qemu-fuzz-x86_64"
  exit 0
fi
[ -z "$only_cached" ] || exit 1

mkdir -p "$cache_root"
# one build at a time: make test starts this build in the background and
# its generic-fuzz stage, which needs the binary, waits here for it
exec 9> "$cache_root/.qemu-fuzz.lock"
if ! flock -n 9; then
  echo "build-qemu-fuzz: waiting for the fuzzing QEMU build already running" >&2
  flock 9
fi
if [ -n "$ver" ] && [ -x "$cache/qemu-fuzz-x86_64" ]; then
  echo "build-qemu-fuzz: cached $cache" >&2
  echo "$cache/qemu-fuzz-x86_64"
  exit 0
fi

"$root/scripts/setup-deps.sh" fuzz >&2
# the same tree emulator/qemu/build.sh extracts (and links our sources into)
tree=$(FPGRAY_QEMU_PREPARE_ONLY=1 "$root/emulator/qemu/build.sh" "$build/qemu" | tail -n 1)
ver=$(apt-cache showsrc qemu | sed -n 's/^Version: //p' | sort -V | tail -n 1)
vdir=${ver#*:}
key=$(cache_key)
cache="$cache_root/qemu-fuzz-$key"

# this build's own tree: a copy of the prepared one with this checkout's
# sources linked in (the card model's file list in hw/misc/meson.build is
# the one build.sh wrote for this checkout, just above)
own="$build/qemu-fuzz/src-$vdir"
if [ ! -f "$own/.fpgray-copied" ]; then
  rm -rf "$own"
  mkdir -p "$build/qemu-fuzz"
  cp -a "$tree" "$own"
  touch "$own/.fpgray-copied"
fi
cp "$tree/hw/misc/meson.build" "$own/hw/misc/meson.build.new"
cmp -s "$own/hw/misc/meson.build.new" "$own/hw/misc/meson.build" ||
  mv -f "$own/hw/misc/meson.build.new" "$own/hw/misc/meson.build"
rm -f "$own/hw/misc/meson.build.new"
misc="$own/hw/misc"
ln -sfn "$root/emulator/qemu/fpgray.c" "$misc/fpgray.c"
rm -rf "$misc/fpgray_core"
mkdir -p "$misc/fpgray_core"
for f in "$root"/emulator/core/*.[ch]; do ln -sfn "$f" "$misc/fpgray_core/"; done
ln -sfn "$root/include/fpgray" "$misc/fpgray_core/fpgray"
ln -sfn "$root/emulator/qemu/fpgray-test.c" "$own/tests/qtest/fpgray-test.c"
cmp -s "$devices" "$own/configs/devices/x86_64-softmmu/fpgray-fuzz.mak" ||
  cp "$devices" "$own/configs/devices/x86_64-softmmu/fpgray-fuzz.mak"

# named by the configure line: a tree configured with another one (an older
# checkout's) is never built on and filed under this line's key
bld="$build/qemu-fuzz/build-$vdir-$(echo "${config[*]}" | sha256sum | cut -c1-12)"
if [ ! -f "$bld/build.ninja" ]; then
  rm -rf "$bld"
  mkdir -p "$bld"
  (cd "$bld" && "$own/configure" "${config[@]}" >&2) || { rm -rf "$bld"; exit 1; }
fi
# a source edited during the long build: build again, file under the new key
while :; do
  ninja -C "$bld" -j "${FPGRAY_JOBS:-2}" qemu-fuzz-x86_64 >&2
  now=$(cache_key)
  [ "$now" != "$key" ] || break
  key=$now
done
cache="$cache_root/qemu-fuzz-$key"

mkdir -p "$cache_root"
tmp=$(mktemp -d "$cache_root/.qemu-fuzz-$key.XXXXXX")
cp "$bld/qemu-fuzz-x86_64" "$tmp/"
echo "$ver ${config[*]}" > "$tmp/KEY"
if ! mv -T "$tmp" "$cache" 2>/dev/null; then
  rm -rf "$tmp"   # someone else filled it meanwhile
fi
echo "build-qemu-fuzz: built $cache" >&2
echo "$cache/qemu-fuzz-x86_64"
