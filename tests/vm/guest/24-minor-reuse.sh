# two cards: while card 0 is being removed (its remove() waits for a
# 500 ms reset), card 1 is unbound and bound again. It must get a minor
# whose name is free (never fpgray0, still in sysfs), and both cards work.
b0=$(basename "$(readlink /sys/class/fpgray/fpgray0/device)")
b1=$(basename "$(readlink /sys/class/fpgray/fpgray1/device)")
drv=/sys/bus/pci/drivers/fpgray
fpgray-drvtest -d /dev/fpgray0 lockstep > /tmp/l 2>&1 &
usleep 150000
echo "$b0" > $drv/unbind &
usleep 100000
echo "$b1" > $drv/unbind || exit 1
echo "$b1" > $drv/bind || { echo "bind of card 1 failed while card 0 was being removed"; exit 1; }
wait
cat /tmp/l
echo "$b0" > $drv/bind || exit 1
ls /dev/fpgray*
for d in /dev/fpgray0 /dev/fpgray1; do
  fpgray-drvtest -d $d basic > /tmp/b || { cat /tmp/b; exit 1; }
  tail -n 1 /tmp/b
done
