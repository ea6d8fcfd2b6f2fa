# ten times out and in; the card keeps working
for i in 1 2 3 4 5 6 7 8 9 10; do
  rmmod fpgray || exit 1
  [ ! -e /dev/fpgray0 ] || { echo "node left behind"; exit 1; }
  insmod /modules/fpgray.ko $(sed -n 's/.*fpgray\.params=\([^ ]*\).*/\1/p' /proc/cmdline | tr ',' ' ') || exit 1
  [ -c /dev/fpgray0 ] || exit 1
done
fpgray-drvtest basic > /tmp/b || { cat /tmp/b; exit 1; }
tail -n 1 /tmp/b
