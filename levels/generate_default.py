#!/usr/bin/env python3
"""Generates roomcast's default level: levels/default.json and levels/assets/*.

    python3 levels/generate_default.py           # (re)write the level, print triangle counts
    python3 levels/generate_default.py --check   # verify the files on disk, write nothing

Everything is made here, procedurally, with the Python 3 standard library only
(zlib + struct for the PNGs).  The output is deterministic: running the script
twice gives byte-identical files.

The level (units metres, right-handed, +Y up, see docs/protocol.md):
four closed rooms in a 2x2 plan joined by four doorways, so one can walk round
in a loop:

            x = -8            x = 0             x = 7
    z = -7  +-----------------+-----------------+
            |  gallery        |  study          |
            |  (orbs, ring)  [d4] (table, lamp) |
            |                 |                 |
    z =  0  +------[d2]-------+-----[d3]--------+
            |  hall (spawn)   |  store          |
            |  (columns)     [d1] (crates,      |
            |                 |      barrels)   |
    z =  8  +-----------------+-----------------+

The building (house.obj) is one solid: a 15.2 x 3.4 x 15.2 m block with the
four rooms and the doorways carved out of it.  Its surface is the outside of
that block (faces wound outward) plus the inside of every room and doorway
(faces wound toward the room), so the walls are 0.2 m thick everywhere (see
the door reveals), floors and ceilings 0.2 m.  Inside surfaces are cut into a
grid of at most 0.5 m cells that is shared by every face (no T-junctions)
because lighting is evaluated per vertex: a coarse floor would miss the light
of a lamp hanging over its middle.
"""

import json
import math
import os
import struct
import sys
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ASSETS = os.path.join(HERE, "assets")
LEVEL_FILE = os.path.join(HERE, "default.json")
README_FILE = os.path.join(HERE, "README.md")

# ---------------------------------------------------------------------------
# Small vector helpers
# ---------------------------------------------------------------------------


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def length(a):
    return math.sqrt(dot(a, a))


def normalize(a):
    n = length(a)
    return (a[0] / n, a[1] / n, a[2] / n) if n > 0 else (0.0, 0.0, 0.0)


def newell(pts):
    """Unnormalised polygon normal (counter-clockwise = toward the viewer)."""
    n = [0.0, 0.0, 0.0]
    for i, p in enumerate(pts):
        q = pts[(i + 1) % len(pts)]
        n[0] += (p[1] - q[1]) * (p[2] + q[2])
        n[1] += (p[2] - q[2]) * (p[0] + q[0])
        n[2] += (p[0] - q[0]) * (p[1] + q[1])
    return tuple(n)


def fmt(x):
    """A coordinate as written to an OBJ: 4 decimals (0.1 mm), no '-0'."""
    s = "%.4f" % x
    s = s.rstrip("0").rstrip(".")
    if s in ("-0", ""):
        s = "0"
    return s


def fmt_n(x):
    s = "%.5f" % x
    s = s.rstrip("0").rstrip(".")
    if s in ("-0", ""):
        s = "0"
    return s


# ---------------------------------------------------------------------------
# Mesh: OBJ writer with per-material face groups and explicit normals
# ---------------------------------------------------------------------------


class Mesh:
    def __init__(self, name, comment):
        self.name = name
        self.comment = comment
        self.v, self.vmap = [], {}
        self.vn, self.nmap = [], {}
        self.vt, self.tmap = [], {}
        self.groups, self.order = {}, []
        self.mat = None
        self.materials = {}  # name -> (r, g, b)
        self.maps = {}  # name -> (texture file, uv(point) -> (u, v)) for textured materials

    def define(self, name, kd, texture=None, uv=None):
        """A material; a textured one names its image (map_Kd, beside the
        MTL) and the (u, v) of a point (metres) on its faces."""
        self.materials[name] = kd
        if texture:
            self.maps[name] = (texture, uv)

    def use(self, mat):
        assert mat in self.materials, mat
        self.mat = mat
        if mat not in self.groups:
            self.groups[mat] = []
            self.order.append(mat)

    @staticmethod
    def vkey(p):
        return (fmt(p[0]), fmt(p[1]), fmt(p[2]))

    def _v(self, key):
        i = self.vmap.get(key)
        if i is None:
            self.v.append(key)
            i = len(self.v)
            self.vmap[key] = i
        return i

    def _n(self, n):
        n = normalize(n)
        key = (fmt_n(n[0]), fmt_n(n[1]), fmt_n(n[2]))
        i = self.nmap.get(key)
        if i is None:
            self.vn.append(key)
            i = len(self.vn)
            self.nmap[key] = i
        return i

    def poly(self, pts, nrms, hint=None):
        """Adds a triangle or quad.  nrms: one normal per point, or a single
        normal for a flat face.  The vertex order is chosen so that the face is
        counter-clockwise seen from the side `hint` (default: the normals)
        points to.  Repeated points (a quad touching an axis) make a triangle;
        a non-planar quad becomes two triangles."""
        if isinstance(nrms[0], (int, float)):
            nrms = [nrms] * len(pts)
        if hint is None:
            hint = (0.0, 0.0, 0.0)
            for n in nrms:
                hint = add(hint, n)
        items = []
        for p, n in zip(pts, nrms):
            k = self.vkey(p)
            if items and items[-1][0] == k:
                continue
            items.append((k, p, n))
        while len(items) > 1 and items[0][0] == items[-1][0]:
            items.pop()
        if len(items) < 3:
            return
        g = newell([it[1] for it in items])
        if length(g) < 1e-12:
            return
        if dot(g, hint) < 0:
            items.reverse()
        if len(items) == 4:
            a, b, c, d = [it[1] for it in items]
            nrm = normalize(cross(sub(b, a), sub(c, a)))
            if abs(dot(sub(d, a), nrm)) > 1e-7:
                # Not planar: split along the shorter diagonal.
                if length(sub(c, a)) <= length(sub(d, b)):
                    tris = [(0, 1, 2), (0, 2, 3)]
                else:
                    tris = [(0, 1, 3), (1, 2, 3)]
                for t in tris:
                    self._emit([items[i] for i in t])
                return
        self._emit(items)

    def _t(self, uv):
        key = (fmt_n(uv[0]), fmt_n(uv[1]))
        i = self.tmap.get(key)
        if i is None:
            self.vt.append(key)
            i = len(self.vt)
            self.tmap[key] = i
        return i

    def _emit(self, items):
        if length(newell([it[1] for it in items])) < 1e-12:
            return
        textured = self.maps.get(self.mat)
        face = [(self._v(k), self._t(textured[1](p)) if textured else None, self._n(n)) for k, p, n in items]
        self.groups[self.mat].append(face)

    def triangles(self):
        return sum(len(f) - 2 for m in self.order for f in self.groups[m])

    def obj_text(self):
        out = ["# %s" % self.name, "# %s" % self.comment,
               "# Generated by levels/generate_default.py (roomcast); do not edit by hand.",
               "mtllib %s.mtl" % self.name, "o %s" % self.name]
        out += ["v %s %s %s" % k for k in self.v]
        out += ["vn %s %s %s" % k for k in self.vn]
        out += ["vt %s %s" % k for k in self.vt]
        for m in self.order:
            out.append("usemtl %s" % m)
            for f in self.groups[m]:
                out.append("f " + " ".join("%d/%s/%d" % (v, "" if t is None else t, n) for v, t, n in f))
        return "\n".join(out) + "\n"

    def mtl_text(self):
        out = ["# materials of %s.obj (generated by levels/generate_default.py)" % self.name]
        for m in self.order:
            kd = self.materials[m]
            out += ["", "newmtl %s" % m, "Kd %s %s %s" % tuple("%.3f" % c for c in kd)]
            if m in self.maps:
                out.append("map_Kd %s" % self.maps[m][0])
        return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------
# Primitives
# ---------------------------------------------------------------------------

IDENT = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))  # columns: local x, y, z axes


