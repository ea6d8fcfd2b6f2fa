#!/usr/bin/env bash
# The ABI check of libfpgray.so.1 (issue 14), with abigail-tools: the built
# library against the ABI on record (abidw of the types in the public
# headers, xz-compressed). An incompatible change fails the stage; additions
# pass and are listed. usage:
#   tests/install/check_abi.sh RECORD.abi.xz BUILD_DIR          check
#   tests/install/check_abi.sh --record RECORD.abi.xz BUILD_DIR write the record
set -uo pipefail
record=0
if [ "${1:-}" = --record ]; then record=1; shift; fi
ref=$1 build=$2
lib=$build/api/libfpgray.so
src=$(cd "$(dirname "$0")/../.." && pwd)
headers=(--headers-dir "$src/api/include/fpgray" --headers-dir "$build/api/include/fpgray")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
abidw "${headers[@]}" --drop-private-types --no-show-locs --no-corpus-path \
      --out-file "$work/now.abi" "$lib" || { echo "stage api-abi: 0 passed, 1 failed"; exit 1; }
if [ "$record" = 1 ]; then
  mkdir -p "$(dirname "$ref")"
  xz -9 -c "$work/now.abi" > "$ref"
  echo "recorded the ABI of $lib in $ref"
  exit 0
fi
xz -dc "$ref" > "$work/ref.abi"
abidiff "$work/ref.abi" "$work/now.abi" > "$work/diff.txt" 2>&1
rc=$?
# abidiff: bit 0 tool error, bit 1 usage error, bit 2 ABI change, bit 3
# incompatible ABI change
if [ $((rc & 11)) -ne 0 ]; then
  cat "$work/diff.txt"
  echo "libfpgray's ABI changed incompatibly against $ref (abidiff exit $rc)"
  echo "stage api-abi: 0 passed, 1 failed"
  exit 1
fi
if [ $((rc & 4)) -ne 0 ]; then
  echo "compatible ABI additions against $ref:"
  cat "$work/diff.txt"
fi
echo "stage api-abi: 1 passed, 0 failed"
