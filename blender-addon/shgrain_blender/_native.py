# SPDX-License-Identifier: MIT OR Apache-2.0
"""The only module that talks to libshgrain.so.

It finds and loads the library, declares the ctypes signature of every C function the add-on
uses, checks the ABI number when the add-on is enabled, and wraps each call so that a
non-zero status becomes a :class:`ShgrainError` carrying the library's last-error message.
Arrays cross as flat numpy buffers: positions ``float64[3·nv]``, triangles ``uint32[3·nf]``.
"""

import ctypes
import os
from ctypes import POINTER, c_char_p, c_double, c_int32, c_size_t, c_uint32, c_uint64, c_void_p

import numpy as np

#: The ABI number this add-on was written against (``SHG_ABI_VERSION`` in shgrain.h).
ABI_VERSION = 1

_LIBNAME = "libshgrain.so"


class ShgrainError(Exception):
    """A libshgrain call failed: ``status`` is the library's status number."""

    def __init__(self, function, status, message):
        self.function = function
        self.status = status
        super().__init__("{}: {} (status {})".format(function, message or "failed", status))


class MissingFunction(ShgrainError):
    """The loaded library does not offer a C function the operation needs."""


class _Lib:
    """The loaded library: ctypes handle, path, version string and ABI number."""

    def __init__(self, cdll, path):
        self.cdll = cdll
        self.path = path
        self.version = ""
        self.abi = -1


_lib = None


def candidate_paths(hint=""):
    """Where the library is looked for, in order: ``hint`` (the preferences), ``$SHGRAIN_LIB``,
    then ``lib/libshgrain.so`` inside this package (the extension ships it there)."""
    here = os.path.dirname(os.path.abspath(__file__))
    paths = []
    for p in (hint, os.environ.get("SHGRAIN_LIB", "")):
        if p:
            paths.append(p)
    paths.append(os.path.join(here, "lib", _LIBNAME))
    return paths


def loaded():
    """The loaded library, or ``None``."""
    return _lib


class Measures(ctypes.Structure):
    """``shg_measures``: exact measures of a closed mesh (density 1)."""

    _fields_ = [
        ("area", c_double),
        ("volume", c_double),
        ("centroid", c_double * 3),
        ("inertia", c_double * 9),
        ("second_moment", c_double * 9),
    ]


class Frame(ctypes.Structure):
    """``shg_frame``: a grain's principal frame and mass summary."""

    _fields_ = [
        ("centroid", c_double * 3),
        ("rotation", c_double * 9),
        ("moments", c_double * 3),
        ("volume", c_double),
        ("semi_axes", c_double * 3),
        ("third_moments", c_double * 3),
    ]


class Descriptors(ctypes.Structure):
    """``shg_descriptors``: the shape descriptors of ``shgrain describe`` (one representation)."""

    _fields_ = [
        ("repr", c_uint32),
        ("volume", c_double),
        ("area", c_double),
        ("centroid", c_double * 3),
        ("inertia", c_double * 9),
        ("moments", c_double * 3),
        ("axes", c_double * 9),
        ("semi_axes", c_double * 3),
        ("ei", c_double),
        ("fi", c_double),
        ("sphericity", c_double),
        ("hull_volume", c_double),
        ("convexity", c_double),
        ("inscribed_center", c_double * 3),
        ("inscribed_radius", c_double),
        ("roundness", c_double),
        ("mean_h", c_double),
        ("mean_k", c_double),
        ("gauss_bonnet", c_double),
        ("corner_fraction", c_double),
    ]


class ClumpQuality(ctypes.Structure):
    """``shg_clump_quality``: the ``quality.csv`` columns of a clump."""

    _fields_ = [
        ("n_spheres", c_size_t),
        ("r_min", c_double),
        ("r_max", c_double),
        ("volume", c_double),
        ("volume_error", c_double),
        ("com_offset", c_double),
        ("inertia_error", c_double),
        ("surface_mean", c_double),
        ("surface_max", c_double),
        ("volume_error_bound", c_double),
    ]


_D = POINTER(c_double)
_U32 = POINTER(c_uint32)
_H = c_void_p  # every opaque handle (shg_mesh*, shg_coeffs*, shg_string*, ...)
_OUT = POINTER(c_void_p)
_S = c_uint32  # shg_status