def rot_z_axes(deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return ((c, s, 0.0), (-s, c, 0.0), (0.0, 0.0, 1.0))


def apply(R, v):
    return (R[0][0] * v[0] + R[1][0] * v[1] + R[2][0] * v[2],
            R[0][1] * v[0] + R[1][1] * v[1] + R[2][1] * v[2],
            R[0][2] * v[0] + R[1][2] * v[1] + R[2][2] * v[2])


def rounded_box(m, mat, centre, half, r, seg=1, R=IDENT):
    """A box with its edges and corners rounded by radius r (seg steps per
    45 degrees of each face's share of the bevel; r = 0 gives a plain box)."""
    m.use(mat)
    inner = [h - r for h in half]
    assert min(inner) > 0

    def coords(i):
        if r == 0:
            return [-half[i], half[i]]
        lo = [-(inner[i] + r * math.tan(math.pi / 4 * (seg - k) / seg)) for k in range(seg + 1)]
        return lo + [-c for c in reversed(lo)]

    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        ub, uc = coords(b), coords(c)
        for s in (-1.0, 1.0):
            face_n = [0.0, 0.0, 0.0]
            face_n[a] = s
            hint = apply(R, face_n)

            def point(u, w):
                p = [0.0, 0.0, 0.0]
                p[a], p[b], p[c] = s * half[a], u, w
                if r == 0:
                    n = tuple(face_n)
                    q = p
                else:
                    q = [max(-inner[i], min(inner[i], p[i])) for i in range(3)]
                    n = normalize(sub(p, q))
                    q = add(q, mul(n, r))
                return add(centre, apply(R, q)), apply(R, n)

            for i in range(len(ub) - 1):
                for j in range(len(uc) - 1):
                    corners = [point(ub[i], uc[j]), point(ub[i + 1], uc[j]),
                               point(ub[i + 1], uc[j + 1]), point(ub[i], uc[j + 1])]
                    m.poly([p for p, n in corners], [n for p, n in corners], hint)


def lathe(m, mat, strips, segs, centre=(0.0, 0.0, 0.0)):
    """Surface of revolution about the vertical axis through `centre`.
    strips: list of polylines of (r, y) or (r, y, nr, ny) points.  Normals are
    smooth within a strip (creases between strips); without explicit normals a
    point's normal is its tangent turned clockwise, i.e. walk each profile
    with the solid on your left."""
    m.use(mat)
    for strip in strips:
        n2 = []
        for i, p in enumerate(strip):
            if len(p) == 4:
                n2.append((p[2], p[3]))
                continue
            a = strip[max(i - 1, 0)]
            b = strip[min(i + 1, len(strip) - 1)]
            tr, ty = b[0] - a[0], b[1] - a[1]
            ln = math.hypot(tr, ty)
            n2.append((ty / ln, -tr / ln))
        for i in range(len(strip) - 1):
            for j in range(segs):
                t0 = 2 * math.pi * j / segs
                t1 = 2 * math.pi * (j + 1) / segs
                pts, nrm = [], []
                for k, t in ((i, t0), (i, t1), (i + 1, t1), (i + 1, t0)):
                    r, y = strip[k][0], strip[k][1]
                    pts.append((centre[0] + r * math.cos(t), centre[1] + y, centre[2] + r * math.sin(t)))
                    nrm.append((n2[k][0] * math.cos(t), n2[k][1], n2[k][0] * math.sin(t)))
                m.poly(pts, nrm)


def polyline_strips(points):
    """Each segment of a polyline as its own strip (sharp creases)."""
    return [[points[i], points[i + 1]] for i in range(len(points) - 1)]


def arc(cr, cy, rad, a0, a1, steps):
    """Profile points on a circle (centre (cr, cy)) from angle a0 to a1 (degrees,
    0 = +r, 90 = +y), with exact outward normals."""
    out = []
    for k in range(steps + 1):
        a = math.radians(a0 + (a1 - a0) * k / steps)
        out.append((cr + rad * math.cos(a), cy + rad * math.sin(a), math.cos(a), math.sin(a)))
    return out


def sphere(m, mat, centre, rad, segs=32, rings=16):
    lathe(m, mat, [arc(0.0, 0.0, rad, -90, 90, rings)], segs, centre)


def torus_upright(m, mat, centre, big, small, segs=48, sides=16):
    """A torus standing in the XY plane (its hole looks along Z)."""
    m.use(mat)

    def pt(u, v):
        cu, su, cv, sv = math.cos(u), math.sin(u), math.cos(v), math.sin(v)
        n = (cv * cu, cv * su, sv)
        p = (centre[0] + (big + small * cv) * cu, centre[1] + (big + small * cv) * su, centre[2] + small * sv)
        return p, n

    for i in range(segs):
        for j in range(sides):
            u0, u1 = 2 * math.pi * i / segs, 2 * math.pi * (i + 1) / segs
            v0, v1 = 2 * math.pi * j / sides, 2 * math.pi * (j + 1) / sides
            c = [pt(u0, v0), pt(u1, v0), pt(u1, v1), pt(u0, v1)]
            m.poly([p for p, n in c], [n for p, n in c])


# ---------------------------------------------------------------------------
# The building
# ---------------------------------------------------------------------------

# Everything in centimetres (integers, so the shared grid is exact).
HT = 10          # half wall thickness
HEIGHT = 300     # floor to ceiling
SLAB = 20        # floor and roof slab thickness
OUTER = (-810, 710, -710, 810)  # x0, x1, z0, z1 of the block

ROOMS = [
    # name, x range, z range, floor pattern, materials
    dict(name="hall", x=(-790, -10), z=(10, 790), pattern="checker100",
         floor_a=(0.80, 0.72, 0.58), floor_b=(0.62, 0.36, 0.26),
         wall=(0.87, 0.81, 0.69), dado=(0.56, 0.42, 0.30), ceiling=(0.56, 0.54, 0.51)),
    dict(name="store", x=(10, 690), z=(10, 790), pattern="planks",
         floor_a=(0.58, 0.42, 0.27), floor_b=(0.49, 0.34, 0.21),
         wall=(0.62, 0.69, 0.76), dado=(0.36, 0.43, 0.52), ceiling=(0.50, 0.52, 0.54)),
    dict(name="gallery", x=(-790, -10), z=(-690, -10), pattern="checker100",
         floor_a=(0.84, 0.85, 0.82), floor_b=(0.28, 0.33, 0.31),
         wall=(0.56, 0.69, 0.56), dado=(0.30, 0.41, 0.33), ceiling=(0.55, 0.57, 0.54)),
    dict(name="study", x=(10, 690), z=(-690, -10), pattern="checker50",
         floor_a=(0.74, 0.66, 0.52), floor_b=(0.36, 0.24, 0.20),
         wall=(0.74, 0.47, 0.41), dado=(0.43, 0.26, 0.22), ceiling=(0.57, 0.52, 0.46)),
]

DOORS = [
    # axis: the wall is the plane <axis> = at; the opening spans lo..hi along
    # the other horizontal axis and 0..h in y.
    dict(name="hall-store", axis="x", at=0, lo=330, hi=470, h=220, rooms=("hall", "store")),
    dict(name="hall-gallery", axis="z", at=0, lo=-500, hi=-300, h=240, rooms=("hall", "gallery")),
    dict(name="store-study", axis="z", at=0, lo=290, hi=410, h=220, rooms=("store", "study")),
    dict(name="gallery-study", axis="x", at=0, lo=-410, hi=-290, h=220, rooms=("gallery", "study")),
]

DADO = 100  # the lower, darker band of every wall ends at 1 m


def room(name):
    return next(r for r in ROOMS if r["name"] == name)


def breaks():
    xs = set(range(-800, 701, 50))
    zs = set(range(-700, 801, 50))
    for r in ROOMS:
        xs.update(r["x"])
        zs.update(r["z"])
    for d in DOORS:
        along = zs if d["axis"] == "x" else xs
        across = xs if d["axis"] == "x" else zs
        along.update((d["lo"], d["hi"]))
        across.update((d["at"] - HT, d["at"] + HT))
    ys = set(range(0, HEIGHT + 1, 50)) | {DADO} | {d["h"] for d in DOORS}
    return sorted(xs), sorted(ys), sorted(zs)


XB, YB, ZB = breaks()
AXIS_BREAKS = (XB, YB, ZB)


def between(bs, lo, hi):
    out = [b for b in bs if lo <= b <= hi]
    assert out[0] == lo and out[-1] == hi, (lo, hi)
    return out


def grid_face(m, fixed, at, ua, ur, va, vr, normal, matfn, hole=lambda u, v: False):
    """Flat face <fixed axis> = at, cut by the shared grid over ur (axis ua)
    and vr (axis va); cells for which hole(u, v) is true are left out."""
    us = between(AXIS_BREAKS[ua], *ur)
    vs = between(AXIS_BREAKS[va], *vr)
    for i in range(len(us) - 1):
        for j in range(len(vs) - 1):
            uc, vc = (us[i] + us[i + 1]) / 2, (vs[j] + vs[j + 1]) / 2
            if hole(uc, vc):
                continue
            m.use(matfn(uc, vc))
            pts = []
            for u, v in ((us[i], vs[j]), (us[i + 1], vs[j]), (us[i + 1], vs[j + 1]), (us[i], vs[j + 1])):
                p = [0.0, 0.0, 0.0]
                p[fixed], p[ua], p[va] = at / 100, u / 100, v / 100
                pts.append(tuple(p))
            m.poly(pts, normal)


def floor_material(r, x, z):
    n = r["name"]
    if r["pattern"] == "checker100":
        odd = (math.floor(x / 100) + math.floor(z / 100)) % 2
    elif r["pattern"] == "checker50":
        odd = (math.floor(x / 50) + math.floor(z / 50)) % 2
    else:  # planks: 0.5 m wide boards running along x
        odd = math.floor(z / 50) % 2
    return "%s_floor_%s" % (n, "b" if odd else "a")


def make_house():
    m = Mesh("house", "the building: four rooms, doorways, walls 0.2 m thick")
    # Floors in 1 m tiles, walls above the dado plastered: (u, v) in metres.
    floor_uv = lambda p: (p[0], -p[2])
    wall_uv = lambda p: (p[0] + p[2], p[1])
    for r in ROOMS:
        n = r["name"]
        for k in ("floor_a", "floor_b"):
            m.define("%s_%s" % (n, k), r[k], "tile.png", floor_uv)
        if TEXTURED_WALLS:
            m.define("%s_wall" % n, r["wall"], "plaster.png", wall_uv)
        for k in ("dado", "ceiling") if TEXTURED_WALLS else ("wall", "dado", "ceiling"):
            m.define("%s_%s" % (n, k), r[k])
    px0, px1 = [c / 100 for c in PAINTING["x"]]
    py0, py1 = [c / 100 for c in PAINTING["y"]]
    m.define("painting", (1.0, 1.0, 1.0), "painting.png",
             lambda p: ((p[0] - px0) / (px1 - px0), (p[1] - py0) / (py1 - py0)))
    m.define("door_frame", (0.42, 0.29, 0.18))
    m.define("threshold", (0.52, 0.50, 0.47))
    m.define("exterior", (0.62, 0.60, 0.56))
    m.define("roof", (0.46, 0.30, 0.25))
    m.define("underside", (0.30, 0.30, 0.30))

    X, Y, Z = 0, 1, 2
    for r in ROOMS:
        n = r["name"]
        x0, x1 = r["x"]
        z0, z1 = r["z"]
        wall_mat = lambda u, v, n=n: "%s_%s" % (n, "dado" if v < DADO else "wall")

        def north_wall_mat(u, v, n=n, wall_mat=wall_mat):
            if (n == PAINTING["room"] and PAINTING["x"][0] < u < PAINTING["x"][1] and
                    PAINTING["y"][0] < v < PAINTING["y"][1]):
                return "painting"
            return wall_mat(u, v)
        grid_face(m, Y, 0, X, (x0, x1), Z, (z0, z1), (0, 1, 0), lambda u, v, r=r: floor_material(r, u, v))
        grid_face(m, Y, HEIGHT, X, (x0, x1), Z, (z0, z1), (0, -1, 0), lambda u, v, n=n: n + "_ceiling")

        def holes(axis, plane):
            ds = [d for d in DOORS if d["axis"] == axis and d["at"] == plane]
            return lambda u, v: any(d["lo"] < u < d["hi"] and v < d["h"] for d in ds)

        grid_face(m, X, x0, Z, (z0, z1), Y, (0, HEIGHT), (1, 0, 0), wall_mat, holes("x", x0 - HT))
        grid_face(m, X, x1, Z, (z0, z1), Y, (0, HEIGHT), (-1, 0, 0), wall_mat, holes("x", x1 + HT))
        grid_face(m, Z, z0, X, (x0, x1), Y, (0, HEIGHT), (0, 0, 1), north_wall_mat, holes("z", z0 - HT))
        grid_face(m, Z, z1, X, (x0, x1), Y, (0, HEIGHT), (0, 0, -1), wall_mat, holes("z", z1 + HT))

    frame = lambda u, v: "door_frame"
    sill = lambda u, v: "threshold"
    for d in DOORS:
        a0, a1 = d["at"] - HT, d["at"] + HT
        if d["axis"] == "x":   # wall across x, opening along z
            grid_face(m, Z, d["lo"], X, (a0, a1), Y, (0, d["h"]), (0, 0, 1), frame)
            grid_face(m, Z, d["hi"], X, (a0, a1), Y, (0, d["h"]), (0, 0, -1), frame)
            grid_face(m, Y, d["h"], X, (a0, a1), Z, (d["lo"], d["hi"]), (0, -1, 0), frame)
            grid_face(m, Y, 0, X, (a0, a1), Z, (d["lo"], d["hi"]), (0, 1, 0), sill)
        else:                  # wall across z, opening along x
            grid_face(m, X, d["lo"], Z, (a0, a1), Y, (0, d["h"]), (1, 0, 0), frame)
            grid_face(m, X, d["hi"], Z, (a0, a1), Y, (0, d["h"]), (-1, 0, 0), frame)
            grid_face(m, Y, d["h"], X, (d["lo"], d["hi"]), Z, (a0, a1), (0, -1, 0), frame)
            grid_face(m, Y, 0, X, (d["lo"], d["hi"]), Z, (a0, a1), (0, 1, 0), sill)

    # The outside of the block: only the sun and ambient light reach it (the
    # lamps are inside, behind these faces), so one quad per side is enough.
    ox0, ox1, oz0, oz1 = [c / 100 for c in OUTER]
    y0, y1 = -SLAB / 100, (HEIGHT + SLAB) / 100
    c = [(x, y, z) for x in (ox0, ox1) for y in (y0, y1) for z in (oz0, oz1)]
    # c index = 4*ix + 2*iy + iz
    sides = [
        ("exterior", (-1, 0, 0), [0, 1, 3, 2]), ("exterior", (1, 0, 0), [4, 5, 7, 6]),
        ("exterior", (0, 0, -1), [0, 2, 6, 4]), ("exterior", (0, 0, 1), [1, 3, 7, 5]),
        ("underside", (0, -1, 0), [0, 1, 5, 4]), ("roof", (0, 1, 0), [2, 3, 7, 6]),
    ]
    for mat, nrm, idx in sides:
        m.use(mat)
        m.poly([c[i] for i in idx], nrm)
    return m


def house_is_air(p):
    """The plan as a solid: True where a point (metres) is in a room, in a
    doorway or outside the block."""
    x, y, z = [c * 100 for c in p]
    if not (OUTER[0] < x < OUTER[1] and -SLAB < y < HEIGHT + SLAB and OUTER[2] < z < OUTER[3]):
        return True
    for r in ROOMS:
        if r["x"][0] < x < r["x"][1] and r["z"][0] < z < r["z"][1] and 0 < y < HEIGHT:
            return True
    for d in DOORS:
        u, w = (x, z) if d["axis"] == "x" else (z, x)
        if d["at"] - HT < u < d["at"] + HT and d["lo"] < w < d["hi"] and 0 < y < d["h"]:
            return True
    return False


# ---------------------------------------------------------------------------
# Decor (each sits on y = 0, centred on the Y axis)
# ---------------------------------------------------------------------------


def make_column():
    m = Mesh("column", "a column: square plinth, torus base, tapering shaft, echinus and abacus; 2.98 m")
    m.define("plinth", (0.78, 0.75, 0.71))
    m.define("stone", (0.93, 0.91, 0.87))
    rounded_box(m, "plinth", (0, 0.08, 0), (0.36, 0.08, 0.36), 0.02, 2)
    shaft = []
    for k in range(13):   # entasis: slightly thinner toward the top
        t = k / 12
        shaft.append((0.26 - 0.045 * t * t, 0.27 + (2.58 - 0.27) * t))
    strips = [
        arc(0.31, 0.215, 0.055, -90, 90, 8),              # torus of the base
        [(0.31, 0.27), (0.26, 0.27)],                     # step in to the shaft
        shaft,
        arc(0.215, 2.57, 0.025, -90, 90, 4),              # astragal ring
        [(0.215 + 0.115 * (1 - math.cos(math.radians(a))), 2.62 + 0.22 * math.sin(math.radians(a)))
         for a in range(0, 91, 15)],                      # echinus
    ]
    strips[4] = [(0.205, 2.575)] + strips[4]   # starts inside the astragal
    lathe(m, "stone", strips, 32)
    rounded_box(m, "plinth", (0, 2.91, 0), (0.36, 0.07, 0.36), 0.02, 2)
    return m


def make_crate():
    m = Mesh("crate", "a 1 m wooden crate: bevelled frame boards, braced sides, inset panels")
    m.define("frame", (0.62, 0.44, 0.26))
    m.define("panel", (0.80, 0.62, 0.40))
    rounded_box(m, "panel", (0, 0.5, 0), (0.46, 0.46, 0.46), 0, 1)
    for sx in (-1, 1):
        for sz in (-1, 1):
            rounded_box(m, "frame", (0.45 * sx, 0.5, 0.45 * sz), (0.05, 0.5, 0.05), 0.012, 1)
    for y in (0.05, 0.95):
        for s in (-1, 1):
            rounded_box(m, "frame", (0, y, 0.45 * s), (0.40, 0.05, 0.05), 0.012, 1)
            rounded_box(m, "frame", (0.45 * s, y, 0), (0.05, 0.05, 0.40), 0.012, 1)
    # Diagonal braces on the four sides, their ends buried in the frame.
    for s in (-1, 1):
        R = rot_z_axes(45 * s)
        rounded_box(m, "frame", (0, 0.5, 0.472 * s), (0.60, 0.045, 0.018), 0.008, 1, R)
        Rx = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))  # local x -> world -z
        R2 = tuple(apply(Rx, col) for col in rot_z_axes(45 * s))
        rounded_box(m, "frame", (0.472 * s, 0.5, 0), (0.60, 0.045, 0.018), 0.008, 1, R2)
    return m


