# callers waiting for the card: restartable, sysfs never waits, a halted
# DMA engine fails at once, unbind with waiters (a card with
# fault-delay-us); on both data paths, and on the zero-copy one the
# caller's buffer stays untouched once a stopped transfer has returned.
# fpgray.card_delay=N names the slow card when the VM has several.
n=$(sed -n 's/.*fpgray\.card_delay=\([0-9]*\).*/\1/p' /proc/cmdline)
st=0
for zc in 0 1; do
  echo $zc > /sys/module/fpgray/parameters/zerocopy
  echo "zerocopy=$zc:"
  for t in restart dmaerror unbind signal; do
    fpgray-drvtest -d "/dev/fpgray${n:-0}" $t > /tmp/waiters.out 2>&1 || st=1
    sed 's/^/  /' /tmp/waiters.out
  done
done
echo 0 > /sys/module/fpgray/parameters/zerocopy
exit $st
