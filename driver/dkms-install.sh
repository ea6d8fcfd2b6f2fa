#!/usr/bin/env bash
# Install fpgray.ko through DKMS on a machine with a real card:
#   sudo driver/dkms-install.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=/usr/src/fpgray-1.0
rm -rf "$src"
mkdir -p "$src/include/fpgray"
cp "$here"/Kbuild "$here"/dkms.conf "$here"/*.c "$here"/*.h "$src/"
cp "$here"/../include/fpgray/hw.h "$here"/../include/fpgray/ioctl.h \
   "$here"/../include/fpgray/schedule.h "$src/include/fpgray/"
dkms add -m fpgray -v 1.0 || true
dkms build -m fpgray -v 1.0
dkms install -m fpgray -v 1.0
