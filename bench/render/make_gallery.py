#!/usr/bin/env python3
"""Writes the renderer benchmark's "gallery" level: over a million triangles.

    python3 bench/render/make_gallery.py [OUT_DIR]      # default OUT_DIR: <repo>/build/bench

Python 3 standard library only; the output is deterministic (the same bytes on
every run).  Files written into OUT_DIR:

    gallery.json         the level (roomcast-level, version 1)
    gallery_room.obj     the hall: floor, walls, ceiling, two dividing walls
    gallery_room.mtl     its materials
    gallery_plinth.obj   a plinth (0.9 x 0.7 x 0.9 m box, open at the bottom)

The level is a hall 8 m wide, 4 m high and 36 m long (x -4..4, z 0..-36),
split into three 12 m rooms by wall stubs and lintels that leave a 5 x 3.2 m
opening on the axis.  Each room has two rows of five plinths along its walls
carrying Stanford bunnies, Utah teapots and Suzannes, and four Spot cows on the
floor beside the aisle.  The spawn stands at the entrance looking down the
axis (-Z), so nearly every model is in the view frustum: frustum culling
cannot make the benchmark trivial.

The test models are not copied: the level points at them by a path relative
to OUT_DIR (tests/models of the repository, or --models DIR).  That path
leaves OUT_DIR, so roomcast-render needs `--root` set to a folder that holds
both; the script prints it (the deepest common ancestor).  glref has no root
and needs nothing.
"""

import argparse
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
DEFAULT_OUT = os.path.join(REPO, "build", "bench")
DEFAULT_MODELS = os.path.join(REPO, "tests", "models")

LEVEL_NAME = "gallery.json"
ROOM_NAME = "gallery_room"
PLINTH_NAME = "gallery_plinth"

# Hall dimensions (metres).
HALF_W = 4.0        # x from -4 to 4
HEIGHT = 4.0
LENGTH = 36.0       # z from 0 to -36
ROOM_LEN = 12.0     # three rooms
CELL = 0.5          # surface grid: lighting is per vertex
DIVIDER_T = 0.4     # thickness of the dividing walls
OPENING_HALF = 2.5  # the opening between rooms: x -2.5..2.5
LINTEL_Y = 3.2      # ... and y 0..3.2

PLINTH_W = 0.9
PLINTH_H = 0.7
PLINTH_X = 3.0      # plinth rows at x = +-3
COW_X = 1.5         # cows beside the aisle at x = +-1.5

# The test models: file, scale (so each stands ~0.5-1.0 m tall) and colour.
# Suzanne, Spot and the teapot's spout face +Z; the bunny looks along -X.
MODELS = {
    "bunny": ("stanford-bunny.obj", 6.0, "#d8cfc0"),    # 0.154 -> 0.92 m tall
    "teapot": ("teapot.obj", 0.17, "#8fb3d9"),          # 3.15 -> 0.54 m
    "suzanne": ("suzanne.obj", 0.35, "#d9a05b"),        # 1.97 -> 0.69 m
    "spot": ("spot.obj", 0.6, "#e8e4dc"),               # 1.69 -> 1.01 m
}

MATERIALS = [  # name, Kd
    ("floor_light", (0.62, 0.58, 0.52)),
    ("floor_dark", (0.36, 0.33, 0.30)),
    ("wall", (0.80, 0.78, 0.72)),
    ("ceiling", (0.88, 0.88, 0.86)),
    ("stone", (0.58, 0.58, 0.62)),
]


def fmt(x):
    """A short, deterministic decimal for OBJ/JSON numbers."""
    s = "%.4f" % x
    s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def rnd(x):
    return float(fmt(x))


# ---------------------------------------------------------------------------
# Geometry: subdivided rectangles written as explicit triangles
# ---------------------------------------------------------------------------


