#!/usr/bin/env bash
# Install libfpgray into a scratch prefix and build tests/install/consumer.cpp
# against it four ways: pkg-config shared and static, find_package shared and
# static. Each program must run and find its hit.
set -euo pipefail
build=$1 src=$2
prefix=$(mktemp -d)
work=$(mktemp -d)
trap 'rm -rf "$prefix" "$work"' EXIT
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig:$prefix/lib/x86_64-linux-gnu/pkgconfig"
export LD_LIBRARY_PATH="$prefix/lib:$prefix/lib/x86_64-linux-gnu"

# the shared library exports the API only: nothing of the card model, the
# backends or the bookkeeping (hidden visibility, FPGRAY_API)
lib=$(find "$prefix" -name libfpgray.so.1 | head -1)
leaks=$(nm -D --defined-only "$lib" | awk '{print $3}' | c++filt |
        grep -E '^(fpg_|tinyobj|Assimp|fpgray::(detail::|Card|LineAllocator|open_card|make_|[A-Za-z]*Backend))' ||
        true)
if [ -n "$leaks" ]; then echo "libfpgray exports internals:" >&2; echo "$leaks" | head >&2; exit 1; fi
echo "exported symbols: $(nm -D --defined-only "$lib" | wc -l)"

c++ -std=c++17 "$src/consumer.cpp" -o "$work/pc_shared" $(pkg-config --cflags --libs fpgray)
"$work/pc_shared"
c++ -std=c++17 -static-libstdc++ "$src/consumer.cpp" -o "$work/pc_static" \
    $(pkg-config --cflags fpgray) -Wl,-Bstatic $(pkg-config --libs-only-L fpgray) -lfpgray \
    -Wl,-Bdynamic $(pkg-config --libs --static fpgray | sed 's/-lfpgray//')
# the static one must not need libfpgray.so
if ldd "$work/pc_static" | grep -q libfpgray; then echo "pc_static links libfpgray.so" >&2; exit 1; fi
"$work/pc_static"

cmake -S "$src" -B "$work/cm" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" > "$work/cmake.log"
cmake --build "$work/cm" > "$work/build.log"
"$work/cm/consumer_shared"
"$work/cm/consumer_static"
if ldd "$work/cm/consumer_static" | grep -q libfpgray; then echo "consumer_static links libfpgray.so" >&2; exit 1; fi
echo "install consumers: 4 built and ran"
