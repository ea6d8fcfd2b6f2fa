#!/usr/bin/env bash
# Install the Debian packages the build and tests need, once: packages that
# are already installed are not touched, and apt-get runs only if something
# is missing. Usage: scripts/setup-deps.sh [host|qemu|vm|kernel|all]
set -euo pipefail

host_pkgs=(build-essential cmake ninja-build pkg-config
  libgtest-dev          # GoogleTest: the test suites
  libembree-dev         # Embree 3.13: reference oracle and speed baseline
  libassimp-dev         # PLY and OFF mesh input
  libtinyobjloader-dev  # OBJ mesh input in file order
  libpci-dev            # fpgray-info: PCI device discovery
  libpng-dev)           # PNG output of the examples
qemu_pkgs=(dpkg-dev meson ninja-build pkg-config python3 libglib2.0-dev
  libpixman-1-dev zlib1g-dev libfdt-dev seabios qemu-system-data)
vm_pkgs=(busybox-static cpio xz-utils kmod linux-headers-amd64)
# the debug guest kernel (tests/vm/kernel/build.sh) from Debian's source
kernel_pkgs=(linux-source-6.1 build-essential flex bison bc libelf-dev xz-utils)

want=()
case "${1:-host}" in
  host) want=("${host_pkgs[@]}") ;;
  qemu) want=("${qemu_pkgs[@]}") ;;
  vm) want=("${vm_pkgs[@]}") ;;
  kernel) want=("${kernel_pkgs[@]}") ;;
  all) want=("${host_pkgs[@]}" "${qemu_pkgs[@]}" "${vm_pkgs[@]}" "${kernel_pkgs[@]}") ;;
  *) echo "usage: $0 [host|qemu|vm|kernel|all]" >&2; exit 2 ;;
esac

missing=()
for p in "${want[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "setup-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
