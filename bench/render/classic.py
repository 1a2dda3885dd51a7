#!/usr/bin/env python3
"""The classic experiment: one model of 88 .. 4528 vertices and one point
light, the camera moving around it; mean frame time of 10 runs per model.

    python3 bench/render/classic.py [--threads 1,2] [--frames 100] [--runs 10]
                             [--size 1280x720] [--no-glref]
                             [--roomcast PATH] [--glref PATH] [--out DIR]

Each model is a sphere of radius 1 with exactly that many vertices
(bench/render/meshgen.py: a UV sphere plus a few vertices inserted into faces),
written without normals so that the renderer's vertex count is the file's.
The level holds the sphere at the origin, one white point light at a fixed
place, ambient 0.1 and no sun.  Run k of 10 (k = 0..9) puts the camera on a
circle around the sphere, 36 degrees further round each run, at a distance
and height that change from run to run, turned up to 12 degrees away from the
sphere (it stays in view).  A run is `--frames` timed frames at that pose
(after the tools' 3 warm-up frames); its time is their median, and the row
gives the mean of the 10 runs.  Both tools get the same poses.

Writes OUT/classic.csv (one line per run) and prints the table.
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

VERTICES = [88, 264, 473, 1258, 2516, 3774, 4528]
REFERENCE_MS = [39, 44, 50, 59, 77, 101, 114]  # the reference program, 4-core i5-7300HQ


def poses(runs):
    out = []
    for k in range(runs):
        a = math.radians(36.0 * k)
        dist = 3.2 + 0.8 * math.sin(2.1 * k)
        height = 0.6 * math.sin(1.3 * k)
        eye = (dist * math.sin(a), height, dist * math.cos(a))
        # Yaw 0 looks toward -Z; yaw turns left.  Look at the origin, then
        # turn away by a few degrees.
        yaw = math.degrees(math.atan2(eye[0], eye[2])) + 12.0 * math.sin(0.9 * k + 0.4)
        pitch = math.degrees(math.atan2(-height, math.hypot(eye[0], eye[2]))) + 5.0 * math.cos(1.7 * k)
        out.append("%.4f,%.4f,%.4f,%.3f,%.3f" % (eye + (yaw, pitch)))
    return out


def write_level(folder, vertices):
    verts, faces, (rings, segments) = meshgen.sphere_with_vertices(vertices)
    name = "sphere_%d" % vertices
    meshgen.write_obj(os.path.join(folder, name + ".obj"), verts, faces,
                      ["sphere: %d vertices, %d triangles (UV %d x %d plus %d inserted), bench/render/classic.py"
                       % (len(verts), len(faces), rings, segments, len(verts) - ((rings - 1) * segments + 2))])
    level = {
        "format": "roomcast-level", "version": 1, "name": name, "fov": 60,
        "background": "#202428", "ambient": 0.1,
        "spawn": {"position": [0, 0, 3.2], "yaw": 0, "pitch": 0},
        "lights": [{"id": "l1", "position": [2.5, 3.0, 2.0], "power": 20, "color": "#ffffff"}],
        "models": [{"id": "m1", "asset": name + ".obj", "position": [0, 0, 0], "pivot": "center",
                    "color": "#c8c8c8"}],
    }
    path = os.path.join(folder, name + ".json")
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        json.dump(level, f, indent=1)
        f.write("\n")
    return path, len(faces)


def run_json(cmd):
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--size", default="1280x720")
    add_tool_arguments(ap)
    args = ap.parse_args()
    folder = os.path.join(args.out, "classic")
    os.makedirs(folder, exist_ok=True)
    threads = [int(t) for t in args.threads.split(",")]
    cams = poses(args.runs)
    tools = ["roomcast"] + ([] if args.no_glref else ["glref"])
    means = {}
    csv_path = os.path.join(args.out, "classic.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["renderer", "threads", "vertices", "triangles", "run", "camera", "frames", "ms_median",
                    "ms_p90", "load1"])
        for v in VERTICES:
            level, tris = write_level(folder, v)
            for t in threads:
                for tool in tools:
                    medians = []
                    for k, cam in enumerate(cams):
                        if tool == "roomcast":
                            cmd = [args.roomcast, level]
                        else:
                            cmd = [args.glref, "render", level]
                        cmd += ["--size", args.size, "--camera", cam, "--frames", str(args.frames),
                                "--threads", str(t)]
                        with open("/proc/loadavg") as la:
                            load1 = la.read().split()[0]
                        r = run_json(cmd)
                        medians.append(r["ms_median"])
                        w.writerow([tool, t, v, tris, k, cam, r["frames"], r["ms_median"], r["ms_p90"], load1])
                    f.flush()
                    mean = sum(medians) / len(medians)
                    means[tool, t, v] = mean
                    print("%-8s %dt %5d vertices %5d triangles: mean %.3f ms (runs %.3f .. %.3f)"
                          % (tool, t, v, tris, mean, min(medians), max(medians)), flush=True)
    print()
    print("| program | " + " | ".join(str(v) for v in VERTICES) + " |")
    print("|---|" + "---:|" * len(VERTICES))
    print("| reference (4-core i5-7300HQ) | " + " | ".join(str(m) for m in REFERENCE_MS) + " |")
    for tool in tools:
        for t in threads:
            print("| %s %dt | " % (tool, t) + " | ".join("%.2f" % means[tool, t, v] for v in VERTICES) + " |")
    print("\nCSV:", csv_path)


if __name__ == "__main__":
    main()
