# SPDX-License-Identifier: MIT OR Apache-2.0
"""Generate Assembly's steps: draw valid grains, size the box, place and build them, settle
them with Blender's rigid-body world at the grains' own scale, and check the result with the
library.

Scale: everything Bullet does by default is tuned for bodies of about a Blender unit (a
collision margin of 0.04, embedded into convex hulls by shrinking them). Here the margin is
``settle_margin`` × the grains' mean bounding radius, added outside each convex hull (so the
hull, which contains the grain, only grows and settled grains rest a margin apart), and the
substeps per frame are chosen so that no grain moves more than a fifth of the smallest
bounding radius in one substep at the speed of a fall through the box.
"""

import math

import bpy
import numpy as np

from . import _native, meshdata, placement
from .progress import Progress

PREFIX = "shgrain_"

#: Fraction of the box the grains' bounding balls fill once the box is raised to fit (random
#: sequential addition of polydisperse balls jams near 0.4; 0.2 places quickly).
GROW_FILL = 0.2
#: Largest fill of the user's box that placement is tried in; above it a fixed box is refused
#: (and a growing one raised) before any object is made.
MAX_FILL = 0.4
#: The floor check's tolerance: a fraction of the mean equivalent-sphere diameter.
FLOOR_TOLERANCE = 0.01


class InvalidDraws(ValueError):
    """Too many draws were invalid to build the assembly."""


def valid_shapes(draw, n, resolution, limit=None):
    """The first ``n`` draws that the library can reconstruct, each as
    ``(coefficients, positions, triangles)``, and the number of invalid draws skipped.

    ``draw(k)`` returns the coefficient rows of draws ``0..k`` (a prefix-stable stream: asking
    for more returns the same first rows). A draw whose surface the library refuses (r ≤ 0
    somewhere, non-finite values) is skipped and replaced by the next one; more than
    ``limit`` (default ``n + 100``) invalid draws is an :class:`InvalidDraws` error.
    """
    limit = n + 100 if limit is None else limit
    shapes, skipped, reasons, taken = [], 0, [], 0
    want = n
    rows = draw(want)
    while len(shapes) < n:
        if taken == len(rows):
            want = min(want + max(8, n - len(shapes)) * 2, n + limit)
            if want <= taken:
                break
            rows = draw(want)
        c = np.asarray(rows[taken], dtype=np.float64)
        taken += 1
        try:
            if not np.all(np.isfinite(c)):
                raise ValueError("non-finite coefficients")
            p, t = _native.reconstruct(c, resolution)
            shapes.append((c, p, t))
        except (_native.ShgrainError, ValueError) as e:
            skipped += 1
            if len(reasons) < 3:
                reasons.append(str(e))
            if skipped > limit:
                break
    if len(shapes) < n:
        raise InvalidDraws("only {} of {} grains are valid after {} draws ({} invalid, e.g. {})".format(
            len(shapes), n, taken, skipped, "; ".join(reasons)))
    return shapes, skipped, reasons


def fit_box(box, radii, mode, force_grow=False):
    """The box to place balls of ``radii`` in and whether it was raised: ``box`` itself while
    the balls fill at most :data:`MAX_FILL` of it (and it is at least one grain high) unless
    ``force_grow`` (placement in it failed); else, for ``mode`` GROW, the box raised so that
    they fill :data:`GROW_FILL` (footprint kept); for FIXED a ``ValueError`` naming the volume
    needed. A footprint narrower than the largest grain is a ``ValueError`` in both modes.
    Called before any object is made."""
    box = np.array(box, dtype=np.float64)
    balls = float(np.sum(4.0 / 3.0 * math.pi * np.asarray(radii) ** 3))
    d_max = 2.0 * float(np.max(radii))
    if np.any(box[:2] < d_max):
        raise ValueError("the box footprint {:.4g} × {:.4g} is narrower than the largest grain (bounding "
                         "diameter {:.4g}): use a larger box".format(box[0], box[1], d_max))
    volume = float(np.prod(box))
    fits = box[2] >= d_max and balls <= MAX_FILL * volume
    if fits and not force_grow:
        return box, False
    if mode == "GROW":
        grown = box.copy()
        grown[2] = max(box[2], d_max, balls / (GROW_FILL * box[0] * box[1]))
        return grown, True
    raise ValueError("the grains' bounding balls ({:.4g} of volume) need a box of at least {:.4g} (fill {:.0%}); "
                     "the box {:.4g} × {:.4g} × {:.4g} holds {:.4g}: use a larger box or Box fit = Raise to "
                     "fit".format(balls, balls / MAX_FILL, MAX_FILL, box[0], box[1], box[2], volume))


