#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
# Checks a one-thread pbrt-fpgray dump's tiles.txt (docs/pbrt.md) against
# what pbrt-v3 does: one mark per 16x16 tile, in ParallelFor2D's index
# order (row-major), the marks rising from ray 0 to at most the dump's
# ray count. With --pinhole (a perspective camera without a lens, the path
# tracer: every pixel sample traces one camera ray from the eye), each
# tile's rays hold exactly width x height x spp rays that start at the eye,
# i.e. the marks cut the dump where the tiles' camera rays say it must.
# usage: check-tile-marks.py --dump DIR --size WxH --spp N [--pinhole]
import argparse
import struct
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dump", required=True)
    ap.add_argument("--size", required=True)
    ap.add_argument("--spp", type=int, required=True)
    ap.add_argument("--pinhole", action="store_true")
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.split("x"))

    with open(a.dump + "/intersect.rays", "rb") as f:
        data = f.read()
    if data[:8] != b"RTRAYS1\0":
        sys.exit("intersect.rays: not RTRAYS1")
    n, rec = struct.unpack_from("<2I", data, 8)
    marks = []
    with open(a.dump + "/tiles.txt") as f:
        for line in f:
            if not line.startswith("#") and line.strip():
                marks.append([int(v) for v in line.split()])

    nx, ny = (w + 15) // 16, (h + 15) // 16
    want = [(x * 16, y * 16, min(w, x * 16 + 16), min(h, y * 16 + 16))
            for y in range(ny) for x in range(nx)]
    got = [tuple(m[2:]) for m in marks]
    errors = []
    if got != want:
        errors.append("tile bounds %s, want the %dx%d grid in row-major order %s"
                      % (got[:3], nx, ny, want[:3]))
    starts = [m[0] for m in marks]
    if not starts or starts[0] != 0:
        errors.append("the first tile does not start at ray 0: %s" % starts[:1])
    if any(b < a for a, b in zip(starts, starts[1:])) or (starts and starts[-1] > n):
        errors.append("the marks do not rise within the dump's %d rays" % n)

    if a.pinhole and not errors:
        eye = struct.unpack_from("<3f", data, 32)  # ray 0: the first camera ray
        scale = max(1.0, max(abs(c) for c in eye))
        at_eye = [max(abs(o - e) for o, e in zip(struct.unpack_from("<3f", data, 32 + rec * i), eye))
                  <= 1e-4 * scale for i in range(n)]
        bounds = starts + [n]
        for k, (x0, y0, x1, y1) in enumerate(want):
            c = sum(at_eye[bounds[k]:bounds[k + 1]])
            if c != (x1 - x0) * (y1 - y0) * a.spp:
                errors.append("tile %d (%d,%d)-(%d,%d): %d rays from the eye, want %d"
                              % (k, x0, y0, x1, y1, c, (x1 - x0) * (y1 - y0) * a.spp))
    for e in errors:
        print("tiles.txt:", e)
    if errors:
        sys.exit(1)
    print("tiles.txt: %d tiles, marks rising from 0 within %d rays%s"
          % (len(marks), n, "; each tile's camera rays inside it" if a.pinhole else ""))


main()
