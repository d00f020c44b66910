"""Plain-Python ctypes test of libshgrain (no Blender, no numpy): load the library, check the
ABI number, fit a mesh, read back the coefficients and the frame, and see an error come back
as a status with its message. Usage: python3 ctypes_fit.py LIBSHGRAIN. Prints
"N passed, M failed"; exit status 1 on any failure."""
import ctypes
import math
import os
import sys


def header_abi():
    """``SHG_ABI_VERSION`` of the committed include/shgrain.h (read, not copied)."""
    header = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "include", "shgrain.h")
    with open(header, encoding="utf-8") as f:
        for line in f:
            parts = line.split()
            if parts[:2] == ["#define", "SHG_ABI_VERSION"]:
                return int(parts[2])
    raise SystemExit(header + ": no SHG_ABI_VERSION")


ABI = header_abi()
SHG_OK, SHG_ERR_MESH, SHG_ERR_NULL_ARGUMENT = 0, 3, 100
passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL:", what, file=sys.stderr)


class Frame(ctypes.Structure):
    _fields_ = [("centroid", ctypes.c_double * 3), ("rotation", ctypes.c_double * 9),
                ("moments", ctypes.c_double * 3), ("volume", ctypes.c_double),
                ("semi_axes", ctypes.c_double * 3), ("third_moments", ctypes.c_double * 3)]


lib = ctypes.CDLL(sys.argv[1])
P, VP = ctypes.POINTER, ctypes.c_void_p
sig = {
    "shg_abi_version": ([], ctypes.c_uint32),
    "shg_version": ([], ctypes.c_char_p),
    "shg_last_error": ([ctypes.c_char_p, ctypes.c_size_t], ctypes.c_size_t),
    "shg_mesh_new": ([P(ctypes.c_double), ctypes.c_size_t, P(ctypes.c_uint32), ctypes.c_size_t, P(VP)], ctypes.c_uint32),
    "shg_mesh_free": ([VP], None),
    "shg_fit_options_new": ([P(VP)], ctypes.c_uint32),
    "shg_fit_options_set_lmax": ([VP, ctypes.c_size_t], ctypes.c_uint32),
    "shg_fit_options_free": ([VP], None),
    "shg_fit_mesh": ([VP, VP, P(VP)], ctypes.c_uint32),
    "shg_fit_free": ([VP], None),
    "shg_fit_coeffs": ([VP, P(VP)], ctypes.c_uint32),
    "shg_fit_frame": ([VP, P(Frame)], ctypes.c_uint32),
    "shg_coeffs_len": ([VP], ctypes.c_size_t),
    "shg_coeffs_copy_into": ([VP, P(ctypes.c_double), ctypes.c_size_t], ctypes.c_uint32),
    "shg_coeffs_free": ([VP], None),
}
for name, (args, res) in sig.items():
    fn = getattr(lib, name)
    fn.argtypes, fn.restype = args, res


def last_error():
    buf = ctypes.create_string_buffer(lib.shg_last_error(None, 0))
    lib.shg_last_error(buf, len(buf))
    return buf.value.decode()


check(lib.shg_abi_version() == ABI, "ABI number")
check(lib.shg_version().decode().count(".") == 2, "version string")

# The cube [0, 1]^3, outward.
pos = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1]
tri = [0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7]


def mesh(triangles):
    h = VP()
    st = lib.shg_mesh_new((ctypes.c_double * 24)(*pos), 8, (ctypes.c_uint32 * len(triangles))(*triangles),
                          len(triangles) // 3, ctypes.byref(h))
    check(st == SHG_OK, f"shg_mesh_new: {st} {last_error()}")
    return h


opts = VP()
check(lib.shg_fit_options_new(ctypes.byref(opts)) == SHG_OK, "options")
check(lib.shg_fit_options_set_lmax(opts, 8) == SHG_OK, "lmax")
cube = mesh(tri)
fit = VP()
st = lib.shg_fit_mesh(cube, opts, ctypes.byref(fit))
check(st == SHG_OK, f"fit: {st} {last_error()}")
coeffs = VP()
check(lib.shg_fit_coeffs(fit, ctypes.byref(coeffs)) == SHG_OK, "coeffs")
n = lib.shg_coeffs_len(coeffs)
check(n == 81, f"(8+1)^2 coefficients, got {n}")
c = (ctypes.c_double * n)()
check(lib.shg_coeffs_copy_into(coeffs, c, n) == SHG_OK, "copy")
# c0 = (1/sqrt(4 pi)) * integral of r over the sphere; for the cube of half-side 1/2 seen from
# its centre, r = 1/(2 max|u_i|); the integral by a fine midpoint rule in (theta, cos phi).
K = 400
integral = 0.0
for i in range(K):
    z = -1 + (i + 0.5) * 2 / K
    s = math.sqrt(1 - z * z)
    for j in range(2 * K):
        t = (j + 0.5) * math.pi / K
        integral += 0.5 / max(abs(s * math.cos(t)), abs(s * math.sin(t)), abs(z))
integral *= (2 / K) * (math.pi / K)
c0 = integral / math.sqrt(4 * math.pi)
check(abs(c[0] - c0) < 2e-3 * c0, f"c0 {c[0]} vs {c0}")
frame = Frame()
check(lib.shg_fit_frame(fit, ctypes.byref(frame)) == SHG_OK, "frame")
check(abs(frame.volume - 1.0) < 1e-12, f"volume {frame.volume}")
check(all(abs(x - 0.5) < 1e-12 for x in frame.centroid), "centroid")
a = (3 / (4 * math.pi)) ** (1 / 3)  # equal inertias: the equivalent sphere
check(all(abs(x - a) < 1e-9 for x in frame.semi_axes), f"semi-axes {list(frame.semi_axes)}")
# Errors come back as a status and a message, outputs untouched.
inside_out = [tri[k + d] for k in range(0, 36, 3) for d in (0, 2, 1)]
bad = mesh(inside_out)
fit2 = VP(12345)
st = lib.shg_fit_mesh(bad, opts, ctypes.byref(fit2))
check(st == SHG_ERR_MESH and "mesh" in last_error() and fit2.value == 12345, f"inside-out: {st} {last_error()}")
check(lib.shg_fit_mesh(None, opts, ctypes.byref(fit2)) == SHG_ERR_NULL_ARGUMENT and "mesh" in last_error(), "NULL")
for f, h in [(lib.shg_coeffs_free, coeffs), (lib.shg_fit_free, fit), (lib.shg_mesh_free, cube),
             (lib.shg_mesh_free, bad), (lib.shg_fit_options_free, opts)]:
    f(h)
print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
