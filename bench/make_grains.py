"""Writes N random star-shaped SH grains (real coefficients, lmax L) as a shgrain coefficient
CSV + sidecar, for the describe and clump benchmarks. c0 = sqrt(4 pi) (mean radius 1); for l >= 1
KIND "rough" (default): c_lm ~ N(0, (0.06 / l)^2), a rough, stone-like perturbation;
KIND "smooth": c_lm ~ N(0, (0.08 c0 / (l + 1)^2)^2), smooth, nearly convex grains (sand). Seeded.

Usage: python3 make_grains.py OUT.csv [N=10000] [L=20] [SEED=1] [KIND=rough|smooth]
"""
import json
import math
import random
import sys

out = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 10000
lmax = int(sys.argv[3]) if len(sys.argv) > 3 else 20
rng = random.Random(int(sys.argv[4]) if len(sys.argv) > 4 else 1)
kind = sys.argv[5] if len(sys.argv) > 5 else "rough"
if kind not in ("rough", "smooth"):
    sys.exit(f"make_grains.py: KIND must be rough or smooth, not {kind!r}")
d = (lmax + 1) ** 2
with open(out, "w") as f:
    f.write("name," + ",".join(f"c{i}" for i in range(d)) + "\n")
    for g in range(n):
        row = [math.sqrt(4 * math.pi)]
        for i in range(1, d):
            l = int(math.isqrt(i))
            sigma = 0.06 / l if kind == "rough" else 0.08 * row[0] / (l + 1) ** 2
            row.append(rng.gauss(0.0, sigma))
        f.write(f"g{g:05d}," + ",".join(repr(x) for x in row) + "\n")
side = {
    "format": "shgrain-coeffs",
    "version": 1,
    "n_grains": n,
    "conventions": {
        "basis": "real-orthonormal",
        "condon_shortley_phase": False,
        "index": "i = l*l + l + m",
        "lmax": lmax,
        "filter": {"kind": "none"},
        "frame": "input",
        "angles": "theta = azimuth from +x in [0, 2pi), phi = polar angle from +z",
    },
}
with open(out + ".json", "w") as f:
    json.dump(side, f, indent=2)
