# every sysfs attribute read in a loop while the card is unbound and bound
# again: no hang, and (debug kernel) no lockdep report of remove() against
# a sysfs reader
dev=/sys/class/fpgray/fpgray0
bdf=$(basename "$(readlink $dev/device)")
drv=/sys/bus/pci/drivers/fpgray
rm -f /tmp/stop
for r in 1 2; do
  ( while [ ! -e /tmp/stop ]; do
      for a in functions resets finished error ram_lines stats; do
        cat $dev/$a > /dev/null 2>&1
      done
    done ) &
done
i=0
while [ $i -lt 10 ]; do
  echo "$bdf" > $drv/unbind || exit 1
  usleep 20000
  echo "$bdf" > $drv/bind || exit 1
  i=$((i + 1))
done
touch /tmp/stop
wait
echo "10 unbind/bind cycles under sysfs readers"
fpgray-drvtest basic > /tmp/b || { cat /tmp/b; exit 1; }
tail -n 1 /tmp/b
