#!/usr/bin/env bash
# Build QEMU's generic-fuzz target (qemu-fuzz-x86_64: --enable-fuzzing,
# clang, ASan+UBSan) with -device fpgray, from Debian's qemu source package.
#
# The finished binary is cached in ~/.cache/fpgray/qemu-fuzz-<key>, where
# the key hashes the source package version, the configure line, this script
# and every source file of the device (emulator/qemu, emulator/core,
# include/fpgray), so fresh clones reuse it. The incremental build tree lives
# in BUILD_DIR/qemu-fuzz; the cache entry is filled in a temp dir and renamed
# into place, so a half-built cache is never used.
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

config=(--target-list=x86_64-softmmu --without-default-features --enable-tcg
        --enable-fuzzing --enable-sanitizers --disable-docs --disable-tools
        --disable-werror --cc=clang --cxx=clang++ --disable-debug-info)
key=$( { echo "$ver"; echo "${config[*]}"; cat "$0";
         cat "$root"/emulator/qemu/fpgray.c "$root"/emulator/qemu/build.sh \
             "$root"/emulator/core/*.[ch] "$root"/include/fpgray/*.h; } |
       sha256sum | cut -c1-16)
cache="$cache_root/qemu-fuzz-$key"
if [ -n "$ver" ] && [ -x "$cache/qemu-fuzz-x86_64" ]; then
  echo "build-qemu-fuzz: cached $cache" >&2
  echo "$cache/qemu-fuzz-x86_64"
  exit 0
fi
[ -z "$only_cached" ] || exit 1

"$root/scripts/setup-deps.sh" fuzz >&2
# the same tree emulator/qemu/build.sh extracts (and links our sources into)
tree=$(FPGRAY_QEMU_PREPARE_ONLY=1 "$root/emulator/qemu/build.sh" "$build/qemu" | tail -n 1)
ver=$(apt-cache showsrc qemu | sed -n 's/^Version: //p' | sort -V | tail -n 1)
vdir=${ver#*:}
key=$( { echo "$ver"; echo "${config[*]}"; cat "$0";
         cat "$root"/emulator/qemu/fpgray.c "$root"/emulator/qemu/build.sh \
             "$root"/emulator/core/*.[ch] "$root"/include/fpgray/*.h; } |
       sha256sum | cut -c1-16)
cache="$cache_root/qemu-fuzz-$key"

bld="$build/qemu-fuzz/build-$vdir"
if [ ! -f "$bld/build.ninja" ]; then
  mkdir -p "$bld"
  (cd "$bld" && "$tree/configure" "${config[@]}" >&2)
fi
nice -n 10 ninja -C "$bld" -j "${FPGRAY_JOBS:-2}" qemu-fuzz-x86_64 >&2

mkdir -p "$cache_root"
tmp=$(mktemp -d "$cache_root/.qemu-fuzz-$key.XXXXXX")
cp "$bld/qemu-fuzz-x86_64" "$tmp/"
echo "$ver ${config[*]}" > "$tmp/KEY"
if ! mv -T "$tmp" "$cache" 2>/dev/null; then
  rm -rf "$tmp"   # someone else filled it meanwhile
fi
echo "build-qemu-fuzz: built $cache" >&2
echo "$cache/qemu-fuzz-x86_64"