def settle_parameters(radii, box, fps, gravity):
    """``(margin per unit fraction, substeps)`` for grains of bounding ``radii`` falling through
    ``box``: substeps so that a grain at the speed of a fall through the box height moves at
    most a fifth of the smallest radius per substep (at least 20, at most 200)."""
    r = np.asarray(radii, dtype=np.float64)
    v = math.sqrt(2.0 * abs(gravity) * float(box[2]))
    sub = int(math.ceil(v / (fps * 0.2 * float(r.min())))) if v > 0 else 20
    return float(r.mean()), int(min(200, max(20, sub)))


def _remove_rigid_bodies(context, objects):
    """Take ``objects`` out of the rigid-body world; leaves no rigid-body data on them."""
    scene = context.scene
    world = scene.rigidbody_world
    for obj in objects:
        if world is not None and world.collection is not None and obj.name in world.collection.objects:
            world.collection.objects.unlink(obj)
    left = [o for o in objects if o.rigid_body is not None]
    for obj in left:
        with _override(context, obj):
            bpy.ops.rigidbody.object_remove()


class _override:
    """An operator context with ``obj`` active and selected (Blender 3.4 and 4.x)."""

    def __init__(self, context, obj):
        self.context, self.obj, self.cm = context, obj, None

    def __enter__(self):
        self.cm = self.context.temp_override(object=self.obj, active_object=self.obj,
                                             selected_objects=[self.obj])
        return self.cm.__enter__()

    def __exit__(self, *exc):
        return self.cm.__exit__(*exc)


