# SPDX-License-Identifier: MIT OR Apache-2.0
"""Reading coefficient tables (``name,c0,…,c{d−1}`` CSV + optional ``<csv>.json`` sidecar),
the format ``shgrain sample -o virtual.csv`` writes.

Interim: the C ABI has no table reader yet, so the add-on reads the CSV itself (text only, no
numerics). When libshgrain offers one (``shg_coeff_table_read``), :func:`read_table` uses it.
"""

import csv
import json
import os

import numpy as np

from . import _native


def read_table(path):
    """``(names, values)`` of the table at ``path``; ``values`` is ``(n, (lmax+1)²)`` float64.

    Raises ``ValueError`` naming the file and line of the first bad entry.
    """
    if not path or not os.path.isfile(path):
        raise ValueError("coefficient table {!r} does not exist".format(path))
    lib = _native.loaded()
    if lib is not None and "shg_coeff_table_read" in _native.SIGNATURES and \
            "shg_coeff_table_read" not in lib.missing:
        return _native.CoeffTable.read(path)
    names, rows = [], []
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if not header or header[0].strip() != "name":
            raise ValueError("{}: line 1 must be the header `name,c0,c1,…`".format(path))
        cols = [i for i, h in enumerate(header) if h.strip().startswith("c") and h.strip()[1:].isdigit()]
        cols.sort(key=lambda i: int(header[i].strip()[1:]))
        if [int(header[i].strip()[1:]) for i in cols] != list(range(len(cols))):
            raise ValueError("{}: the coefficient columns must be c0…c{{d-1}}".format(path))
        d = len(cols)
        lmax = int(round(np.sqrt(d))) - 1
        if d == 0 or (lmax + 1) ** 2 != d:
            raise ValueError("{}: {} coefficient columns is not (lmax+1)²".format(path, d))
        for line, row in enumerate(reader, start=2):
            if not row:
                continue
            try:
                rows.append([float(row[i]) for i in cols])
            except (ValueError, IndexError):
                raise ValueError("{}: line {} is not `name,{} numbers`".format(path, line, d)) from None
            names.append(row[0])
    if not rows:
        raise ValueError("{}: no grain rows".format(path))
    sidecar = path + ".json"
    if os.path.isfile(sidecar):
        with open(sidecar) as f:
            conv = json.load(f).get("conventions", {})
        if "lmax" in conv and int(conv["lmax"]) != lmax:
            raise ValueError("{}: sidecar says lmax {}, the table has lmax {}".format(sidecar, conv["lmax"], lmax))
    return names, np.array(rows, dtype=np.float64)
