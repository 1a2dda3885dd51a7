#!/usr/bin/env python3
"""Writes the glTF test models beside this script, each with the same mesh as
an OBJ + MTL, so that tests can check a glTF renders as its OBJ does.

  crate.glb          a cube with per-face normals, UVs and 16-bit indices, its
                     texture (crate.png) embedded in the binary buffer
  crate.obj/.mtl     the same cube as OBJ (vt = (u, 1 - v): glTF's v runs down)
  tower.gltf/.bin    a node hierarchy (translation, rotation, scale, a matrix,
                     a mirroring scale) over three meshes: a block without
                     NORMAL and 8-bit indices, a roof with NORMAL and no
                     indices, a slab with 32-bit indices in a data: URI buffer
  tower.obj/.mtl     the same triangles, the node transforms baked in

Python 3 standard library only; run it again after changing it and commit
what it writes (the output is the same on every run).
"""

import base64
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def png(width, height, pixel):
    """An 8-bit RGB PNG; pixel(x, y) gives (r, g, b), y = 0 the top row."""
    raw = b"".join(b"\0" + bytes(c for x in range(width) for c in pixel(x, y)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def crate_texture(x, y):
    # Four coloured quarters with a dark border, so that a flipped v or u shows.
    if x in (0, 15) or y in (0, 15):
        return (40, 30, 20)
    quarter = (x >= 8) + 2 * (y >= 8)
    return [(230, 60, 50), (60, 200, 80), (50, 90, 230), (240, 220, 60)][quarter]


# --- matrices (4x4, row-major lists; glTF stores them column-major) ---------


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def translate(t):
    return [[1, 0, 0, t[0]], [0, 1, 0, t[1]], [0, 0, 1, t[2]], [0, 0, 0, 1]]


def scale(s):
    return [[s[0], 0, 0, 0], [0, s[1], 0, 0], [0, 0, s[2], 0], [0, 0, 0, 1]]


def quat_matrix(q):
    x, y, z, w = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), 0],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), 0],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), 0], [0, 0, 0, 1]]


def axis_quat(axis, degrees):
    h = math.radians(degrees) / 2
    n = math.sqrt(sum(a * a for a in axis))
    return [axis[0] / n * math.sin(h), axis[1] / n * math.sin(h), axis[2] / n * math.sin(h), math.cos(h)]


def apply(m, p, w=1.0):
    return [m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3] * w for i in range(3)]


def normal_matrix(m):
    """The inverse transpose of m's upper 3x3 (cofactors over the determinant)."""
    a = [row[:3] for row in m[:3]]
    cof = [[(a[(i + 1) % 3][(j + 1) % 3] * a[(i + 2) % 3][(j + 2) % 3] -
             a[(i + 1) % 3][(j + 2) % 3] * a[(i + 2) % 3][(j + 1) % 3]) for j in range(3)] for i in range(3)]
    det = sum(a[0][j] * cof[0][j] for j in range(3))
    return [[cof[i][j] / det for j in range(3)] for i in range(3)], det


def f32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


# --- meshes -----------------------------------------------------------------


def cube(size=1.0, with_uvs=True):
    """24 vertices (4 a face), per-face normals, two counter-clockwise triangles a face."""
    h = size / 2
    faces = [((1, 0, 0), (0, 0, -1)), ((-1, 0, 0), (0, 0, 1)), ((0, 1, 0), (1, 0, 0)),
             ((0, -1, 0), (1, 0, 0)), ((0, 0, 1), (1, 0, 0)), ((0, 0, -1), (-1, 0, 0))]
    pos, nor, uv, idx = [], [], [], []
    for n, u in faces:
        v = (n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0])
        base = len(pos)
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append([h * (n[i] + su * u[i] + sv * v[i]) for i in range(3)])
            nor.append(list(n))
            # glTF's v = 0 is the image's top row.
            uv.append([(su + 1) / 2, 1 - (sv + 1) / 2])
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return {"pos": pos, "nor": nor, "uv": uv if with_uvs else None, "idx": idx}


