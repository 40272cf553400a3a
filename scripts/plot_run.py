#!/usr/bin/python3
"""Plot every CSV time series of a run directory to PNG (one figure per CSV).

usage: /usr/bin/python3 scripts/plot_run.py OUT_DIR [--max-columns 6]

Each CSV written by fsi (docs/conventions.md) has a header and a first column that is the time
(or window number). Every other column becomes a subplot, saved as OUT_DIR/<csv-stem>.png.
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        return None, None
    header = rows[0]
    cols = [[] for _ in header]
    for r in rows[1:]:
        if len(r) != len(header):
            continue  # an incomplete row (should not happen: rows are written whole)
        try:
            vals = [float(v) for v in r]
        except ValueError:
            continue
        for c, v in zip(cols, vals):
            c.append(v)
    return header, cols


def plot_csv(path, max_columns):
    header, cols = read_csv(path)
    if not header or not cols[0]:
        return None
    # Prefer a time column as the abscissa.
    xi = 0
    for k, h in enumerate(header):
        if h.lower() in ("t", "time", "t_s", "time_s", "t_nd"):
            xi = k
            break
    ys = [k for k in range(len(header)) if k != xi][:max_columns]
    if not ys:
        return None
    fig, axes = plt.subplots(len(ys), 1, figsize=(7, 1.9 * len(ys) + 0.6), sharex=True, squeeze=False)
    for ax, k in zip(axes[:, 0], ys):
        ax.plot(cols[xi], cols[k], lw=1.0)
        ax.set_ylabel(header[k])
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(header[xi])
    fig.suptitle(os.path.basename(path))
    fig.tight_layout()
    png = os.path.splitext(path)[0] + ".png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--max-columns", type=int, default=6)
    a = ap.parse_args()
    if not os.path.isdir(a.out_dir):
        sys.exit(f"plot_run.py: {a.out_dir} is not a directory (give the run's --out folder)")
    made = []
    for name in sorted(os.listdir(a.out_dir)):
        if name.endswith(".csv"):
            png = plot_csv(os.path.join(a.out_dir, name), a.max_columns)
            if png:
                made.append(png)
    for p in made:
        print(f"wrote {p}")
    if not made:
        print(f"plot_run.py: no CSV time series in {a.out_dir}", file=sys.stderr)


if __name__ == "__main__":
    main()