class Mesh:
    def __init__(self):
        self.verts = []                  # (x, y, z)
        self.faces = {}                  # material -> [(i, j, k)] (1-based)
        self.order = []                  # materials in first-use order

    def vertex(self, p):
        self.verts.append(p)
        return len(self.verts)

    def tri(self, mat, a, b, c):
        if mat not in self.faces:
            self.faces[mat] = []
            self.order.append(mat)
        self.faces[mat].append((a, b, c))

    def rect(self, origin, u, v, nu, nv, mat):
        """A grid of nu x nv cells spanning origin + s*u + t*v (s, t in 0..1).
        Triangles are wound counter-clockwise seen from the side u x v points
        to.  mat is a name or a function (i, j) -> name.  The rectangle gets its
        own vertices, so its computed normals are flat."""
        idx = {}
        for j in range(nv + 1):
            for i in range(nu + 1):
                s, t = i / nu, j / nv
                idx[i, j] = self.vertex(tuple(origin[k] + s * u[k] + t * v[k] for k in range(3)))
        for j in range(nv):
            for i in range(nu):
                m = mat(i, j) if callable(mat) else mat
                a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
                self.tri(m, a, b, c)
                self.tri(m, a, c, d)

    def triangles(self):
        return sum(len(f) for f in self.faces.values())

    def write(self, path, header, mtllib=None):
        lines = ["# " + h for h in header]
        if mtllib:
            lines.append("mtllib " + mtllib)
        lines.extend("v %s %s %s" % tuple(fmt(c) for c in p) for p in self.verts)
        for m in self.order:
            if mtllib:
                lines.append("usemtl " + m)
            lines.extend("f %d %d %d" % f for f in self.faces[m])
        write_text(path, "\n".join(lines) + "\n")


def cells(length):
    return max(1, int(round(length / CELL)))


