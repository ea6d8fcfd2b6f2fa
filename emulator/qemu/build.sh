#!/usr/bin/env bash
# Build qemu-system-x86_64 with the FPGRay device from Debian's qemu source
# package. The source tree and its build live in the cache,
# ${FPGRAY_CACHE:-~/.cache/fpgray}/qemu-<source package version>, shared by
# every checkout (a cold build is about 1000 compile steps; fresh clones then
# recompile only the device and the card model). The checkout's sources are
# linked (not copied) into the tree, so an edit rebuilds in seconds; a lock
# keeps two checkouts from building at once. BUILD_DIR gets copies of the
# binaries. Nothing is downloaded except through apt.
#
# usage: emulator/qemu/build.sh [BUILD_DIR]   (default: build/qemu)
# prints the path of the qemu-system-x86_64 it built on its last line.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-$root/build/qemu}
mkdir -p "$out"
out=$(cd "$out" && pwd)

"$root/scripts/setup-deps.sh" qemu >&2

# deb-src entries for the archive the machine already uses
if ! apt-cache showsrc qemu 2>/dev/null | grep -q '^Version:'; then
  src=/etc/apt/sources.list.d/fpgray-deb-src.sources
  if [ ! -f "$src" ]; then
    echo "build.sh: adding deb-src entries ($src)" >&2
    if [ -f /etc/apt/sources.list.d/debian.sources ]; then
      sed 's/^Types: deb$/Types: deb-src/' /etc/apt/sources.list.d/debian.sources > "$src"
    else
      printf 'Types: deb-src\nURIs: http://deb.debian.org/debian\nSuites: bookworm bookworm-updates\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' > "$src"
    fi
  fi
  apt-get update -qq >&2