#: Every C function the add-on calls: name -> (restype, argtypes, required).
#: Functions marked optional are newer parts of the ABI; the add-on reports their absence when
#: an operator needs them instead of refusing to load.
SIGNATURES = {
    "shg_version": (c_char_p, [], True),
    "shg_abi_version": (c_uint32, [], True),
    "shg_fit_lmax_max": (c_size_t, [], False),
    "shg_fit_lmax_default": (c_size_t, [], False),
    "shg_describe_oversampling_default": (c_double, [], False),
    "shg_descriptor_count": (c_size_t, [], False),
    "shg_descriptor_name": (c_char_p, [c_size_t], False),
    "shg_descriptor_unit": (c_char_p, [c_size_t], False),
    "shg_descriptors_values": (_S, [POINTER(Descriptors), _D, c_size_t], False),
    "shg_descriptors_to_world": (_S, [POINTER(Descriptors), POINTER(Frame)], False),
    "shg_dem_format_count": (c_size_t, [], False),
    "shg_dem_format_name": (c_char_p, [c_uint32], False),
    "shg_status_name": (c_char_p, [_S], True),
    "shg_last_error": (c_size_t, [c_char_p, c_size_t], True),
    "shg_debug_panic": (_S, [], False),
    "shg_string_len": (c_size_t, [_H], True),
    "shg_string_copy_into": (_S, [_H, c_char_p, c_size_t], True),
    "shg_string_free": (None, [_H], True),
    "shg_coeffs_new": (_S, [_D, c_size_t, c_uint32, _OUT], True),
    "shg_coeffs_clone": (_S, [_H, _OUT], True),
    "shg_coeffs_free": (None, [_H], True),
    "shg_coeffs_len": (c_size_t, [_H], True),
    "shg_coeffs_lmax": (c_size_t, [_H], True),
    "shg_coeffs_frame": (c_uint32, [_H], True),
    "shg_coeffs_copy_into": (_S, [_H, _D, c_size_t], True),
    "shg_coeffs_conventions_json": (_S, [_H, _OUT], True),
    "shg_coeffs_lanczos": (_S, [_H, c_size_t, _OUT], True),
    "shg_coeffs_energy_spectrum": (_S, [_H, _D, c_size_t], True),
    "shg_coeffs_eval": (_S, [_H, _D, _D, c_size_t, _D], True),
    "shg_mesh_new": (_S, [_D, c_size_t, _U32, c_size_t, _OUT], True),
    "shg_mesh_new_geodesic_sphere": (_S, [c_size_t, _OUT], True),
    "shg_mesh_clone": (_S, [_H, _OUT], True),
    "shg_mesh_free": (None, [_H], True),
    "shg_mesh_vertex_count": (c_size_t, [_H], True),
    "shg_mesh_face_count": (c_size_t, [_H], True),
    "shg_mesh_copy_positions": (_S, [_H, _D, c_size_t], True),
    "shg_mesh_copy_triangles": (_S, [_H, _U32, c_size_t], True),
    "shg_mesh_measures": (_S, [_H, POINTER(Measures)], True),
    "shg_mesh_transform": (_S, [_H, _D, _D], True),
    "shg_coeffs_reconstruct": (_S, [_H, c_size_t, _OUT], False),
    "shg_coeffs_read_anm": (_S, [c_char_p, _OUT], False),
    "shg_mesh_principal_frame": (_S, [_H, POINTER(Frame)], False),
    "shg_mesh_outer_shell": (_S, [_H, c_void_p, _OUT], False),
    "shg_fit_options_new": (_S, [_OUT], False),
    "shg_fit_options_free": (None, [_H], False),
    "shg_fit_options_set_lmax": (_S, [_H, c_size_t], False),
    "shg_fit_options_set_lanczos": (_S, [_H, c_size_t], False),
    "shg_fit_mesh": (_S, [_H, _H, _OUT], False),
    "shg_fit_free": (None, [_H], False),
    "shg_fit_coeffs": (_S, [_H, _OUT], False),
    "shg_fit_frame": (_S, [_H, POINTER(Frame)], False),
    "shg_fit_multi_fraction": (c_double, [_H], False),
    "shg_fit_miss_fraction": (c_double, [_H], False),
    "shg_mesh_count_overlaps": (_S, [POINTER(c_void_p), c_size_t, POINTER(c_size_t), POINTER(c_size_t)], False),
    "shg_mesh_descriptors": (_S, [_H, POINTER(Descriptors)], False),
    "shg_coeffs_descriptors": (_S, [_H, c_double, POINTER(Descriptors)], False),
    "shg_population_new": (_S, [_OUT], False),
    "shg_population_free": (None, [_H], False),
    "shg_population_push": (_S, [_H, c_char_p, _H], False),
    "shg_population_read": (_S, [c_char_p, _OUT], False),
    "shg_population_write": (_S, [_H, c_char_p], False),
    "shg_population_len": (c_size_t, [_H], False),
    "shg_population_get": (_S, [_H, c_size_t, _OUT], False),
    "shg_population_name": (_S, [_H, c_size_t, _OUT], False),
    "shg_model_options_new": (_S, [_OUT], False),
    "shg_model_options_free": (None, [_H], False),
    "shg_model_options_set_kind": (_S, [_H, c_uint32], False),
    "shg_model_options_set_variance": (_S, [_H, c_double], False),
    "shg_model_options_set_components": (_S, [_H, c_size_t], False),
    "shg_model_options_set_clusters": (_S, [_H, c_size_t], False),
    "shg_model_options_set_clusters_auto": (_S, [_H], False),
    "shg_model_options_set_size_joint": (_S, [_H, c_int32], False),
    "shg_model_options_set_folds": (_S, [_H, c_size_t], False),
    "shg_model_options_set_seed": (_S, [_H, c_uint64], False),
    "shg_model_fit": (_S, [_H, _H, _OUT], False),
    "shg_model_free": (None, [_H], False),
    "shg_model_read": (_S, [c_char_p, _OUT], False),
    "shg_model_write": (_S, [_H, c_char_p], False),
    "shg_model_lmax": (c_size_t, [_H], False),
    "shg_model_component_count": (c_size_t, [_H], False),
    "shg_model_sample": (_S, [_H, c_size_t, c_uint64, _OUT], False),
    "shg_clump_options_new": (_S, [_OUT], False),
    "shg_clump_options_free": (None, [_H], False),
    "shg_clump_options_set_spheres": (_S, [_H, c_size_t], False),
    "shg_clump_options_set_voxels": (_S, [_H, c_size_t], False),
    "shg_mesh_clump": (_S, [_H, _H, _OUT], False),
    "shg_clump_free": (None, [_H], False),
    "shg_clump_sphere_count": (c_size_t, [_H], False),
    "shg_clump_copy_spheres": (_S, [_H, c_int32, _D, c_size_t], False),
    "shg_clump_get_quality": (_S, [_H, POINTER(ClumpQuality)], False),
    "shg_clump_template_pose": (_S, [_H, _D, _D], False),
    "shg_clump_write": (_S, [_H, c_int32, c_char_p], False),
    "shg_dem_options_new": (_S, [_OUT], False),
    "shg_dem_options_free": (None, [_H], False),
    "shg_dem_options_set_format": (_S, [_H, c_uint32], False),
    "shg_dem_options_set_density": (_S, [_H, c_double], False),
    "shg_dem_options_set_box": (_S, [_H, c_double, c_double, c_double], False),
    "shg_dem_options_set_seed": (_S, [_H, c_uint64], False),
    "shg_dem_options_set_steps": (_S, [_H, c_size_t], False),
    "shg_dem_options_set_placements": (_S, [_H, _U32, _D, _D, c_size_t], False),
    "shg_dem_export": (_S, [POINTER(c_void_p), POINTER(c_char_p), c_size_t, _H, c_char_p, POINTER(c_size_t)], False),
}

