#!/usr/bin/env bash
# Boot the guest with FPGRay devices, run guest tests, collect the result.
#
# usage: tests/vm/boot.sh BUILD_DIR NAME "DEVICE ARGS" TEST.sh... [-- BIN...]
#   DEVICE ARGS  e.g. "-device fpgray -device fpgray,fault-hang=on"
#   TEST.sh      guest shell scripts, run in order; each passes by exit 0
#   BIN          host programs copied into the guest (with their libraries)
# The serial console goes to BUILD_DIR/vm/NAME.log; a hung guest is killed
# after $FPGRAY_VM_TIMEOUT seconds (default 600). Prints
# "vm NAME (ACCEL): N passed, N failed (KERNEL kernel)".
#   FPGRAY_VM_KERNEL=stock  Debian's kernel (tests/vm/prepare.sh; default)
#   FPGRAY_VM_KERNEL=debug  the debug kernel (make kernel-debug: KASAN,
#                           lockdep, DMA-API debugging, kmemleak, page
#                           poisoning on); give BIN the module built for it
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$1 name=$2 devices=$3
shift 3
tests=() bins=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; bins=("$@"); break; fi
  tests+=("$1"); shift
done
vm=$build/vm
qemu=$build/qemu/qemu-system-x86_64
kname=${FPGRAY_VM_KERNEL:-stock}
case "$kname" in
  stock) kernel=$vm/vmlinux kappend="" ;;
  debug) kernel=$vm/bzImage-debug kappend="page_poison=1" ;;
  *) echo "boot.sh: FPGRAY_VM_KERNEL=$kname: stock or debug" >&2; exit 2 ;;
esac
[ -f "$kernel" ] || { echo "boot.sh: no $kernel (make vm-prepare / kernel-debug)" >&2; exit 2; }
timeout_s=${FPGRAY_VM_TIMEOUT:-600}

img=$(mktemp -d)
# shellcheck disable=SC2034  # used by the EXIT trap's time line
t0=$(date +%s)
# the time line: wall and CPU seconds of this script's children (QEMU, cpio)
. "$root/scripts/children-cpu.sh"
trap 'rm -rf "$img"; [ -n "${FPGRAY_VM_INTERACTIVE:-}" ] ||
  { children_cpu vm_cpu "$img.times"; echo "time vm $name: $(( $(date +%s) - t0 )) s, $vm_cpu s CPU"; }' EXIT
mkdir -p "$img"/{bin,sbin,proc,sys,dev,tmp,tests,lib,lib64,usr/bin,modules}
cp /bin/busybox "$img/bin/busybox"
add_bin() {  # a program and the libraries ldd names, at their own paths
  local f=$1 dest=${2:-/usr/bin/$(basename "$1")}
  mkdir -p "$img$(dirname "$dest")"
  cp -L "$f" "$img$dest"
  ldd "$f" 2>/dev/null | grep -o '/[^ ]*' | while read -r lib; do
    [ -f "$lib" ] && { mkdir -p "$img$(dirname "$lib")"; cp -Ln "$lib" "$img$lib" 2>/dev/null || true; }
  done
}
for b in "${bins[@]}"; do
  case "$b" in
    *.ko) cp "$b" "$img/modules/" ;;
    *) add_bin "$b" ;;
  esac
done
# data directories at the paths the programs were built with (a path may
# go through "..": the directory before it must exist too). The guest has
# no symlinks, so the copy goes where the path leads textually: a
# ../shared that is a symlink on the host is a directory in the guest.
for d in ${FPGRAY_VM_DIRS:-}; do
  logical=$(realpath -s "$d")
  mkdir -p "$img$logical" "$img${d%%/..*}"
  cp -rL "$d/." "$img$logical/"
done
i=0
for t in "${tests[@]}"; do
  i=$((i + 1))
  cp "$t" "$img/tests/$(printf %02d "$i")-$(basename "$t")"
done
cp "$root/tests/vm/guest/init" "$img/init"
cp "$root/tests/vm/guest/run-tests.sh" "$img/run-tests.sh"
chmod +x "$img/init"
(cd "$img" && find . | cpio -o -H newc --quiet) > "$vm/$name.cpio"