def build_room():
    m = Mesh()
    W, H, L = 2 * HALF_W, HEIGHT, LENGTH

    def floor_mat(i, j):  # 1 m checker (two 0.5 m cells a tile)
        return "floor_light" if (i // 2 + j // 2) % 2 == 0 else "floor_dark"

    # Floor (normal +Y): u along +X, v along -Z  -> u x v = +Y.
    m.rect((-HALF_W, 0, 0), (W, 0, 0), (0, 0, -L), cells(W), cells(L), floor_mat)
    # Ceiling (normal -Y): u along -Z, v along +X -> -Y.
    m.rect((-HALF_W, H, 0), (0, 0, -L), (W, 0, 0), cells(L), cells(W), "ceiling")
    # Left wall x = -4 (normal +X): u along -Z, v along +Y -> +X.
    m.rect((-HALF_W, 0, 0), (0, 0, -L), (0, H, 0), cells(L), cells(H), "wall")
    # Right wall x = 4 (normal -X): u along +Y, v along -Z -> -X.
    m.rect((HALF_W, 0, 0), (0, H, 0), (0, 0, -L), cells(H), cells(L), "wall")
    # Entrance wall z = 0 (normal -Z): u along +Y, v along +X -> -Z.
    m.rect((-HALF_W, 0, 0), (0, H, 0), (W, 0, 0), cells(H), cells(W), "wall")
    # End wall z = -36 (normal +Z): u along +X, v along +Y -> +Z.
    m.rect((-HALF_W, 0, -L), (W, 0, 0), (0, H, 0), cells(W), cells(H), "wall")

    # Dividing walls between the rooms: two stubs and a lintel each.
    stub_w = HALF_W - OPENING_HALF
    for k in range(1, int(LENGTH / ROOM_LEN)):
        zc = -k * ROOM_LEN
        zf, zb = zc + DIVIDER_T / 2, zc - DIVIDER_T / 2   # front (+Z side), back
        for sx in (-1, 1):
            x0, x1 = sorted((sx * OPENING_HALF, sx * HALF_W))
            # Front face (normal +Z), back face (normal -Z).
            m.rect((x0, 0, zf), (x1 - x0, 0, 0), (0, H, 0), cells(stub_w), cells(H), "stone")
            m.rect((x0, 0, zb), (0, H, 0), (x1 - x0, 0, 0), cells(H), cells(stub_w), "stone")
            # Reveal at x = sx*2.5, facing the opening (normal -sx X).
            xr = sx * OPENING_HALF
            if sx > 0:   # normal -X: u along +Y, v along -Z
                m.rect((xr, 0, zf), (0, H, 0), (0, 0, -DIVIDER_T), cells(H), 1, "stone")
            else:        # normal +X: u along -Z, v along +Y
                m.rect((xr, 0, zf), (0, 0, -DIVIDER_T), (0, H, 0), 1, cells(H), "stone")
        # Lintel over the opening: front, back, underside (normal -Y).
        lw, lh = 2 * OPENING_HALF, H - LINTEL_Y
        m.rect((-OPENING_HALF, LINTEL_Y, zf), (lw, 0, 0), (0, lh, 0), cells(lw), cells(lh), "stone")
        m.rect((-OPENING_HALF, LINTEL_Y, zb), (0, lh, 0), (lw, 0, 0), cells(lh), cells(lw), "stone")
        m.rect((-OPENING_HALF, LINTEL_Y, zf), (0, 0, -DIVIDER_T), (lw, 0, 0), 1, cells(lw), "stone")
    return m


def build_plinth():
    m = Mesh()
    w, h = PLINTH_W / 2, PLINTH_H
    n = 2  # a little subdivision for the per-vertex lighting
    m.rect((-w, h, w), (2 * w, 0, 0), (0, 0, -2 * w), n, n, "p")     # top, +Y
    m.rect((-w, 0, w), (2 * w, 0, 0), (0, h, 0), n, n, "p")          # +Z
    m.rect((w, 0, -w), (-2 * w, 0, 0), (0, h, 0), n, n, "p")         # -Z
    m.rect((w, 0, w), (0, 0, -2 * w), (0, h, 0), n, n, "p")          # +X
    m.rect((-w, 0, -w), (0, 0, 2 * w), (0, h, 0), n, n, "p")         # -X
    return m


# ---------------------------------------------------------------------------
# Level
# ---------------------------------------------------------------------------


def count_obj_triangles(path):
    """Triangles after splitting every face into (n - 2), as a renderer would."""
    n = 0
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("f ") or line.startswith("f\t"):
                n += max(0, len(line.split()) - 3)
    return n


def camera(position, yaw, pitch):
    return {"position": [rnd(c) for c in position], "yaw": rnd(yaw), "pitch": rnd(pitch)}


def look_at(eye, target):
    dx, dy, dz = (target[i] - eye[i] for i in range(3))
    # forward = (-sin(yaw)cos(pitch), sin(pitch), -cos(yaw)cos(pitch))
    yaw = math.degrees(math.atan2(-dx, -dz))
    pitch = math.degrees(math.atan2(dy, math.hypot(dx, dz)))
    return camera(eye, yaw, pitch)


def build_level(model_rel, room_tris, plinth_tris, model_tris):
    models, placed = [], []
    tris = {"room": room_tris, "plinth": plinth_tris}
    tris.update(model_tris)
    counts = {}

    def add(kind, asset, position, yaw=0.0, scale=None, color=None, pivot=None):
        m = {"id": "m%d" % (len(models) + 1), "asset": asset,
             "position": [rnd(c) for c in position], "rotation": [0, rnd(yaw), 0]}
        if scale is not None:
            m["scale"] = rnd(scale)
        if color is not None:
            m["color"] = color
        if pivot is not None:
            m["pivot"] = pivot
        models.append(m)
        counts[kind] = counts.get(kind, 0) + 1
        placed.append((kind, position, yaw))

    add("room", ROOM_NAME + ".obj", (0, 0, 0), color="#ffffff", pivot="origin")

    # Plinths: 3 rooms x 2 sides x 5, at 3, 5, 7, 9, 11 m into each room.
    # Bunnies on every other plinth, staggered across the aisle (15 of 30);
    # the others alternate teapot / suzanne (8 and 7).
    plinths = []
    for r in range(int(LENGTH / ROOM_LEN)):
        for slot in range(5):
            z = -(r * ROOM_LEN + 3.0 + 2.0 * slot)
            for sx in (-1, 1):
                plinths.append((sx * PLINTH_X, z, sx, (r + slot + (sx > 0)) % 2 == 0))
    others = ["teapot", "suzanne"]
    k_other = 0
    for i, (x, z, sx, is_bunny) in enumerate(plinths):
        add("plinth", PLINTH_NAME + ".obj", (x, 0, z), color="#9a968e")
        if is_bunny:
            kind = "bunny"
        else:
            kind = others[k_other % 2]
            k_other += 1
        fname, scale, color = MODELS[kind]
        # Face the aisle, turned 30 degrees toward the entrance (+Z), with a
        # small deterministic variation.
        yaw = (-60.0 if sx > 0 else 60.0) + ((i * 37) % 21 - 10)
        if kind == "bunny":
            yaw += 90.0   # the bunny looks along -X in its file
        add(kind, model_rel + "/" + fname, (x, PLINTH_H, z), yaw, scale, color)

    # Cows on the floor beside the aisle: 2 per side per room, at 5 and 9 m.
    fname, scale, color = MODELS["spot"]
    for r in range(int(LENGTH / ROOM_LEN)):
        for j, off in enumerate((5.0, 9.0)):
            for sx in (-1, 1):
                z = -(r * ROOM_LEN + off)
                yaw = 180.0 + sx * (25.0 + 20.0 * ((r + j) % 2))   # walking toward the entrance
                add("spot", model_rel + "/" + fname, (sx * COW_X, 0, z), yaw, scale, color)

    total = sum(tris[k] * n for k, n in counts.items())

    spawn = camera((0.0, 1.7, -0.6), 0.0, -6.0)
    # Extra views: the far end looking back, and a close-up of one bunny
    # (few, large triangles on screen: fill-bound rather than vertex-bound).
    back = camera((0.0, 1.7, -LENGTH + 0.6), 180.0, -6.0)
    # The bunny on the left, 7 m in: stand 1.6 m in front of its face (-X in
    # its file, turned by its yaw), clear of the cows at 5 and 9 m.
    (bx, _, bz), byaw = [(p, y) for k, p, y in placed
                         if k == "bunny" and p[0] < 0 and p[2] == -7.0][0]
    face = (-math.cos(math.radians(byaw)), math.sin(math.radians(byaw)))
    eye = (bx + 1.6 * face[0], 1.3, bz + 1.6 * face[1])
    close = look_at(eye, (bx, PLINTH_H + 0.45, bz))

    level = {
        "format": "roomcast-level",
        "version": 1,
        "name": "gallery",
        "fov": 60,
        "background": "#202428",
        "ambient": 0.15,
        "spawn": spawn,
        "sun": {"direction": [-0.3, -1, -0.45], "power": 0.3, "color": "#fff4e0"},
        "lights": [
            {"id": "l%d" % (i + 1), "position": [0, 3.4, rnd(-(ROOM_LEN * i * 0.75 + 4.5))],
             "power": 12, "color": c}
            for i, c in enumerate(("#ffe8cc", "#e6ecff", "#fff4e8", "#ffe0c0"))
        ],
        "models": models,
    }
    views = [("spawn", spawn), ("back", back), ("bunny close-up", close)]
    return level, counts, tris, total, views


def level_json(level):
    """The level as JSON, one top-level field, light or model a line."""
    def one(v):
        return json.dumps(v, separators=(",", ":"))
    parts = []
    for k, v in level.items():
        if k in ("models", "lights"):
            body = ",\n".join("  " + one(x) for x in v)
            parts.append(' "%s":[\n%s]' % (k, body))
        else:
            parts.append(" %s:%s" % (one(k), one(v)))
    return "{\n" + ",\n".join(parts) + "\n}\n"


def write_text(path, text):
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def pose(c):
    return ",".join(fmt(v) for v in c["position"] + [c["yaw"], c["pitch"]])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", nargs="?", default=DEFAULT_OUT,
                    help="output folder (default: <repo>/build/bench)")
    ap.add_argument("--models", default=DEFAULT_MODELS,
                    help="the test models folder (default: <repo>/tests/models)")
    args = ap.parse_args()

    out = os.path.realpath(args.out)
    models_dir = os.path.realpath(args.models)
    for fname, _, _ in MODELS.values():
        if not os.path.isfile(os.path.join(models_dir, fname)):
            sys.exit("make_gallery: %s not found in %s" % (fname, models_dir))
    os.makedirs(out, exist_ok=True)
    model_rel = os.path.relpath(models_dir, out).replace(os.sep, "/")
    root = os.path.commonpath([out, models_dir])

    room = build_room()
    mtl = ["# gallery_room materials (written by bench/render/make_gallery.py)"]
    for name, kd in MATERIALS:
        mtl += ["", "newmtl " + name, "Kd %s %s %s" % tuple(fmt(c) for c in kd)]
    write_text(os.path.join(out, ROOM_NAME + ".mtl"), "\n".join(mtl) + "\n")
    room.write(os.path.join(out, ROOM_NAME + ".obj"),
               ["gallery hall, written by bench/render/make_gallery.py"], ROOM_NAME + ".mtl")
    plinth = build_plinth()
    plinth.write(os.path.join(out, PLINTH_NAME + ".obj"),
                 ["gallery plinth, written by bench/render/make_gallery.py"])

    model_tris = {k: count_obj_triangles(os.path.join(models_dir, v[0])) for k, v in MODELS.items()}
    level, counts, tris, total, views = build_level(model_rel, room.triangles(),
                                                    plinth.triangles(), model_tris)
    level_path = os.path.join(out, LEVEL_NAME)
    write_text(level_path, level_json(level))

    print("wrote %s (%d models, %d triangles)" % (level_path, len(level["models"]), total))
    for kind in ("room", "plinth", "bunny", "teapot", "suzanne", "spot"):
        print("  %-8s %3d x %6d = %8d" % (kind, counts[kind], tris[kind], counts[kind] * tris[kind]))
    print("views (--camera x,y,z,yaw,pitch):")
    for name, c in views:
        print("  %-15s %s" % (name, pose(c)))
    print("triangles: %d" % total)
    print("root: %s" % root)


if __name__ == "__main__":
    main()
