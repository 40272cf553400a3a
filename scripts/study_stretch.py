#!/usr/bin/env /usr/bin/python3
"""What a grid stretched in y buys (issue 16 item 3): Schäfer–Turek 2D-1 and 2D-2 on a uniform grid
and on one with the same Δx whose rows cluster in a band around the cylinder (y = 0.2) and grow to
`ratio` times that height towards the walls. Runs build/bin/fsi-fluid on scenes generated from
configs/schafer_turek_2d1.toml; writes docs/stretch-study.json and prints the table rows.

  scripts/study_stretch.py 2d1 --dh 20 40 [--ratio 3] [--width 0.16]
  scripts/study_stretch.py 2d2 --dh 20 40 [--end-time 8]
  scripts/study_stretch.py report        the markdown table from docs/stretch-study.json
Every run's scene and output stay in build/study_stretch/<case>/.
"""
import argparse, importlib.util, json, math, os, sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("study_ibm", ROOT / "scripts" / "study_ibm.py")
ibm = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ibm)
ibm.WORK = ROOT / "build" / "study_stretch"
ibm.BIN = Path(os.environ.get("FSI_FLUID_BIN", ibm.BIN))  # a frozen copy, so a rebuild does not change a study midway
DB = ROOT / "docs" / "stretch-study.json"
REF_2D1 = ibm.ST_REF
# Schäfer & Turek (1996), 2D-2 reference ranges (lower, upper)
REF_2D2 = {"cd_max": (3.22, 3.24), "cl_max": (0.99, 1.01), "st": (0.295, 0.305), "dp": (2.46, 2.50)}


def tanh_band_faces(ny, ly, center, width, ratio, transition):
    """The law of fluid_solver/include/fsi/fluid/grid.hpp (tanh_band_faces), to choose ny."""
    lo, hi = center - width / 2, center + width / 2
    n = max(1 << 14, 256 * ny)
    h = ly / n
    ys = [k * h for k in range(n + 1)]
    s = [1 + (ratio - 1) * (1 - 0.5 * (math.tanh((y - lo) / transition + 2) - math.tanh((y - hi) / transition - 2))) for y in ys]
    xi = [0.0]
    for k in range(1, n + 1):
        xi.append(xi[-1] + 0.5 * h * (1 / s[k - 1] + 1 / s[k]))
    faces, k = [0.0], 0
    for j in range(1, ny):
        target = xi[-1] * j / ny
        while xi[k + 1] < target:
            k += 1
        faces.append((k + (target - xi[k]) / (xi[k + 1] - xi[k])) * h)
    faces.append(ly)
    return faces


def rows_for(dx, ly, width, ratio):
    """The fewest rows whose smallest cell is no taller than Δx (square cells in the band)."""
    ny = 8
    while True:
        f = tanh_band_faces(ny, ly, 0.2, width, ratio, width / 4)
        if min(b - a for a, b in zip(f, f[1:])) <= dx * (1 + 1e-9):
            return ny
        ny += 1


def scene(case, dh, stretch, ratio, width, end_time):
    text = (ROOT / "configs" / "schafer_turek_2d1.toml").read_text()
    dx = 0.1 / dh
    nx = 22 * dh
    ny = rows_for(dx, 0.41, width, ratio) if stretch else 41 * dh // 10
    text = ibm.set_key(text, "fluid.domain", "nx", nx)
    text = ibm.set_key(text, "fluid.domain", "ny", ny)
    if stretch:
        text = text.replace(f"ny = {ny}\n", f"ny = {ny}\nstretch_y = {{ law = \"tanh_band\", center = 0.2, width = {width}, ratio = {ratio} }}\n", 1)
    text = ibm.set_key(text, "fluid.time", "end_time", end_time)
    text = ibm.set_key(text, "fluid.output", "interval", 0.0)
    if case == "2d2":
        text = text.replace("u_max = 0.3", "u_max = 1.5").replace("reference_velocity = 0.2", "reference_velocity = 1.0")
        text = ibm.set_key(text, "fluid.output", "monitor_every", 1)
    return text, nx * ny


def load_db():
    return json.loads(DB.read_text()) if DB.exists() else {}


def save_row(case, key, row):
    db = load_db()
    db.setdefault(case, {})[key] = row
    DB.write_text(json.dumps(db, indent=1) + "\n")


