#!/usr/bin/env bash
# device_del during a transfer: the guest starts a long transfer and says
# so on the console; the host then removes the card through QMP. The
# transfer must end with -ENODEV, the kernel must stay clean. The guest
# kernel is FPGRAY_VM_KERNEL's (boot.sh); give the module built for it.
# usage: tests/vm/device-del.sh BUILD_DIR GUEST_PROGRAMS...
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$1
shift
vm=$build/vm
rm -f "$vm/device-del.log"   # the helper must not see an old run's marker
(
  # wait for the guest's marker, then unplug the card (pcie root port)
  for _ in $(seq 1 600); do
    if grep -qa FPGRAY-HOLD-READY "$vm/device-del.log" 2>/dev/null; then
      sleep 0.5
      python3 - "$vm/device-del.qmp" <<'PY'
import json, socket, sys, time
s = socket.socket(socket.AF_UNIX)
for _ in range(50):
    try:
        s.connect(sys.argv[1]); break
    except OSError:
        time.sleep(0.1)
f = s.makefile('rw')
f.readline()
for cmd in ({"execute": "qmp_capabilities"},
            {"execute": "device_del", "arguments": {"id": "card0"}}):
    f.write(json.dumps(cmd) + "\n"); f.flush(); print(f.readline().strip())
PY
      exit 0
    fi
    sleep 0.2
  done
) > "$vm/device-del.qmp.log" 2>&1 &
helper=$!
cat > "$vm/hold.sh" <<'EOS'
# a transfer runs while the host unplugs the card, and sysfs readers read
# every attribute all along (remove() must not deadlock against them)
dev=/sys/class/fpgray/fpgray0
( while [ -e $dev ]; do
    for a in functions resets finished error ram_lines stats; do cat $dev/$a > /dev/null 2>&1; done
  done ) &
fpgray-drvtest hold > /tmp/h 2>&1 &
sleep 1
echo FPGRAY-HOLD-READY > /dev/console
wait
cat /tmp/h
dmesg | grep -E "Attention button|fpgray0 removed"
grep -q "drvtest hold: 2 passed, 0 failed" /tmp/h || exit 1
sleep 1
[ ! -e /dev/fpgray0 ] || { echo "/dev/fpgray0 still there"; exit 1; }
EOS
# Linux 6.1's pciehp itself takes reset_lock and pci_rescan_remove_lock in
# both orders on every hot-unplug: lockdep reports that (not the driver's
# locks) and then switches itself off. So this run proves no locking;
# KASAN, DMA-API debugging and kmemleak stay on, and the driver's removal
# path runs under lockdep through unbind (25-driver-waiters.sh,
# 26-sysfs-unbind.sh), which calls the same remove().
if [ "${FPGRAY_VM_KERNEL:-stock}" = debug ]; then
  export FPGRAY_VM_APPEND="${FPGRAY_VM_APPEND:-} lockdep.prove_locking=0"
fi
"$root/tests/vm/boot.sh" "$build" device-del \
  "-global ICH9-LPC.acpi-pci-hotplug-with-bridge-support=off -device pcie-root-port,id=rp0,bus=pcie.0,chassis=1,slot=1 -device fpgray,id=card0,bus=rp0,fault-delay-us=5000" \
  "$root/tests/vm/guest/10-driver-load.sh" "$vm/hold.sh" "$root/tests/vm/guest/99-dmesg-clean.sh" -- "$@"
rc=$?
wait "$helper" || true
exit $rc