def make_barrel():
    m = Mesh("barrel", "a barrel: bulging staves, recessed lid, four iron hoops")
    m.define("wood", (0.56, 0.37, 0.21))
    m.define("lid", (0.48, 0.31, 0.18))
    m.define("iron", (0.26, 0.26, 0.28))

    def rad(y):
        return 0.30 + 0.055 * math.sin(math.pi * y)

    staves = [(rad(k / 12), k / 12) for k in range(13)]
    lathe(m, "wood", polyline_strips([(0, 0), (0.30, 0)]) + [staves] +
          polyline_strips([(0.30, 1.0), (0.28, 1.0), (0.28, 0.975)]), 20)
    lathe(m, "lid", [[(0.28, 0.975), (0, 0.975)]], 20)
    for yc in (0.1, 0.3, 0.7, 0.9):
        ro = rad(yc) + 0.008
        ri = rad(yc) - 0.01
        lathe(m, "iron", polyline_strips([(ri, yc - 0.025), (ro, yc - 0.025), (ro, yc + 0.025), (ri, yc + 0.025)]), 20)
    return m


def make_table():
    m = Mesh("table", "a 1.6 x 0.9 m table with turned legs; top at 0.76 m")
    m.define("top", (0.62, 0.42, 0.25))
    m.define("wood", (0.46, 0.29, 0.17))
    rounded_box(m, "top", (0, 0.73, 0), (0.80, 0.03, 0.45), 0.015, 2)
    rounded_box(m, "wood", (0, 0.645, 0.37), (0.66, 0.055, 0.015), 0.006, 1)
    rounded_box(m, "wood", (0, 0.645, -0.37), (0.66, 0.055, 0.015), 0.006, 1)
    rounded_box(m, "wood", (0.70, 0.645, 0), (0.015, 0.055, 0.31), 0.006, 1)
    rounded_box(m, "wood", (-0.70, 0.645, 0), (0.015, 0.055, 0.31), 0.006, 1)
    leg = [(0.030, 0.0), (0.040, 0.06), (0.034, 0.14), (0.026, 0.30), (0.030, 0.42), (0.040, 0.50),
           (0.044, 0.56), (0.044, 0.70)]
    for sx in (-1, 1):
        for sz in (-1, 1):
            lathe(m, "wood", [[(0, 0), (0.030, 0)], leg], 12, (0.70 * sx, 0, 0.37 * sz))
    return m


