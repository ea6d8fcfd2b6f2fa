#!/usr/bin/env bash
# make deb: the four Debian packages from debian/, built with
# dpkg-buildpackage in a copy of the tree under OUT (dpkg-buildpackage
# writes its results beside the source tree, which must stay clean), then
# checked with lintian: any error or warning fails the build.
# usage: scripts/build-debs.sh OUT JOBS   -> OUT/*.deb, OUT/lintian.txt
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(mkdir -p "$1" && cd "$1" && pwd)
jobs=${2:-2}

# one version: project(VERSION) in CMakeLists.txt; the changelog must agree
ver=$(sed -n 's/^project(FPGRay VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")
chver=$(dpkg-parsechangelog -l "$root/debian/changelog" -S Version)
if [ -z "$ver" ] || [ "$ver" != "$chver" ]; then
  echo "build-debs: debian/changelog is at $chver but CMakeLists.txt's project(VERSION) is" \
       "'$ver': add a changelog entry (dch --newversion $ver)" >&2
  exit 1
fi

# the tree as git sees it (committed or not, without what .gitignore names)
src=$out/src/fpgray-$ver
rm -rf "$out/src"
mkdir -p "$src"
(cd "$root" && git ls-files -z -co --exclude-standard) |
  while IFS= read -r -d '' f; do
    [ -e "$root/$f" ] || continue  # deleted, not yet committed
    mkdir -p "$src/$(dirname "$f")"
    cp -a "$root/$f" "$src/$f"
  done

echo "build-debs: dpkg-buildpackage in $src (log: $out/build.log)"
if ! (cd "$src" && DEB_BUILD_OPTIONS="parallel=$jobs" dpkg-buildpackage -b -us -uc) \
    > "$out/build.log" 2>&1; then
  tail -n 40 "$out/build.log"
  echo "build-debs: dpkg-buildpackage failed (log: $out/build.log)" >&2
  exit 1
fi
changes=$(ls "$out"/src/fpgray_"$ver"_*.changes)
rm -f "$out"/*.deb
for deb in $(sed -n 's/^ [0-9a-f]\{32\} [0-9]* [a-z]* [a-z]* \(.*\.deb\)$/\1/p' "$changes"); do
  cp "$out/src/$deb" "$out/"
done

# lintian on the packages; only tags at error or warning level fail
lintian --fail-on error,warning --display-info "$changes" > "$out/lintian.txt" 2>&1 || lrc=$?
cat "$out/lintian.txt"
if [ "${lrc:-0}" -ne 0 ]; then
  echo "build-debs: lintian reports errors or warnings ($out/lintian.txt)" >&2
  exit 1
fi
ls "$out"/*.deb