#: What each optional function is needed for (named by :func:`require`'s error).
PENDING = {
    "shg_fit_mesh": "the SH fit of a mesh (Fit SH)",
    "shg_mesh_outer_shell": "mesh triage / outer shell (Fit SH on raw scans)",
    "shg_mesh_descriptors": "the shape descriptors of `shgrain describe` (Fit SH)",
    "shg_descriptor_count": "the library's descriptor table (Fit SH, the descriptor panel)",
    "shg_descriptors_values": "the descriptor values in the library's column order (Fit SH)",
    "shg_descriptors_to_world": "the SH descriptors' points in world coordinates (Fit SH)",
    "shg_dem_format_count": "the library's DEM format table (Export for DEM)",
    "shg_coeffs_read_anm": "reading .anm files",
    "shg_population_read": "reading coefficient tables and .anm files",
    "shg_model_fit": "fitting a population model (Fit Population)",
    "shg_model_read": "loading a model file (Generate Assembly)",
    "shg_model_sample": "sampling virtual grains (Generate Assembly)",
    "shg_mesh_count_overlaps": "the non-overlap check of placed grains (Generate Assembly)",
    "shg_mesh_clump": "sphere clumps (Export for DEM)",
    "shg_clump_template_pose": "the body frames of DEM templates (Export for DEM)",
    "shg_dem_export": "DEM export (Export for DEM)",
}


def _ptr(a, ctype):
    return a.ctypes.data_as(POINTER(ctype))


def load(hint=""):
    """Load libshgrain (see :func:`candidate_paths`), declare the signatures and check the ABI
    number. Raises ``ImportError`` (which Blender shows when enabling fails) with the reason."""
    global _lib
    errors = []
    for path in candidate_paths(hint):
        if not os.path.exists(path):
            errors.append("{}: no such file".format(path))
            continue
        try:
            cdll = ctypes.CDLL(path)
        except OSError as e:
            errors.append("{}: {}".format(path, e))
            continue
        lib = _Lib(cdll, path)
        lib.missing = set()
        for name, (restype, argtypes, required) in SIGNATURES.items():
            try:
                f = getattr(cdll, name)
            except AttributeError:
                if required:
                    raise ImportError("{} lacks {}: not a libshgrain of ABI {}".format(path, name, ABI_VERSION))
                lib.missing.add(name)
                continue
            f.restype = restype
            f.argtypes = argtypes
        lib.abi = int(cdll.shg_abi_version())
        lib.version = cdll.shg_version().decode("utf-8")
        if lib.abi != ABI_VERSION:
            raise ImportError(
                "{} has ABI {} (libshgrain {}), this add-on needs ABI {}".format(
                    path, lib.abi, lib.version, ABI_VERSION))
        _lib = lib
        return lib
    raise ImportError("libshgrain.so not found; tried " + "; ".join(errors))


