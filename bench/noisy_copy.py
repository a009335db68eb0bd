#!/usr/bin/env python3
# bench/noisy_copy.py SUBSET.ply NOISY.ply OUT.ply : the subset copy's points, each moved to its
# source_index'th point of the noisy copy (same order as points.ply), so the density copy gets the
# same 0.5% noise the 50k input has. Binary little-endian PLY in, same layout out.
import struct, sys
def read(path):
    b = open(path, 'rb').read()
    end = b.index(b'end_header\n') + len(b'end_header\n')
    hdr = b[:end].decode().splitlines()
    n = 0; props = []
    for l in hdr:
        w = l.split()
        if w[:2] == ['element', 'vertex']: n = int(w[2])
        elif w[0] == 'property': props.append((w[1], w[2]))
    fmt = '<' + ''.join({'double': 'd', 'int': 'i', 'float': 'f', 'uchar': 'B'}[t] for t, _ in props)
    sz = struct.calcsize(fmt)
    rows = [list(struct.unpack_from(fmt, b, end + i * sz)) for i in range(n)]
    return hdr, props, fmt, rows, b[:end]
sub, noisy, out = sys.argv[1:]
hs, ps, fs, rs, raw = read(sub)
hn, pn, fn, rn, _ = read(noisy)
names = [p for _, p in ps]; si = names.index('source_index')
xyz = [names.index(c) for c in 'xyz']
nxyz = [[p for _, p in pn].index(c) for c in 'xyz']
with open(out, 'wb') as f:
    f.write(raw)
    for r in rs:
        src = rn[r[si]]
        for a, b in zip(xyz, nxyz): r[a] = src[b]
        f.write(struct.pack(fs, *r))
