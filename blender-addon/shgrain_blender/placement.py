# SPDX-License-Identifier: MIT OR Apache-2.0
"""Random orientations and random sequential placement of grains in a box.

Pure numpy (no bpy) so that it is testable outside Blender. Each grain is represented by its
bounding sphere about its own origin (the largest vertex distance of its mesh): a triangle
mesh whose vertices lie within radius r of a point lies entirely within that ball, so
non-overlapping balls mean non-overlapping grains. The library checks the placed meshes
independently afterwards.
"""

import numpy as np


def random_rotations(rng, n):
    """``n`` rotation matrices drawn uniformly on SO(3) (normalised Gaussian quaternions)."""
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    w, x, y, z = q.T
    r = np.empty((n, 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - z * w)
    r[:, 0, 2] = 2 * (x * z + y * w)
    r[:, 1, 0] = 2 * (x * y + z * w)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - x * w)
    r[:, 2, 0] = 2 * (x * z - y * w)
    r[:, 2, 1] = 2 * (y * z + x * w)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def quaternions(rotations):
    """Unit quaternions ``(w, x, y, z)`` of ``(n, 3, 3)`` rotation matrices (the inverse of the
    map in :func:`random_rotations`), each with ``w ≥ 0``; from the largest of the four
    diagonal combinations (Shepperd), so every branch is well conditioned."""
    r = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    q = np.empty((len(r), 4))
    for k, m in enumerate(r):
        t = np.array([m[0, 0] + m[1, 1] + m[2, 2], m[0, 0], m[1, 1], m[2, 2]])
        i = int(np.argmax([t[0], 2 * t[1] - t[0], 2 * t[2] - t[0], 2 * t[3] - t[0]]))
        if i == 0:
            s = 2 * np.sqrt(1 + t[0])
            v = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
        elif i == 1:
            s = 2 * np.sqrt(1 + m[0, 0] - m[1, 1] - m[2, 2])
            v = [(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
        elif i == 2:
            s = 2 * np.sqrt(1 - m[0, 0] + m[1, 1] - m[2, 2])
            v = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s]
        else:
            s = 2 * np.sqrt(1 - m[0, 0] - m[1, 1] + m[2, 2])
            v = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4]
        v = np.array(v)
        q[k] = (v if v[0] >= 0 else -v) / np.linalg.norm(v)
    return q


class PlacementError(ValueError):
    """The grains do not fit in the box with the given number of attempts."""


def place_spheres(rng, radii, box, max_attempts=20000):
    """Centres for balls of ``radii`` inside the box ``[0, box[0]] × [0, box[1]] × [0, box[2]]``,
    pairwise disjoint, by random sequential addition (largest first).

    Returns an ``(n, 3)`` array in the order of ``radii``. Raises :class:`PlacementError` naming
    how many balls were placed when one of them finds no free spot in ``max_attempts`` tries.
    A uniform cell grid (cell = largest diameter) keeps each trial O(1) on average.
    """
    radii = np.asarray(radii, dtype=np.float64)
    box = np.asarray(box, dtype=np.float64)
    n = len(radii)
    if n == 0:
        return np.zeros((0, 3))
    if np.any(radii <= 0) or not np.all(np.isfinite(radii)):
        raise PlacementError("grain radii must be positive and finite")
    if np.any(2 * radii.max() > box):
        raise PlacementError(
            "the largest grain (bounding diameter {:.4g}) does not fit in the box {}".format(
                2 * radii.max(), tuple(box)))
    cell = 2 * radii.max()
    dims = np.maximum(1, np.floor(box / cell).astype(int))
    grid = {}
    centres = np.zeros((n, 3))
    order = np.argsort(-radii, kind="stable")
    placed = 0
    for i in order:
        r = radii[i]
        lo, hi = np.full(3, r), box - r
        ok = False
        # Draw trial points in batches to keep the Python overhead small.
        tries = 0
        while tries < max_attempts and not ok:
            batch = lo + rng.random((64, 3)) * (hi - lo)
            tries += 64
            for p in batch:
                c = np.minimum((p / cell).astype(int), dims - 1)
                near = []
                for dx in (-1, 0, 1):
                    for dy in (-1, 0, 1):
                        for dz in (-1, 0, 1):
                            near.extend(grid.get((c[0] + dx, c[1] + dy, c[2] + dz), ()))
                if near:
                    d = np.linalg.norm(centres[near] - p, axis=1)
                    if np.any(d < radii[near] + r):
                        continue
                centres[i] = p
                grid.setdefault((int(c[0]), int(c[1]), int(c[2])), []).append(i)
                ok = True
                break
        if not ok:
            raise PlacementError(
                "placed {} of {} grains: no free spot for grain {} (bounding radius {:.4g}) "
                "after {} attempts; use a larger box or fewer grains".format(
                    placed, n, int(i), r, tries))
        placed += 1
    return centres