def make_chair():
    m = Mesh("chair", "a chair facing +Z (its back toward -Z); seat at 0.47 m")
    m.define("wood", (0.50, 0.32, 0.19))
    m.define("seat", (0.66, 0.46, 0.28))
    rounded_box(m, "seat", (0, 0.45, 0), (0.23, 0.025, 0.22), 0.01, 1)
    for sx in (-1, 1):
        rounded_box(m, "wood", (0.19 * sx, 0.2125, 0.18), (0.02, 0.2125, 0.02), 0.006, 1)
        rounded_box(m, "wood", (0.19 * sx, 0.49, -0.19), (0.02, 0.49, 0.02), 0.006, 1)
    for y in (0.66, 0.80, 0.94):
        rounded_box(m, "wood", (0, y, -0.19), (0.17, 0.03, 0.012), 0.005, 1)
    for sx in (-1, 1):   # side stretchers between the front and back legs
        rounded_box(m, "wood", (0.19 * sx, 0.15, -0.005), (0.012, 0.015, 0.175), 0.004, 1)
    return m


def plinth(m, mat):
    """A 0.98 m square plinth for sculptures; returns the height of its top."""
    rounded_box(m, mat, (0, 0.04, 0), (0.30, 0.04, 0.30), 0.012, 1)
    rounded_box(m, mat, (0, 0.49, 0), (0.25, 0.41, 0.25), 0.012, 1)
    rounded_box(m, mat, (0, 0.94, 0), (0.30, 0.04, 0.30), 0.012, 1)
    return 0.98


def make_stairs():
    """Walking has somewhere to climb: five 0.17 m steps, 0.3 m deep and
    1.2 m wide, up to a raised floor 1.1 m deep, 1.6 m wide and 1.02 m high
    (the sixth riser), which leaves 1.98 m under the 3 m ceiling.  Solid
    blocks from the floor up, rising toward +x (placed turned, toward -x).
    The raised floor stands against the west wall; the steps face the walk."""
    m = Mesh("stairs", "five 0.17 m steps up to a raised floor 1.02 m high")
    m.define("tread", (0.62, 0.50, 0.38))
    for i in range(5):
        top = 0.17 * (i + 1)
        rounded_box(m, "tread", (-1.15 + 0.3 * i, top / 2, 0), (0.15, top / 2, 0.6), 0)
    rounded_box(m, "tread", (0.75, 0.51, 0), (0.55, 0.51, 0.8), 0)
    return m


def make_podium():
    """A 0.6 m block: a step too high to climb (the walker's limit is 0.35 m)."""
    m = Mesh("podium", "a 1 m square block 0.6 m high, too high to step onto")
    m.define("stone", (0.70, 0.68, 0.64))
    rounded_box(m, "stone", (0, 0.3, 0), (0.5, 0.3, 0.5), 0)
    return m


def make_orb():
    m = Mesh("orb", "a sphere on a collar on a square plinth; 1.60 m")
    m.define("marble", (0.88, 0.87, 0.83))
    m.define("orb", (0.96, 0.84, 0.52))
    top = plinth(m, "marble")
    lathe(m, "marble", polyline_strips([(0.13, top), (0.13, top + 0.04), (0.10, top + 0.06), (0.0, top + 0.06)]), 32)
    sphere(m, "orb", (0, top + 0.04 + 0.28, 0), 0.28, 32, 16)
    return m


def make_ring():
    m = Mesh("ring", "an upright torus (hole along Z) in a cradle on a square plinth; 2.06 m")
    m.define("marble", (0.88, 0.87, 0.83))
    m.define("bronze", (0.72, 0.50, 0.30))
    top = plinth(m, "marble")
    rounded_box(m, "bronze", (0, top + 0.04, 0), (0.12, 0.04, 0.10), 0.01, 1)
    torus_upright(m, "bronze", (0, top + 0.06 + 0.42 + 0.09, 0), 0.42, 0.09, 48, 16)
    return m


def make_lamp():
    m = Mesh("lamp", "a floor lamp: base, pole, bulb and a cone shade with wall thickness; 1.70 m")
    m.define("brass", (0.72, 0.56, 0.31))
    m.define("shade", (0.96, 0.89, 0.72))
    m.define("bulb", (1.0, 0.97, 0.88))
    lathe(m, "brass", polyline_strips([(0, 0), (0.18, 0), (0.18, 0.025)]) +
          [[(0.18, 0.025), (0.14, 0.05), (0.06, 0.065), (0.02, 0.08)], [(0.02, 0.08), (0.015, 0.08)]] +
          [[(0.015, 0.08), (0.015, 1.40)], [(0.015, 1.40), (0, 1.40)]], 24)
    lathe(m, "shade", polyline_strips([(0.21, 1.30), (0.22, 1.30), (0.13, 1.70), (0.12, 1.70), (0.21, 1.30)]), 32)
    sphere(m, "bulb", (0, 1.45, 0), 0.05, 16, 8)
    return m


def make_pendant():
    m = Mesh("pendant", "a ceiling lamp: canopy, cord, bulb and a cone shade; hangs 0.70 m")
    m.define("metal", (0.22, 0.22, 0.24))
    m.define("shade", (0.92, 0.92, 0.90))
    m.define("bulb", (1.0, 0.97, 0.88))
    # canopy (its top touches the ceiling and is left open) and cord
    lathe(m, "metal", polyline_strips([(0.008, 0.66), (0.07, 0.66), (0.07, 0.70)]), 24)
    lathe(m, "metal", [[(0.008, 0.22), (0.008, 0.66)]], 8)
    # shade: a cone shell, 1 cm thick, open below
    lathe(m, "shade", polyline_strips([(0.25, 0.0), (0.26, 0.0), (0.065, 0.22), (0.0, 0.22)]) +
          polyline_strips([(0.0, 0.21), (0.055, 0.21), (0.25, 0.0)]), 32)
    sphere(m, "bulb", (0, 0.12, 0), 0.045, 16, 8)
    return m


# ---------------------------------------------------------------------------
# Sprite textures (RGBA pixel art)
# ---------------------------------------------------------------------------


def png_bytes(w, h, rows):
    """rows: h lists of w (r, g, b, a) tuples, or of (r, g, b) for an opaque RGB image."""
    raw = b"".join(b"\x00" + bytes(c for px in row for c in px) for row in rows)
    colour_type = 6 if len(rows[0][0]) == 4 else 2

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour_type, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


class Canvas:
    def __init__(self, w, h):
        self.w, self.h = w, h
        self.px = [[(0, 0, 0, 0) for _ in range(w)] for _ in range(h)]

    def fill(self, inside, colour):
        """Paints every pixel whose centre satisfies inside(x, y)."""
        for y in range(self.h):
            for x in range(self.w):
                if inside(x + 0.5, y + 0.5):
                    self.px[y][x] = tuple(colour) + (255,)

    def outline(self, colour):
        """Recolours the opaque pixels that touch a transparent one (or the edge)."""
        edge = []
        for y in range(self.h):
            for x in range(self.w):
                if self.px[y][x][3] == 0:
                    continue
                for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    nx, ny = x + dx, y + dy
                    if not (0 <= nx < self.w and 0 <= ny < self.h) or self.px[ny][nx][3] == 0:
                        edge.append((x, y))
                        break
        for x, y in edge:
            self.px[y][x] = tuple(colour) + (255,)

    def png(self):
        return png_bytes(self.w, self.h, self.px)


def ellipse(cx, cy, rx, ry):
    return lambda x, y: ((x - cx) / rx) ** 2 + ((y - cy) / ry) ** 2 <= 1.0


def rect(x0, y0, x1, y1):
    return lambda x, y: x0 <= x < x1 and y0 <= y < y1


def union(*fs):
    return lambda x, y: any(f(x, y) for f in fs)


def ghost_png():
    c = Canvas(48, 64)

    def body(x, y):
        if ellipse(24, 22, 18, 18)(x, y) and y <= 22:
            return True
        if 6 <= x < 42 and 22 <= y:
            bottom = 57 - 5 * abs(math.sin(math.pi * (x - 6) / 9))
            return y <= bottom
        return False

    c.fill(body, (226, 234, 252))
    c.fill(lambda x, y: body(x, y) and (x > 33 or (x - 24) ** 2 + (y - 22) ** 2 > 15 ** 2 and x > 24),
           (190, 202, 236))
    c.outline((62, 72, 120))
    for ex in (17, 31):
        c.fill(ellipse(ex, 25, 3.2, 5.0), (24, 24, 44))
        c.fill(ellipse(ex - 1, 23, 1.1, 1.5), (255, 255, 255))
    c.fill(ellipse(24, 37, 3.0, 3.6), (40, 30, 60))
    c.fill(ellipse(11.5, 32, 2.5, 1.5), (246, 170, 190))
    c.fill(ellipse(36.5, 32, 2.5, 1.5), (246, 170, 190))
    return c.png()