# KVM only where a probe boot proves it works (the nested hypervisor here
# cannot boot a stock kernel); otherwise TCG
accel_file=$vm/accel
if [ ! -f "$accel_file" ]; then
  echo tcg > "$accel_file"
  if [ -w /dev/kvm ]; then
    if timeout 15 "$qemu" -L /usr/share/seabios -L /usr/share/qemu -nodefaults -machine q35 \
        -accel kvm -cpu host -m 256M -nographic -no-reboot -serial stdio \
        -kernel "$vm/vmlinux" -initrd "$vm/$name.cpio" \
        -append "console=ttyS0 panic=-1 quiet fpgray.probe=1" \
        -device isa-debug-exit,iobase=0xf4,iosize=0x04 2>/dev/null | grep -q FPGRAY-GUEST-START; then
      echo kvm > "$accel_file"
    fi
  fi
fi
accel=$(cat "$accel_file")
cpu=""
[ "$accel" = kvm ] && cpu="-cpu host"

# Two CPUs as two sockets: the debug kernel has no ACPI and finds its CPUs
# in SeaBIOS's MP table, which lists one CPU per package; QEMU's default
# topology for -smp 2 is one package of two cores, and that kernel then
# ran on one CPU
smp=2,sockets=2,cores=1,threads=1
if [ -n "${FPGRAY_VM_INTERACTIVE:-}" ]; then
  # shellcheck disable=SC2086
  exec "$qemu" -L /usr/share/seabios -L /usr/share/qemu -nodefaults -machine q35 \
    -accel "$accel" $cpu -smp "$smp" -m 1024M -nographic -no-reboot -serial mon:stdio \
    -kernel "$kernel" -initrd "$vm/$name.cpio" \
    -append "console=ttyS0 panic=-1 quiet no_timer_check $kappend fpgray.shell=1" \
    -device isa-debug-exit,iobase=0xf4,iosize=0x04 $devices
fi
log=$vm/$name.log
# no_timer_check: under TCG on a loaded host the kernel's check of the
# IO-APIC timer can fail and panic the boot; the emulated timer is fine
set +e
# shellcheck disable=SC2086
timeout "$timeout_s" "$qemu" -L /usr/share/seabios -L /usr/share/qemu -nodefaults \
  -machine q35 -accel "$accel" $cpu -smp "$smp" -m 1024M -nographic -no-reboot -serial stdio \
  -kernel "$kernel" -initrd "$vm/$name.cpio" \
  -append "console=ttyS0 panic=-1 quiet no_timer_check $kappend ${FPGRAY_VM_APPEND:-} ${FPGRAY_VM_SHOW:+fpgray.show=1}" \
  -device isa-debug-exit,iobase=0xf4,iosize=0x04 \
  -qmp "unix:$vm/$name.qmp,server=on,wait=off" $devices > "$log" 2>&1
rc=$?
set -e
if [ "$rc" -eq 124 ]; then
  echo "vm $name: the guest hung; killed after ${timeout_s}s (log: $log)"
fi
grep -E '^GUEST-(PASS|FAIL|TIME)' "$log" | sed "s/^/  vm $name: /" || true
if [ -n "${FPGRAY_VM_SHOW:-}" ]; then
  sed -n '/FPGRAY-GUEST-START/,/^GUEST-RESULT/p' "$log" | grep -av 'GUEST-' || true
fi
result=$(grep -a '^GUEST-RESULT' "$log" | tail -n 1 | sed 's/^GUEST-RESULT //' || true)
if [ -z "$result" ]; then
  tail -n 30 "$log"
  echo "vm $name ($accel): 0 passed, 1 failed ($kname kernel)"
  exit 1
fi
echo "vm $name ($accel): $result ($kname kernel)"
case "$result" in *" 0 failed"*) exit 0 ;; *) grep -a -A30 '^GUEST-FAIL' "$log" | head -60; exit 1 ;; esac
