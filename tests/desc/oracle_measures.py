"""Oracle for tests/desc: MeshLab (pymeshlab) and scipy measures of one mesh file.

Usage: python oracle_measures.py MESH  ->  one JSON object on stdout with
volume, area, com, inertia (3x3, about the COM, world axes, density 1),
axis_momenta (ascending), pca (rows = axes), hull_meshlab (volume of MeshLab's
generate_convex_hull), hull_scipy (scipy.spatial.ConvexHull(vertices).volume).
"""
import json
import sys

import numpy as np
import pymeshlab
from scipy.spatial import ConvexHull

ms = pymeshlab.MeshSet()
ms.load_new_mesh(sys.argv[1])
m = ms.current_mesh()
v = np.asarray(m.vertex_matrix(), dtype=np.float64)
g = ms.get_geometric_measures()
out = {
    "n_vertices": int(m.vertex_number()),
    "volume": float(g["mesh_volume"]),
    "area": float(g["surface_area"]),
    "com": [float(x) for x in g["center_of_mass"]],
    "inertia": np.asarray(g["inertia_tensor"], dtype=float).tolist(),
    "axis_momenta": [float(x) for x in g["axis_momenta"]],
    "pca": np.asarray(g["pca"], dtype=float).tolist(),
    "hull_scipy": float(ConvexHull(v).volume),
    "first_vertex": v[0].tolist(),
}
ms.generate_convex_hull()
out["hull_meshlab"] = float(ms.get_geometric_measures()["mesh_volume"])
print(json.dumps(out))