def settle(context, objects, box, frames, margin_fraction=0.02, keep_rigid_body=False):
    """Drop ``objects`` under the scene's gravity into the open box ``[0, Lx] × [0, Ly]`` (floor
    z = 0) with Blender's rigid-body world, then keep their final transforms. Margins and
    substeps are scaled to the grains (module doc). Unless ``keep_rigid_body``, the grains are
    left as plain meshes and the walls, and a world this call added, are removed. Returns the
    settings used."""
    scene = context.scene
    added_world = scene.rigidbody_world is None
    if added_world:
        bpy.ops.rigidbody.world_add()
    world = scene.rigidbody_world
    added_collection = world.collection is None
    if added_collection:
        world.collection = bpy.data.collections.new("RigidBodyWorld")
    radii = np.array([float(o.get(PREFIX + "bounding_radius", max(o.dimensions) / 2)) for o in objects])
    fps = scene.render.fps / scene.render.fps_base
    r_mean, substeps = settle_parameters(radii, box, fps, scene.gravity[2])
    margin = margin_fraction * r_mean
    world.point_cache.frame_start = scene.frame_start
    world.point_cache.frame_end = scene.frame_start + frames
    world.substeps_per_frame = max(world.substeps_per_frame, substeps)
    world.solver_iterations = max(world.solver_iterations, 30)
    walls = []
    bx, by, bz = box
    t = 0.25 * max(box)
    specs = [((bx / 2, by / 2, -t / 2), (bx + 2 * t, by + 2 * t, t))]
    for cx in (-t / 2, bx + t / 2):
        specs.append(((cx, by / 2, bz / 2), (t, by + 2 * t, bz)))
    for cy in (-t / 2, by + t / 2):
        specs.append(((bx / 2, cy, bz / 2), (bx, t, bz)))
    for k, (c, s) in enumerate(specs):
        mesh = bpy.data.meshes.new("shgrain wall {}".format(k))
        # Centred on the object's origin: the BOX collision shape is the bounding box about it.
        v = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)]) * s
        f = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        mesh.from_pydata(v.tolist(), [], f)
        wall = bpy.data.objects.new("shgrain wall {}".format(k), mesh)
        wall.location = c
        scene.collection.objects.link(wall)
        walls.append(wall)
    for obj in walls + list(objects):
        world.collection.objects.link(obj)
    for obj in walls:
        rb = obj.rigid_body
        rb.type = "PASSIVE"
        rb.collision_shape = "BOX"
        rb.use_margin = True  # a box's margin lies inside it: its faces stay where they are
        rb.collision_margin = min(margin, 0.25 * t)
    for obj, r in zip(objects, radii):
        rb = obj.rigid_body
        rb.collision_shape = "CONVEX_HULL"
        # use_margin: the hull is not shrunk by Blender's embedded 0.04; the margin is ours.
        rb.use_margin = True
        rb.collision_margin = margin
        rb.friction = 0.6
        rb.mass = float((r / r_mean) ** 3)
    with Progress(context, "Settle", frames) as p:
        for k, f in enumerate(range(scene.frame_start, scene.frame_start + frames + 1)):
            scene.frame_set(f)
            p.update(k)
    final = [o.matrix_world.copy() for o in objects]
    for wall in walls:
        world.collection.objects.unlink(wall)
    if not keep_rigid_body:
        _remove_rigid_bodies(context, objects)
    for obj, m in zip(objects, final):
        obj.matrix_world = m
    for wall in walls:
        mesh = wall.data
        bpy.data.objects.remove(wall)
        bpy.data.meshes.remove(mesh)
    if not keep_rigid_body:
        coll = world.collection
        if added_world:
            world.collection = None
            bpy.ops.rigidbody.world_remove()
        if added_collection and coll is not None and len(coll.objects) == 0 and coll.users == 0:
            bpy.data.collections.remove(coll)
    scene.frame_set(scene.frame_start)
    for obj, m in zip(objects, final):
        obj.matrix_world = m
    return {"margin": margin, "substeps": substeps, "frames": frames}


def check(context, objects, box):
    """The library's overlap test on the grains' world meshes and the floor check: returns
    ``{"overlaps", "first_pair", "lowest", "tolerance", "mean_size", "outside"}`` where
    ``lowest`` is the lowest vertex height, ``tolerance`` = :data:`FLOOR_TOLERANCE` × the mean
    equivalent-sphere diameter ``mean_size``, and ``outside`` counts grains whose centre left the
    box footprint."""
    dg = context.evaluated_depsgraph_get()
    arrays = [meshdata.object_arrays(o, dg) for o in objects]
    count, first = _native.count_overlaps(arrays)
    volumes = np.array([_native.mesh_measures(p, t)["volume"] for p, t in arrays])
    d = np.cbrt(6.0 * np.abs(volumes) / math.pi)
    lowest = float(min(p[:, 2].min() for p, _ in arrays))
    centres = np.array([o.matrix_world.translation[:] for o in objects])
    outside = int(np.sum(np.any((centres[:, :2] < 0) | (centres[:, :2] > np.asarray(box)[:2]), axis=1)))
    return {
        "outside": outside,
        "overlaps": int(count),
        "first_pair": [objects[first[0]].name, objects[first[1]].name] if first else None,
        "lowest": lowest,
        "mean_size": float(d.mean()),
        "tolerance": FLOOR_TOLERANCE * float(d.mean()),
    }


def check_passes(result):
    return result["overlaps"] == 0 and result["lowest"] >= -result["tolerance"] and result["outside"] == 0


def placement_matrices(rng, radii, box):
    """Random orientations and disjoint bounding-ball centres in ``box``: ``(n, 4, 4)``."""
    n = len(radii)
    rot = placement.random_rotations(rng, n)
    centres = placement.place_spheres(rng, radii, np.asarray(box))
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = rot
    m[:, :3, 3] = centres
    m[:, 3, 3] = 1.0
    return m
