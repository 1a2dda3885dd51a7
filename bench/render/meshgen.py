"""Generated test meshes for the benchmarks (Python 3 standard library only).

    from meshgen import uv_sphere, sphere_with_vertices, write_obj

Spheres are written without normals: the loader computes smooth ones, and a
vertex of the file is then exactly one vertex of the renderer (one per
position), so the vertex counts below are the renderer's.
"""

import math


def uv_sphere(rings, segments, radius=1.0):
    """A UV sphere: `rings` bands from pole to pole, `segments` around.

    (rings - 1) * segments + 2 vertices and 2 * segments * (rings - 1)
    triangles, counter-clockwise seen from outside.  Returns (verts, faces),
    faces 0-based."""
    verts = [(0.0, radius, 0.0)]
    for i in range(1, rings):
        theta = math.pi * i / rings
        y, r = radius * math.cos(theta), radius * math.sin(theta)
        for j in range(segments):
            phi = 2.0 * math.pi * j / segments
            verts.append((r * math.cos(phi), y, -r * math.sin(phi)))
    verts.append((0.0, -radius, 0.0))
    bottom = len(verts) - 1

    def ring(i, j):  # vertex j of ring i (1..rings-1)
        return 1 + (i - 1) * segments + j % segments

    faces = []
    for j in range(segments):
        faces.append((0, ring(1, j), ring(1, j + 1)))
    for i in range(1, rings - 1):
        for j in range(segments):
            a, b = ring(i, j), ring(i, j + 1)
            c, d = ring(i + 1, j), ring(i + 1, j + 1)
            faces.append((a, c, d))
            faces.append((a, d, b))
    for j in range(segments):
        faces.append((bottom, ring(rings - 1, j + 1), ring(rings - 1, j)))
    return verts, faces


def sphere_with_vertices(count, radius=1.0):
    """A sphere of exactly `count` vertices: the largest UV sphere with about
    twice as many segments as rings that fits, then one vertex inserted at the
    centre of each of a few faces spread over the sphere (pushed out onto it),
    each splitting its face in three.  Returns (verts, faces, (rings, segments))."""
    best = None
    for rings in range(3, 400):
        segments = 2 * rings
        for seg in (segments, segments - 1, segments + 1):
            n = (rings - 1) * seg + 2
            if n <= count and (best is None or n > best[0]):
                best = (n, rings, seg)
    _, rings, segments = best
    verts, faces = uv_sphere(rings, segments, radius)
    extra = count - len(verts)
    if extra > len(faces):
        raise ValueError("too many vertices to insert")
    # Split faces spread evenly through the list (so over the whole sphere).
    chosen = sorted({(k * len(faces)) // extra for k in range(extra)}) if extra else []
    out = []
    chosen_set = set(chosen)
    for fi, (a, b, c) in enumerate(faces):
        if fi not in chosen_set:
            out.append((a, b, c))
            continue
        p = [sum(verts[v][k] for v in (a, b, c)) / 3.0 for k in range(3)]
        length = math.sqrt(sum(x * x for x in p)) or 1.0
        verts.append(tuple(radius * x / length for x in p))
        m = len(verts) - 1
        out += [(a, b, m), (b, c, m), (c, a, m)]
    assert len(verts) == count, (len(verts), count)
    return verts, out, (rings, segments)


def write_obj(path, verts, faces, header=()):
    lines = ["# " + h for h in header]
    lines += ["v %.6f %.6f %.6f" % v for v in verts]
    lines += ["f %d %d %d" % (a + 1, b + 1, c + 1) for a, b, c in faces]
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
