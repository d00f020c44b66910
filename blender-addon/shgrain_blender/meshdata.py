# SPDX-License-Identifier: MIT OR Apache-2.0
"""Bulk mesh data between Blender and flat numpy buffers.

One layout everywhere (the C ABI's): positions ``float64[nv, 3]`` and triangles
``uint32[nf, 3]``, counter-clockwise seen from outside. Everything goes through
``foreach_get`` / ``foreach_set``: no per-vertex Python loops.
"""

import bpy
import numpy as np
from mathutils import Matrix


def object_arrays(obj, depsgraph, world=True):
    """Triangulated positions and triangles of a mesh object, with modifiers applied.

    Positions are Blender's float32 coordinates widened exactly to float64; with ``world`` they
    are mapped by the object's world matrix (so the object's scale is the grain's size), else
    they stay in the object's local coordinates.
    """
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        mesh.calc_loop_triangles()
        nv = len(mesh.vertices)
        nt = len(mesh.loop_triangles)
        co = np.empty(3 * nv, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
        tri = np.empty(3 * nt, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", tri)
    finally:
        evaluated.to_mesh_clear()
    pos = co.astype(np.float64).reshape(nv, 3)
    if world:
        m = np.array(obj.matrix_world, dtype=np.float64)
        if not np.array_equal(m, np.eye(4)):
            pos = pos @ m[:3, :3].T + m[:3, 3]
    return np.ascontiguousarray(pos), np.ascontiguousarray(tri.astype(np.uint32).reshape(nt, 3))


def new_mesh(name, positions, triangles):
    """A new mesh datablock from ``positions`` (nv×3) and ``triangles`` (nf×3)."""
    positions = np.asarray(positions, dtype=np.float32).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int32).reshape(-1, 3)
    nv, nf = len(positions), len(triangles)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(nv)
    mesh.vertices.foreach_set("co", positions.ravel())
    mesh.loops.add(3 * nf)
    mesh.loops.foreach_set("vertex_index", triangles.ravel())
    mesh.polygons.add(nf)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * nf, 3, dtype=np.int32))
    if bpy.app.version < (4, 0, 0):
        # Blender 4.0 derives loop_total from loop_start; 3.x needs it set.
        mesh.polygons.foreach_set("loop_total", np.full(nf, 3, dtype=np.int32))
    mesh.update(calc_edges=True)
    return mesh


def set_world_matrices(objects, matrices):
    """Set the world matrices of ``objects`` from an (n, 4, 4) float array."""
    for obj, m in zip(objects, matrices):
        obj.matrix_world = Matrix(m.tolist())
