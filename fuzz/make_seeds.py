#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz targets into tests/data/fuzz/<target>/ (small valid
inputs of every format, and the hand-made cases of issue #18). The files found by fuzzing are
added next to them by `.ci/fuzz.sh --minimise`-style runs (see docs/reliability.md).
Usage: python3 fuzz/make_seeds.py MODEL_JSON SIDECAR_JSON (a small model file written by
`shgrain model fit`, and the sidecar of an lmax-1 coefficient CSV written by shgrain)."""
import base64, json, os, struct, sys

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "fuzz")

def put(target, name, data):
    d = os.path.join(root, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)

V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
T = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]

# STL
b = b"seed tetrahedron".ljust(80, b" ") + struct.pack("<I", len(T))
for t in T:
    b += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *V[i]) for i in t) + b"\0\0"
put("mesh_stl", "seed_binary.stl", b)
a = "solid t\n" + "".join(
    "facet normal 0 0 0\nouter loop\n" + "".join("vertex %g %g %g\n" % V[i] for i in t) + "endloop\nendfacet\n" for t in T
) + "endsolid t\n"
put("mesh_stl", "seed_ascii.stl", a)
put("mesh_stl", "issue18_f32_overflow.stl", a.replace("vertex 1 0 0", "vertex 1e39 0 0", 1))

# OBJ
put("mesh_obj", "seed.obj", "".join("v %g %g %g\n" % v for v in V) + "".join("f %d %d %d\n" % tuple(i + 1 for i in t) for t in T))
put("mesh_obj", "seed_quads.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n")

# PLY
hdr = "ply\nformat %s 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
put("mesh_ply", "seed_ascii.ply", hdr % "ascii" + "".join("%g %g %g\n" % v for v in V) + "".join("3 %d %d %d\n" % t for t in T))
body = b"".join(struct.pack("<3f", *v) for v in V) + b"".join(struct.pack("<B3i", 3, *t) for t in T)
put("mesh_ply", "seed_le.ply", (hdr % "binary_little_endian").encode() + body)
body = b"".join(struct.pack(">3f", *v) for v in V) + b"".join(struct.pack(">B3i", 3, *t) for t in T)
put("mesh_ply", "seed_be.ply", (hdr % "binary_big_endian").encode() + body)
junk = ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element junk 2147483648\nproperty uchar a\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
put("mesh_ply", "issue18_junk_2147483648.ply", junk)
put("mesh_ply", "issue18_junk_no_properties.ply", junk.replace("property uchar a\n", ""))
put("mesh_ply", "issue18_point_cloud.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n")

# glTF / GLB
pos = b"".join(struct.pack("<3f", *v) for v in V)
idx = b"".join(struct.pack("<3H", *t) for t in T)
binb = pos + idx
def gltf(prim='{"attributes":{"POSITION":0},"indices":1}', nodes='[{"mesh":0}]', uri=None, extra=""):
    u = uri or "data:application/octet-stream;base64," + base64.b64encode(binb).decode()
    return ('{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":%s,"meshes":[{"primitives":[%s]}],'
            '"buffers":[{"byteLength":%d,"uri":"%s"}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":%d},'
            '{"buffer":0,"byteOffset":%d,"byteLength":%d}],"accessors":[{"bufferView":0,"componentType":5126,"count":4,'
            '"type":"VEC3","min":[0,0,0],"max":[1,1,1]},{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}%s]}'
            % (nodes, prim, len(binb), u, len(pos), len(pos), len(idx), extra))
put("mesh_gltf", "seed.gltf", gltf())
put("mesh_gltf", "issue18_missing_position_accessor.gltf", gltf(prim='{"attributes":{"POSITION":9},"indices":1}'))
put("mesh_gltf", "issue18_float_indices.gltf", gltf(prim='{"attributes":{"POSITION":0},"indices":2}',
    extra=',{"bufferView":1,"componentType":5126,"count":6,"type":"SCALAR"}'))
put("mesh_gltf", "issue18_shared_children.gltf", gltf(nodes='[' + ",".join('{"children":[%d,%d]}' % (i + 1, i + 1) for i in range(30)) + ',{"mesh":0}]'))
put("mesh_gltf", "issue18_cycle.gltf", gltf(nodes='[{"children":[1]},{"children":[0],"mesh":0}]'))
for name, uri in [("dev_zero", "file:///dev/zero"), ("dev_stdin", "/dev/stdin"), ("etc_passwd", "/etc/passwd"),
                  ("proc_environ", "/proc/self/environ"), ("dotdot", "../x.bin")]:
    put("mesh_gltf", "issue18_uri_%s.gltf" % name, gltf(uri=uri))
js = gltf(uri="x").replace(',"uri":"x"', "").encode()
js += b" " * (-len(js) % 4)
bb = binb + b"\0" * (-len(binb) % 4)
glb = b"glTF" + struct.pack("<II", 2, 12 + 8 + len(js) + 8 + len(bb)) + struct.pack("<I", len(js)) + b"JSON" + js + struct.pack("<I", len(bb)) + b"BIN\0" + bb
put("mesh_gltf", "seed.glb", glb)

# .anm
put("anm", "seed.anm", "   0   0       31.3931155190        0.0000000000\n   1   1       -0.1661257997       -0.1600440591\n"
    "   1   0        0.3613512623        0.0000000000\n   1  -1        0.1661257997       -0.1600440591\n")

# coefficient CSV + NUL + sidecar
side = open(sys.argv[2]).read() if len(sys.argv) > 2 else "{}"
put("coeffs_csv", "seed_no_sidecar.csv", "name,c0,c1,c2,c3\na,1,0,0,0\n\"b,c\",2,0.1,-0.1,1e-3\n")
put("coeffs_csv", "seed_sidecar.bin", "name,c0,c1,c2,c3\na,1,0,0,0\nb,2,0.1,-0.1,1e-3\n\0" + side)

# model JSON
if len(sys.argv) > 1:
    m = json.load(open(sys.argv[1]))
    put("model_json", "seed_%s.json" % m.get("kind", "model"), json.dumps(m))
    # the four inconsistent models of issue #18 (built from the seed where it has the parts)
    c = m["clusters"][0]
    def variant(name, f):
        v = json.loads(json.dumps(m))
        try:
            f(v["clusters"][0], v)
        except (KeyError, IndexError, TypeError):
            return
        put("model_json", "issue18_%s.json" % name, json.dumps(v))
    variant("empty_size_sigma", lambda c, v: c["size"].__setitem__("sigma", []))
    variant("empty_size_points", lambda c, v: c["size"].__setitem__("points", []))
    variant("axes_1e308", lambda c, v: v["basis"].__setitem__("axes", [[1e308] * len(a) for a in v["basis"]["axes"]]))
    variant("short_mean", lambda c, v: v["basis"]["mean"].pop())
    variant("no_clusters", lambda c, v: v.__setitem__("clusters", []))

# C ABI mesh entry: nv, nf, positions (f64), triangles (u32)
put("ffi_mesh", "seed_tetra.bin", bytes([4, 4]) + b"".join(struct.pack("<3d", *v) for v in V) + b"".join(struct.pack("<3I", *t) for t in T))
put("ffi_mesh", "issue18_huge_coordinates.bin", bytes([4, 4]) + b"".join(struct.pack("<3d", *(x * 1e150 for x in v)) for v in V) + b"".join(struct.pack("<3I", *t) for t in T))
