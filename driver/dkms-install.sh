#!/usr/bin/env bash
# Install fpgray.ko through DKMS on a machine with a real card, from the
# checkout (the fpgray-dkms package does the same: see README):
#   sudo driver/dkms-install.sh
# The version is the project's one version, project(VERSION) in the top
# CMakeLists.txt; dkms.conf carries it as #MODULE_VERSION#, as dh_dkms fills it.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
ver=$(sed -n 's/^project(FPGRay VERSION \([0-9.]*\).*/\1/p' "$here/../CMakeLists.txt")
[ -n "$ver" ] || { echo "dkms-install: no project(VERSION) in CMakeLists.txt" >&2; exit 1; }
src=/usr/src/fpgray-$ver
rm -rf "$src"
mkdir -p "$src/include/fpgray"
cp "$here"/Kbuild "$here"/*.c "$here"/*.h "$src/"
sed "s/#MODULE_VERSION#/$ver/" "$here/dkms.conf" > "$src/dkms.conf"
cp "$here"/../include/fpgray/hw.h "$here"/../include/fpgray/ioctl.h \
   "$here"/../include/fpgray/schedule.h "$src/include/fpgray/"
dkms add -m fpgray -v "$ver" || true
dkms build -m fpgray -v "$ver"
dkms install -m fpgray -v "$ver"