def robot_png():
    c = Canvas(48, 64)
    metal, dark, trim = (168, 176, 190), (86, 104, 142), (60, 66, 80)
    c.fill(rect(23, 3, 25, 10), trim)                     # antenna
    c.fill(rect(12, 9, 36, 28), metal)                    # head
    c.fill(rect(20, 28, 28, 31), trim)                    # neck
    c.fill(rect(8, 31, 40, 51), dark)                     # body
    c.fill(rect(3, 32, 8, 47), metal)                     # arms
    c.fill(rect(40, 32, 45, 47), metal)
    c.fill(rect(13, 51, 21, 60), metal)                   # legs
    c.fill(rect(27, 51, 35, 60), metal)
    c.fill(rect(11, 60, 22, 64), trim)                    # feet
    c.fill(rect(26, 60, 37, 64), trim)
    c.outline((34, 38, 50))
    c.fill(ellipse(24, 3.5, 2.6, 2.6), (230, 50, 40))     # antenna light
    c.fill(rect(15, 13, 33, 22), (28, 38, 60))            # visor
    c.fill(rect(18, 16, 22, 19), (90, 232, 255))          # eyes
    c.fill(rect(26, 16, 30, 19), (90, 232, 255))
    c.fill(rect(18, 24, 30, 26), (60, 66, 80))            # mouth grille
    c.fill(rect(13, 35, 35, 46), (120, 140, 180))         # chest panel
    for i, col in enumerate(((250, 90, 70), (250, 210, 70), (90, 220, 120))):
        c.fill(rect(16 + 6 * i, 38, 20 + 6 * i, 42), col)
    c.fill(rect(4, 45, 7, 47), (60, 66, 80))              # hands
    c.fill(rect(41, 45, 44, 47), (60, 66, 80))
    return c.png()


def flame_png():
    c = Canvas(32, 48)

    def drop(scale, cy_off):
        cy, rad, tip = 33 + cy_off, 12 * scale, 33 + cy_off - 31 * scale

        def f(x, y):
            wob = 1.8 * math.sin((y - tip) / 5.0) * scale
            dx = x - 16 - wob
            if y >= cy:
                return dx * dx + (y - cy) ** 2 <= rad * rad
            if y < tip:
                return False
            hw = rad * ((y - tip) / (cy - tip)) ** 0.9
            return abs(dx) <= hw
        return f

    c.fill(drop(1.0, 0), (226, 74, 24))
    c.outline((120, 28, 10))
    c.fill(drop(0.68, 3), (255, 150, 36))
    c.fill(drop(0.38, 5), (255, 232, 128))
    return c.png()


def banner_png():
    c = Canvas(40, 64)

    def cloth(x, y):
        if not (5 <= x < 35 and 4 <= y):
            return False
        return y <= 50 + 10 * abs(x - 20) / 15

    c.fill(cloth, (176, 30, 42))
    c.outline((230, 186, 70))
    c.fill(lambda x, y: cloth(x, y) and not cloth(x - 2, y) or cloth(x, y) and not cloth(x + 2, y),
           (230, 186, 70))
    c.fill(lambda x, y: abs(x - 20) + abs(y - 27) <= 10, (230, 186, 70))
    c.fill(lambda x, y: abs(x - 20) + abs(y - 27) <= 7, (120, 20, 32))
    c.fill(ellipse(20, 27, 3.2, 3.2), (240, 210, 110))
    c.fill(rect(8, 12, 32, 14), (230, 186, 70))
    c.fill(rect(8, 41, 32, 43), (230, 186, 70))
    c.fill(rect(1, 1, 39, 4), (104, 66, 30))             # rod
    c.fill(ellipse(1.5, 2.5, 1.6, 2.2), (200, 160, 60))
    c.fill(ellipse(38.5, 2.5, 1.6, 2.2), (200, 160, 60))
    return c.png()


# ---------------------------------------------------------------------------
# Model textures (opaque RGB, map_Kd of house.mtl): small, so that most of
# what a camera in a room sees is magnified (one mip level, the cheap case)
# ---------------------------------------------------------------------------


