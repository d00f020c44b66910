# SPDX-License-Identifier: MIT OR Apache-2.0
"""The scene's length unit, recorded in every file the add-on writes.

Blender stores lengths in Blender units (BU); ``scene.unit_settings.scale_length`` is the
number of metres one BU stands for (``system`` METRIC or IMPERIAL; for NONE the add-on takes
the same factor). Descriptors, coefficients and models keep Blender units and carry this
record; the DEM files are in SI (the library's DEM writers assume metres), so Export for DEM
multiplies every length by ``metres_per_unit``.
"""

import json
import os

import numpy as np


def metres_per_unit(scene):
    """Metres per Blender unit: the scene's ``scale_length``, which Blender keeps in float32,
    as the shortest decimal that float32 rounds to it (0.001, not 0.0010000000474974513)."""
    return float(repr(np.float32(scene.unit_settings.scale_length)))


def record(scene):
    """The scene's unit settings as a JSON-ready dict."""
    u = scene.unit_settings
    m = metres_per_unit(scene)
    return {"system": u.system, "scale_length": m, "length_unit": u.length_unit, "metres_per_unit": m}


#: The key of the record in the model files the add-on writes.
MODEL_KEY = "blender_length_unit"


def stamp_model_json(text, rec):
    """``text`` (the library's model JSON) with the unit record as its first member; the rest
    is left byte for byte (the library ignores members it does not know)."""
    if not text.startswith("{\n"):
        raise ValueError("unexpected model JSON layout")
    return "{\n  " + json.dumps(MODEL_KEY) + ": " + json.dumps(rec, sort_keys=True) + ",\n" + text[2:]


def model_metres_per_unit(path):
    """The ``metres_per_unit`` a model file records (``None`` for files without a record,
    e.g. `shgrain model fit`'s)."""
    try:
        with open(path, encoding="utf-8") as f:
            rec = json.load(f).get(MODEL_KEY)
        return float(rec["metres_per_unit"]) if rec else None
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def write_folder_record(folder, rec, what):
    """``shgrain-units.json`` in ``folder``: the unit record and what it applies to."""
    doc = dict(rec)
    doc["applies_to"] = what
    path = os.path.join(folder, "shgrain-units.json")
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)
    return path