def lmax_max():
    """The highest SH degree the library fits (``shg_fit_lmax_max``; a library older than that
    function had the same limit, 200)."""
    if _lib is None or "shg_fit_lmax_max" in _lib.missing:
        return 200
    return int(_lib.cdll.shg_fit_lmax_max())


def fit_lmax_default():
    """The library's default SH degree of a fit (``shg_fit_lmax_default``: ``shgrain fit``'s)."""
    if _lib is None or "shg_fit_lmax_default" in _lib.missing:
        return 20
    return int(_lib.cdll.shg_fit_lmax_default())


def describe_oversampling_default():
    """The library's default grid oversampling of SH descriptors
    (``shg_describe_oversampling_default``: ``shgrain describe --oversampling``'s)."""
    if _lib is None or "shg_describe_oversampling_default" in _lib.missing:
        return 3.0
    return float(_lib.cdll.shg_describe_oversampling_default())


def descriptor_columns():
    """The descriptor columns of ``shgrain describe`` (its CSV header after ``name,repr``), in
    order, from the library's table (``shg_descriptor_count`` / ``shg_descriptor_name``)."""
    require("shg_descriptor_count")
    c = _c()
    return tuple(c.shg_descriptor_name(i).decode("utf-8") for i in range(c.shg_descriptor_count()))


def descriptor_units():
    """The unit of each of :func:`descriptor_columns` (``shg_descriptor_unit``)."""
    require("shg_descriptor_count")
    c = _c()
    return tuple(c.shg_descriptor_unit(i).decode("utf-8") for i in range(c.shg_descriptor_count()))


def dem_formats():
    """``shgrain export-dem --format`` names → ``SHG_DEM_*`` codes, from the library's table
    (``shg_dem_format_count`` / ``shg_dem_format_name``), in code order."""
    require("shg_dem_format_count")
    c = _c()
    return {c.shg_dem_format_name(i).decode("utf-8"): i for i in range(c.shg_dem_format_count())}


def _c():
    if _lib is None:
        raise ShgrainError("libshgrain", -1, "the library is not loaded")
    return _lib.cdll


def last_error():
    """The message of the last failed call on this thread."""
    c = _c()
    n = c.shg_last_error(None, 0)
    buf = ctypes.create_string_buffer(n)
    c.shg_last_error(buf, n)
    return buf.value.decode("utf-8", "replace")


def check(name, status):
    """Raise :class:`ShgrainError` for a non-zero status of function ``name``."""
    if status != 0:
        c = _c()
        msg = last_error()
        label = c.shg_status_name(status)
        raise ShgrainError(name, status, "{}: {}".format(label.decode() if label else "?", msg))


def call(name, *args):
    """Call status-returning function ``name`` and raise on failure."""
    check(name, getattr(_c(), name)(*args))


def require(name):
    """Raise a clear error when the loaded library lacks C function ``name``."""
    lib = _lib
    if lib is None:
        raise ShgrainError(name, -1, "the library is not loaded")
    if name in SIGNATURES and name not in lib.missing:
        return
    what = PENDING.get(name, name)
    raise MissingFunction(
        name, -1, "libshgrain {} (ABI {}) does not offer {} in its C ABI yet".format(lib.version, lib.abi, what))


def _string(handle):
    c = _c()
    try:
        n = c.shg_string_len(handle)
        buf = ctypes.create_string_buffer(n + 1)
        call("shg_string_copy_into", handle, buf, n + 1)
        return buf.value.decode("utf-8")
    finally:
        c.shg_string_free(handle)


