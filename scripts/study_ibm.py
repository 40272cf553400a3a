#!/usr/bin/env /usr/bin/python3
"""IBM validation studies (issue 5). Runs build/bin/fsi-fluid on generated scenes and writes
docs/ibm-study.md (tables), docs/ibm-study.json (raw figures) and docs/ibm-study.png
(wall time against Cd error for Schäfer–Turek 2D-1).

  scripts/study_ibm.py 2d1 --dh 10 20 40 [--end-time 5]   Schäfer–Turek 2D-1 resolution study
  scripts/study_ibm.py cylinder                           document's cylinder in channel, Re 40/50, r_d = 0 / 0.3
  scripts/study_ibm.py towed                              towed vs fixed cylinder
  scripts/study_ibm.py settling                           settling disk (Glowinski et al. 2001)
  scripts/study_ibm.py report                             rewrite docs/ from docs/ibm-study.json
Every run's scene and output stay in build/study_ibm/<case>/.
"""
import argparse, json, math, os, re, subprocess, sys, time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "build" / "bin" / "fsi-fluid"
WORK = ROOT / "build" / "study_ibm"
DOCS = ROOT / "docs"
DB = DOCS / "ibm-study.json"
CONFIGS = ROOT / "configs"

ST_REF = {"cd": 5.57953523384, "cl": 0.010618948146, "dp": 0.11752016697}


def load_db():
    return json.loads(DB.read_text()) if DB.exists() else {}


def save_db(db):
    DB.write_text(json.dumps(db, indent=1, sort_keys=True) + "\n")


def update_db(section, key, row):
    """Read-modify-write of one entry, so that studies running side by side do not drop rows."""
    db = load_db()
    if key is None:
        db[section] = row
    else:
        db.setdefault(section, {})[key] = row
    save_db(db)
    return db


def set_key(text, table, key, value):
    """Replace `key = ...` inside [table] (first occurrence after the header)."""
    start = text.index(f"[{table}]")
    m = re.compile(rf"^{re.escape(key)}\s*=.*$", re.M).search(text, start)
    assert m, (table, key)
    return text[:m.start()] + f"{key} = {value}" + text[m.end():]


def run_scene(name, text):
    d = WORK / name
    d.mkdir(parents=True, exist_ok=True)
    scene = d / "scene.toml"
    scene.write_text(text)
    out = d / "out"
    t0 = time.time()
    p = subprocess.run([str(BIN), "--scene", str(scene), "--out", str(out)], capture_output=True, text=True)
    wall = time.time() - t0
    summ = json.loads((out / "fluid.summary.json").read_text())
    if p.returncode != 0:
        print(p.stderr[-2000:], file=sys.stderr)
        raise SystemExit(f"{name}: fsi-fluid exited with {p.returncode}")
    summ["_wall_s"] = wall
    summ["_out"] = str(out)
    return summ


