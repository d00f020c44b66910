"""Drives pymeshlab for tests/meshlab: loads the shgrain plugin, runs a list of filters.

usage: python drive_pymeshlab.py <plugin.so> <job.json>
job = {"mesh": path or null, "steps": [{"filter": name, "params": {...}}, ...],
       "script_out": optional path: the filter script pymeshlab records (save_filter_script),
       whose <Param type=...> says how each parameter is declared}
Prints one JSON object: {"filters": [names of the plugin's filters],
  "steps": [{"values": {...}} or {"error": message}, with "layers": [...] for new layers]}.
A layer is described by its vertex and face counts, its volume (divergence theorem in numpy,
independent of shgrain and MeshLab) and a sha256 of its vertex and face arrays.
"""
import hashlib
import json
import sys

import numpy as np
import pymeshlab


def volume(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def plain(v):
    """Output values as JSON: numbers as floats (full precision), arrays as lists."""
    if isinstance(v, (bool, int, float, np.floating, np.integer)):
        return float(v)
    if isinstance(v, np.ndarray):
        return v.astype(float).tolist()
    return str(v)


def layer(m):
    v = np.ascontiguousarray(m.vertex_matrix(), dtype=np.float64)
    f = np.ascontiguousarray(m.face_matrix(), dtype=np.int64)
    h = hashlib.sha256(v.tobytes() + f.tobytes()).hexdigest()
    return {"vn": int(m.vertex_number()), "fn": int(m.face_number()),
            "volume": volume(v, f), "sha256": h,
            "bbox_min": v.min(axis=0).tolist() if len(v) else [],
            "bbox_max": v.max(axis=0).tolist() if len(v) else []}


def main():
    plugin, job = sys.argv[1], json.load(open(sys.argv[2]))
    pymeshlab.load_plugin(plugin)
    ms = pymeshlab.MeshSet()
    if job.get("mesh"):
        ms.load_new_mesh(job["mesh"])
    out = {"filters": sorted(n for n in pymeshlab.filter_list() if n.startswith("shgrain_")),
           "steps": []}
    for step in job["steps"]:
        before = ms.mesh_number()
        current = ms.current_mesh_id() if before else None
        r = {}
        try:
            vals = ms.apply_filter(step["filter"], **step.get("params", {}))
            r["values"] = {k: plain(v) for k, v in (vals or {}).items()}
        except pymeshlab.PyMeshLabException as e:
            r["error"] = str(e)
        ids = [i for i in range(ms.mesh_number() + 8) if ms.mesh_id_exists(i)]
        r["layers"] = [layer(ms.mesh(i)) for i in ids[before:]]
        out["steps"].append(r)
        if current is not None:
            ms.set_current_mesh(current)
    if job.get("script_out"):
        ms.save_filter_script(job["script_out"])
    json.dump(out, sys.stdout)


main()
