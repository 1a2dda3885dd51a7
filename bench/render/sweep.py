#!/usr/bin/env python3
"""Scaling sweeps: frame time against triangle count and against resolution,
roomcast-render and glref side by side at each thread count.  See bench/README.md.

    python3 bench/render/sweep.py [--sweeps triangles,resolution] [--threads 1,2]
                           [--frames 50] [--glref-frames 20] [--repeat 3] [--no-glref]
                           [--roomcast PATH] [--glref PATH] [--out DIR]

Triangles: a level of N copies of one 10,000-triangle UV sphere (5,002
vertices) on a grid facing the camera, N = 1 .. 400 (10k .. 4M triangles),
1280x720.  The spheres shrink as N grows so they cover about the same part of
the screen: the fill stays roughly constant and the triangles get smaller.
Resolution: the default level (no sprites: glref draws none) from its spawn at
640x360 .. 3840x2160.

Every point runs --repeat times (default 3), the repeats going round the
whole sweep.  Writes OUT/sweep_triangles.csv and OUT/sweep_resolution.csv
(OUT default: build/bench), one line per run; bench/render/plot_sweeps.py draws
them.  The levels go to OUT/sweep/.
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import meshgen  # noqa: E402
from tool_args import add_tool_arguments  # noqa: E402

INSTANCES = [1, 4, 10, 25, 50, 100, 200, 400]
SIZES = ["640x360", "960x540", "1280x720", "1920x1080", "2560x1440", "3840x2160"]
COLUMNS = ["sweep", "renderer", "threads", "width", "height", "triangles", "frames",
           "ms_median", "ms_p90", "ms_min", "load1", "repeat"]


def write_instanced_level(folder, n):
    """n spheres on a grid in the plane z = 0, seen from z = 10 (fov 60, 16:9)."""
    dist = 10.0
    view_h = 2.0 * dist * math.tan(math.radians(30.0))
    view_w = view_h * 16.0 / 9.0
    cols = max(1, math.ceil(math.sqrt(n * 16.0 / 9.0)))
    rows = math.ceil(n / cols)
    step = min(0.9 * view_w / cols, 0.9 * view_h / rows)
    models = []
    for i in range(n):
        r, c = divmod(i, cols)
        x = (c - (cols - 1) / 2.0) * step
        y = ((rows - 1) / 2.0 - r) * step
        models.append({"id": "s%d" % (i + 1), "asset": "sphere10k.obj", "position": [round(x, 4), round(y, 4), 0],
                       "rotation": [0, (i * 37) % 360, 0], "scale": round(0.42 * step, 4), "pivot": "center",
                       "color": "#c8c8c8"})
    level = {
        "format": "roomcast-level", "version": 1, "name": "sweep-%d" % n, "fov": 60,
        "background": "#202428", "ambient": 0.15,
        "spawn": {"position": [0, 0, dist], "yaw": 0, "pitch": 0},
        "sun": {"direction": [-0.4, -1, -0.6], "power": 0.5, "color": "#ffffff"},
        "lights": [{"id": "l1", "position": [3, 4, 6], "power": 15, "color": "#ffffff"}],
        "models": models,
    }
    path = os.path.join(folder, "triangles_%d.json" % n)
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        json.dump(level, f, separators=(",", ":"))
        f.write("\n")
    return path


def run_json(cmd):
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def load1():
    try:
        with open("/proc/loadavg") as f:
            return f.read().split()[0]
    except OSError:
        return ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sweeps", default="triangles,resolution")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--frames", type=int, default=50, help="roomcast timed frames per point")
    ap.add_argument("--glref-frames", type=int, default=20, help="glref timed frames per point")
    ap.add_argument("--repeat", type=int, default=3, help="runs of every point (default 3)")
    add_tool_arguments(ap)
    args = ap.parse_args()

    threads = [int(t) for t in args.threads.split(",")]
    folder = os.path.join(args.out, "sweep")
    os.makedirs(folder, exist_ok=True)
    verts, faces = meshgen.uv_sphere(51, 100)
    meshgen.write_obj(os.path.join(folder, "sphere10k.obj"), verts, faces,
                      ["UV sphere, 51 rings x 100 segments: %d vertices, %d triangles (bench/render/sweep.py)"
                       % (len(verts), len(faces))])

    points = []  # (sweep, level, size, extra roomcast args)
    for sweep in args.sweeps.split(","):
        if sweep == "triangles":
            for n in INSTANCES:
                points.append((sweep, write_instanced_level(folder, n), "1280x720", []))
        elif sweep == "resolution":
            for size in SIZES:
                points.append((sweep, os.path.join(REPO, "levels", "default.json"), size, ["--no-sprites"]))
        else:
            sys.exit("sweep.py: unknown sweep %r (triangles, resolution)" % sweep)

    files = {}
    for sweep in {p[0] for p in points}:
        path = os.path.join(args.out, "sweep_%s.csv" % sweep)
        f = open(path, "w", newline="")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        files[sweep] = (f, w, path)

    # Repeats go round the whole sweep, so a busy spell of the machine
    # spoils one run of several points rather than every run of one.
    for rep in range(args.repeat):
        for sweep, level, size, extra in points:
            for t in threads:
                runs = [("roomcast", [args.roomcast, level, "--size", size, "--frames", str(args.frames),
                                      "--threads", str(t)] + extra)]
                if not args.no_glref:
                    runs.append(("glref", [args.glref, "render", level, "--size", size,
                                           "--frames", str(args.glref_frames), "--threads", str(t)]))
                for name, cmd in runs:
                    la = load1()
                    r = run_json(cmd)
                    row = [sweep, name, t, r["width"], r["height"], r["triangles"], r["frames"],
                           r["ms_median"], r["ms_p90"], r["ms_min"], la, rep]
                    f, w, _ = files[sweep]
                    w.writerow(row)
                    f.flush()
                    print("%-10s %-8s %dt %9s %8d tris  %8.2f ms (p90 %.2f) load %s run %d" % (
                        sweep, name, t, size, r["triangles"], r["ms_median"], r["ms_p90"], la, rep), flush=True)
    for f, _, path in files.values():
        f.close()
        print("CSV:", path)


if __name__ == "__main__":
    main()
