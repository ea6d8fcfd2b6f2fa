#!/usr/bin/env bash
# checkpatch.pl --strict on the driver (and the kernel-shared headers'
# warnings and errors). checkpatch ships in Debian's linux-source package.
# usage: scripts/checkpatch.sh BUILD_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$1/checkpatch
if [ ! -x "$out/scripts/checkpatch.pl" ]; then
  if ! ls /usr/src/linux-source-6.1.tar.xz > /dev/null 2>&1; then
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq linux-source-6.1 >&2
  fi
  mkdir -p "$out"
  tar -xf /usr/src/linux-source-6.1.tar.xz -C "$out" --strip-components=1 \
    linux-source-6.1/scripts/checkpatch.pl linux-source-6.1/scripts/spelling.txt \
    linux-source-6.1/scripts/const_structs.checkpatch
fi
cp=$out/scripts/checkpatch.pl
bad=0
for f in "$root"/driver/fpgray_*.c "$root"/driver/fpgray_*.h; do
  r=$("$cp" --strict --no-tree -q -f "$f" || true)
  if [ -n "$r" ]; then echo "$r"; bad=1; fi
done
# hw.h and schedule.h are shared with user space: BIT() and u32 do not
# exist there, so only warnings and errors count for them
for f in "$root"/include/fpgray/*.h; do
  r=$("$cp" --strict --no-tree -q -f "$f" | grep -E '^(WARNING|ERROR)' || true)
  if [ -n "$r" ]; then echo "$f: $r"; bad=1; fi
done
if [ "$bad" -eq 0 ]; then echo "checkpatch --strict: driver clean"; fi
exit "$bad"