def block():
    """A box 1 x 0.6 x 1 standing on y = 0, 8 shared corners, no normals."""
    pos = [[x, y, z] for y in (0.0, 0.6) for z in (-0.5, 0.5) for x in (-0.5, 0.5)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    idx = []
    for a, b, c, d in quads:
        idx += [a, b, c, a, c, d]
    return {"pos": pos, "nor": None, "uv": None, "idx": idx}


def roof():
    """A four-sided pyramid, one vertex per corner (no indices), flat normals."""
    apex, ring = [0, 0.5, 0], [[-0.6, 0, -0.6], [-0.6, 0, 0.6], [0.6, 0, 0.6], [0.6, 0, -0.6]]
    pos, nor = [], []
    for i in range(4):
        a, b = ring[i], ring[(i + 1) % 4]
        tri = [a, b, apex]
        e1 = [b[k] - a[k] for k in range(3)]
        e2 = [apex[k] - a[k] for k in range(3)]
        n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
        length = math.sqrt(sum(c * c for c in n))
        pos += tri
        nor += [[c / length for c in n]] * 3
    return {"pos": pos, "nor": nor, "uv": None, "idx": None}


# --- glTF writing -----------------------------------------------------------


class Buffer:
    """One glTF buffer being filled, with its views and accessors in `doc`."""

    def __init__(self, doc, index):
        self.doc, self.index, self.data = doc, index, bytearray()

    def view(self, data, target=None):
        while len(self.data) % 4:
            self.data += b"\0"
        view = {"buffer": self.index, "byteOffset": len(self.data), "byteLength": len(data)}
        if target:
            view["target"] = target
        self.data += data
        self.doc["bufferViews"].append(view)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, kind, component, fmt, target=None, bounds=False):
        flat = [c for v in values for c in (v if isinstance(v, list) else [v])]
        acc = {"bufferView": self.view(struct.pack("<%d%s" % (len(flat), fmt), *flat), target),
               "componentType": component, "count": len(values), "type": kind}
        if bounds:
            acc["min"] = [min(v[i] for v in values) for i in range(3)]
            acc["max"] = [max(v[i] for v in values) for i in range(3)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1


INDEX_TYPES = {1: (5121, "B"), 2: (5123, "H"), 4: (5125, "I")}


def add_mesh(doc, buf, name, mesh, material, index_bytes):
    attributes = {"POSITION": buf.accessor(mesh["pos"], "VEC3", 5126, "f", 34962, bounds=True)}
    if mesh["nor"]:
        attributes["NORMAL"] = buf.accessor(mesh["nor"], "VEC3", 5126, "f", 34962)
    if mesh["uv"]:
        attributes["TEXCOORD_0"] = buf.accessor(mesh["uv"], "VEC2", 5126, "f", 34962)
    prim = {"attributes": attributes, "material": material, "mode": 4}
    if mesh["idx"] is not None:
        component, fmt = INDEX_TYPES[index_bytes]
        prim["indices"] = buf.accessor(mesh["idx"], "SCALAR", component, fmt, 34963)
    doc["meshes"].append({"name": name, "primitives": [prim]})
    return len(doc["meshes"]) - 1


def new_doc():
    return {"asset": {"version": "2.0", "generator": "roomcast tests/models/gltf/make_models.py"},
            "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [], "meshes": [], "materials": [],
            "accessors": [], "bufferViews": [], "buffers": []}


def glb(doc, binary):
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    binary = bytes(binary) + b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body


# --- OBJ writing ------------------------------------------------------------


class Obj:
    """The same triangles as OBJ text: v (and vt, vn) per vertex, as placed."""

    def __init__(self, mtl):
        self.lines = ["# written by make_models.py: the same mesh as the glTF beside it", "mtllib " + mtl]
        self.nv = self.nt = self.nn = 0  # v, vt and vn written so far

    def add(self, mesh, world, material):
        nm, det = normal_matrix(world)
        for p in mesh["pos"]:
            self.lines.append("v %.9g %.9g %.9g" % tuple(f32(c) for c in apply(world, [f32(c) for c in p])))
        if mesh["uv"]:
            for u, v in mesh["uv"]:
                self.lines.append("vt %.9g %.9g" % (f32(u), 1 - f32(v)))
        if mesh["nor"]:
            for n in mesh["nor"]:
                self.lines.append("vn %.9g %.9g %.9g" % tuple(sum(nm[i][j] * f32(n[j]) for j in range(3)) for i in range(3)))
        self.lines.append("usemtl " + material)
        idx = mesh["idx"] if mesh["idx"] is not None else list(range(len(mesh["pos"])))
        for t in range(0, len(idx), 3):
            tri = idx[t:t + 3]
            if det < 0:  # a mirroring node: glTF turns the winding back
                tri = [tri[0], tri[2], tri[1]]
            corner = []
            for i in tri:
                t_index = str(self.nt + i + 1) if mesh["uv"] else ""
                n_index = str(self.nn + i + 1) if mesh["nor"] else ""
                corner.append("%d/%s/%s" % (self.nv + i + 1, t_index, n_index))
            self.lines.append("f " + " ".join(c.rstrip("/") for c in corner))
        self.nv += len(mesh["pos"])
        self.nt += len(mesh["pos"]) if mesh["uv"] else 0
        self.nn += len(mesh["pos"]) if mesh["nor"] else 0

    def text(self):
        return "\n".join(self.lines) + "\n"


def mtl(materials):
    out = ["# written by make_models.py"]
    for name, color, texture in materials:
        out += ["newmtl " + name, "Kd %.9g %.9g %.9g" % tuple(f32(c) for c in color)]
        if texture:
            out.append("map_Kd " + texture)
    return "\n".join(out) + "\n"


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def make_crate():
    texture = png(16, 16, crate_texture)
    doc = new_doc()
    buf = Buffer(doc, 0)
    color = [1.0, 0.85, 0.7]
    doc["materials"].append({"name": "crate", "pbrMetallicRoughness": {
        "baseColorFactor": color + [1.0], "baseColorTexture": {"index": 0}}})
    mesh = cube()
    doc["nodes"].append({"name": "crate", "mesh": add_mesh(doc, buf, "cube", mesh, 0, 2)})
    doc["images"] = [{"bufferView": buf.view(texture), "mimeType": "image/png"}]
    doc["textures"] = [{"source": 0}]
    doc["buffers"].append({"byteLength": (len(buf.data) + 3) // 4 * 4})
    write("crate.glb", glb(doc, buf.data))
    write("crate.png", texture)
    obj = Obj("crate.mtl")
    obj.add(mesh, translate([0, 0, 0]), "crate")
    write("crate.obj", obj.text())
    write("crate.mtl", mtl([("crate", color, "crate.png")]))


def make_tower():
    doc = new_doc()
    main, embedded = Buffer(doc, 0), Buffer(doc, 1)
    colors = [("stone", [0.8, 0.75, 0.7]), ("tile", [0.7, 0.25, 0.2]), ("wood", [0.55, 0.4, 0.25])]
    for name, c in colors:
        doc["materials"].append({"name": name, "pbrMetallicRoughness": {"baseColorFactor": c + [1.0]}})
    # Read, not drawn: the loader's one warning names these.
    doc["materials"][2]["pbrMetallicRoughness"]["metallicFactor"] = 0.0
    doc["materials"][2]["emissiveFactor"] = [0.1, 0.0, 0.0]
    meshes = {"block": block(), "roof": roof(), "slab": cube(1.0, with_uvs=False)}
    ids = {"block": add_mesh(doc, main, "block", meshes["block"], 0, 1),
           "roof": add_mesh(doc, main, "roof", meshes["roof"], 1, 0),
           "slab": add_mesh(doc, embedded, "slab", meshes["slab"], 2, 4)}
    # base (root, no mesh) -> block (scaled) -> roof (translated, rotated);
    # base -> slab (a matrix); base -> mirrored block (scale -1 on x).
    rot = axis_quat([0, 1, 0], 30)
    slab_m = mat_mul(translate([1.4, 0.1, 0.3]), mat_mul(quat_matrix(axis_quat([1, 0, 1], 20)), scale([0.9, 0.2, 0.6])))
    nodes = [
        {"name": "base", "translation": [0, 0, -0.2], "rotation": axis_quat([0, 1, 0], -15), "children": [1, 3, 4]},
        {"name": "block", "mesh": ids["block"], "scale": [1.2, 1.5, 1.0], "children": [2]},
        {"name": "roof", "mesh": ids["roof"], "translation": [0, 0.6, 0], "rotation": rot},
        {"name": "slab", "mesh": ids["slab"], "matrix": [slab_m[r][c] for c in range(4) for r in range(4)]},
        {"name": "mirror", "mesh": ids["block"], "translation": [-1.3, 0, 0.4], "scale": [-0.6, 0.8, 0.6]},
    ]
    doc["nodes"] = nodes
    doc["buffers"] = [{"uri": "tower.bin", "byteLength": len(main.data)},
                      {"uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(embedded.data)).decode(),
                       "byteLength": len(embedded.data)}]
    write("tower.gltf", json.dumps(doc, indent=1) + "\n")
    write("tower.bin", bytes(main.data))

    def world(i):
        n = nodes[i]
        if "matrix" in n:
            return [[n["matrix"][c * 4 + r] for c in range(4)] for r in range(4)]
        m = translate(n.get("translation", [0, 0, 0]))
        m = mat_mul(m, quat_matrix(n.get("rotation", [0, 0, 0, 1])))
        return mat_mul(m, scale(n.get("scale", [1, 1, 1])))

    base, blk = world(0), mat_mul(world(0), world(1))
    obj = Obj("tower.mtl")
    obj.add(meshes["block"], blk, "stone")
    obj.add(meshes["roof"], mat_mul(blk, world(2)), "tile")
    obj.add(meshes["slab"], mat_mul(base, world(3)), "wood")
    obj.add(meshes["block"], mat_mul(base, world(4)), "stone")
    write("tower.obj", obj.text())
    write("tower.mtl", mtl([(n, c, None) for n, c in colors]))


if __name__ == "__main__":
    make_crate()
    make_tower()