class Mesh:
    """A library-owned mesh (freed with the object)."""

    def __init__(self, handle):
        self._h = c_void_p(handle)

    @classmethod
    def from_arrays(cls, positions, triangles):
        """Copy ``positions`` (nv×3 float64) and ``triangles`` (nf×3 uint32) into the library."""
        pos = np.ascontiguousarray(positions, dtype=np.float64).reshape(-1)
        tri = np.ascontiguousarray(triangles, dtype=np.uint32).reshape(-1)
        out = c_void_p()
        call("shg_mesh_new", _ptr(pos, c_double), pos.size // 3, _ptr(tri, c_uint32), tri.size // 3,
             ctypes.byref(out))
        return cls(out.value)

    @classmethod
    def geodesic_sphere(cls, n):
        out = c_void_p()
        call("shg_mesh_new_geodesic_sphere", n, ctypes.byref(out))
        return cls(out.value)

    def arrays(self):
        """``(positions nv×3 float64, triangles nf×3 uint32)`` copies."""
        c = _c()
        nv, nf = c.shg_mesh_vertex_count(self._h), c.shg_mesh_face_count(self._h)
        pos = np.empty(3 * nv, dtype=np.float64)
        tri = np.empty(3 * nf, dtype=np.uint32)
        call("shg_mesh_copy_positions", self._h, _ptr(pos, c_double), pos.size)
        call("shg_mesh_copy_triangles", self._h, _ptr(tri, c_uint32), tri.size)
        return pos.reshape(nv, 3), tri.reshape(nf, 3)

    def measures(self):
        """Exact area, signed volume, centroid, inertia tensor (3×3) and second moment (3×3)."""
        m = Measures()
        call("shg_mesh_measures", self._h, ctypes.byref(m))
        return {
            "area": m.area,
            "volume": m.volume,
            "centroid": np.array(m.centroid[:]),
            "inertia": np.array(m.inertia[:]).reshape(3, 3),
            "second_moment": np.array(m.second_moment[:]).reshape(3, 3),
        }

    def __del__(self):
        if _lib is not None and self._h:
            _lib.cdll.shg_mesh_free(self._h)
            self._h = c_void_p()


FRAME_PRINCIPAL = 0
FRAME_INPUT = 1


class Coeffs:
    """A library-owned coefficient set (real orthonormal SH, i = l²+l+m)."""

    def __init__(self, handle):
        self._h = c_void_p(handle)

    @classmethod
    def from_values(cls, values, frame=FRAME_PRINCIPAL):
        v = np.ascontiguousarray(values, dtype=np.float64)
        out = c_void_p()
        call("shg_coeffs_new", _ptr(v, c_double), v.size, frame, ctypes.byref(out))
        return cls(out.value)

    def values(self):
        n = _c().shg_coeffs_len(self._h)
        v = np.empty(n, dtype=np.float64)
        call("shg_coeffs_copy_into", self._h, _ptr(v, c_double), n)
        return v

    @property
    def lmax(self):
        return int(_c().shg_coeffs_lmax(self._h))

    def conventions_json(self):
        out = c_void_p()
        call("shg_coeffs_conventions_json", self._h, ctypes.byref(out))
        return _string(out)

    def lanczos(self, l0):
        out = c_void_p()
        call("shg_coeffs_lanczos", self._h, l0, ctypes.byref(out))
        return Coeffs(out.value)

    def energy_spectrum(self):
        e = np.empty(self.lmax + 1, dtype=np.float64)
        call("shg_coeffs_energy_spectrum", self._h, _ptr(e, c_double), e.size)
        return e

    def eval(self, theta, phi):
        """r(θ, φ) at the given azimuths ``theta`` and polar angles ``phi`` (radians)."""
        t = np.ascontiguousarray(theta, dtype=np.float64)
        p = np.ascontiguousarray(phi, dtype=np.float64)
        r = np.empty(t.size, dtype=np.float64)
        call("shg_coeffs_eval", self._h, _ptr(t, c_double), _ptr(p, c_double), t.size, _ptr(r, c_double))
        return r

    def __del__(self):
        if _lib is not None and self._h:
            _lib.cdll.shg_coeffs_free(self._h)
            self._h = c_void_p()


def read_anm(path):
    """The real coefficient values of an ``.anm`` file (input frame)."""
    require("shg_coeffs_read_anm")
    out = c_void_p()
    call("shg_coeffs_read_anm", os.fsencode(path), ctypes.byref(out))
    return Coeffs(out.value).values()


def mesh_measures(positions, triangles):
    """Exact measures of a mesh given as arrays (see :meth:`Mesh.measures`)."""
    return Mesh.from_arrays(positions, triangles).measures()


#: Representations ``shgrain describe`` describes: the mesh and the SH form.
REPRESENTATIONS = ("mesh", "sh")


def _descriptor_row(d):
    """``{column: value}`` of a :class:`Descriptors`, as ``shgrain describe`` writes its row
    (``shg_descriptors_values``: the library's columns and order)."""
    require("shg_descriptors_values")
    names = descriptor_columns()
    values = (c_double * len(names))()
    call("shg_descriptors_values", ctypes.byref(d), values, len(names))
    return dict(zip(names, (float(x) for x in values)))


class FitResult:
    """What Fit SH stores: coefficient values, descriptors, principal frame."""

    def __init__(self, coeffs, descriptors, centroid, rotation):
        self.coeffs = coeffs
        self.descriptors = descriptors
        self.centroid = centroid
        self.rotation = rotation


