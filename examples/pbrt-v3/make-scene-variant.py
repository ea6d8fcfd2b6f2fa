#!/usr/bin/env python3
"""Write a pbrt-v3 scene variant for the tests and benchmarks (docs/pbrt.md).

From a scene in shared/scenes/pbrt-v3 (read-only), write OUT/NAME.pbrt (and
every file it Includes) with:
  * the film resolution, the image file and the pixel samples given;
  * the integrator replaced if --integrator is given (its maxdepth kept);
  * Accelerator "ACCEL" with the given parameters before WorldBegin;
  * what this copy of the scene lacks swapped (shared/scenes/pbrt-v3/README):
    a Fourier material whose .bsdf file is missing becomes "plastic", an
    image texture whose file is missing a constant one, an infinite light
    whose environment map is missing a constant one. None of these changes
    which triangle a ray hits.
The scene's data directories (geometry, spds, ...) are linked, not copied.
"""
import argparse
import os
import re
import sys

TOKEN = re.compile(r'\s+|#[^\n]*|"[^"]*"|\[|\]|[^\s\[\]"#]+')


def tokens(text, path):
    pos = 0
    out = []
    while pos < len(text):
        m = TOKEN.match(text, pos)
        if not m:
            sys.exit(f"{path}: cannot read pbrt syntax at offset {pos}")
        out.append(m.group(0))
        pos = m.end()
    return out


def is_word(tok):
    return tok[0].isalpha()


def statements(toks):
    """Split into (leading whitespace/comments, [tokens of one statement])."""
    stmts, pre, cur = [], [], None
    for t in toks:
        if t.isspace() or t.startswith('#'):
            (cur if cur is not None else pre).append(t)
            continue
        if is_word(t):
            if cur is not None:
                stmts.append(cur)
            cur = [t]
        elif cur is None:
            sys.exit("parameter before any statement")
        else:
            cur.append(t)
    if cur is not None:
        stmts.append(cur)
    return pre, stmts


def params(stmt):
    """(head tokens, [(name token, [value tokens])]) of a statement."""
    sig = [t for t in stmt if not (t.isspace() or t.startswith('#'))]
    head, i = [sig[0]], 1
    # the quoted arguments before the first typed parameter
    while i < len(sig) and sig[i].startswith('"') and ' ' not in sig[i].strip('"').strip():
        head.append(sig[i])
        i += 1
    plist = []
    while i < len(sig):
        name = sig[i]
        i += 1
        vals = []
        if i < len(sig) and sig[i] == '[':
            i += 1
            while sig[i] != ']':
                vals.append(sig[i])
                i += 1
            i += 1
        elif i < len(sig):
            vals.append(sig[i])
            i += 1
        plist.append((name, vals))
    return head, plist


def emit(head, plist):
    s = ' '.join(head)
    for name, vals in plist:
        s += f'\n    {name} [ {" ".join(vals)} ]'
    return s + '\n'


def pname(name):
    return name.strip('"').split()[-1]


