"""Prints the tables as the Blender add-on's ctypes layer (blender-addon/shgrain_blender/_native.py)
gives them to the add-on, in the format of tests/cpp/list_tables.cpp: `descriptor NAME UNIT`,
`dem CODE NAME`, `default KEY VALUE` (tab-separated). Also prints `fit NAME VALUE` for the
columns of one SH fit of an octahedron, so that the keys the add-on stores can be checked.
Usage: python list_tables.py LIBSHGRAIN (needs numpy; no Blender)."""
import importlib.util
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "..", "..", "blender-addon", "shgrain_blender", "_native.py")
spec = importlib.util.spec_from_file_location("_native", path)
native = importlib.util.module_from_spec(spec)
spec.loader.exec_module(native)
native.load(sys.argv[1])

for name, unit in zip(native.descriptor_columns(), native.descriptor_units()):
    print("descriptor\t{}\t{}".format(name, unit))
for name, code in native.dem_formats().items():
    print("dem\t{}\t{}".format(code, name))
print("default\tdescribe_oversampling\t{!r}".format(native.describe_oversampling_default()))
print("default\tfit_lmax\t{}".format(native.fit_lmax_default()))
print("default\tfit_lmax_max\t{}".format(native.lmax_max()))
pos = [1, 0, 0, -1, 0, 0, 0, 1.2, 0, 0, -1.2, 0, 0, 0, 1.5, 0, 0, -1.5]
tri = [0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5]
fit = native.fit_mesh(native.np.array(pos, dtype=float), native.np.array(tri, dtype=native.np.uint32), 4)
for k, v in fit.descriptors.items():
    print("fit\t{}\t{!r}".format(k, v))