def fit_mesh(positions, triangles, lmax, lanczos=None, outer_shell=True, describe=REPRESENTATIONS,
             oversampling=None):
    """SH fit of a closed, outward grain mesh (one body: its outer shell).

    ``lanczos`` is the degree l0 the Lanczos σ filter starts from, or ``None``. With
    ``outer_shell`` the library's triage first keeps the grain's outer closed shell, turned
    outward (``shg_mesh_outer_shell``, as ``shgrain fit`` does); a defective mesh is an error
    naming the reason. ``describe`` names the representations (``"mesh"``, ``"sh"``) whose
    descriptors are computed as ``shgrain describe --repr …`` computes them: the mesh row on
    the fitted mesh, the SH row on the coefficients (grid ``oversampling``; ``None``: the library's default, that
    of ``shgrain describe``) with its centroid and inscribed centre in world coordinates
    (``shg_descriptors_to_world``). Returns a :class:`FitResult`: coefficients
    (principal frame), the frame, and descriptors ``{"mesh_volume": …, "sh_EI": …,
    "multi_fraction": …, "miss_fraction": …}`` (the last two: the fit's star-shape fractions).
    """
    require("shg_fit_mesh")
    c = _c()
    mesh = Mesh.from_arrays(positions, triangles)
    if outer_shell:
        require("shg_mesh_outer_shell")
        shell = c_void_p()
        call("shg_mesh_outer_shell", mesh._h, None, ctypes.byref(shell))
        mesh = Mesh(shell.value)
    opts = c_void_p()
    call("shg_fit_options_new", ctypes.byref(opts))
    fit = c_void_p()
    try:
        call("shg_fit_options_set_lmax", opts, lmax)
        if lanczos is not None:
            call("shg_fit_options_set_lanczos", opts, lanczos)
        call("shg_fit_mesh", mesh._h, opts, ctypes.byref(fit))
        ch = c_void_p()
        call("shg_fit_coeffs", fit, ctypes.byref(ch))
        coeffs = Coeffs(ch.value)
        fr = Frame()
        call("shg_fit_frame", fit, ctypes.byref(fr))
        multi = c.shg_fit_multi_fraction(fit)
        miss = c.shg_fit_miss_fraction(fit)
    finally:
        c.shg_fit_free(fit)
        c.shg_fit_options_free(opts)
    rotation = np.array(fr.rotation[:]).reshape(3, 3)
    descriptors = {"multi_fraction": multi, "miss_fraction": miss}
    for rep in describe:
        d = Descriptors()
        if rep == "mesh":
            require("shg_mesh_descriptors")
            call("shg_mesh_descriptors", mesh._h, ctypes.byref(d))
            row = _descriptor_row(d)
        elif rep == "sh":
            require("shg_coeffs_descriptors")
            require("shg_descriptors_to_world")
            over = describe_oversampling_default() if oversampling is None else oversampling
            call("shg_coeffs_descriptors", coeffs._h, over, ctypes.byref(d))
            call("shg_descriptors_to_world", ctypes.byref(d), ctypes.byref(fr))
            row = _descriptor_row(d)
        else:
            raise ValueError("unknown representation {!r}: expected one of {}".format(rep, REPRESENTATIONS))
        descriptors.update(("{}_{}".format(rep, k), v) for k, v in row.items())
    return FitResult(coeffs.values(), descriptors, np.array(fr.centroid[:]), rotation)


def reconstruct(values, resolution):
    """The SH surface of coefficient ``values`` as a mesh ``(positions, triangles)`` on a
    geodesic sphere of ``20·n²`` triangles (``shg_coeffs_reconstruct``; with an older library,
    the sphere's vertices moved to r(u)·u with r from ``shg_coeffs_eval``). Raises when r ≤ 0
    somewhere (the surface would fold through the origin)."""
    coeffs = Coeffs.from_values(values)
    if "shg_coeffs_reconstruct" not in _lib.missing:
        out = c_void_p()
        call("shg_coeffs_reconstruct", coeffs._h, resolution, ctypes.byref(out))
        return Mesh(out.value).arrays()
    unit, tri = Mesh.geodesic_sphere(resolution).arrays()
    theta = np.arctan2(unit[:, 1], unit[:, 0])
    phi = np.arccos(np.clip(unit[:, 2], -1.0, 1.0))
    r = coeffs.eval(theta, phi)
    if not np.all(r > 0):
        raise ValueError("the SH surface has r <= 0 in {} of {} directions: not star-shaped".format(
            int(np.sum(~(r > 0))), r.size))
    return unit * r[:, None], tri


