#!/usr/bin/env bash
# Install the Debian packages the build and tests need, once: packages that
# are already installed are not touched, and apt-get runs only if something
# is missing. Usage: scripts/setup-deps.sh GROUP...   (default: host)
# GROUP is one of the lists below (host qemu vm kernel fuzz pbrt abi deb) or all.
set -euo pipefail

host_pkgs=(build-essential cmake ninja-build pkg-config
  libgtest-dev          # GoogleTest: the test suites
  libembree-dev         # Embree 3.13: reference oracle and speed baseline
  libassimp-dev         # the PLY/OFF readers' test oracle
  libtinyobjloader-dev  # OBJ mesh input in file order
  libpci-dev            # fpgray-info: PCI device discovery
  libpng-dev            # PNG output of the examples
  gnuplot-nox           # the benchmark plots (pngcairo and svg terminals)
  glmark2-data)         # the Stanford bunny of the default scene without ../shared
qemu_pkgs=(dpkg-dev meson ninja-build pkg-config python3 libglib2.0-dev
  libpixman-1-dev zlib1g-dev libfdt-dev seabios qemu-system-data)
vm_pkgs=(busybox-static cpio xz-utils kmod linux-headers-amd64)
# the debug guest kernel (tests/vm/kernel/build.sh) from Debian's source
kernel_pkgs=(linux-source-6.1 build-essential flex bison bc libelf-dev xz-utils)
# libFuzzer targets and QEMU's generic-fuzz: clang with its sanitizer and
# fuzzer runtimes (plus the qemu group for the fuzzing QEMU)
fuzz_pkgs=(clang libclang-rt-dev llvm)
pbrt_pkgs=(xz-utils patch python3  # unpack and patch pbrt-v3, the scene variants
  zlib1g-dev)                      # pbrt links the system zlib
abi_pkgs=(abigail-tools xz-utils)  # libfpgray's ABI check (mk/api-abi.mk)
# make deb and its tests: the Debian packages, the module through DKMS
deb_pkgs=(dpkg-dev debhelper dh-dkms dkms fakeroot lintian help2man adduser)

groups=(host qemu vm kernel fuzz pbrt abi deb)
[ $# -gt 0 ] || set -- host
want=()
for g in "$@"; do
  if [ "$g" = all ]; then set -- "${groups[@]}"; break; fi
done
for g in "$@"; do
  case " ${groups[*]} " in
    *" $g "*) list="${g}_pkgs[@]"; want+=("${!list}") ;;
    *) echo "usage: $0 [${groups[*]}|all]..." >&2; exit 2 ;;
  esac
done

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
