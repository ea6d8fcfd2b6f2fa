# the probe's error paths (debug kernel: fail-nth fault injection): the
# n-th allocation of a bind fails, for n = 1 .. 120; after every failed
# probe the card's DMA engine is off, and nothing leaked (kmemleak, in
# 99-dmesg-clean.sh); then a bind without faults works
[ -e /proc/self/fail-nth ] || { echo "no fault injection in this kernel: skipped"; exit 0; }
dbg=/sys/kernel/debug
[ -d $dbg/failslab ] || mount -t debugfs none $dbg
echo N > $dbg/failslab/ignore-gfp-wait
echo 0 > $dbg/failslab/verbose
bdf=$(basename "$(readlink /sys/class/fpgray/fpgray0/device)")
drv=/sys/bus/pci/drivers/fpgray
n=1 failed=0
while [ $n -le 120 ]; do
  [ -e $drv/$bdf ] && { echo "$bdf" > $drv/unbind || exit 1; }
  echo $n > /proc/self/fail-nth
  if echo "$bdf" > $drv/bind 2> /dev/null; then
    echo 0 > /proc/self/fail-nth
  else
    echo 0 > /proc/self/fail-nth
    failed=$((failed + 1))
    fpgray-drvtest engine-off "$bdf" > /tmp/e || { echo "after failing allocation $n:"; cat /tmp/e; exit 1; }
  fi
  n=$((n + 1))
done
echo Y > $dbg/failslab/ignore-gfp-wait
[ -e $drv/$bdf ] || echo "$bdf" > $drv/bind || exit 1
echo "bind failed $failed of 120 times (the n-th allocation failing), engine off after each"
[ "$failed" -ge 3 ] || { echo "too few failed probes"; exit 1; }
[ -c /dev/fpgray0 ] || exit 1
fpgray-drvtest basic > /tmp/b || { cat /tmp/b; exit 1; }
tail -n 1 /tmp/b
