# the guest runs the driver on the two CPUs boot.sh gives it (-smp 2): the
# concurrency tests mean nothing on one
[ "$(nproc)" -ge 2 ] || { echo "the guest sees $(nproc) CPU(s), boot.sh gave it 2"; exit 1; }
# insmod binds every card: /dev/fpgrayN, the probe message, sysfs
# module parameters from the kernel command line: fpgray.params=a=1,b=2
params=$(sed -n 's/.*fpgray\.params=\([^ ]*\).*/\1/p' /proc/cmdline | tr ',' ' ')
insmod /modules/fpgray.ko $params || exit 1
n=$(ls /sys/bus/pci/drivers/fpgray | grep -c '^0000:')
[ "$n" -ge 1 ] || { echo "no card bound"; exit 1; }
for i in $(seq 0 $((n - 1))); do
  [ -c /dev/fpgray$i ] || { echo "/dev/fpgray$i missing"; exit 1; }
  [ "$(cat /sys/class/fpgray/fpgray$i/functions)" = 0x3f ] || exit 1
  cat /sys/class/fpgray/fpgray$i/stats
done
dmesg | grep -q "fpgray0: FPGRay v1.0 at" || { dmesg | tail; exit 1; }
dmesg | grep "fpgray"