class Variant:
    def __init__(self, args):
        self.a = args
        self.src_root = os.path.dirname(os.path.abspath(args.scene))
        self.swaps = []

    def exists(self, rel):
        return os.path.exists(os.path.join(self.src_root, rel.strip('"')))

    def convert(self, rel, is_main):
        path = os.path.join(self.src_root, rel)
        with open(path) as f:
            text = f.read()
        pre, stmts = statements(tokens(text, path))
        out = [''.join(pre)]
        for st in stmts:
            out.append(self.statement(st, is_main, rel))
        dst = os.path.join(self.a.out, rel if not is_main else self.a.name + '.pbrt')
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        with open(dst, 'w') as f:
            f.write(''.join(out))

    def statement(self, st, is_main, rel):
        kw = st[0]
        verbatim = ''.join(st)
        if kw in ('Film', 'Sampler', 'Integrator', 'Accelerator') and not is_main:
            sys.exit(f"{rel}: {kw} outside the main file is not supported")
        head, plist = params(st)
        if kw == 'Film':
            plist = [(n, v) for n, v in plist
                     if pname(n) not in ('xresolution', 'yresolution', 'filename')]
            w, h = self.a.size.split('x')
            plist += [('"integer xresolution"', [w]), ('"integer yresolution"', [h]),
                      ('"string filename"', [f'"{self.a.image}"'])]
            return emit(head, plist)
        if kw == 'Sampler':
            plist = [(n, v) for n, v in plist if pname(n) != 'pixelsamples']
            plist.append(('"integer pixelsamples"', [str(self.a.spp)]))
            return emit(head, plist)
        if kw == 'Integrator' and self.a.integrator:
            plist = [(n, v) for n, v in plist if pname(n) == 'maxdepth']
            return emit(['Integrator', f'"{self.a.integrator}"'], plist)
        if kw == 'Accelerator':
            return '# (Accelerator of the original replaced below)\n'
        if kw == 'WorldBegin':
            acc = f'Accelerator "{self.a.accel}" {" ".join(self.a.accel_param)}\n'
            return acc + verbatim
        if kw == 'Include':
            inc = head[1].strip('"') if len(head) > 1 else plist[0][0].strip('"')
            self.convert(inc, False)
            return verbatim
        if kw in ('MakeNamedMaterial', 'Material'):
            for n, v in plist:
                if pname(n) == 'bsdffile' and not self.exists(v[0]):
                    self.swaps.append(f'{" ".join(head)}: {v[0]} missing -> plastic')
                    if kw == 'Material':
                        return 'Material "plastic"\n'
                    return emit(head, [('"string type"', ['"plastic"'])])
        if kw == 'Texture' and len(head) >= 4 and head[3] == '"imagemap"':
            for n, v in plist:
                if pname(n) == 'filename' and not self.exists(v[0]):
                    self.swaps.append(f'{" ".join(head)}: {v[0]} missing -> constant')
                    return emit(head[:3] + ['"constant"'], [('"color value"', ['0.5', '0.5', '0.5'])])
        if kw == 'LightSource' and len(head) >= 2 and head[1] == '"infinite"':
            keep = []
            for n, v in plist:
                if pname(n) == 'mapname' and not self.exists(v[0]):
                    self.swaps.append(f'infinite light: {v[0]} missing -> constant')
                    continue
                keep.append((n, v))
            return emit(head, keep)
        return verbatim

    def link_data(self):
        for d in os.listdir(self.src_root):
            src = os.path.join(self.src_root, d)
            dst = os.path.join(self.a.out, d)
            if os.path.isdir(src) and not os.path.lexists(dst):
                os.symlink(src, dst)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--scene', required=True, help='the scene\'s main .pbrt file')
    ap.add_argument('--out', required=True, help='output directory')
    ap.add_argument('--name', required=True, help='the variant\'s file name (no .pbrt)')
    ap.add_argument('--size', required=True, help='WxH')
    ap.add_argument('--spp', required=True, type=int)
    ap.add_argument('--integrator', help='replace the integrator (maxdepth kept)')
    ap.add_argument('--image', required=True, help='the film\'s output file')
    ap.add_argument('--accel', default='kdtree')
    ap.add_argument('--accel-param', action='append', default=[],
                    help='a parameter of the accelerator, e.g. \'"string dump" "dir"\'')
    a = ap.parse_args()
    if not re.fullmatch(r'[1-9][0-9]*x[1-9][0-9]*', a.size):
        sys.exit(f'--size {a.size}: want WxH')
    if not os.path.isfile(a.scene):
        sys.exit(f'{a.scene}: no such scene file')
    os.makedirs(a.out, exist_ok=True)
    v = Variant(a)
    v.convert(os.path.basename(a.scene), True)
    v.link_data()
    for s in v.swaps:
        print(f'make-scene-variant: {s}', file=sys.stderr)


if __name__ == '__main__':
    main()
