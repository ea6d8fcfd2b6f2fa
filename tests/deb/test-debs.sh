#!/usr/bin/env bash
# The packages as a user gets them: install the four .debs (dpkg -i), build
# tests/install's outside program against /usr with pkg-config and with
# find_package and run it on the in-process card, run the installed tools
# on their default scene, build fpgray.ko with DKMS from the installed
# source for the guest's kernel and run the driver's basic guest tests with
# that module, then purge everything again (the machine is shared).
# usage: tests/deb/test-debs.sh BUILD_DIR DEB_DIR
# Prints "stage test-deb: N passed, N failed" (the guest run prints its own).
set -uo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$1 debs=$2
pkgs=(fpgray-tools fpgray-dkms libfpgray-dev libfpgray1)
ver=$(sed -n 's/^project(FPGRay VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")
kver=$("$root/tests/vm/prepare.sh" "$build" 2>/dev/null) || { echo "test-deb: no guest kernel"; exit 1; }
work=$(mktemp -d)
pass=0 fail=0
check() {  # check NAME COMMAND...: one counted assertion, its output in the log
  local name=$1 t0=$SECONDS; shift
  if "$@" > "$work/$name.log" 2>&1; then
    pass=$((pass + 1)); echo "  ok   $name ($((SECONDS - t0)) s)"
  else
    fail=$((fail + 1)); echo "  FAIL $name"; tail -n 20 "$work/$name.log" | sed 's/^/       /'
  fi
}
# dpkg, waiting while another job on this machine holds its lock
dpkg_wait() {
  local i out rc
  for i in $(seq 60); do
    out=$(dpkg "$@" 2>&1); rc=$?
    printf '%s\n' "$out"
    case "$out" in *"dpkg frontend lock"*|*"lock-frontend"*|*"/var/lib/dpkg/lock"*) sleep 10 ;; *) return $rc ;; esac
  done
  return 1
}
installed() { dpkg-query -W -f='${db:Status-Status}\n' "$@" 2>/dev/null | grep -qx installed; }