def analyse_2d2(out, t_from):
    """c_D,max, c_L,max over the last periods (t ≥ t_from), St from the Cl upward zero crossings,
    Δp at half a period after each Cl maximum (Schäfer & Turek 1996: t0 = max Cl, Δp(t0 + 1/(2f)))."""
    t, cd = ibm.read_series(out, "cylinder_cd")
    _, cl = ibm.read_series(out, "cylinder_cl")
    _, dp = ibm.read_series(out, "dp_Pa")
    k0 = next(k for k in range(len(t)) if t[k] >= t_from)
    up = [t[k - 1] + (t[k] - t[k - 1]) * (-cl[k - 1]) / (cl[k] - cl[k - 1]) for k in range(k0 + 1, len(t)) if cl[k - 1] < 0 <= cl[k]]
    if len(up) < 3:
        return None
    period = (up[-1] - up[0]) / (len(up) - 1)
    st = 0.1 / period  # f D / U_mean, U_mean = 1
    kmax = max(range(k0, len(t)), key=lambda k: cl[k] if t[k] <= t[-1] - period else -1e9)
    t_half = t[kmax] + period / 2
    k = next(k for k in range(kmax, len(t)) if t[k] >= t_half)
    dpv = dp[k - 1] + (dp[k] - dp[k - 1]) * (t_half - t[k - 1]) / (t[k] - t[k - 1])
    return {"cd_max": max(cd[k0:]), "cl_max": max(cl[k0:]), "st": st, "dp": dpv, "periods": len(up) - 1}


def study(args):
    for dh in args.dh:
        for stretch in [g == "stretched" for g in args.grids]:
            text, cells = scene(args.case, dh, stretch, args.ratio, args.width, args.end_time)
            name = f"{args.case}_dh{dh}_" + (f"tanh_r{args.ratio}_w{args.width}" if stretch else "uniform")
            tol = ibm.STEADY_TOL if args.case == "2d1" else None
            s = ibm.run_scene(name, text, steady_tol=tol)
            out = s["_out"]
            ny = int(ibm.re.search(r"^ny = (\d+)", text, ibm.re.M).group(1))
            row = {"dh": dh, "grid": "stretched" if stretch else "uniform", "nx": 22 * dh, "ny": ny, "cells": cells,
                   "steps": s["steps"], "wall_s": s["_wall_s"], "cpu_s": s.get("cpu_time_s", float("nan")),
                   "load": os.getloadavg()[0], "ratio": args.ratio if stretch else 1.0, "width": args.width if stretch else None}
            if args.case == "2d1":
                for k, col in (("cd", "cylinder_cd"), ("cl", "cylinder_cl"), ("dp", "dp_Pa")):
                    row[k] = ibm.tail_mean(out, col)
                    row[k + "_err_pct"] = 100 * (row[k] / REF_2D1[k] - 1)
                row["steady_t"] = s.get("steady_time")
            else:
                a = analyse_2d2(out, args.end_time - args.window)
                row.update(a or {})
                for k, (lo, hi) in REF_2D2.items():
                    if k in row:
                        mid = 0.5 * (lo + hi)
                        row[k + "_err_pct"] = 100 * (row[k] / mid - 1)
                        row[k + "_in_range"] = lo <= row[k] <= hi
            print(json.dumps(row), flush=True)
            save_row(args.case, name, row)


def report(_):
    db = load_db()
    for case, rows in db.items():
        print(f"\n{case}")
        keys = ("cd", "dp") if case == "2d1" else ("cd_max", "cl_max", "st", "dp")
        print("| D/h | grid | nx × ny | cells | steps | CPU s | wall s (load) | " + " | ".join(keys) + " |")
        print("| " + " | ".join(["---"] * (7 + len(keys))) + " |")
        for r in sorted(rows.values(), key=lambda r: (r["dh"], r["grid"] != "uniform", -r["ratio"])):
            vals = " | ".join(f"{r[k]:.4f} ({r[k + '_err_pct']:+.2f} %)" if k in r else "–" for k in keys)
            grid = r["grid"] if r["grid"] == "uniform" else f"stretched, ratio {r['ratio']:g}"
            print(f"| {r['dh']} | {grid} | {r['nx']} × {r['ny']} | {r['cells']} | {r['steps']} | {r['cpu_s']:.0f} | "
                  f"{r['wall_s']:.0f} ({r['load']:.0f}) | {vals} |")


def main():
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="cmd", required=True)
    for c in ("2d1", "2d2"):
        q = sub.add_parser(c)
        q.add_argument("--dh", type=int, nargs="+", default=[20, 40])
        q.add_argument("--ratio", type=float, default=3.0)
        q.add_argument("--width", type=float, default=0.16)
        q.add_argument("--end-time", type=float, default=8.0 if c == "2d1" else 10.0)
        q.add_argument("--window", type=float, default=2.0)  # 2D-2: the analysed tail
        q.add_argument("--grids", nargs="+", default=["uniform", "stretched"], choices=["uniform", "stretched"])
        q.set_defaults(func=study, case=c)
    sub.add_parser("report").set_defaults(func=report)
    a = p.parse_args([x for x in sys.argv[1:] if x != "--force"])
    a.func(a)


if __name__ == "__main__":
    main()
