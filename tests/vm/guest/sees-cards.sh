# The guest sees fpgray.cards=N (kernel command line, default 1) cards with
# the IDs, BAR size and MSI capability of docs/device.md, through sysfs and
# through fpgray-info (libpci).
want=$(sed -n 's/.*fpgray\.cards=\([0-9]*\).*/\1/p' /proc/cmdline)
want=${want:-1}
n=0
for d in /sys/bus/pci/devices/*; do
  [ "$(cat "$d/vendor")" = 0x1172 ] || continue
  [ "$(cat "$d/device")" = 0xf9a7 ] || { echo "$d: wrong device id"; exit 1; }
  [ "$(cat "$d/class")" = 0x120000 ] || { echo "$d: class $(cat "$d/class")"; exit 1; }
  set -- $(head -n 1 "$d/resource")
  size=$(( $2 - $1 + 1 ))
  [ "$size" -eq 1048576 ] || { echo "$d: BAR0 size $size"; exit 1; }
  n=$((n + 1))
done
[ "$n" -eq "$want" ] || { echo "found $n cards, want $want"; exit 1; }
json=$(fpgray-info --json)
echo "$json"
[ "$(echo "$json" | grep -o '"device": "0xf9a7"' | wc -l)" -eq "$want" ] || exit 1
[ "$(echo "$json" | grep -o '"msi": true' | wc -l)" -eq "$want" ] || exit 1
[ "$(echo "$json" | grep -o '"size": 1048576' | wc -l)" -eq "$want" ] || exit 1
fpgray-info
