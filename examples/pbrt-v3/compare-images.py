#!/usr/bin/env python3
"""Compare two PFM images written by pbrt (docs/pbrt.md).

Prints one line: identical, or the mean and max absolute difference (over
all channels), the number of pixels that differ and the mean of the first
image. --identical fails unless every float is the same bit pattern;
--max-mean-diff FRAC fails if the mean absolute difference exceeds FRAC
times the mean of the first image.
"""
import argparse
import struct
import sys


def read_pfm(path):
    with open(path, 'rb') as f:
        data = f.read()
    parts = data.split(b'\n', 3)
    if len(parts) < 4 or parts[0] not in (b'PF', b'Pf'):
        sys.exit(f'{path}: not a PFM image')
    ch = 3 if parts[0] == b'PF' else 1
    w, h = (int(x) for x in parts[1].split())
    scale = float(parts[2])
    fmt = '<' if scale < 0 else '>'
    n = w * h * ch
    if len(parts[3]) != 4 * n:
        sys.exit(f'{path}: {len(parts[3])} data bytes, expected {4 * n}')
    raw = parts[3]
    return w, h, ch, raw, struct.unpack(f'{fmt}{n}f', raw)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('a')
    ap.add_argument('b')
    ap.add_argument('--identical', action='store_true')
    ap.add_argument('--max-mean-diff', type=float)
    args = ap.parse_args()
    wa, ha, ca, rawa, pa = read_pfm(args.a)
    wb, hb, cb, rawb, pb = read_pfm(args.b)
    if (wa, ha, ca) != (wb, hb, cb):
        sys.exit(f'{args.a} is {wa}x{ha}x{ca}, {args.b} is {wb}x{hb}x{cb}')
    diffs = [abs(x - y) for x, y in zip(pa, pb)]
    npix = wa * ha
    differing = sum(1 for i in range(npix) if any(diffs[i * ca + c] != 0 for c in range(ca)))
    mean_a = sum(pa) / len(pa)
    if rawa == rawb:
        print(f'images identical ({wa}x{ha}, mean {mean_a:.6g})')
        return 0
    print(f'images differ: mean |diff| {sum(diffs) / len(diffs):.6g}, max |diff| '
          f'{max(diffs):.6g}, {differing} of {npix} pixels differ, image mean {mean_a:.6g}')
    if args.identical:
        return 1
    mean_diff = sum(diffs) / len(diffs)
    if args.max_mean_diff is not None and mean_diff > args.max_mean_diff * mean_a:
        print(f'mean |diff| is more than {args.max_mean_diff:g} of the image mean')
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