class CoeffTable:
    """Named coefficient rows (one grain per row), as a library population holds them."""

    def __init__(self, names, values):
        self.names = list(names)
        self.values = np.asarray(values, dtype=np.float64)

    def __len__(self):
        return len(self.names)

    @classmethod
    def from_rows(cls, names, values):
        return cls(names, values)

    @classmethod
    def read(cls, path):
        """A coefficient CSV (with its ``.json`` sidecar; without one the library assumes its
        conventions) or an ``.anm`` file, read by the library (``shg_population_read``)."""
        require("shg_population_read")
        out = c_void_p()
        call("shg_population_read", os.fsencode(path), ctypes.byref(out))
        return cls._from_population(out.value)

    @classmethod
    def _from_population(cls, handle):
        c = _c()
        try:
            names, rows = [], []
            for i in range(c.shg_population_len(handle)):
                ch, nh = c_void_p(), c_void_p()
                call("shg_population_get", handle, i, ctypes.byref(ch))
                rows.append(Coeffs(ch.value).values())
                call("shg_population_name", handle, i, ctypes.byref(nh))
                names.append(_string(nh))
        finally:
            c.shg_population_free(handle)
        return cls(names, np.array(rows, dtype=np.float64))

    def _population(self):
        """A new library population of these rows (principal frame); the caller frees it."""
        require("shg_population_new")
        out = c_void_p()
        call("shg_population_new", ctypes.byref(out))
        try:
            for name, v in zip(self.names, self.values):
                coeffs = Coeffs.from_values(v)  # held until the call returns (freed with the object)
                call("shg_population_push", out, name.encode("utf-8"), coeffs._h)
        except ShgrainError:
            _c().shg_population_free(out)
            raise
        return out

    def write(self, path):
        """The coefficient CSV and its ``.json`` sidecar (atomically), as ``shgrain fit`` writes."""
        pop = self._population()
        try:
            call("shg_population_write", pop, os.fsencode(path))
        finally:
            _c().shg_population_free(pop)


#: ``shgrain model fit --model`` names → ``SHG_MODEL_*`` codes.
MODEL_KINDS = {"gaussian": 0, "nataf": 1, "kde": 2, "mkde": 3}


class Model:
    """A population model (fitted, or loaded from a model file), owned by the library."""

    def __init__(self, handle):
        self._h = c_void_p(handle)

    @classmethod
    def fit(cls, table, kind="kde", variance=None, components=None, clusters="none", size_joint=False,
            folds=4, seed=0):
        """``shgrain model fit`` on the rows of ``table`` (a :class:`CoeffTable`): ``kind`` one of
        :data:`MODEL_KINDS`; ``components`` (exactly m) or ``variance`` (the smallest m reaching
        the fraction; 0.99 when both are ``None``); ``clusters`` ``"none"``, ``"auto"`` or a count;
        size modelled jointly with shape when ``size_joint``."""
        require("shg_model_fit")
        if kind not in MODEL_KINDS:
            raise ValueError("model {!r}: expected one of {}".format(kind, ", ".join(MODEL_KINDS)))
        c = _c()
        opts = c_void_p()
        call("shg_model_options_new", ctypes.byref(opts))
        pop = None
        try:
            call("shg_model_options_set_kind", opts, MODEL_KINDS[kind])
            if components is not None:
                call("shg_model_options_set_components", opts, int(components))
            elif variance is not None:
                call("shg_model_options_set_variance", opts, float(variance))
            if clusters == "auto":
                call("shg_model_options_set_clusters_auto", opts)
            elif clusters != "none":
                call("shg_model_options_set_clusters", opts, int(clusters))
            call("shg_model_options_set_size_joint", opts, 1 if size_joint else 0)
            call("shg_model_options_set_folds", opts, int(folds))
            call("shg_model_options_set_seed", opts, int(seed))
            pop = table._population()
            out = c_void_p()
            call("shg_model_fit", pop, opts, ctypes.byref(out))
        finally:
            c.shg_population_free(pop)
            c.shg_model_options_free(opts)
        return cls(out.value)

    @classmethod
    def load(cls, path):
        """A model file (``shgrain model fit``'s JSON)."""
        require("shg_model_read")
        out = c_void_p()
        call("shg_model_read", os.fsencode(path), ctypes.byref(out))
        return cls(out.value)

    def save(self, path):
        """Write the model file (atomically)."""
        call("shg_model_write", self._h, os.fsencode(path))

    @property
    def lmax(self):
        return int(_c().shg_model_lmax(self._h))

    @property
    def components(self):
        return int(_c().shg_model_component_count(self._h))

    def sample(self, n, seed):
        """``n`` virtual grains (the rows of ``shgrain sample -n N --seed S``) as a
        :class:`CoeffTable` named ``virtual_<i>``; their sizes come from the model."""
        require("shg_model_sample")
        out = c_void_p()
        call("shg_model_sample", self._h, n, seed, ctypes.byref(out))
        return CoeffTable._from_population(out.value)

    def __del__(self):
        if _lib is not None and self._h:
            _lib.cdll.shg_model_free(self._h)
            self._h = c_void_p()