def noise(seed, w, h, cell):
    """Smooth value noise in [0, 1) on a w x h grid that wraps (so the
    texture repeats without a seam), from a lattice of `cell` texels."""
    rnd = [[((x * 73856093) ^ (y * 19349663) ^ (seed * 83492791)) % 1000 / 1000.0
            for x in range(w // cell)] for y in range(h // cell)]
    nx, ny = w // cell, h // cell

    def at(x, y):
        fx, fy = x / cell, y / cell
        x0, y0 = int(fx), int(fy)
        tx, ty = fx - x0, fy - y0
        tx, ty = tx * tx * (3 - 2 * tx), ty * ty * (3 - 2 * ty)
        a = rnd[y0 % ny][x0 % nx] + (rnd[y0 % ny][(x0 + 1) % nx] - rnd[y0 % ny][x0 % nx]) * tx
        b = rnd[(y0 + 1) % ny][x0 % nx] + (rnd[(y0 + 1) % ny][(x0 + 1) % nx] - rnd[(y0 + 1) % ny][x0 % nx]) * tx
        return a + (b - a) * ty
    return at


def rgb_png(w, h, colour):
    """An opaque image: colour(x, y) gives each pixel's (r, g, b) in 0..1."""
    rows = [[tuple(max(0, min(255, int(round(255 * c)))) for c in colour(x, y)) for x in range(w)]
            for y in range(h)]
    return png_bytes(w, h, rows)


def tile_png():
    """A 1 m floor tile, 32 x 32: mottled stone with a grout line round it."""
    n1, n2 = noise(1, 32, 32, 8), noise(2, 32, 32, 4)

    def colour(x, y):
        if x == 0 or y == 0:
            return (0.55, 0.53, 0.50)
        t = 0.86 + 0.10 * n1(x, y) + 0.04 * n2(x, y)
        return (t, t * 0.98, t * 0.95)
    return rgb_png(32, 32, colour)


def plaster_png():
    """1 m of plastered wall, 32 x 32: a faint mottle."""
    n1, n2 = noise(3, 32, 32, 16), noise(4, 32, 32, 4)
    return rgb_png(32, 32, lambda x, y: (0.90 + 0.06 * n1(x, y) + 0.04 * n2(x, y),) * 3)


def painting_png():
    """A 1.5 x 1 m landscape in a gilt frame, 96 x 64."""
    w, h = 96, 64
    hills = noise(5, 96, 64, 16)

    def colour(x, y):
        if x < 4 or y < 4 or x >= w - 4 or y >= h - 4:
            edge = min(x, y, w - 1 - x, h - 1 - y)
            return (0.62 + 0.08 * edge, 0.46 + 0.07 * edge, 0.16 + 0.03 * edge)
        ridge = 36 + 10 * math.sin(x / 11.0) + 6 * hills(x, 20)
        if y < ridge:                       # sky, lighter toward the horizon
            t = y / ridge
            sky = (0.42 + 0.40 * t, 0.60 + 0.28 * t, 0.86 + 0.08 * t)
            if (x - 70) ** 2 + (y - 16) ** 2 < 36:
                return (1.0, 0.90, 0.60)    # the sun
            return sky
        t = (y - ridge) / (h - ridge)
        g = 0.7 * hills(x, y) + 0.3
        return (0.20 + 0.15 * g, 0.42 + 0.20 * g - 0.1 * t, 0.16 + 0.08 * g)
    return rgb_png(w, h, colour)


# Plaster above the dado; False leaves the walls plain, the first thing to
# drop if the level goes over its render budget (docs/performance.md
# "Textured models").
TEXTURED_WALLS = True

MODEL_TEXTURES = [("tile", tile_png, (32, 32)), ("painting", painting_png, (96, 64))]
if TEXTURED_WALLS:
    MODEL_TEXTURES.append(("plaster", plaster_png, (32, 32)))

# The painting, on the hall's north wall (z = 0.1, facing the spawn), in
# cells of the shared grid (cm): x from -250 to -100, y from 150 to 250.
PAINTING = dict(x=(-250, -100), y=(150, 250), room="hall")


# ---------------------------------------------------------------------------
# The level
# ---------------------------------------------------------------------------

ASSET_MAKERS = [
    ("house", make_house), ("column", make_column), ("crate", make_crate), ("barrel", make_barrel),
    ("table", make_table), ("chair", make_chair), ("orb", make_orb), ("ring", make_ring),
    ("lamp", make_lamp), ("pendant", make_pendant),
    ("stairs", make_stairs), ("podium", make_podium),
]

TEXTURES = [("ghost", ghost_png, (48, 64)), ("robot", robot_png, (48, 64)),
            ("flame", flame_png, (32, 48)), ("banner", banner_png, (40, 64))]

PENDANT_Y = 2.30   # bottom of the pendant shades (their tops touch the 3 m ceiling)
LIGHT_Y = 2.22     # the lamps' lights, just below the shades

# asset, position, rotation about Y, scale, colour (pivot "base" unless noted)
PLACEMENTS = [
    ("house", (0, 0, 0), 0, 1, "#ffffff", "origin"),
    # hall: four columns framing the walk from the spawn to the gallery doorway
    ("column", (-6.4, 0, 2.6), 0, 1, "#f4efe6", None),
    ("column", (-1.6, 0, 2.6), 0, 1, "#f4efe6", None),
    ("column", (-6.4, 0, 5.4), 45, 1, "#f4efe6", None),
    ("column", (-1.6, 0, 5.4), 45, 1, "#f4efe6", None),
    ("barrel", (-7.35, 0, 7.35), 0, 1, "#ffffff", None),
    ("barrel", (-6.6, 0, 7.45), 0, 0.9, "#e8d8c8", None),
    ("orb", (-0.75, 0, 0.75), 0, 0.8, "#ffffff", None),
    ("pendant", (-4.0, PENDANT_Y, 4.0), 0, 1, "#fff2dc", None),
    # store: crates and barrels along the walls, the walk x = 3.5 kept clear
    ("crate", (5.9, 0, 7.0), 0, 1, "#ffffff", None),
    ("crate", (5.9, 1.0, 7.0), 25, 0.8, "#f0e0c8", None),
    ("crate", (4.75, 0, 7.15), -12, 0.9, "#e0d0b8", None),
    ("crate", (6.2, 0, 4.9), 8, 1, "#d8c8a8", None),
    ("crate", (1.0, 0, 7.15), 20, 0.7, "#ffffff", None),
    ("barrel", (0.85, 0, 0.85), 0, 1, "#ffffff", None),
    ("barrel", (1.65, 0, 0.7), 0, 1, "#d8c8b8", None),
    ("barrel", (6.3, 0, 1.0), 0, 1, "#ffffff", None),
    ("barrel", (6.35, 0, 2.05), 0, 0.9, "#c8b8a8", None),
    ("pendant", (3.5, PENDANT_Y, 4.0), 0, 1, "#dfe8ff", None),
    # gallery: sculptures on plinths
    ("ring", (-4.0, 0, -5.6), 0, 1, "#ffffff", None),
    ("orb", (-6.6, 0, -5.7), 0, 1, "#ffffff", None),
    ("orb", (-1.4, 0, -5.7), 0, 1, "#c8e0ff", None),
    ("orb", (-7.0, 0, -1.0), 0, 0.8, "#ffd0c0", None),
    ("ring", (-1.0, 0, -1.1), 90, 0.75, "#d0ffd8", None),
    ("pendant", (-4.0, PENDANT_Y, -3.5), 0, 1, "#e8fff0", None),
    # study: a table with chairs, a floor lamp in the corner
    ("table", (3.5, 0, -5.3), 0, 1, "#ffffff", None),
    ("chair", (3.0, 0, -4.45), 180, 1, "#ffffff", None),
    ("chair", (4.1, 0, -4.45), 190, 1, "#ffffff", None),
    ("chair", (2.35, 0, -5.3), 90, 1, "#f0d8c0", None),
    ("chair", (4.65, 0, -5.3), -90, 1, "#f0d8c0", None),
    ("lamp", (6.3, 0, -6.3), 0, 1, "#ffffff", None),
    ("barrel", (0.8, 0, -6.3), 0, 0.8, "#ffffff", None),
    ("crate", (6.25, 0, -1.0), 35, 0.6, "#ffffff", None),
    ("pendant", (3.5, PENDANT_Y, -3.5), 0, 1, "#ffe8cc", None),
] + [
    # store: stairs up to a raised floor by the south wall, a block too high to step onto
    ("stairs", (1.45, 0, 5.8), 180, 1, "#ffffff", None),
    ("podium", (5.0, 0, 2.5), 0, 1, "#ffffff", None),
]

LIGHTS = [
    ((-4.0, LIGHT_Y, 4.0), 7.0, "#ffe8cc"),    # hall, warm
    ((3.5, LIGHT_Y, 4.0), 7.0, "#dce6ff"),     # store, cool
    ((-4.0, LIGHT_Y, -3.5), 7.0, "#f4fff4"),   # gallery, neutral-green
    ((3.5, LIGHT_Y, -3.5), 6.5, "#ffe2bc"),    # study, warm
    ((6.3, 1.38, -6.3), 1.5, "#ffb070"),       # the study's floor lamp, orange
]

SPRITES = [
    # texture, position, size, target, speed, loop, billboard, yaw
    ("ghost", (-4.0, 0.15, 5.0), (1.05, 1.4), (-4.0, 0.15, -2.2), 0.8, True, True, 0),   # hall <-> gallery
    ("robot", (3.5, 0, 6.5), (0.9, 1.2), (3.5, 0, -2.0), 1.0, True, True, 0),            # store <-> study
    ("flame", (-6.8, 0.35, -3.5), (0.6, 0.9), (5.6, 0.35, -3.5), 1.2, True, True, 0),     # gallery <-> study
    ("banner", (-6.6, 0.8, 0.16), (1.0, 1.6), None, 1.0, False, False, 0),                # hall, on the north wall
]

VIEWS = [
    ((-4, 1.7, 7, 0, -6), "the spawn: the hall's columns, the gallery through the wide doorway"),
    ((-6.5, 1.7, 4, -90, -5), "hall looking east, the store through its doorway"),
    ((1, 1.7, 1.2, -135, -10), "store: crates (one stacked) in the far corner, barrels"),
    ((-7.5, 1.7, -3.5, -90, -5), "gallery: sculptures, the study through its doorway, the hall on the right"),
    ((0.8, 1.7, -0.8, -42, -10), "study: table and chairs, the floor lamp in the corner"),
]

SPAWN = dict(position=(-4.0, 1.7, 7.0), yaw=0, pitch=-6)
SUN = dict(direction=(-0.4, -1, -0.25), power=0.35, color="#fff2dc")
AMBIENT = 0.2


def num(x):
    x = round(float(x), 4)
    return int(x) if x == int(x) else x


def vec(v):
    return [num(c) for c in v]


def level_document():
    lights = [{"id": "l%d" % (i + 1), "position": vec(p), "power": num(w), "color": c}
              for i, (p, w, c) in enumerate(LIGHTS)]
    models = []
    for i, (asset, pos, ry, s, colour, pivot) in enumerate(PLACEMENTS):
        models.append({"id": "m%d" % (i + 1), "asset": "assets/%s.obj" % asset, "position": vec(pos),
                       "rotation": vec((0, ry, 0)), "scale": vec((s, s, s)), "color": colour,
                       "pivot": pivot or "base", "backface_cull": False})
    sprites = []
    for i, (tex, pos, size, target, speed, loop, bb, yaw) in enumerate(SPRITES):
        sprites.append({"id": "s%d" % (i + 1), "texture": "assets/%s.png" % tex, "position": vec(pos),
                        "size": vec(size), "target": vec(target) if target else None, "speed": num(speed),
                        "loop": loop, "billboard": bb, "yaw": num(yaw)})
    return {
        "format": "roomcast-level", "version": 1, "name": "default",
        "fov": 60, "background": "#202428", "ambient": num(AMBIENT),
        "spawn": {"position": vec(SPAWN["position"]), "yaw": num(SPAWN["yaw"]), "pitch": num(SPAWN["pitch"])},
        "sun": {"direction": vec(SUN["direction"]), "power": num(SUN["power"]), "color": SUN["color"]},
        "lights": lights, "models": models, "sprites": sprites,
    }


def write(path, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    kw = {} if isinstance(data, bytes) else {"encoding": "utf-8", "newline": "\n"}
    with open(path, mode, **kw) as f:
        f.write(data)


def readme_text(tri, uses):
    rows = ["| asset | triangles | instances | in the level |", "|---|---:|---:|---:|"]
    total = 0
    for name, _ in ASSET_MAKERS:
        n = uses.get(name, 0)
        total += tri[name] * n
        rows.append("| `assets/%s.obj` | %d | %d | %d |" % (name, tri[name], n, tri[name] * n))
    rows.append("| **total** | | %d | **%d** |" % (sum(uses.values()), total))
    tex = ", ".join("`assets/%s.png` (%dx%d)" % (n, w, h) for n, _, (w, h) in TEXTURES)
    sp = SPAWN["position"]
    return """# Levels

`default.json` is roomcast's default level. **Everything in this folder is
written by `generate_default.py`** (Python 3 standard library only): the level
file, every OBJ/MTL under `assets/`, every sprite and model texture PNG and this README. All of
it is the project's own, made procedurally; nothing is copied from elsewhere.
Don't edit the outputs by hand; change the script and regenerate:

```sh
python3 levels/generate_default.py           # rewrites default.json, assets/*, README.md
python3 levels/generate_default.py --check   # verifies the files on disk (writes nothing)
```

The output is deterministic (running the script twice gives identical bytes).
`--check` parses every OBJ back (indices valid, faces are triangles or planar
convex quads, materials defined), checks that the building is closed and
consistently wound (every edge used once in each direction, every face facing
air), that every doorway is open and every other stretch of wall is solid,
and that sprite paths, decor and lights stay inside the rooms.

## What the level contains

Four closed rooms, 3 m high, in a 2x2 plan (x from -8.1 to 7.1, z from -7.1
to 8.1), joined by four doorways so one can walk round in a loop:

| room | interior (x, z) | doorways | contents |
|---|---|---|---|
| hall (spawn) | -7.9..-0.1, 0.1..7.9 | store (x=0, z 3.3..4.7), gallery (z=0, x -5..-3, 2.4 m high) | 4 columns, barrels, an orb, a banner sprite |
| store | 0.1..6.9, 0.1..7.9 | hall, study (z=0, x 2.9..4.1) | crates (one stacked), barrels |
| gallery | -7.9..-0.1, -6.9..-0.1 | hall, study (x=0, z -4.1..-2.9) | a ring sculpture, orbs, a small ring |
| study | 0.1..6.9, -6.9..-0.1 | store, gallery | a table, four chairs, a floor lamp, a barrel, a crate |

- `assets/house.obj`: the building as one solid block with the rooms and
  doorways carved out (walls 0.2 m thick, floor and roof slabs 0.2 m). Faces
  are wound counter-clockwise seen from the air side: from inside the rooms
  and doorways, and from outside the block. Each room has its own floor
  (checkered or planks, two materials), wall, dado (lower 1 m of the walls)
  and ceiling colours; door reveals are wood, thresholds stone. The inside is
  cut into a shared grid of at most 0.5 m cells (no T-junctions) because the
  lighting is per vertex. Placed with `pivot: "origin"`. The floors are
  textured (`map_Kd`, `vt` in metres): every room's floor materials tint the
  same 1 m stone tile, `assets/tile.png` (32x32), so the pattern stays; the
  hall's north wall has a painting, `assets/painting.png` (96x64), on a
  1.5 x 1 m patch of its grid (x -2.5..-1, y 1.5..2.5). Walls are left plain:
  textured walls cost too much of the 8 ms frame budget
  (docs/performance.md, "Textured models").
- Decor, each sitting on y = 0 and centred on the Y axis (default pivot
  `base`), with explicit `vn` normals: `column` (2.98 m, just under the
  ceiling), `crate` (1 m, bevelled frame, braces), `barrel`, `table`,
  `chair`, `orb` (sphere on a plinth), `ring` (upright torus on a plinth),
  `lamp` (floor lamp), `pendant` (ceiling lamp, placed with its bottom at
  y = 2.3 so its top touches the ceiling). Instances are rotated about Y,
  scaled and tinted with `color`.
- Lights: one under each room's pendant (y = 2.22, power %s-%s, warm in the
  hall and study, cool in the store) and a dim orange one in the study's
  floor lamp: 5 point lights (`glref` handles up to 7). Sun
  `[-0.4,-1,-0.25]`, power 0.35; ambient 0.2.
- Sprites, drawn as pixel art on a transparent background: a ghost
  patrolling from the hall through the wide doorway into the gallery, a robot
  from the store into the study, a flame from the gallery through its doorway
  across the study (all `loop: true`), and a banner fixed on the hall's north
  wall (`billboard: false`, yaw 0, `target: null`). Textures: %s.
- Spawn: [%s, %s, %s], yaw %s, pitch %s: in the hall, eye height 1.7 m, looking
  between the columns through the gallery doorway.

## Views

Camera poses (`x,y,z,yaw,pitch`) that show each room, e.g.
`glref render levels/default.json --camera -7.5,1.7,-3.5,-90,-5 --out gallery.png`
(`glref` draws no sprites):

%s

## Triangle counts

Per asset (after splitting quads, as a renderer would) and as placed:

%s
""" % (num(min(l[1] for l in LIGHTS[:4])), num(max(l[1] for l in LIGHTS[:4])), tex, num(sp[0]), num(sp[1]), num(sp[2]), SPAWN["yaw"], SPAWN["pitch"],
       "\n".join("- `%s`: %s" % (",".join(str(num(c)) for c in pose), what) for pose, what in VIEWS),
       "\n".join(rows))


def generate():
    os.makedirs(ASSETS, exist_ok=True)
    tri = {}
    for name, maker in ASSET_MAKERS:
        m = maker()
        write(os.path.join(ASSETS, name + ".obj"), m.obj_text())
        write(os.path.join(ASSETS, name + ".mtl"), m.mtl_text())
        tri[name] = m.triangles()
    for name, maker, _ in TEXTURES + MODEL_TEXTURES:
        write(os.path.join(ASSETS, name + ".png"), maker())
    doc = level_document()
    write(LEVEL_FILE, json.dumps(doc, indent=2) + "\n")
    uses = {}
    for p in PLACEMENTS:
        uses[p[0]] = uses.get(p[0], 0) + 1
    write(README_FILE, readme_text(tri, uses))
    total = 0
    print("%-10s %9s %5s %9s" % ("asset", "triangles", "uses", "in level"))
    for name, _ in ASSET_MAKERS:
        n = uses.get(name, 0)
        total += tri[name] * n
        print("%-10s %9d %5d %9d" % (name, tri[name], n, tri[name] * n))
    print("%-10s %9s %5d %9d" % ("total", "", sum(uses.values()), total))


# ---------------------------------------------------------------------------
# --check: verify the files on disk
# ---------------------------------------------------------------------------


def read_obj(path):
    vs, ns, faces, mats, used = [], [], [], set(), set()
    mtllib = None
    cur = None
    with open(path, encoding="utf-8") as f:
        for ln, line in enumerate(f, 1):
            t = line.split()
            if not t or t[0].startswith("#"):
                continue
            if t[0] == "v":
                vs.append(tuple(float(c) for c in t[1:4]))
            elif t[0] == "vn":
                ns.append(tuple(float(c) for c in t[1:4]))
            elif t[0] == "mtllib":
                mtllib = t[1]
            elif t[0] == "usemtl":
                cur = t[1]
                used.add(cur)
            elif t[0] == "f":
                idx = []
                for c in t[1:]:
                    parts = c.split("/")
                    vi = int(parts[0])
                    ni = int(parts[2]) if len(parts) > 2 and parts[2] else None
                    idx.append((vi, ni))
                faces.append((ln, idx, cur))
    if mtllib:
        with open(os.path.join(os.path.dirname(path), mtllib), encoding="utf-8") as f:
            for line in f:
                t = line.split()
                if t and t[0] == "newmtl":
                    mats.add(t[1])
    return vs, ns, faces, mats, used


def seg_hits(p, q, tris):
    """Number of triangles the segment p-q crosses (Moller-Trumbore)."""
    d = sub(q, p)
    hits = 0
    for a, b, c in tris:
        e1, e2 = sub(b, a), sub(c, a)
        h = cross(d, e2)
        det = dot(e1, h)
        if abs(det) < 1e-12:
            continue
        inv = 1.0 / det
        s = sub(p, a)
        u = dot(s, h) * inv
        if u < 0 or u > 1:
            continue
        qv = cross(s, e1)
        v = dot(d, qv) * inv
        if v < 0 or u + v > 1:
            continue
        t = dot(e2, qv) * inv
        if 0 <= t <= 1:
            hits += 1
    return hits


def instance_box(asset_box, pos, ry, s):
    """World AABB (x0, x1, y0, y1, z0, z1) of an instance with pivot base."""
    (x0, y0, z0), (x1, y1, z1) = asset_box
    px, pz = (x0 + x1) / 2, (z0 + z1) / 2
    a = math.radians(ry)
    xs, zs = [], []
    for x in (x0, x1):
        for z in (z0, z1):
            lx, lz = (x - px) * s, (z - pz) * s
            xs.append(pos[0] + lx * math.cos(a) + lz * math.sin(a))
            zs.append(pos[2] - lx * math.sin(a) + lz * math.cos(a))
    return (min(xs), max(xs), pos[1], pos[1] + (y1 - y0) * s, min(zs), max(zs))


def room_of(x, z, margin=0.0):
    for r in ROOMS:
        if (r["x"][0] / 100 + margin <= x <= r["x"][1] / 100 - margin and
                r["z"][0] / 100 + margin <= z <= r["z"][1] / 100 - margin):
            return r["name"]
    return None


def check():
    problems = []

    def bad(msg):
        problems.append(msg)
        print("PROBLEM:", msg)

    doc = json.load(open(LEVEL_FILE, encoding="utf-8"))
    keys = list(doc)
    if keys != ["format", "version", "name", "fov", "background", "ambient", "spawn", "sun", "lights",
                "models", "sprites"]:
        bad("level keys out of order: %s" % keys)
    boxes, tris_of, total = {}, {}, 0
    house_tris = None
    for name, _ in ASSET_MAKERS:
        path = os.path.join(ASSETS, name + ".obj")
        vs, ns, faces, mats, used = read_obj(path)
        ntri = 0
        world_tris = []
        for ln, idx, mat in faces:
            if len(idx) not in (3, 4):
                bad("%s:%d: face with %d vertices" % (name, ln, len(idx)))
            for vi, ni in idx:
                if not 1 <= vi <= len(vs):
                    bad("%s:%d: vertex index %d out of range" % (name, ln, vi))
                if ni is not None and not 1 <= ni <= len(ns):
                    bad("%s:%d: normal index %d out of range" % (name, ln, ni))
            pts = [vs[vi - 1] for vi, _ in idx]
            g = newell(pts)
            if length(g) < 1e-9:
                bad("%s:%d: degenerate face" % (name, ln))
                continue
            gn = normalize(g)
            if len(pts) == 4:
                dev = abs(dot(sub(pts[3], pts[0]), normalize(cross(sub(pts[1], pts[0]), sub(pts[2], pts[0])))))
                if dev > 5e-4:
                    bad("%s:%d: quad not planar (%.5f m)" % (name, ln, dev))
                for i in range(4):
                    e0 = sub(pts[(i + 1) % 4], pts[i])
                    e1 = sub(pts[(i + 2) % 4], pts[(i + 1) % 4])
                    if dot(cross(e0, e1), gn) <= 0:
                        bad("%s:%d: quad not convex" % (name, ln))
                        break
            # vn should agree with the winding (front = the side the normals face)
            nsum = (0.0, 0.0, 0.0)
            for vi, ni in idx:
                if ni is not None:
                    nsum = add(nsum, ns[ni - 1])
            if length(nsum) > 0 and dot(normalize(nsum), gn) < 0.2:
                bad("%s:%d: winding disagrees with the vn normals" % (name, ln))
            if mat not in mats:
                bad("%s:%d: material %s not in the MTL" % (name, ln, mat))
            ntri += len(idx) - 2
            world_tris.append((pts[0], pts[1], pts[2]))
            if len(pts) == 4:
                world_tris.append((pts[0], pts[2], pts[3]))
        lo = tuple(min(v[i] for v in vs) for i in range(3))
        hi = tuple(max(v[i] for v in vs) for i in range(3))
        boxes[name] = (lo, hi)
        tris_of[name] = ntri
        if name != "house":
            if abs(lo[1]) > 1e-9 or abs(lo[0] + hi[0]) > 2e-4 or abs(lo[2] + hi[2]) > 2e-4:
                bad("%s: not standing on y=0 centred on the Y axis: %s %s" % (name, lo, hi))
        else:
            house_tris = world_tris
            # closed and consistently oriented: each directed edge exactly once, and its reverse
            edges = {}
            for ln, idx, mat in faces:
                vi = [i for i, _ in idx]
                for k in range(len(vi)):
                    e = (vi[k], vi[(k + 1) % len(vi)])
                    edges[e] = edges.get(e, 0) + 1
            for (a, b), n in edges.items():
                if n != 1 or edges.get((b, a)) != 1:
                    bad("house: edge %s-%s used %d times, reverse %s" % (vs[a - 1], vs[b - 1], n, edges.get((b, a))))
                    break
            # every face has air in front of it and solid behind it
            for ln, idx, mat in faces:
                pts = [vs[vi - 1] for vi, _ in idx]
                c = mul(add(add(pts[0], pts[1]), add(pts[2], pts[-1])), 0.25)
                n = normalize(newell(pts))
                if not house_is_air(add(c, mul(n, 0.01))) or house_is_air(sub(c, mul(n, 0.01))):
                    bad("house:%d: face does not face the air side" % ln)
                    break
        print("%-10s %6d triangles, %6d v, bbox %s .. %s" % (name, ntri, len(vs),
                                                             tuple(round(c, 4) for c in lo),
                                                             tuple(round(c, 4) for c in hi)))

    # Doorways open; walls elsewhere solid; rooms closed on every side.
    centre = {r["name"]: ((r["x"][0] + r["x"][1]) / 200, 1.2, (r["z"][0] + r["z"][1]) / 200) for r in ROOMS}
    for d in DOORS:
        mid = (d["lo"] + d["hi"]) / 200
        at = d["at"] / 100
        door = (at, 1.0, mid) if d["axis"] == "x" else (mid, 1.0, at)
        a, b = centre[d["rooms"][0]], centre[d["rooms"][1]]
        for y in (0.1, 1.0, d["h"] / 100 - 0.1):
            dp = (door[0], y, door[2])
            if seg_hits((a[0], y, a[2]), dp, house_tris) or seg_hits(dp, (b[0], y, b[2]), house_tris):
                bad("doorway %s is blocked at y=%.2f" % (d["name"], y))
        for off in (-1.5, 1.5):   # beside the door, the same wall must be solid
            p = (door[0], 1.0, door[2] + off) if d["axis"] == "x" else (door[0] + off, 1.0, door[2])
            q0 = sub(p, (0.5, 0, 0)) if d["axis"] == "x" else sub(p, (0, 0, 0.5))
            q1 = add(p, (0.5, 0, 0)) if d["axis"] == "x" else add(p, (0, 0, 0.5))
            if seg_hits(q0, q1, house_tris) < 2:
                bad("wall beside doorway %s is not solid" % d["name"])
        above = (door[0], d["h"] / 100 + 0.3, door[2])
        q0 = sub(above, (0.5, 0, 0)) if d["axis"] == "x" else sub(above, (0, 0, 0.5))
        q1 = add(above, (0.5, 0, 0)) if d["axis"] == "x" else add(above, (0, 0, 0.5))
        if seg_hits(q0, q1, house_tris) < 2:
            bad("no lintel above doorway %s" % d["name"])
    for r in ROOMS:
        c = centre[r["name"]]
        n_doors = sum(1 for d in DOORS if r["name"] in d["rooms"])
        open_dirs = 0
        for k in range(72):
            a = 2 * math.pi * k / 72
            far = add(c, (30 * math.cos(a), 0, 30 * math.sin(a)))
            if seg_hits(c, far, house_tris) == 0:
                open_dirs += 1
        if open_dirs:
            bad("room %s: %d horizontal rays escape the building" % (r["name"], open_dirs))
        for dy in (-30, 30):
            if seg_hits(c, add(c, (0, dy, 0)), house_tris) == 0:
                bad("room %s: open above or below" % r["name"])
        print("room %-8s closed on all sides, %d doorways" % (r["name"], n_doors))

    # Instances inside rooms, lights inside rooms, sprite paths clear.
    inst = []
    for mo in doc["models"]:
        name = os.path.splitext(os.path.basename(mo["asset"]))[0]
        if name == "house":
            continue
        s = mo["scale"][0]
        b = instance_box(boxes[name], mo["position"], mo["rotation"][1], s)
        inst.append((mo["id"], name, b))
        rn = room_of(b[0], b[4]) 
        if rn is None or rn != room_of(b[1], b[5]) or b[3] > 3.0 + 1e-6 or b[2] < -1e-9:
            bad("model %s (%s) is not inside one room: %s" % (mo["id"], name, [round(v, 3) for v in b]))
    for i in range(len(inst)):
        for j in range(i + 1, len(inst)):
            a, b = inst[i][2], inst[j][2]
            ov = all(a[2 * k] < b[2 * k + 1] - 1e-6 and b[2 * k] < a[2 * k + 1] - 1e-6 for k in range(3))
            if ov:
                bad("models %s (%s) and %s (%s) overlap" % (inst[i][0], inst[i][1], inst[j][0], inst[j][1]))
    for li in doc["lights"]:
        p = li["position"]
        if room_of(p[0], p[2], 0.1) is None or not 0 < p[1] < 3:
            bad("light %s is not inside a room" % li["id"])
    for sp in doc["sprites"]:
        p0 = sp["position"]
        p1 = sp["target"] or p0
        w, h = sp["size"]
        for y in (p0[1] + 0.05, p0[1] + h / 2, p0[1] + h - 0.05):
            for side in (-1, 0, 1):
                d = normalize(sub(p1, p0)) if sp["target"] else (1, 0, 0)
                perp = (-d[2] * w / 2 * side, 0, d[0] * w / 2 * side)
                a = add((p0[0], y, p0[2]), perp)
                b = add((p1[0], y, p1[2]), perp)
                if sp["target"] and seg_hits(a, b, house_tris):
                    bad("sprite %s: its path crosses a wall" % sp["id"])
        if room_of(p0[0], p0[2]) is None or room_of(p1[0], p1[2]) is None:
            bad("sprite %s: starts or ends outside the rooms" % sp["id"])
        if sp["target"]:
            xs0, xs1 = min(p0[0], p1[0]) - w / 2, max(p0[0], p1[0]) + w / 2
            zs0, zs1 = min(p0[2], p1[2]) - w / 2, max(p0[2], p1[2]) + w / 2
            for iid, name, b in inst:
                if b[0] < xs1 and xs0 < b[1] and b[4] < zs1 and zs0 < b[5] and b[2] < p0[1] + h and p0[1] < b[3]:
                    bad("sprite %s walks into model %s (%s)" % (sp["id"], iid, name))
            print("sprite %s (%s): %s -> %s, %.1f m at %s m/s" % (sp["id"], sp["texture"], p0, p1,
                                                                 length(sub(p1, p0)), sp["speed"]))
        else:
            print("sprite %s (%s): fixed at %s, yaw %s" % (sp["id"], sp["texture"], p0, sp["yaw"]))
    for name, _, (w, h) in TEXTURES:
        data = open(os.path.join(ASSETS, name + ".png"), "rb").read()
        iw, ih = struct.unpack(">II", data[16:24])
        if (iw, ih) != (w, h) or data[24:26] != b"\x08\x06":
            bad("%s.png is not a %dx%d RGBA PNG" % (name, w, h))
            continue
        idat, pos = b"", 8
        while pos < len(data):
            n, tag = struct.unpack(">I4s", data[pos:pos + 8])
            if tag == b"IDAT":
                idat += data[pos + 8:pos + 8 + n]
            pos += 12 + n
        raw = zlib.decompress(idat)
        stride = 1 + 4 * w
        alphas = set(raw[y * stride + 1 + 4 * x + 3] for y in range(h) for x in range(w))
        opaque = sum(1 for y in range(h) for x in range(w) if raw[y * stride + 1 + 4 * x + 3] == 255)
        if len(raw) != stride * h or not alphas <= {0, 255} or not 0 < opaque < w * h:
            bad("%s.png: expected an opaque figure on a transparent background" % name)
        print("texture %-7s %dx%d RGBA, %d%% opaque" % (name, w, h, 100 * opaque // (w * h)))
    for name, _, (w, h) in MODEL_TEXTURES:
        data = open(os.path.join(ASSETS, name + ".png"), "rb").read()
        if struct.unpack(">II", data[16:24]) != (w, h) or data[24:26] != b"\x08\x02":
            bad("%s.png is not a %dx%d RGB PNG" % (name, w, h))
        print("texture %-8s %dx%d RGB (model texture)" % (name, w, h))
    with open(os.path.join(ASSETS, "house.mtl"), encoding="utf-8") as f:
        named = {line.split()[1] for line in f if line.startswith("map_Kd ")}
    if named != {n + ".png" for n, _, _ in MODEL_TEXTURES}:
        bad("house.mtl's map_Kd images %s are not the model textures" % sorted(named))
    for mo in doc["models"]:
        name = os.path.splitext(os.path.basename(mo["asset"]))[0]
        total += tris_of[name]
    print("level: %d models, %d lights, %d sprites, %d triangles" % (len(doc["models"]), len(doc["lights"]),
                                                                     len(doc["sprites"]), total))
    if problems:
        print("%d problem(s)" % len(problems))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    if sys.argv[1:] == ["--check"]:
        sys.exit(check())
    if sys.argv[1:]:
        sys.exit("usage: generate_default.py [--check]")
    generate()
