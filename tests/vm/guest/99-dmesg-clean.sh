# after everything the kernel log is clean: no BUG, Oops, WARNING, Call
# Trace or KASAN report. Lockdep, DMA-API debugging and DEBUG_OBJECTS
# report through WARNING or INFO:, page poisoning through "corrupt"
# (pagealloc: memory corruption). On the debug kernel kmemleak scans too
# and must find nothing new since boot (init marked the rest seen).
bad='BUG|Oops|WARNING|Call Trace|KASAN|UBSAN|INFO: |corrupt|general protection|Bad page|ODEBUG'
kml=/sys/kernel/debug/kmemleak
if [ -e $kml ]; then
  # an object counts as leaked once unreferenced for 5 s: scan, wait, scan
  echo scan > $kml
  sleep 6
  echo scan > $kml
  if [ -s $kml ]; then
    echo "kmemleak:"
    head -c 4000 $kml
    exit 1
  fi
  echo "kmemleak: no leaks"
fi
if dmesg | grep -E "$bad"; then exit 1; fi
dmesg | grep -c fpgray
