# The card's clock through the driver (mk/timing.mk): the guest has
# -device fpgray,design=1ILs and an untimed -device fpgray. The timed card's
# sysfs timing/ files and its registers through the driver must equal the
# in-process card model's for the same scene and rays (fpgray-timing-check);
# the untimed card has no timing files.
dump=$(find / -xdev -name mesh.bin -path '*timing/vm-dump*' 2>/dev/null | head -n 1)
[ -n "$dump" ] || { echo "no timing/vm-dump in the guest"; exit 1; }
dir=$(dirname "$dump")
timed="" untimed=""
for c in /sys/class/fpgray/fpgray*; do
  echo "$c/timing: $(ls "$c/timing" | tr '\n' ' ')"
  if [ -f "$c/timing/design" ]; then timed=$c; else untimed=$c; fi
done
[ -n "$timed" ] || { echo "no card with timing/design"; exit 1; }
[ -n "$untimed" ] || { echo "no untimed card"; exit 1; }
[ -z "$(ls "$untimed/timing" 2>/dev/null)" ] || { echo "$untimed/timing not empty"; exit 1; }
echo "PASS the untimed card ($untimed) shows no timing files"
cat "$timed/timing/design"
fpgray-timing-check "$dir/mesh.bin" "$dir/primary.rays" 1ILs 1 1 "$timed/timing" \
  "/dev/$(basename "$timed")"