fi
ver=$(apt-cache showsrc qemu | sed -n 's/^Version: //p' | sort -V | tail -n 1)
[ -n "$ver" ] || { echo "build.sh: no qemu source package found" >&2; exit 1; }
vdir=${ver#*:}   # no epoch: configure refuses colons in paths
cache=${FPGRAY_CACHE:-$HOME/.cache/fpgray}/qemu-$vdir
mkdir -p "$cache"
exec 9> "$cache/.lock"
flock 9
tree="$cache/src-$vdir"
# the configure line and the device set (guest-devices.mak) name the build
# directory: a change to either configures a new one
config=(--target-list=x86_64-softmmu --without-default-features
        --enable-kvm --enable-tcg --enable-fdt=system --disable-docs --disable-tools
        --disable-debug-info --without-default-devices --with-devices-x86_64=fpgray-guest)
devices=$root/emulator/qemu/guest-devices.mak
conf_key=$( { echo "${config[*]}"; cat "$devices"; } | sha256sum | cut -c1-12)
bld="$cache/build-$vdir-$conf_key"

if [ ! -f "$tree/.fpgray-extracted" ]; then
  echo "build.sh: fetching qemu $ver source" >&2
  rm -rf "$cache/dl" "$tree" "$cache"/build-"$vdir"*
  mkdir -p "$cache/dl"
  (cd "$cache/dl" && apt-get source --download-only "qemu=$ver" >&2)
  dpkg-source -x "$cache"/dl/qemu_*.dsc "$tree" >&2
  touch "$tree/.fpgray-extracted"
fi

# link the device, the card model and the qtest into the tree (the links
# of a file since removed from the checkout go)
misc="$tree/hw/misc"
ln -sfn "$root/emulator/qemu/fpgray.c" "$misc/fpgray.c"
rm -rf "$misc/fpgray_core"
mkdir -p "$misc/fpgray_core"
for f in "$root"/emulator/core/*.[ch]; do ln -sfn "$f" "$misc/fpgray_core/"; done
ln -sfn "$root/include/fpgray" "$misc/fpgray_core/fpgray"
ln -sfn "$root/emulator/qemu/fpgray-test.c" "$tree/tests/qtest/fpgray-test.c"
# every C file of the card model: the list follows emulator/core, and a
# tree extracted before a file was added gets its block rewritten
core_files=$(cd "$root/emulator/core" && ls *.c | sed "s|.*|'fpgray_core/&'|" | paste -sd, -)
if grep -q CONFIG_FPGRAY "$misc/meson.build" &&
   ! grep -qF "files($core_files)" "$misc/meson.build"; then
  sed -i '/^# FPGRay: the card model/,/declare_dependency(link_with: fpgray_core)\])/d' \
    "$misc/meson.build"
fi
if ! grep -q CONFIG_FPGRAY "$misc/meson.build"; then
  cat >> "$misc/meson.build" <<EOF
# FPGRay: the card model (no FMA contraction: kdintersect keeps pbrt's
# bits) and its PCI device
fpgray_core = static_library('fpgray_core',
  files($core_files),
  c_args: ['-ffp-contract=off', '-fno-fast-math'],
  dependencies: [threads], pic: true)
softmmu_ss.add(when: 'CONFIG_FPGRAY',
  if_true: [files('fpgray.c'), declare_dependency(link_with: fpgray_core)])
EOF
fi
if ! grep -q 'config FPGRAY' "$misc/Kconfig"; then
  printf '\nconfig FPGRAY\n    bool\n    default y if TEST_DEVICES\n    depends on PCI && MSI_NONBROKEN\n' >> "$misc/Kconfig"
fi
if ! grep -q "fpgray-test" "$tree/tests/qtest/meson.build"; then
  sed -i "s/^qtests_x86_64 = /qtests_x86_64 = ['fpgray-test'] + /" "$tree/tests/qtest/meson.build"
  grep -q "'fpgray-test'" "$tree/tests/qtest/meson.build" || {
    echo "build.sh: could not add the qtest to tests/qtest/meson.build" >&2; exit 1; }
fi

# tests/fuzz/build-qemu-fuzz.sh only wants the prepared tree
if [ -n "${FPGRAY_QEMU_PREPARE_ONLY:-}" ]; then
  echo "$tree"
  exit 0
fi

cmp -s "$devices" "$tree/configs/devices/x86_64-softmmu/fpgray-guest.mak" ||
  cp "$devices" "$tree/configs/devices/x86_64-softmmu/fpgray-guest.mak"
if [ ! -f "$bld/build.ninja" ]; then
  rm -rf "$bld"
  mkdir -p "$bld"
  (cd "$bld" && "$tree/configure" "${config[@]}" >&2) || { rm -rf "$bld"; exit 1; }
fi
# The tree is shared: another checkout may have linked its sources in since
# this one built, and ninja goes by modification times, which an older
# checkout's files do not advance. A hash of the linked sources' contents
# decides: when it differs from the last build's, the device's objects go.
sources=$(cat "$root"/emulator/qemu/fpgray.c "$root"/emulator/qemu/fpgray-test.c \
  "$root"/emulator/core/*.[ch] "$root"/include/fpgray/*.h | sha256sum | cut -d' ' -f1)
if [ "$(cat "$bld/.fpgray-sources" 2>/dev/null)" != "$sources" ]; then
  find "$bld" -name '*fpgray*' \( -name '*.o' -o -name '*.a' \) -delete
fi
ninja -C "$bld" -j "${FPGRAY_JOBS:-2}" qemu-system-x86_64 tests/qtest/fpgray-test >&2
echo "$sources" > "$bld/.fpgray-sources"
# copies, not links: the next checkout's build must not change this one's
# binaries under its running tests
for b in qemu-system-x86_64 tests/qtest/fpgray-test; do
  cp "$bld/$b" "$out/.$(basename "$b").part"
  mv -f "$out/.$(basename "$b").part" "$out/$(basename "$b")"
done
echo "build.sh: built QEMU $ver with -device fpgray" >&2
echo "$out/qemu-system-x86_64"
