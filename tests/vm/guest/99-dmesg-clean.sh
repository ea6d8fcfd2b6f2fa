# after everything the kernel log is clean: no BUG, Oops, WARNING, Call
# Trace or KASAN report. Lockdep, DMA-API debugging and DEBUG_OBJECTS
# report through WARNING or INFO:, page poisoning through "corrupt"
# (pagealloc: memory corruption). On the debug kernel kmemleak scans too
# and must find nothing (boot included: init does not hide anything), and
# lockdep must still be on: it switches itself off after its first report
# (or when its tables overflow), and a run it stopped watching proves no
# locking. A run booted with lockdep.prove_locking=0 says so instead.
bad='BUG|Oops|WARNING|Call Trace|KASAN|UBSAN|INFO: |corrupt|general protection|Bad page|ODEBUG'
kml=/sys/kernel/debug/kmemleak
if [ -e $kml ]; then
  # an object is reported once unreferenced and at least 5 s old, and only
  # by a scan that finds its contents as the scan before it did (a first
  # scan only takes their checksum): scan, wait, scan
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
if dmesg | grep -qE "$bad"; then
  # the whole report, from its first line on, for the log
  dmesg | sed -nE "/$bad/,\$p" | head -n 200
  exit 1
fi
if [ -e /proc/lockdep_stats ]; then
  if grep -q 'lockdep.prove_locking=0' /proc/cmdline; then
    echo "lockdep: off (lockdep.prove_locking=0 on the command line)"
  else
    on=$(sed -n 's/^ *debug_locks: *//p' /proc/lockdep_stats)
    prove=$(cat /sys/module/lockdep/parameters/prove_locking 2>/dev/null)
    if [ "$on" != 1 ] || [ "$prove" != 1 ]; then
      echo "lockdep is off at the end (debug_locks=$on prove_locking=$prove)"
      exit 1
    fi
    echo "lockdep: on at the end, $(sed -n 's/^ *dependency chains: *//p' /proc/lockdep_stats) chains"
  fi
fi
dmesg | grep -c fpgray
