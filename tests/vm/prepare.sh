#!/usr/bin/env bash
# Prepare the guest: the Debian kernel the archive has today (resolved at
# run time), decompressed to an ELF vmlinux for a fast PVH boot, and a
# busybox base for initramfs images. Cached under build/vm/.
# usage: tests/vm/prepare.sh BUILD_DIR  -> prints KVER
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
vm=$1/vm
mkdir -p "$vm"
"$root/scripts/setup-deps.sh" vm >&2
kver=$(apt-cache depends linux-headers-amd64 | sed -n 's/.*Depends: linux-headers-\(.*\)$/\1/p' | head -n 1)
[ -n "$kver" ] || { echo "prepare.sh: cannot resolve the kernel version" >&2; exit 1; }
if [ ! -d "/usr/src/linux-headers-$kver" ]; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "linux-headers-$kver" >&2
fi
if [ ! -f "$vm/vmlinux-$kver" ]; then
  tmp=$(mktemp -d)
  (cd "$tmp" && apt-get download "linux-image-$kver" >&2 2>/dev/null)
  dpkg-deb --fsys-tarfile "$tmp"/linux-image-*.deb | tar -x -C "$tmp" "./boot/vmlinuz-$kver"
  # the bzImage carries an xz-compressed ELF: PVH boots that directly
  off=$(grep -abo $'\xfd7zXZ' "$tmp/boot/vmlinuz-$kver" | head -n 1 | cut -d: -f1)
  tail -c +$((off + 1)) "$tmp/boot/vmlinuz-$kver" | xz -dc > "$vm/vmlinux-$kver.part" 2>/dev/null || true
  file -b "$vm/vmlinux-$kver.part" | grep -q ELF || { echo "prepare.sh: no ELF kernel" >&2; exit 1; }
  mv "$vm/vmlinux-$kver.part" "$vm/vmlinux-$kver"
  rm -rf "$tmp"
fi
ln -sfn "vmlinux-$kver" "$vm/vmlinux"
echo "$kver"