def study_2d1(args):
    db = load_db()
    base = (CONFIGS / "schafer_turek_2d1.toml").read_text()
    rows = db.setdefault("2d1", {})
    for dh in args.dh:
        for rd in args.retraction:
            text = set_key(base, "fluid.domain", "nx", 22 * dh)
            text = set_key(text, "fluid.domain", "ny", 41 * dh // 10)
            text = set_key(text, "fluid.time", "end_time", args.end_time)
            text = set_key(text, "fluid.output", "interval", 0.0)
            text = set_key(text, "[fluid.body]", "retraction", rd)
            s = run_scene(f"2d1_dh{dh}_rd{rd}", text)
            # Steady values: time-weighted means over the last 10% of the run from the CSV (as the
            # summary does; independent of the summary's steadiness flag).
            tail = {k: tail_mean(s["_out"], col) for k, col in (("cd", "cylinder_cd"), ("cl", "cylinder_cl"), ("dp", "dp"))}
            row = {"dh": dh, "retraction": rd, "cells": s["cells"], "steps": s["steps"], "wall_s": s["wall_time_s"],
                   "cpu_s": s.get("cpu_time_s", float("nan")), "cd": tail["cd"], "cl": tail["cl"], "dp": tail["dp"], "steady": s["ibm"]["bodies"]["cylinder"]["steady"],
                   "slip": s["ibm"]["slip_error_last"], "end_time": args.end_time}
            for k in ("cd", "cl", "dp"):
                row[k + "_err_pct"] = 100 * (row[k] / ST_REF[k] - 1)
            print(json.dumps(row))
            db = update_db("2d1", f"{dh}_{rd}", row)
    report(db)


def recompute(args):
    """Rebuild the 2D-1 rows from the finished runs in build/study_ibm (CSV tail means)."""
    db = load_db()
    for d in sorted(WORK.glob("2d1_dh*_rd*")):
        m = re.match(r"2d1_dh(\d+)_rd([0-9.]+)", d.name)
        summ_path = d / "out" / "fluid.summary.json"
        if not m or not summ_path.exists():
            continue
        s = json.loads(summ_path.read_text())
        if s.get("status") != "ok":
            continue
        dh, rd = int(m.group(1)), float(m.group(2))
        end_time = float(re.search(r"end_time = ([0-9.]+)", (d / "scene.toml").read_text()).group(1))
        row = {"dh": dh, "retraction": rd, "cells": s["cells"], "steps": s["steps"], "wall_s": s["wall_time_s"],
               "cpu_s": s.get("cpu_time_s", float("nan")), "steady": s["ibm"]["bodies"]["cylinder"]["steady"], "slip": s["ibm"]["slip_error_last"], "end_time": end_time}
        for k, col in (("cd", "cylinder_cd"), ("cl", "cylinder_cl"), ("dp", "dp")):
            row[k] = tail_mean(d / "out", col)
            row[k + "_err_pct"] = 100 * (row[k] / ST_REF[k] - 1)
        db.setdefault("2d1", {})[f"{dh}_{rd}"] = row
    save_db(db)
    report(db)


def study_cylinder(args):
    db = load_db()
    rows = db.setdefault("cylinder", {})
    for re_d, cfg in ((40, "cylinder_re40.toml"), (50, "cylinder_re50.toml")):
        base = (CONFIGS / cfg).read_text()
        for rd in (0.0, 0.3):
            for scale in args.scale:
                if f"{re_d}_{rd}_{scale}" in rows and not args.force:
                    continue  # already measured (use --force to rerun)
                text = set_key(base, "[fluid.body]", "retraction", rd)
                nx = int(re.search(r"nx = (\d+)", base).group(1)) * scale
                ny = int(re.search(r"ny = (\d+)", base).group(1)) * scale
                text = set_key(text, "fluid.domain", "nx", nx)
                text = set_key(text, "fluid.domain", "ny", ny)
                s = run_scene(f"cyl_re{re_d}_rd{rd}_x{scale}", text)
                b = s["ibm"]["bodies"]["cylinder"]
                row = {"re": re_d, "retraction": rd, "nx": nx, "ny": ny, "cd": b["cd"],
                                                "steady": b["steady"], "cd_amplitude": b["cd_amplitude"],
                                                "wall_s": s["wall_time_s"], "steps": s["steps"]}
                print(json.dumps(row))
                db = update_db("cylinder", f"{re_d}_{rd}_{scale}", row)
                rows = db["cylinder"]
    report(db)


def read_series(out, col):
    import csv
    with open(Path(out) / "fluid_bodies.csv") as f:
        r = csv.DictReader(f)
        t, y = [], []
        for row in r:
            t.append(float(row["t"]))
            y.append(float(row[col]))
    return t, y


def tail_mean(out, col, frac=0.1):
    t, y = read_series(out, col)
    # Drop a final step shortened to land on end_time (its force is biased, see docs/ibm.md).
    if len(t) >= 3 and t[-1] - t[-2] < 0.9 * (t[-2] - t[-3]):
        t, y = t[:-1], y[:-1]
    t0 = t[-1] - frac * (t[-1] - t[0])
    w = m = 0.0
    for k in range(1, len(t)):
        if t[k - 1] >= t0:
            dt = t[k] - t[k - 1]
            w += dt
            m += 0.5 * dt * (y[k] + y[k - 1])
    return m / w


def study_towed(args):
    import numpy as np
    db = load_db()
    fixed = run_scene("towed_fixed", (CONFIGS / "ibm_fixed_cylinder_uniform.toml").read_text())
    towed = run_scene("towed_moving", (CONFIGS / "towed_cylinder.toml").read_text())
    tf, cf = read_series(fixed["_out"], "cylinder_cd")
    tt, ct = read_series(towed["_out"], "cylinder_cd")
    t_end = min(tf[-1], tt[-1])
    t0 = 0.5 * t_end
    grid = np.linspace(t0, t_end, 2000)
    a = np.interp(grid, tf, cf)
    b = np.interp(grid, tt, ct)
    # Both drags point along +x (the towed body moves towards -x, the fixed one sits in a +x stream).
    diff = b - a
    # Cell-crossing oscillation alone: towed Cd minus its running mean over one time unit (10 cells).
    k = max(1, int(len(grid) / (t_end - t0)))
    smooth = np.convolve(b, np.ones(k) / k, mode="same")
    inner = slice(k, len(grid) - k)
    hp = (b - smooth)[inner]
    row = {"cd_fixed_mean": float(a.mean()), "cd_towed_mean": float(b.mean()),
           "rel_diff_pct": float(100 * (b.mean() / a.mean() - 1)),
           "cd_fixed_final": float(a[-1]), "cd_towed_final": float(b[-1]),
           "towed_std_over_mean_pct": float(100 * diff.std() / a.mean()),
           "towed_highpass_std_over_mean_pct": float(100 * hp.std() / b.mean()),
           "window": [t0, t_end], "wall_fixed_s": fixed["wall_time_s"], "wall_towed_s": towed["wall_time_s"]}
    print(json.dumps(row))
    report(update_db("towed", None, row))


def study_settling(args):
    db = load_db()
    s = run_scene("settling_disk", (CONFIGS / "settling_disk.toml").read_text())
    t, v = read_series(s["_out"], "disk_v")
    vmin = min(v)
    d, nu = 0.25, 0.1  # configs/settling_disk.toml: cm, cm²/s
    row = {"terminal_velocity": -vmin, "re_terminal": -vmin * d / nu, "final_velocity": -v[-1],
           "re_final": -v[-1] * d / nu, "t_end": t[-1], "wall_s": s["wall_time_s"], "steps": s["steps"]}
    print(json.dumps(row))
    report(update_db("settling", None, row))


def report(db=None, _args=None):
    db = db or load_db()
    L = ["# IBM validation study (generated by scripts/study_ibm.py)", "",
         "All figures below come from runs of `build/bin/fsi-fluid` made by this script on the 2-core, shared",
         "development machine while ~20 other jobs ran (load average 11–21): wall times are inflated many times;",
         "the CPU time of the run is given beside it.", ""]
    if "2d1" in db:
        L += ["## Schäfer & Turek 2D-1 (Re = 20), steady state by time marching (adaptive Δt, CFL 0.8)", "",
              f"References: Cd = {ST_REF['cd']}, Cl = {ST_REF['cl']}, Δp = {ST_REF['dp']}.", "",
              "Cd, Cl, Δp: time-weighted means over the last 10 % of the run (the final, shortened step left out).",
              "slip: max |U_p − I u**| at the markers after the last forcing iteration (N_s = 2), in units of U0 = 1 m/s.", "",
              "| D/h | r_d | cells | steps | t_end | wall [s] | CPU [s] | Cd | err Cd | Cl | err Cl | Δp | err Δp | slip |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        rows = sorted(db["2d1"].values(), key=lambda r: (r["retraction"], r["dh"]))
        for r in rows:
            L.append(f"| {r['dh']} | {r['retraction']} | {r['cells']} | {r['steps']} | {r['end_time']} | {r['wall_s']:.1f} | {r.get('cpu_s', float('nan')):.1f} | "
                     f"{r['cd']:.5f} | {r['cd_err_pct']:+.3f}% | {r['cl']:.5f} | {r['cl_err_pct']:+.1f}% | {r['dp']:.5f} | "
                     f"{r['dp_err_pct']:+.2f}% | {r['slip']:.2g} |")
        # Observed order from consecutive resolutions (retraction 0.3).
        r3 = [r for r in rows if r["retraction"] == 0.3]
        orders = []
        for a, b in zip(r3, r3[1:]):
            ea, eb = abs(a["cd"] - ST_REF["cd"]), abs(b["cd"] - ST_REF["cd"])
            if ea > 0 and eb > 0:
                orders.append(f"D/h {a['dh']}→{b['dh']}: {math.log(ea / eb) / math.log(b['dh'] / a['dh']):.2f}")
        if orders:
            L += ["", "Observed order of the Cd error (r_d = 0.3): " + "; ".join(orders) + "."]
        L += ["", "![wall time vs Cd error](ibm-study.png)", "",
              "**Against the body-fitted OpenFOAM figures in issue 5** (simpleFoam v1912: 1.4k cells −0.21 % in",
              "0.3–0.8 s; 20k cells −0.019 % in 9–20 s; 77k cells −0.0006 % in 156–288 s): for this steady, fixed-body",
              "benchmark the IBM is far behind — it needs D/h = 20 (36k cells) for a Cd error of about +0.3 %, and",
              "minutes of wall time. The reasons are structural: a uniform Cartesian grid spends its cells far from",
              "the body (no local refinement); the steady state is reached by explicit time marching whose Δt is",
              "bounded by the viscous limit ∝ h² (the adaptive Δt is viscous-limited from D/h = 40 on); and the",
              "regularised interface is about one cell thick, which limits the order near the body (retraction removes",
              "most of the thickening bias, not the smoothing). Where the IBM wins is everything that moves: the towed",
              "cylinder, the settling disk and the coupled flap run on the same fixed grid with no remeshing, mesh",
              "motion or interpolation between meshes, at the same cost per step, and the forcing itself costs well",
              "under 1 % of a time step (bench_ibm).", ""]
        plot(rows)
    if "bench" in db:
        b = db["bench"]
        L += ["## IBM share of a time step (bench_ibm)", "", f"`{b['command']}` ({b['note']}):", "",
              "| D/h | cells | markers | step with IBM, CPU [ms] | IBM forcing (3 substeps, N_s = 2), CPU [µs] | share |",
              "|---|---|---|---|---|---|"]
        for r in b["rows"]:
            L.append(f"| {r['dh']} | {r['cells']} | {r['markers']} | {r['step_ms']} | {r['ibm_us']} | {100 * r['ibm_us'] / (1000 * r['step_ms']):.2f}% |")
        L.append("")
    if "cylinder" in db:
        L += ["## Cylinder in a channel (the document's case, seed §3)", "",
              "| Re | r_d | grid | Cd | steady | wall [s] | document |", "|---|---|---|---|---|---|---|"]
        for r in sorted(db["cylinder"].values(), key=lambda r: (r["re"], r["nx"], r["retraction"])):
            doc = "6.00" if r["re"] == 40 else "5.55"
            L.append(f"| {r['re']} | {r['retraction']} | {r['nx']}×{r['ny']} | {r['cd']:.4f} | {r['steady']} | {r['wall_s']:.1f} | {doc} |")
        L += ["", "The document's printed geometry (Lx = 4, Ly = 1, 120×60, D = 1, \"blockage 0.9\") is not self-consistent,",
              "so configs/cylinder_re40.toml / _re50.toml use D = 0.25 in a 4 × 1 channel with square cells at the",
              "document's coarse resolution (D/h = 15), Re = U_mean D/ν. The absolute Cd is therefore not comparable",
              "with 6.00 / 5.55; what carries over is the effect of the retraction: r_d = 0.3 lowers Cd, the",
              "direction of the document's diagnosis (its IBM body looks thicker, Cd 9–11 % high).", ""]
    if "towed" in db:
        r = db["towed"]
        L += ["## Towed cylinder vs fixed cylinder in a uniform stream (Re = 20, D/h = 10)", "",
              f"Window t ∈ [{r['window'][0]:.1f}, {r['window'][1]:.1f}] (same time after the impulsive start):",
              f"mean Cd fixed {r['cd_fixed_mean']:.4f}, towed {r['cd_towed_mean']:.4f} → difference {r['rel_diff_pct']:+.2f}%;",
              f"force oscillation of the towed body: std(Cd_towed − Cd_fixed)/mean = {r['towed_std_over_mean_pct']:.2f}%, "
              f"std of Cd_towed about its 1-time-unit running mean / mean = {r.get('towed_highpass_std_over_mean_pct', float('nan')):.2f}%.", ""]
    if "settling" in db:
        r = db["settling"]
        L += ["## Settling disk (Glowinski et al. 2001 set-up, ρ_p/ρ_f = 1.25, ν = 0.1 cm²/s, D/h = 16)", "", "Published maximum Re about 17 (Glowinski et al. 2001; Wang et al. 2008), not checked against the papers here.", "",
              f"Peak settling velocity {r['terminal_velocity']:.4f} cm/s → Re = {r['re_terminal']:.2f}; at t = {r['t_end']:.2f}: "
              f"{r['final_velocity']:.4f} cm/s (Re = {r['re_final']:.2f}).", ""]
    (DOCS / "ibm-study.md").write_text("\n".join(L) + "\n")


def plot(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for rd, mk in ((0.3, "o-"), (0.0, "s--")):
        rr = [r for r in rows if r["retraction"] == rd]
        if rr:
            ax.loglog([r["wall_s"] for r in rr], [abs(r["cd_err_pct"]) for r in rr], mk, label=f"IBM wall time, r_d = {rd}")
            ax.loglog([r.get("cpu_s", float("nan")) for r in rr], [abs(r["cd_err_pct"]) for r in rr], mk[0] + ":",
                      mfc="none", label=f"IBM CPU time, r_d = {rd}")
            for r in rr:
                ax.annotate(f"D/h={r['dh']}", (r["wall_s"], abs(r["cd_err_pct"])), fontsize=8)
    of = [(0.3, 0.8, 0.21, "1.4k"), (9, 20, 0.019, "20k"), (156, 288, 0.0006, "77k")]
    for lo, hi, e, n in of:
        ax.plot([lo, hi], [e, e], "k-", lw=3)
        ax.annotate(f"OpenFOAM simpleFoam {n} cells", (hi, e), fontsize=7)
    ax.set_xlabel("time [s] (IBM: 2 cores shared with ~20 other jobs; OpenFOAM: issue 5, wall)")
    ax.set_ylabel("|Cd error| [%]")
    ax.set_title("Schäfer–Turek 2D-1: cost against drag error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(DOCS / "ibm-study.png", dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("2d1")
    a.add_argument("--dh", type=int, nargs="+", default=[10, 20, 40])
    a.add_argument("--retraction", type=float, nargs="+", default=[0.3])
    a.add_argument("--end-time", type=float, default=5.0)
    a.set_defaults(fn=study_2d1)
    c = sub.add_parser("cylinder")
    c.add_argument("--scale", type=int, nargs="+", default=[1])
    c.add_argument("--force", action="store_true")
    c.set_defaults(fn=study_cylinder)
    sub.add_parser("towed").set_defaults(fn=study_towed)
    sub.add_parser("settling").set_defaults(fn=study_settling)
    sub.add_parser("report").set_defaults(fn=lambda a: report())
    sub.add_parser("recompute").set_defaults(fn=recompute)
    args = ap.parse_args()
    if not BIN.exists():
        raise SystemExit(f"{BIN} not found: build first (cmake --build build --target fsi-fluid)")
    WORK.mkdir(parents=True, exist_ok=True)
    args.fn(args)


if __name__ == "__main__":
    main()
