"""MeshLab (pymeshlab) as an oracle for shgrain's C ABI.

Usage: python meshlab_oracle.py LIBSHGRAIN MESH CURV_TSV|- [MESH CURV_TSV|- ...]

For each mesh file: pymeshlab loads it; shgrain gets the same vertices and faces through
its C ABI (ctypes) and computes its exact measures. One JSON line per mesh goes to stdout:
  {"file", "nv", "nf",
   "ml":  {volume, area, center_of_mass, inertia_tensor, axis_momenta, hull_volume},
   "shg": {volume, area, centroid, inertia},
   "ref": {volume, centroid, inertia}}  (extended precision, see reference())
With a TSV path, per-vertex curvature from MeshLab goes there, one line per vertex:
  x y z H_discrete K_discrete H_quadric K_quadric k1 k2
(compute_scalar_by_discrete_curvature_per_vertex: Mean/Gaussian; and
compute_curvature_principal_directions_per_vertex, method 'Quadric Fitting': mean, Gaussian,
min and max curvature). Runs in the oracle venv (numpy, pymeshlab); imports no bpy.
"""
import ctypes
import json
import sys

import numpy as np
import pymeshlab


class Measures(ctypes.Structure):
    _fields_ = [
        ("area", ctypes.c_double),
        ("volume", ctypes.c_double),
        ("centroid", ctypes.c_double * 3),
        ("inertia", ctypes.c_double * 9),
        ("second_moment", ctypes.c_double * 9),
    ]


def load_lib(path):
    lib = ctypes.CDLL(path)
    lib.shg_mesh_new.argtypes = [
        ctypes.POINTER(ctypes.c_double), ctypes.c_size_t,
        ctypes.POINTER(ctypes.c_uint32), ctypes.c_size_t,
        ctypes.POINTER(ctypes.c_void_p),
    ]
    lib.shg_mesh_new.restype = ctypes.c_uint32
    lib.shg_mesh_measures.argtypes = [ctypes.c_void_p, ctypes.POINTER(Measures)]
    lib.shg_mesh_measures.restype = ctypes.c_uint32
    lib.shg_mesh_free.argtypes = [ctypes.c_void_p]
    lib.shg_mesh_free.restype = None
    lib.shg_last_error.argtypes = [ctypes.c_char_p, ctypes.c_size_t]
    lib.shg_last_error.restype = ctypes.c_size_t
    return lib


def check(lib, status):
    if status != 0:
        buf = ctypes.create_string_buffer(1024)
        lib.shg_last_error(buf, len(buf))
        raise RuntimeError(f"shgrain status {status}: {buf.value.decode()}")


def shg_measures(lib, v, f):
    p = np.ascontiguousarray(v, dtype=np.float64).ravel()
    t = np.ascontiguousarray(f, dtype=np.uint32).ravel()
    h = ctypes.c_void_p()
    check(lib, lib.shg_mesh_new(
        p.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), len(p) // 3,
        t.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)), len(t) // 3, ctypes.byref(h)))
    m = Measures()
    try:
        check(lib, lib.shg_mesh_measures(h, ctypes.byref(m)))
    finally:
        lib.shg_mesh_free(h)
    return {
        "volume": m.volume, "area": m.area, "centroid": list(m.centroid),
        "inertia": [list(m.inertia[3 * i:3 * i + 3]) for i in range(3)],
    }


def reference(v, f):
    """Volume, centroid and inertia in extended precision (numpy longdouble), exact formulas
    of the divergence theorem over signed tetrahedra from the first vertex: a third,
    independent computation for when MeshLab and shgrain differ."""
    V = np.asarray(v, dtype=np.longdouble)
    o = V[0]
    a, b, c = V[f[:, 0]] - o, V[f[:, 1]] - o, V[f[:, 2]] - o
    d = np.einsum("ij,ij->i", a, np.cross(b, c))
    vol = d.sum() / 6
    s = a + b + c
    cen = (d[:, None] * s).sum(0) / 24 / vol
    m2 = sum(np.einsum("i,ij,ik->jk", d, x, x) for x in (a, b, c, s)) / 120 - vol * np.outer(cen, cen)
    inertia = np.trace(m2) * np.eye(3) - m2
    return {"volume": float(vol), "centroid": as_list(cen + o), "inertia": as_list(inertia)}


def as_list(x):
    return np.asarray(x, dtype=np.float64).tolist()


def oracle(lib, path, tsv):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    mesh = ms.current_mesh()
    v, f = mesh.vertex_matrix(), mesh.face_matrix()
    g = ms.get_geometric_measures()
    ml = {
        "volume": float(g["mesh_volume"]), "area": float(g["surface_area"]),
        "center_of_mass": as_list(g["center_of_mass"]), "inertia_tensor": as_list(g["inertia_tensor"]),
        "axis_momenta": as_list(g["axis_momenta"]),
    }
    if tsv != "-":
        cols = [v[:, 0], v[:, 1], v[:, 2]]
        for kind in ("Mean Curvature", "Gaussian Curvature"):
            ms.compute_scalar_by_discrete_curvature_per_vertex(curvaturetype=kind)
            cols.append(ms.current_mesh().vertex_scalar_array().copy())
        for kind in ("Mean Curvature", "Gaussian Curvature", "Min Curvature", "Max Curvature"):
            ms.compute_curvature_principal_directions_per_vertex(method="Quadric Fitting", curvcolormethod=kind)
            cols.append(ms.current_mesh().vertex_scalar_array().copy())
        np.savetxt(tsv, np.column_stack(cols), fmt="%.17g")
    ms.generate_convex_hull()
    ml["hull_volume"] = float(ms.get_geometric_measures()["mesh_volume"])
    out = {"file": path, "nv": int(v.shape[0]), "nf": int(f.shape[0]), "ml": ml, "shg": shg_measures(lib, v, f),
           "ref": reference(v, f)}
    print(json.dumps(out), flush=True)


def main(argv):
    if len(argv) < 4 or len(argv) % 2 != 0:
        print(__doc__, file=sys.stderr)
        return 2
    lib = load_lib(argv[1])
    for k in range(2, len(argv), 2):
        oracle(lib, argv[k], argv[k + 1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