def count_overlaps(placed):
    """``(count, first_pair)`` of the overlapping pairs among placed meshes
    ``[(positions, triangles), ...]`` (closed, outward, world coordinates), as the library
    finds them; ``first_pair`` is ``None`` when ``count`` is 0."""
    require("shg_mesh_count_overlaps")
    meshes = [Mesh.from_arrays(p, t) for p, t in placed]
    handles = (c_void_p * len(meshes))(*[m._h.value for m in meshes])
    count = c_size_t()
    first = (c_size_t * 2)()
    call("shg_mesh_count_overlaps", handles, len(meshes), ctypes.byref(count), first)
    return count.value, ((first[0], first[1]) if count.value else None)


class Clump:
    """A sphere clump of a grain mesh (``shgrain clump``), owned by the library."""

    def __init__(self, handle):
        self._h = c_void_p(handle)

    @classmethod
    def of_mesh(cls, positions, triangles, spheres=20, voxels=48):
        """The clump of a closed grain mesh with at most ``spheres`` spheres on a voxel grid of
        ``voxels`` along the grain's longest side."""
        require("shg_mesh_clump")
        c = _c()
        mesh = Mesh.from_arrays(positions, triangles)
        opts = c_void_p()
        call("shg_clump_options_new", ctypes.byref(opts))
        try:
            call("shg_clump_options_set_spheres", opts, spheres)
            call("shg_clump_options_set_voxels", opts, voxels)
            out = c_void_p()
            call("shg_mesh_clump", mesh._h, opts, ctypes.byref(out))
        finally:
            c.shg_clump_options_free(opts)
        return cls(out.value)

    def spheres(self, input_frame=True):
        """``(n, 4)`` rows ``x y z r``: in the input mesh's coordinates, or (``input_frame``
        false) in the clump file's frame."""
        n = _c().shg_clump_sphere_count(self._h)
        buf = np.empty(4 * n, dtype=np.float64)
        call("shg_clump_copy_spheres", self._h, 1 if input_frame else 0, _ptr(buf, c_double), buf.size)
        return buf.reshape(n, 4)

    def quality(self):
        q = ClumpQuality()
        call("shg_clump_get_quality", self._h, ctypes.byref(q))
        return {name: getattr(q, name) for name, _ in ClumpQuality._fields_}

    def template_pose(self):
        """``(centroid, rotation)`` of the DEM template's body frame in the input mesh's
        coordinates (rows of ``rotation`` = body axes): a body point b lies at
        ``centroid + rotationᵀ·b``."""
        require("shg_clump_template_pose")
        centroid = np.empty(3, dtype=np.float64)
        rotation = np.empty(9, dtype=np.float64)
        call("shg_clump_template_pose", self._h, _ptr(centroid, c_double), _ptr(rotation, c_double))
        return centroid, rotation.reshape(3, 3)

    def write(self, path):
        """The clump file of ``shgrain clump`` (``x y z r`` per line, its frame)."""
        call("shg_clump_write", self._h, 0, os.fsencode(path))

    def __del__(self):
        if _lib is not None and self._h:
            _lib.cdll.shg_clump_free(self._h)
            self._h = c_void_p()


def export_dem(out_dir, fmt, clumps, names, templates, positions, quaternions, box, density=2650.0,
               steps=2000000, seed=0):
    """``shgrain export-dem`` of ``clumps`` (:class:`Clump`, named ``names``) with grains placed
    by the host: grain i is template ``templates[i]`` with its centre of mass at
    ``positions[i]`` and orientation ``quaternions[i]`` (``w x y z``, body → world) in the box
    ``[0, box]``. Returns the number of files written into ``out_dir``."""
    require("shg_dem_export")
    formats = dem_formats()
    if fmt not in formats:
        raise ValueError("DEM format {!r}: expected one of {}".format(fmt, ", ".join(formats)))
    c = _c()
    tpl = np.ascontiguousarray(templates, dtype=np.uint32)
    pos = np.ascontiguousarray(positions, dtype=np.float64).reshape(-1)
    quat = np.ascontiguousarray(quaternions, dtype=np.float64).reshape(-1)
    opts = c_void_p()
    call("shg_dem_options_new", ctypes.byref(opts))
    try:
        call("shg_dem_options_set_format", opts, formats[fmt])
        call("shg_dem_options_set_density", opts, density)
        call("shg_dem_options_set_steps", opts, steps)
        call("shg_dem_options_set_seed", opts, seed)
        call("shg_dem_options_set_box", opts, *[float(v) for v in box])
        call("shg_dem_options_set_placements", opts, _ptr(tpl, c_uint32), _ptr(pos, c_double),
             _ptr(quat, c_double), tpl.size)
        handles = (c_void_p * len(clumps))(*[k._h.value for k in clumps])
        cnames = (c_char_p * len(names))(*[n.encode("utf-8") for n in names])
        files = c_size_t()
        call("shg_dem_export", handles, cnames, len(clumps), opts, os.fsencode(out_dir), ctypes.byref(files))
    finally:
        c.shg_dem_options_free(opts)
    return files.value
