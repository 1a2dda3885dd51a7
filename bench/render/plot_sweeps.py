#!/usr/bin/env python3
"""Draws the scaling sweeps of bench/render/sweep.py and fits a line to each series.

    python3 bench/render/plot_sweeps.py [--csv-dir build/bench] [--out docs/perf]

Needs matplotlib (Debian: python3-matplotlib).  Reads sweep_triangles.csv and
sweep_resolution.csv, writes triangles.png and resolution.png into --out, and
prints per series the least-squares line ms = a + b x (x: millions of
triangles, or megapixels), its R^2 and the largest relative residual, as a
Markdown table (also written to --out/fits.md).  A point is the best (lowest)
of its runs' medians when the CSV holds several runs of it.
"""

import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

SWEEPS = {
    "triangles": ("triangles (millions), 1280x720", lambda r: int(r["triangles"]) / 1e6, "Mtri"),
    "resolution": ("megapixels (default level)", lambda r: int(r["width"]) * int(r["height"]) / 1e6, "MPix"),
}
STYLE = {("roomcast", 1): ("C0", "o", "-"), ("roomcast", 2): ("C0", "s", "--"),
         ("glref", 1): ("C3", "o", "-"), ("glref", 2): ("C3", "s", "--")}


def fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    a = my - b * mx
    ss_res = sum((y - (a + b * x)) ** 2 for x, y in zip(xs, ys))
    ss_tot = sum((y - my) ** 2 for y in ys)
    worst = max(abs(y - (a + b * x)) / y for x, y in zip(xs, ys))
    return a, b, 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0, worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--csv-dir", default=os.path.join(REPO, "build", "bench"))
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "perf"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    table = ["| sweep | renderer | threads | intercept a (ms) | slope b | R² | max residual |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for sweep, (xlabel, xof, unit) in SWEEPS.items():
        path = os.path.join(args.csv_dir, "sweep_%s.csv" % sweep)
        if not os.path.exists(path):
            continue
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        # A point's time is the best of its runs' medians: other work on the
        # machine only ever adds time.
        best = {}
        for r in rows:
            key = (r["renderer"], int(r["threads"]), xof(r))
            best[key] = min(best.get(key, float("inf")), float(r["ms_median"]))
        series = {}
        for (name, threads, x), ms in best.items():
            series.setdefault((name, threads), []).append((x, ms))
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for key in sorted(series):
            pts = sorted(series[key])
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            a, b, r2, worst = fit(xs, ys)
            table.append("| %s | %s | %d | %.2f | %.2f ms/%s | %.4f | %.0f%% |" % (
                sweep, key[0], key[1], a, b, unit, r2, 100 * worst))
            color, marker, ls = STYLE.get(key, ("k", "x", ":"))
            label = "%s %dt: %.2f + %.2f x" % (key[0], key[1], a, b)
            for ax in axes:
                ax.plot(xs, ys, marker=marker, linestyle="none", color=color)
                ax.plot(xs, [a + b * x for x in xs], linestyle=ls, color=color, linewidth=1, label=label)
        axes[0].set_title("linear axes")
        axes[1].set_title("log-log axes")
        axes[1].set_xscale("log")
        axes[1].set_yscale("log")
        for ax in axes:
            ax.set_xlabel(xlabel)
            ax.set_ylabel("ms per frame (median)")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        png = os.path.join(args.out, "%s.png" % sweep)
        fig.savefig(png, dpi=90)
        plt.close(fig)
        print("wrote", png)
    text = "\n".join(table) + "\n"
    with open(os.path.join(args.out, "fits.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