had_group=0
getent group fpgray > /dev/null && had_group=1
cleanup() {
  dpkg_wait --purge "${pkgs[@]}" > "$work/purge.log" 2>&1 || cat "$work/purge.log"
  # the package keeps its group on purge, as Debian packages do; the test
  # leaves the machine as it found it
  if [ "$had_group" = 0 ] && getent group fpgray > /dev/null; then delgroup --quiet --system fpgray || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
if installed "${pkgs[@]}"; then
  echo "test-deb: fpgray packages are installed already (an interrupted run?): purging them first"
  dpkg_wait --purge "${pkgs[@]}" > /dev/null
fi

# make deb failed already if lintian had an error or a warning; count it
check lintian-clean sh -c "test -f '$debs/lintian.txt' && ! grep -q '^[EW]: ' '$debs/lintian.txt'"
debfiles=("$debs"/libfpgray1_"$ver"_*.deb "$debs"/libfpgray-dev_"$ver"_*.deb
          "$debs"/fpgray-dkms_"$ver"_all.deb "$debs"/fpgray-tools_"$ver"_*.deb)
echo "test-deb: installing ${debfiles[*]##*/}"
check dpkg-install dpkg_wait -i "${debfiles[@]}"
check all-four-installed installed "${pkgs[@]}"

# an outside program against /usr: pkg-config, then CMake's find_package
consumer=$root/tests/install
check pkg-config-version test "$(pkg-config --modversion fpgray)" = "$ver"
# the .pc file's own directories, not only the compiler's defaults
check pkg-config-dirs sh -c 'test -f "$(pkg-config --variable=includedir fpgray)/fpgray/fpgray.hpp" && test -f "$(pkg-config --variable=libdir fpgray)/libfpgray.so"'

check pkg-config-build sh -c "c++ -std=c++17 '$consumer/consumer.cpp' -o '$work/pc' \$(pkg-config --cflags --libs fpgray) && ldd '$work/pc' | grep -q 'libfpgray.so.1 => /\(usr/\)\?lib/x86_64-linux-gnu/libfpgray.so.1'"
check pkg-config-runs "$work/pc"
check find-package-build sh -c "cmake -S '$consumer' -B '$work/cm' -G Ninja && cmake --build '$work/cm'"
check find-package-runs-shared "$work/cm/consumer_shared"
check find-package-runs-static sh -c "'$work/cm/consumer_static' && ! ldd '$work/cm/consumer_static' | grep -q libfpgray"

# the tools, their man pages and the default scene (box + glmark2's bunny)
check tools-info /usr/bin/fpgray-info
check tools-render-default-scene /usr/bin/fpgray-render --size 48x48 --spp 1 --quiet \
  --device emu --out "$work/render.png"
check tools-hello-thesis sh -c "FPGRAY_DEVICE=emu /usr/bin/fpgray-hello-thesis | grep -q 'ray 100: hit'"
check tools-man-pages sh -c 'for p in /usr/bin/fpgray-*; do man -w "$(basename "$p")" > /dev/null || exit 1; done'
# /dev/fpgray*: group fpgray, 0660 (the rule udev reads; the group postinst made)
check dkms-group getent group fpgray
check dkms-udev-rule grep -q 'GROUP="fpgray", MODE="0660"' /lib/udev/rules.d/60-fpgray-dkms.rules

# DKMS: the module for the guest's kernel from /usr/src/fpgray-VERSION
check dkms-source test -f "/usr/src/fpgray-$ver/dkms.conf"
check dkms-build dkms build -m fpgray -v "$ver" -k "$kver" --force
ko=$(ls /var/lib/dkms/fpgray/"$ver"/"$kver"/*/module/fpgray.ko* 2>/dev/null | head -n 1)
mkdir -p "$work/guest"
case "$ko" in
  *.xz) xz -dc "$ko" > "$work/guest/fpgray.ko" ;;
  *.zst) zstd -qdc "$ko" > "$work/guest/fpgray.ko" ;;
  ?*) cp "$ko" "$work/guest/fpgray.ko" ;;
esac
check dkms-module-for-guest-kernel sh -c "modinfo -F vermagic '$work/guest/fpgray.ko' | grep -q '^$kver '"

echo "stage test-deb: $pass passed, $fail failed"
# the guest: the DKMS module, loaded and run through the driver's basic tests
G=$root/tests/vm/guest
"$root/tests/vm/boot.sh" "$build" deb-dkms "-device fpgray" "$G/10-driver-load.sh" \
  "$G/20-driver-basic.sh" "$G/99-dmesg-clean.sh" -- "$work/guest/fpgray.ko" \
  "$build/release/tests/vm/fpgray-drvtest" /usr/bin/fpgray-info | tee "$work/vm.out"
vm_rc=${PIPESTATUS[0]}
# a guest that ends without its result line still counts as a failure
grep -q '^vm deb-dkms ' "$work/vm.out" || echo "vm deb-dkms (failed): 0 passed, 1 failed"

# purge: nothing of the packages left
dpkg_wait --purge "${pkgs[@]}" > "$work/purge.log" 2>&1
purged=0
if ! installed fpgray-dkms && [ ! -e "/usr/src/fpgray-$ver" ] && [ ! -e /var/lib/dkms/fpgray ] &&
   [ ! -e /usr/lib/x86_64-linux-gnu/libfpgray.so.1 ]; then purged=1; fi
if [ "$purged" = 1 ]; then
  echo "stage test-deb-purge: 1 passed, 0 failed"
else
  cat "$work/purge.log"; echo "stage test-deb-purge: 0 passed, 1 failed"
fi
[ "$fail" = 0 ] && [ "$vm_rc" = 0 ] && [ "$purged" = 1 ]
