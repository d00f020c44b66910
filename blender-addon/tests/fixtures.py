# SPDX-License-Identifier: MIT OR Apache-2.0
"""Test grains: a coefficient table of star-shaped, ellipsoid-like grains.

Each grain has c0 = √(4π)·R (a sphere of radius R, R uniform in [r_min, r_max]) plus random
degree-2 and degree-3 coefficients of at most ``amp``·R each (8 % by default, so that
r(θ, φ) > 0.28 R everywhere: |Y_l^m| ≤ √((2l+1)/4π) < 0.75 for l ≤ 3, 12 terms). A fixture for the tests and scripts
until model sampling is in the C ABI; written in the CSV layout of ``shgrain sample``.
"""

import math

import numpy as np


def grain_table(path, n, seed, lmax=3, r_min=0.5, r_max=1.0, amp=0.08):
    rng = np.random.default_rng(seed)
    d = (lmax + 1) ** 2
    values = np.zeros((n, d))
    radius = rng.uniform(r_min, r_max, n)
    values[:, 0] = math.sqrt(4 * math.pi) * radius
    lo = 4  # first index of degree 2 (i = l² + l + m)
    values[:, lo:] = rng.uniform(-amp, amp, (n, d - lo)) * radius[:, None]
    with open(path, "w") as f:
        f.write("name," + ",".join("c{}".format(i) for i in range(d)) + "\n")
        for k in range(n):
            f.write("grain-{:04d},".format(k) + ",".join(repr(float(v)) for v in values[k]) + "\n")
    return values
