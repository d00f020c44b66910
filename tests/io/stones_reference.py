"""Independent reference for the triage of the shared stones (numpy + scipy, no shgrain code).

Usage: python stones_reference.py <stones dir>
Prints one JSON object per stone: vertices after exact welding (numpy.unique on the raw
float32 bytes), faces, edges (unordered vertex pairs of triangle sides, sides with equal ends
excluded), non-manifold edges (more than two sides), degenerate faces (repeated index),
edge-connected components of the non-degenerate faces (scipy connected_components), and
the face count and signed volume (divergence theorem, origin 0) of the largest component.
"""
import json
import struct
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as cg

REC = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])

for path in sorted(Path(sys.argv[1]).glob("stone-*.stl")):
    b = path.read_bytes()
    n = struct.unpack("<I", b[80:84])[0]
    assert len(b) == 84 + 50 * n
    v = np.frombuffer(b[84:], dtype=REC)["v"].reshape(-1, 3)
    u, inv = np.unique(v.view(np.dtype((np.void, 12))), return_inverse=True)
    F = inv.reshape(-1, 3)
    nf = len(F)
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    fe = np.concatenate([np.arange(nf)] * 3)
    ok = e[:, 0] != e[:, 1]
    e, fe = e[ok], fe[ok]
    ue, cnt = np.unique(e, axis=0, return_counts=True)
    rep = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 0] == F[:, 2])
    key = e[:, 0].astype(np.int64) * (len(u) + 1) + e[:, 1]
    o = np.argsort(key, kind="stable")
    same = key[o][1:] == key[o][:-1]
    a, c = fe[o][:-1][same], fe[o][1:][same]
    keep = ~rep[a] & ~rep[c]
    g = sp.coo_matrix((np.ones(keep.sum()), (a[keep], c[keep])), shape=(nf, nf))
    _, lab = cg.connected_components(g, directed=False)
    good = ~rep
    comps = np.unique(lab[good])
    P = v.reshape(-1, 3, 3).astype(np.float64)
    vol = np.einsum("ij,ij->i", P[:, 0], np.cross(P[:, 1], P[:, 2])) / 6.0
    cvol = {int(k): float(vol[(lab == k) & good].sum()) for k in comps}
    big = max(cvol, key=lambda k: abs(cvol[k]))
    print(json.dumps({
        "name": path.name,
        "vertices": int(len(u)),
        "faces": int(nf),
        "edges": int(len(ue)),
        "non_manifold_edges": int((cnt > 2).sum()),
        "boundary_edges": int((cnt == 1).sum()),
        "degenerate_faces": int(rep.sum()),
        "components": int(len(comps)),
        "shell_faces": int(((lab == big) & good).sum()),
        "shell_volume": cvol[big],
    }))
