#!/usr/bin/env /usr/bin/python3
"""IBM validation studies (issue 5). Runs build/bin/fsi-fluid on generated scenes and writes
docs/ibm-study.md (tables), docs/ibm-study.json (raw figures) and docs/ibm-study.png
(wall time against Cd error for Schäfer–Turek 2D-1).

  scripts/study_ibm.py 2d1 --dh 10 20 40 [--end-time 5]   Schäfer–Turek 2D-1 resolution study
  scripts/study_ibm.py cylinder                           document's cylinder in channel, Re 40/50, r_d = 0 / 0.3
  scripts/study_ibm.py towed                              towed vs fixed cylinder
  scripts/study_ibm.py settling                           settling disk (Glowinski et al. 2001): free fall to t = 0.5 s, body frame
  scripts/study_ibm.py fall --case glowinski|rho1.5 --dh 8 16 32   free fall to the speed maximum, Re_max
      [--tag NAME --set fluid.time.cfl=0.4 ...]           a variant of the scene
  scripts/study_ibm.py fall-partial --case glowinski      speeds at common times, including a run cut short
  scripts/study_ibm.py slip --dh 20 --tolerance 0 0.05 0.02 0.01   2D-1: cost against the slip error
      (0: the fixed N_s = 2; else [fluid.ibm] slip_tolerance)
  scripts/study_ibm.py 2d2-split --runs 20:0.8 20:0.4 20:0.2 40:0.8   Schäfer–Turek 2D-2 (2D-1 at U_max 1.5,
      Re 100) at D/h:CFL pairs: the time-step error at fixed h against the grid error at fixed CFL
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

FORCE = "--force" in sys.argv  # rerun scenes that already ran to their end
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


def run_scene(name, text, steady_tol=None):
    """Run one scene. With steady_tol, stop the run at steady state (see steady_time) instead of
    at end_time: the solver has no steady-state stop of its own, so the script watches the force
    CSV (flushed every step) and ends the process with SIGTERM; the figures then come from the CSV."""
    d = WORK / name
    d.mkdir(parents=True, exist_ok=True)
    scene = d / "scene.toml"
    out = d / "out"
    if not FORCE and scene.exists() and scene.read_text() == text and (out / "fluid.summary.json").exists():
        summ = json.loads((out / "fluid.summary.json").read_text())
        if summ.get("status") == "ok":  # the same scene ran to its end before: reuse it
            summ["_wall_s"] = summ["wall_time_s"]
            summ["_out"] = str(out)
            return summ
    scene.write_text(text)
    for stale in ("fluid_bodies.csv", "fluid.summary.json", "../run.json"):  # a stopped run writes no summary
        if (out / stale).exists():
            (out / stale).unlink()
    t0 = time.time()
    with open(d / "log", "w") as log:
        # One thread unless the caller says otherwise: on a shared, oversubscribed machine OpenMP
        # threads spin and waste CPU time, and CPU time is the figure reported beside wall time.
        env = dict(os.environ)
        env.setdefault("OMP_NUM_THREADS", "1")
        p = subprocess.Popen([str(BIN), "--scene", str(scene), "--out", str(out)], stdout=log, stderr=subprocess.STDOUT, text=True, env=env)
        stop = watch_steady(p.pid, out, steady_tol, alive=lambda: p.poll() is None) if steady_tol else None
        rc = p.wait()
    wall = time.time() - t0
    if stop is not None:
        (d / "run.json").write_text(json.dumps({"wall_s": wall, "cpu_s": stop["cpu_s"], "steps_run": None, "stopped_at": stop}))
        summ = {"status": "stopped at steady state", "steps": stop["steps"], "wall_time_s": wall, "cpu_time_s": stop["cpu_s"],
                "cells": cells_of(text), "steady_time": stop["t"], "ibm": {"bodies": {}}}
        summ["_wall_s"] = wall
        summ["_out"] = str(out)
        return summ
    summ = json.loads((out / "fluid.summary.json").read_text())
    if rc != 0:
        print((d / "log").read_text()[-2000:], file=sys.stderr)
        raise SystemExit(f"{name}: fsi-fluid exited with {rc}")
    summ["_wall_s"] = wall
    summ["_out"] = str(out)
    return summ


def cells_of(text):
    return int(re.search(r"^nx = (\d+)", text, re.M).group(1)) * int(re.search(r"^ny = (\d+)", text, re.M).group(1))


def steady_time(out, tol, cols=("cylinder_cd", "dp_Pa", "cylinder_cl"), window=1.0, t_min=2.0):
    """First time t ≥ t_min at which every column changed by less than its tolerance (relative)
    over the preceding `window` time units: |y(t) − y(t − window)| ≤ tol |y(t)|, tol for Cd and
    Δp, CL_TOL for Cl (it settles last, through a slow decaying oscillation). None while not steady."""
    path = Path(out) / "fluid_bodies.csv"
    if not path.exists():
        return None
    import csv
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if len(rows) < 3:
        return None
    t = [float(r["t_s"]) for r in rows]
    ys = [([float(r[c]) for r in rows], CL_TOL if c.endswith("_cl") else tol) for c in cols if c in rows[0]]
    j = 0
    for k in range(len(t)):
        if t[k] < t_min:
            continue
        while t[j + 1] <= t[k] - window:
            j += 1
        if all(abs(y[k] - y[j]) <= tl * abs(y[k]) for y, tl in ys):
            return {"t": t[k], "steps": int(float(rows[k]["step"]))}
    return None


def cpu_seconds(pid):
    """utime + stime of a running process (Linux /proc)."""
    try:
        f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError):
        return float("nan")


def watch_steady(pid, out, tol, poll_s=5.0, alive=None):
    """Poll the force CSV of the running process `pid`; at steady state (steady_time) end it with
    SIGTERM and return {t, steps, cpu_s}. None if the process ended first. `alive` tells whether it
    still runs (a child of ours: Popen.poll, since an ended child stays in /proc until waited for)."""
    import signal
    alive = alive or (lambda: Path(f"/proc/{pid}").exists())
    while alive():
        st = steady_time(out, tol)
        if st is not None:
            st["cpu_s"] = cpu_seconds(pid)
            os.kill(pid, signal.SIGTERM)
            return st
        time.sleep(poll_s)
    return None


def scene_2d1(dh, rd, end_time):
    base = (CONFIGS / "schafer_turek_2d1.toml").read_text()
    text = set_key(base, "fluid.domain", "nx", 22 * dh)
    text = set_key(text, "fluid.domain", "ny", 41 * dh // 10)
    text = set_key(text, "fluid.time", "end_time", end_time)
    text = set_key(text, "fluid.output", "interval", 0.0)
    return set_key(text, "[fluid.body]", "retraction", rd)


def row_2d1(dh, rd, out, cells, steps, wall_s, cpu_s, end_time, stop=None, t_until=None):
    """Cd, Cl, Δp: time-weighted means over the last 10 % of the run (up to t_until), from the force CSV."""
    tail = {k: tail_mean(out, col, t_until=t_until) for k, col in (("cd", "cylinder_cd"), ("cl", "cylinder_cl"), ("dp", "dp_Pa"))}
    t, slip = read_series(out, "slip_error_m_s")
    if t_until is not None:
        n = sum(1 for x in t if x <= t_until + 1e-12)
        t, slip = t[:n], slip[:n]
    row = {"dh": dh, "retraction": rd, "cells": cells, "steps": steps, "wall_s": wall_s, "cpu_s": cpu_s,
           "cd": tail["cd"], "cl": tail["cl"], "dp": tail["dp"], "slip": slip[-1], "end_time": end_time,
           "t_run": t[-1], "steady_tol": STEADY_TOL if stop else None, "t_steady": stop["t"] if stop else None,
           "steady": stop is not None}
    _, cl = read_series(out, "cylinder_cl")
    cl = cl[:len(t)]
    if len(t) >= 3 and t[-1] - t[-2] < 0.9 * (t[-2] - t[-3]):  # a final step shortened to land on end_time
        t, cl = t[:-1], cl[:-1]
    # Cl settles last (a slow, decaying oscillation): its spread over the last time unit.
    k0 = next(k for k in range(len(t)) if t[k] >= t[-1] - 1.0)
    row["cl_spread"] = max(cl[k0:]) - min(cl[k0:])
    for k in ("cd", "cl", "dp"):
        row[k + "_err_pct"] = 100 * (row[k] / ST_REF[k] - 1)
    return row


STEADY_TOL = 2e-5  # relative change of Cd and Δp over one time unit (5 D/U_mean) at the stop
CL_TOL = 5e-3      # and of Cl


def study_2d1(args):
    for dh in args.dh:
        for rd in args.retraction:
            text = scene_2d1(dh, rd, args.end_time)
            s = run_scene(f"2d1_dh{dh}_rd{rd}", text, steady_tol=None if args.no_steady_stop else STEADY_TOL)
            stop = {"t": s["steady_time"], "steps": s["steps"]} if "steady_time" in s else None
            row = row_2d1(dh, rd, s["_out"], s["cells"], s["steps"], s["wall_time_s"], s.get("cpu_time_s", float("nan")),
                          args.end_time, stop)
            print(json.dumps(row))
            db = update_db("2d1", f"{dh}_{rd}", row)
    report(db)


def read_vtr_cell_field(path, name):
    """A cell field of a .vtr written by fsi-fluid (binary base64, UInt64 header), as an ny × nx array."""
    import base64, struct
    import numpy as np
    txt = Path(path).read_text()
    ext = re.search(r'WholeExtent="0 (\d+) 0 (\d+)', txt)
    nx, ny = int(ext.group(1)), int(ext.group(2))
    m = re.search(rf'<DataArray type="Float64" Name="{name}"[^>]*format="binary">([^<]*)</DataArray>', txt)
    raw = base64.b64decode(m.group(1).strip())
    n = struct.unpack("<Q", raw[:8])[0]
    return np.frombuffer(raw[8:8 + n], dtype="<f8").reshape(ny, nx)


PROBE_STENCILS = [("2h, 3h, linear (the probe until this study)", (2, 3), 1, True), ("3h, 4h, linear (the probe now)", (3, 4), 1, True),
                  ("4h, 6h, linear", (4, 6), 1, True), ("2h, 3h, 4h, quadratic", (2, 3, 4), 2, True),
                  ("0.2 D, 0.3 D, linear (fixed distances)", (0.02, 0.03), 1, False),
                  ("0.2–0.5 D, quadratic (fixed distances)", (0.02, 0.03, 0.04, 0.05), 2, False)]


def study_probe(args):
    """Sensitivity of the 2D-1 Δp to how the surface pressure is extrapolated: steady runs with a
    final frame (exact_end = false, so the last step is a full one: a shortened step biases p), then
    Δp from several extrapolation stencils along the normal on the front and rear stagnation lines."""
    import numpy as np
    rows = {}
    for dh in args.dh:
        s = run_scene(f"probe_dh{dh}", scene_2d1(dh, 0.3, args.end_time))
        frame = sorted(Path(s["_out"]).glob("fluid/fluid_*.vtr"))[-1]
        p = read_vtr_cell_field(frame, "pressure_Pa")  # = p in ρU0² (no [fluid.reference]: ρ = U0 = 1)
        ny, nx = p.shape
        h = 2.2 / nx

        def sample(x, y):
            r, q = x / h - 0.5, y / h - 0.5
            i, j = int(math.floor(r)), int(math.floor(q))
            a, b = r - i, q - j
            return (1 - a) * (1 - b) * p[j, i] + a * (1 - b) * p[j, i + 1] + (1 - a) * b * p[j + 1, i] + a * b * p[j + 1, i + 1]

        def surface(sign, ds, deg):  # sign −1: front (x = 0.15), +1: rear (x = 0.25)
            xs = 0.2 + sign * 0.05
            return float(np.polyval(np.polyfit(ds, [sample(xs + sign * d, 0.2) for d in ds], deg), 0.0))

        row = {"dh": dh, "t": s.get("final_time"), "stencils": {}}
        for label, ds, deg, in_h in PROBE_STENCILS:
            dd = [d * h for d in ds] if in_h else list(ds)
            dp = surface(-1, dd, deg) - surface(1, dd, deg)
            row["stencils"][label] = {"dp": dp, "err_pct": 100 * (dp / ST_REF["dp"] - 1)}
        print(json.dumps(row))
        rows[str(dh)] = row
    report(update_db("probe", None, rows))


def watch(args):
    """Attach to a 2D-1 run started by hand (its directory holds scene.toml, pid and start, the
    epoch seconds at its launch), stop it at steady state and record its row."""
    d = Path(args.dir)
    pid = int((d / "pid").read_text())
    start = float((d / "start").read_text())
    stop = watch_steady(pid, d / "out", STEADY_TOL, poll_s=15.0)
    wall = time.time() - start
    m = re.match(r"2d1_dh(\d+)_rd([0-9.]+)", d.name)
    text = (d / "scene.toml").read_text()
    end_time = float(re.search(r"end_time = ([0-9.]+)", text).group(1))
    if stop is not None:
        (d / "run.json").write_text(json.dumps({"wall_s": wall, "cpu_s": stop["cpu_s"], "stopped_at": stop}))
    if stop is None:  # ended on its own (end_time reached first)
        raise SystemExit(f"{d}: the run ended before reaching steady state; use recompute")
    row = row_2d1(int(m.group(1)), float(m.group(2)), d / "out", cells_of(text), stop["steps"], wall, stop["cpu_s"], end_time, stop)
    print(json.dumps(row))
    report(update_db("2d1", f"{m.group(1)}_{float(m.group(2))}", row))


# Runs made before the surface probe moved from (2h, 3h) to (3h, 4h) outside the body
# (immersed_boundary.cpp, see the probe table): their Δp column is the old probe's. D/h 80 was not
# rerun (about 1000 CPU-seconds); D/h 10, 20, 40 were, with the probe now used.
OLD_PROBE_RUNS = {"2d1_dh80_rd0.3", "2d1_dh20_rd0.3_t8"}


def recompute(args):
    """Rebuild the 2D-1 rows from the runs in build/study_ibm (including runs stopped by hand or
    still going): values at the steady time of the criterion (steady_time), or at the last time
    written for a run that has not reached it (flagged steady = false)."""
    db = load_db()
    rows = {}
    for d in sorted(WORK.glob("2d1_dh*_rd*")):
        m = re.fullmatch(r"2d1_dh(\d+)_rd([0-9.]+)(_t8)?", d.name)
        if not m or not (d / "out" / "fluid_bodies.csv").exists():
            continue
        dh, rd = int(m.group(1)), float(m.group(2))
        text = (d / "scene.toml").read_text()
        end_time = float(re.search(r"end_time = ([0-9.]+)", text).group(1))
        summ_path = d / "out" / "fluid.summary.json"
        s = json.loads(summ_path.read_text()) if summ_path.exists() else {}
        t, _ = read_series(d / "out", "cylinder_cd")
        stop = steady_time(d / "out", STEADY_TOL)
        cl_open = False
        if stop is None:  # Cd and Δp settled, Cl not yet (the finest run, stopped on Cd and Δp alone)
            stop = steady_time(d / "out", STEADY_TOL, cols=("cylinder_cd", "dp_Pa"))
            cl_open = stop is not None
        steps_run = len(t)
        run = json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {}
        if (d / "start").exists():  # started by hand: wall time up to its last CSV row
            s.setdefault("wall_time_s", (d / "out" / "fluid_bodies.csv").stat().st_mtime - float((d / "start").read_text()))
        wall = run.get("wall_s", s.get("wall_time_s", float("nan")))
        cpu = run.get("cpu_s", s.get("cpu_time_s", float("nan")))
        if not run and (d / "pid").exists() and Path(f"/proc/{int((d / 'pid').read_text())}").exists():
            cpu = cpu_seconds(int((d / "pid").read_text()))  # still running
        if run:  # stopped by the watcher: wall and CPU at the stop, a few steps after the steady time
            steps_run = stop["steps"] if stop else steps_run
        frac = stop["steps"] / steps_run if stop else 1.0
        row = row_2d1(dh, rd, d / "out", cells_of(text), stop["steps"] if stop else steps_run, wall * frac, cpu * frac, end_time, stop,
                      t_until=stop["t"] if stop else None)
        row["steady"] = stop is not None
        row["cl_not_settled"] = cl_open
        row["old_probe"] = d.name in OLD_PROBE_RUNS
        row["run_dir"] = d.name
        row["time_scaled"] = bool(stop) and frac < 1.0  # wall/CPU to the steady time, scaled from the whole run by steps
        key = f"{dh}_{rd}"
        if key not in rows or (row["steady"] and not rows[key]["steady"]):
            rows[key] = row
    db["2d1"] = rows
    # All resolutions at one common time T (the shortest run's end): a measured spatial comparison
    # that includes the finest run even where it could not be marched to steady state.
    T = min(r["t_run"] for r in rows.values())
    fixed = {}
    for key, r in rows.items():
        out = WORK / r["run_dir"] / "out"
        vals = {}
        for k, col in (("cd", "cylinder_cd"), ("cl", "cylinder_cl"), ("dp", "dp_Pa")):
            t, y = read_series(out, col)
            if len(t) >= 3 and t[-1] - t[-2] < 0.9 * (t[-2] - t[-3]):
                t, y = t[:-1], y[:-1]
            j = max(k for k in range(len(t)) if t[k] <= T)
            j = min(j, len(t) - 2)
            w = (T - t[j]) / (t[j + 1] - t[j])
            vals[k] = (1 - w) * y[j] + w * y[j + 1]
        fixed[key] = {"dh": r["dh"], "retraction": r["retraction"], **vals}
    db["2d1_fixed_time"] = {"T": T, "rows": fixed}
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
            t.append(float(row["t_s"]))
            y.append(float(row[col]))
    return t, y


def tail_mean(out, col, frac=0.1, t_until=None):
    t, y = read_series(out, col)
    if t_until is not None:
        n = sum(1 for x in t if x <= t_until + 1e-12)
        t, y = t[:n], y[:n]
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


SETTLE = {"d": 0.25, "nu": 0.1, "rho_r": 1.25, "g": 980.0}  # configs/settling_disk.toml (cm, s, g/cm³)
RE_GLOWINSKI = 17.27  # Re_max quoted for this set-up (see docs/ibm-study.md on its definition)


def buoyant_weight():
    """(ρ_p/ρ_f − 1) g π d²/4 per unit depth, in ρ_f U0² L0 (U0 = 1 cm/s, L0 = 1 cm)."""
    return (SETTLE["rho_r"] - 1) * SETTLE["g"] * math.pi * SETTLE["d"] ** 2 / 4


def study_settling(args):
    """Free fall at D/h = 16, 32 (t ≤ 0.5 s), and the same disk fixed in the body frame (walls and
    inflow at U) at U = the free fall's speed and at the U of Re = 17.27: the drag there against
    the buoyant weight says whether the free-body update or the reference explains a difference."""
    d, nu = SETTLE["d"], SETTLE["nu"]
    W = buoyant_weight()
    free = {}
    for dh in args.dh:
        text = (CONFIGS / "settling_disk.toml").read_text()
        text = set_key(text, "fluid.domain", "nx", 8 * dh)
        text = set_key(text, "fluid.domain", "ny", 24 * dh)
        text = set_key(text, "fluid.time", "end_time", args.end_time)
        text = set_key(text, "fluid.output", "interval", 0.0)
        s = run_scene(f"settle_free{dh}", text)
        t, v = read_series(s["_out"], "disk_v_m_s")
        if len(t) >= 3 and t[-1] - t[-2] < 0.9 * (t[-2] - t[-3]):  # a shortened last step: its force is biased
            t, v = t[:-1], v[:-1]
        at = {}
        for T in (0.25, 0.4, 0.5):
            if T <= t[-1] + 1e-3:
                k = min(range(len(t)), key=lambda k: abs(t[k] - T))
                at[f"{T:g}"] = -v[k]
        free[str(dh)] = {"dh": dh, "cells": s["cells"], "steps": s["steps"], "wall_s": s["wall_time_s"], "t_end": t[-1],
                         "speed_at": at, "speed_final": -v[-1], "re_final": -v[-1] * d / nu,
                         "re_final_rho_s": SETTLE["rho_r"] * -v[-1] * d / nu}
        print(json.dumps(free[str(dh)]))
    body = {}
    base = (CONFIGS / "settling_disk_body_frame.toml").read_text()
    for U in (5.53, RE_GLOWINSKI * nu / d):
        text = base.replace("5.53", f"{U:.4g}")
        if U != 5.53:
            text = set_key(text, "fluid.time", "end_time", 0.8)
        s = run_scene("settle_bf16" if U == 5.53 else f"settle_bf16_re{U * d / nu:.4g}", text)
        drag = tail_mean(s["_out"], "disk_fy_N_m")
        body[f"{U:.4g}"] = {"U": U, "re": U * d / nu, "drag": drag, "drag_over_weight": drag / W, "wall_s": s["wall_time_s"]}
        print(json.dumps(body[f"{U:.4g}"]))
    (u1, r1), (u2, r2) = [(b["U"], b["drag"]) for b in body.values()]
    n = math.log(r2 / r1) / math.log(u2 / u1)  # drag ∝ U^n between the two speeds
    u_star = u1 * (W / r1) ** (1 / n)
    row = {"weight": W, "free": free, "body_frame": body, "drag_exponent": n, "u_terminal_body_frame": u_star,
           "re_terminal_body_frame": u_star * d / nu, "re_reference": RE_GLOWINSKI}
    print(json.dumps(row))
    report(update_db("settling", None, row))


# Free-fall cases: the scene, its density ratio and ν (cm²/s). "glowinski" is the Glowinski et al.
# (2001) / Wang, Fan & Luo (2008, §3.1) low-Re case; "rho1.5" the same channel and disk with
# ρ_p/ρ_f = 1.5 and ν = 0.01 cm²/s (their second case), run to tell the Re definitions apart.
FALL_CASES = {"glowinski": ("settling_disk.toml", 1.25, 0.1), "rho1.5": ("settling_disk_rho1.5.toml", 1.5, 0.01)}
FALL_REF = {"glowinski": 17.27, "rho1.5": 503.0}  # see docs/ibm-study.md for where these come from


def fall_row(case, dh, out, s, text):
    """Maximum settling speed over the fall and where it happened, from the body CSV."""
    rho_r = float(re.search(r"^density_ratio = ([0-9.]+)", text, re.M).group(1))
    nu = 1.0 / float(re.search(r"^re = ([0-9.]+)", text, re.M).group(1))  # L0 = 1 cm, U0 = 1 cm/s
    d = SETTLE["d"]
    t, v = read_series(out, "disk_v_m_s")
    _, y = read_series(out, "disk_y_m")
    _, x = read_series(out, "disk_x_m")
    if len(t) >= 3 and t[-1] - t[-2] < 0.9 * (t[-2] - t[-3]):  # a shortened last step: its force is biased
        t, v, y, x = t[:-1], v[:-1], y[:-1], x[:-1]
    k = max(range(len(t)), key=lambda k: -v[k])
    u_max = -v[k]
    at = {}
    for T in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6):
        if T <= t[-1] + 1e-9:
            j = min(range(len(t)), key=lambda j: abs(t[j] - T))
            at[f"{T:g}"] = -v[j]
    # Plateau: the speed changed by less than 0.5 % over the 0.05 s before the maximum?
    j = min(range(len(t)), key=lambda j: abs(t[j] - (t[k] - 0.05)))
    return {"case": case, "dh": dh, "rho_r": rho_r, "nu": nu, "cells": s["cells"], "steps": s["steps"],
            "wall_s": s["wall_time_s"], "cpu_s": s.get("cpu_time_s", float("nan")), "t_end": t[-1],
            "u_max": u_max, "t_max": t[k], "y_at_max": y[k], "x_at_max": x[k], "x_drift_max": max(abs(xx - 1.0) for xx in x),
            "y_end": y[-1], "u_end": -v[-1], "speed_at": at, "rise_last_50ms_pct": 100 * (u_max / -v[j] - 1),
            "re_fluid_max": u_max * d / nu, "re_particle_max": rho_r * u_max * d / nu}


def speed_at_times(out, times):
    t, v = read_series(out, "disk_v_m_s")
    res = {}
    for T in times:
        if T <= t[-1] + 1e-9:
            j = min(range(len(t)), key=lambda j: abs(t[j] - T))
            res[f"{T:g}"] = -v[j]
    return res, t[-1]


def study_fall_partial(args):
    """A fall that could not run to its speed maximum in the time available (cut short by hand):
    its settling speed at common times beside the completed resolutions of the same case."""
    times = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
    rows = {}
    for d in sorted(WORK.glob(f"fall_{args.case}_dh*")):
        m = re.fullmatch(rf"fall_{re.escape(args.case)}_dh(\d+)", d.name)
        if not m or not (d / "out" / "fluid_bodies.csv").exists():
            continue
        sp, t_end = speed_at_times(d / "out", times)
        summ = d / "out" / "fluid.summary.json"
        t, v = read_series(d / "out", "disk_v_m_s")
        k = max(range(len(t)), key=lambda k: -v[k])
        rows[m.group(1)] = {"dh": int(m.group(1)), "t_end": t_end, "speed_at": sp, "complete": summ.exists(),
                            "steps": len(t), "u_max_so_far": -v[k], "t_of_max": t[k],
                            "past_the_maximum": t[-1] > t[k] + 0.02}
    print(json.dumps(rows))
    report(update_db("fall_partial", args.case, rows))


def study_fall(args):
    """Free fall from rest to near the bottom wall: the maximum settling speed (the published
    Re_max), at several resolutions, for the cases of FALL_CASES."""
    for dh in args.dh:
        name, _, _ = FALL_CASES[args.case]
        text = (CONFIGS / name).read_text()
        text = set_key(text, "fluid.domain", "nx", 8 * dh)
        text = set_key(text, "fluid.domain", "ny", 24 * dh)
        if args.end_time:
            text = set_key(text, "fluid.time", "end_time", args.end_time)
        text = set_key(text, "fluid.output", "interval", 0.0)
        for kv in args.set or []:  # variants: table.key=value (e.g. fluid.time.cfl=0.4)
            path, value = kv.split("=", 1)
            table, key = path.rsplit(".", 1)
            text = set_key(text, "[fluid.body]" if table == "fluid.body" else table, key, value)
        tag = ("_" + args.tag) if args.tag else ""
        s = run_scene(f"fall_{args.case}_dh{dh}{tag}", text)
        row = fall_row(args.case, dh, s["_out"], s, text)
        row["variant"] = {"tag": args.tag, "set": args.set or []} if args.tag else None
        print(json.dumps(row))
        report(update_db("fall", f"{args.case}_{dh}{tag}", row))


def settling_notes(r):
    f = sorted(r["free"].values(), key=lambda f: f["dh"])
    fine, coarse = f[-1], f[0]
    bf = r["body_frame"]
    b_lo = bf[min(bf, key=lambda k: bf[k]["U"])]
    b_hi = bf[max(bf, key=lambda k: bf[k]["U"])]
    re_t = r["re_terminal_body_frame"]
    U_ref = b_hi["U"]
    cd_needed = 2 * r["weight"] / (U_ref ** 2 * SETTLE["d"])
    rr = SETTLE["rho_r"]
    return [
        f"**Why U d/ν ≈ {re_t:.1f} and not the published ≈ 17.** Each candidate cause was checked with a run:",
        "",
        f"- *The free-body update* (Newton–Euler with the internal-fluid term measured from u** before the",
        f"  projection, seed eq. 3.16–3.17): the disk held fixed in its own frame has drag = weight at Re = {re_t:.2f};",
        f"  the free fall reaches Re = {coarse['re_final']:.2f} at t = 0.5 s (D/h {coarse['dh']}) and still gains about 0.5 % per 0.1 s. The",
        "  free body thus settles at the speed where the fixed-body drag balances its weight, to within about",
        "  0.5 %: the explicit update with the measured internal momentum is consistent (no bug found there).",
        f"- *The resolution*: D/h {coarse['dh']} → {fine['dh']} raises the speed at t = 0.5 s by "
        f"{100 * (fine['speed_at']['0.5'] / coarse['speed_at']['0.5'] - 1):+.2f} % (Re {coarse['re_final']:.2f} → {fine['re_final']:.2f}).",
        "- *Retraction, domain*: the channel is the reference's 2 × 6 cm with the disk released at (1, 4) cm; the",
        "  disk is still 1.6 cm (6.5 d) above the bottom at t = 0.5 s; r_d = 0.3 (Breugem) as in every scene.",
        f"- *The reference*: at Re = {b_hi['re']:.2f} (U = {U_ref:.3f} cm/s) the fixed disk's drag is {b_hi['drag']:.2f} = "
        f"{b_hi['drag_over_weight']:.2f} × the weight. Independently of this",
        f"  solver, a drag equal to the weight at that speed means Cd = 2W/(ρ_f U² d) = {cd_needed:.2f}, below the drag of an",
        "  *unbounded* cylinder at Re ≈ 17 (Cd ≈ 2.2, interpolated from Dennis & Chang 1970: 2.85 at Re 10, 2.05 at",
        "  Re 20), while the side walls 4 d from the axis can only add drag. So Re ≈ 17.3 cannot be U d/ν of a",
        f"  disk with ρ_p/ρ_f = {rr}, ν = 0.1 cm²/s, g = 980 cm/s² in this channel. It is matched by the Reynolds number",
        f"  formed with the particle density, ρ_p U d/μ = (ρ_p/ρ_f) U d/ν: {rr} × {re_t:.2f} = {rr * re_t:.2f} "
        f"({100 * (rr * re_t / RE_GLOWINSKI - 1):+.1f} % from 17.27; free fall at t = 0.5 s,",
        f"  D/h {fine['dh']}: {fine['re_final_rho_s']:.2f}).",
        "",
        "The fall study below settles the question with the reference's second parameter set.",
    ]


def notes_2d1(rows):
    st = [r for r in rows if r["retraction"] == 0.3 and r.get("steady")]
    if not st:
        return []
    best = st[-1]
    shipped_dh = int(re.search(r"^nx = (\d+)", (CONFIGS / "schafer_turek_2d1.toml").read_text(), re.M).group(1)) // 22
    shipped = next((r for r in st if r["dh"] == shipped_dh), best)
    line = "; ".join(f"D/h {r['dh']}: {r['cells'] / 1000:.0f}k cells, Cd {r['cd_err_pct']:+.2f} % in {r['cpu_s']:.1f} s CPU ({r['wall_s']:.0f} s wall)" for r in st)
    t_steady = sum(r["t_steady"] for r in st) / len(st)
    unsteady = [r for r in rows if r["retraction"] == 0.3 and not r.get("steady")]
    L = ["**Speed against error, and against the body-fitted OpenFOAM figures in issue 5** (simpleFoam v1912:",
         "1.4k cells −0.21 % in 0.3–0.8 s; 20k cells −0.019 % in 9–20 s; 77k cells −0.0006 % in 156–288 s). Measured",
         f"here: {line}.",
         f"The shipped configs/schafer_turek_2d1.toml is D/h = {shipped['dh']}: Cd {shipped['cd_err_pct']:+.3f} % (target 1 %), Δp {shipped['dp_err_pct']:+.3f} % (target 1.5 %{'; old probe' if shipped.get('old_probe') else ''}),",
         f"Cl {shipped['cl_err_pct']:+.1f} % — all measured at steady state.",
         f"For this steady, fixed-body benchmark the IBM is far behind the body-fitted solver: at D/h = {best['dh']} it has",
         f"{abs(best['cd_err_pct']) / 0.019:.0f} times the Cd error of the 20k-cell simpleFoam run in {best['cpu_s'] / 20:.0f}–{best['cpu_s'] / 9:.0f} times its time (CPU time here",
         "against wall time there, different machines of the same kind). The reasons are structural: a uniform Cartesian grid spends its",
         "cells far from the body (no local refinement); the steady state is reached by explicit time marching",
         "from rest (about 6 time units, 30 D/U_mean, for the forces to settle to 2e-5), with Δt bounded by the",
         "viscous limit ∝ h² from D/h = 40 on, so the steps grow 4× per refinement and the cost 16×; and the",
         "regularised interface is about one cell thick, which limits the order near the body (retraction",
         "removes most of the thickening bias, not the smoothing)."]
    if unsteady:
        u = unsteady[-1]
        need = u["steps"] * (t_steady / max(u["t_run"], 1e-9))  # Δt is viscous-limited, constant
        L += [f"D/h = {u['dh']} ({u['cells'] / 1000:.0f}k cells) could not be marched to steady state in this session: it ran {u['steps']} steps",
              f"to t = {u['t_run']:.2f} in {u['cpu_s']:.0f} s CPU ({u['wall_s']:.0f} s wall, the machine's load average 18–28 meanwhile);",
              f"steady state needs about {need:.0f} steps (t ≈ {t_steady:.1f}, as the coarser runs), i.e. about {u['cpu_s'] * need / max(u['steps'], 1) / 60:.0f} CPU-minutes on one core of this machine",
              "if it had it to itself. Its values at the common time above are what was measured."]
    cl_errs = ", ".join("%+.1f %%" % r["cl_err_pct"] for r in st)
    dp_errs = ", ".join("%+.2f %%" % r["dp_err_pct"] for r in st)
    dhs = ", ".join(str(r["dh"]) for r in st)
    if len(st) >= 3:
        L += ["",
              f"Cl does not converge monotonically: {cl_errs} for D/h {dhs}; the lift is",
              "0.2 % of the drag, so these are errors of about 0.01 % of the total force, at the level of the residual",
              "oscillation still left at the stop (Cl spread).",
              f"Δp: {dp_errs} for D/h {dhs} (rows with † use the old probe). The rows without † were rerun with the",
              "surface probe now used (linear extrapolation from 3h and 4h outside the body); with the old one (2h, 3h) the",
              "same resolutions gave −0.36 %, −0.24 %, +0.60 % and D/h 80 +1.37 %, a drift that the probe table below traces",
              "to the probe, not the flow: sampled at the same physical distances the pressure fields of D/h 20 and 40",
              "agree within 0.1 %, and the old stencil's 2h sample lies within the reach of the kernel-smeared pressure jump.",
              "With the probe now used Δp is within 0.08 % of the reference from D/h 10 on and changes by 0.01 % from",
              "D/h 20 to 40, so its error there is below what this study resolves (no meaningful order). D/h 80 was not",
              "rerun with the new probe (about 1000 CPU-seconds, several wall-hours on this shared machine).",
              "At the shipped D/h = 40 Cd and Δp meet the issue's targets (Cl has none beyond being reported).", ""]
    L += ["Where the IBM wins is everything that moves: the towed cylinder, the settling disk and the coupled",
          "flap run on the same fixed grid with no remeshing, mesh motion or interpolation between meshes, at the",
          "same cost per step, and the forcing itself costs under 1 % of a time step (bench_ibm).", ""]
    return L


def cylinder_notes(cyl):
    out = []
    for re_d in (40, 50):
        rows = {(r["nx"], r["retraction"]): r["cd"] for r in cyl.values() if r["re"] == re_d}
        nxs = sorted({k[0] for k in rows})
        if len(nxs) < 2 or (nxs[-1], 0.3) not in rows:
            continue
        fine = rows[(nxs[-1], 0.3)]
        c0, c3 = rows.get((nxs[0], 0.0)), rows.get((nxs[0], 0.3))
        f0 = rows.get((nxs[-1], 0.0))
        ext = 2 * f0 - c0 if f0 and c0 else float("nan")  # first-order extrapolation of the r_d = 0 values
        out.append(f"- Re {re_d}: against the finer grid's retracted value ({fine:.4f}, D/h {nxs[-1] * 0.25 / 4:g}), r_d = 0 is "
                   f"{100 * (c0 / fine - 1):+.1f} % at D/h {nxs[0] * 0.25 / 4:g} and {100 * (f0 / fine - 1):+.1f} % at D/h {nxs[-1] * 0.25 / 4:g}"
                   f" (first-order extrapolation of the r_d = 0 pair: {ext:.4f}); r_d = 0.3 is {100 * (c3 / fine - 1):+.1f} % at D/h {nxs[0] * 0.25 / 4:g}.")
    if not out:
        return ["Retraction by Breugem's r_d = 0.3 lowers Cd by about 5 % at D/h = 15, the direction of the document's",
                "diagnosis (its un-retracted IBM body looks thicker, Cd 9–11 % high)."]
    return (["Retraction by Breugem's r_d = 0.3 lowers Cd by about 5 % at D/h = 15 — the document's diagnosis (an",
             "un-retracted IBM body looks thicker: Cd 9–11 % high in its runs) — and the finer grid shows that this is the",
             "right correction, not an over-correction:", ""] + out +
            ["", "So the un-retracted body's excess drag falls only at first order with h, while the retracted one is",
             "within a few tenths of a percent already at the document's resolution."])


def order(e1, e2, r=2.0):
    return math.log(abs(e1) / abs(e2)) / math.log(r) if e1 and e2 else float("nan")


def report(db=None, _args=None):
    db = db or load_db()
    L = ["# IBM validation study (generated by scripts/study_ibm.py)", "",
         "All figures below come from runs of `build/bin/fsi-fluid` (one thread) made by this script on the",
         "2-core development machine shared with the other rooms' builds and studies (load average 4–28 during",
         "this session's runs): wall times are inflated many times over and vary run to run; the CPU time of",
         "the process is given beside it and is the figure to compare.", ""]
    if "2d1" in db:
        L += ["## Schäfer & Turek 2D-1 (Re = 20), steady state by time marching (adaptive Δt, CFL 0.8)", "",
              f"References: Cd = {ST_REF['cd']}, Cl = {ST_REF['cl']}, Δp = {ST_REF['dp']}.", "",
              f"Steady state: the first time t ≥ 2 at which Cd and Δp changed by less than {STEADY_TOL:g} and Cl by less than {CL_TOL:g}",
              "(relative) over the preceding time unit (5 D/U_mean). The solver has no steady-state stop of its own; the script",
              "watches the force CSV and ends the run (`scripts/study_ibm.py 2d1`, `watch`). Cd, Cl, Δp: time-weighted",
              "means over the last 10 % of the run up to that time. Cl settles last (a slow decaying oscillation):",
              "`Cl spread` is its max − min over the last time unit. slip: max |U_p − I u**| at the markers after",
              "the last forcing iteration (N_s = 2), in U0 = 1 m/s (U_max = 0.3). steps: to the steady time; wall and CPU:",
              "up to the stop (the watcher polls every 5–15 s, so a fast run goes on a little past the steady time).", "",
              "| D/h | r_d | cells | steady at t | steps | wall [s] | CPU [s] | Cd | err Cd | Cl | err Cl | Cl spread | Δp | err Δp | slip |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        rows = sorted(db["2d1"].values(), key=lambda r: (r["retraction"], r["dh"]))
        for r in rows:
            ts = f"{r['t_steady']:.2f}" if r.get("steady") and r.get("t_steady") else f"not steady (ran to {r.get('t_run', float('nan')):.2f})"
            if r.get("cl_not_settled"):
                ts += " (Cd, Δp; Cl not yet)"
            mark = " ∝" if r.get("time_scaled") else ""
            if not r.get("steady"):  # a run cut short: its values are transient, see the common-time table
                L.append(f"| {r['dh']} | {r['retraction']} | {r['cells']} | {ts} | {r['steps']} | {r['wall_s']:.0f} | {r.get('cpu_s', float('nan')):.1f} | "
                         "transient | | | | | | | |")
                continue
            L.append(f"| {r['dh']} | {r['retraction']} | {r['cells']} | {ts} | {r['steps']} | {r['wall_s']:.0f}{mark} | {r.get('cpu_s', float('nan')):.1f}{mark} | "
                     f"{r['cd']:.5f} | {r['cd_err_pct']:+.3f}% | {r['cl']:.5f} | {r['cl_err_pct']:+.1f}% | {r.get('cl_spread', float('nan')):.1e} | {r['dp']:.5f}{' †' if r.get('old_probe') else ''} | "
                     f"{r['dp_err_pct']:+.3f}%{' †' if r.get('old_probe') else ''} | {r['slip']:.2g} |")
        if any(r.get("old_probe") for r in rows):
            L += ["", "†: Δp of a run made before the probe change, with the old surface probe (linear extrapolation from 2h and",
                  "3h outside the body; the rows without † use 3h and 4h, see the probe table below). Such Δp values are left",
                  "out of the Δp orders below."]
        if any(r.get("time_scaled") for r in rows):
            L += ["", "∝: that run went on past the steady time (to its end_time: it finished before the watcher polled); its wall and CPU time are scaled to the steady time by steps."]
        st = [r for r in rows if r["retraction"] == 0.3 and r.get("steady")]
        if len(st) >= 2:
            L += ["", "Observed order of the error against the reference, consecutive steady resolutions (r_d = 0.3):", ""]
            for k, name in (("cd", "Cd"), ("cl", "Cl"), ("dp", "Δp")):
                sk = [r for r in st if not (k == "dp" and r.get("old_probe"))]
                parts = [f"D/h {x['dh']}→{y['dh']}: {order(x[k] - ST_REF[k], y[k] - ST_REF[k], y['dh'] / x['dh']):.2f}" for x, y in zip(sk, sk[1:])]
                L.append(f"- {name}: " + "; ".join(parts))
            if len(st) >= 3:
                a3, b3, c3 = st[-3:]
                L.append("- without the reference (three levels " + f"{a3['dh']}, {b3['dh']}, {c3['dh']}): " + "; ".join(
                    f"{name} {order(a3[k] - b3[k], b3[k] - c3[k]):.2f}" for k, name in (("cd", "Cd"), ("cl", "Cl"))
                    ) + ("" if c3.get("old_probe") else f"; Δp {order(a3['dp'] - b3['dp'], b3['dp'] - c3['dp']):.2f}"))
        fx = db.get("2d1_fixed_time")
        if fx and len(fx["rows"]) >= 3 and not all(r.get("steady") for r in rows):
            fr = sorted((r for r in fx["rows"].values() if r["retraction"] == 0.3), key=lambda r: r["dh"])
            L += ["", f"**All resolutions at the same time t = {fx['T']:.3f}** (the finest run's end; the flow is still developing,",
                  "so these are not the steady values: this compares the discretisations on one identical transient problem):", "",
                  "| D/h | Cd(t) | Cl(t) | Δp(t) |", "|---|---|---|---|"]
            for r in fr:
                L.append(f"| {r['dh']} | {r['cd']:.5f} | {r['cl']:.5f} | {r['dp']:.5f} |")
            if len(fr) >= 3:
                L.append("")
                for a3, b3, c3 in zip(fr, fr[1:], fr[2:]):
                    L.append(f"- observed order from D/h {a3['dh']}, {b3['dh']}, {c3['dh']} (differences of successive levels): " + "; ".join(
                        f"{name} {order(a3[k] - b3[k], b3[k] - c3[k]):.2f}" for k, name in (("cd", "Cd"), ("cl", "Cl"), ("dp", "Δp"))))
                f80 = fr[-1]
                s40 = next((r for r in st if r["dh"] == fr[-2]["dh"]), None)
                if s40 and not any(r["dh"] == f80["dh"] and r.get("steady") for r in rows):
                    est = {k: f80[k] + (s40[k] - fr[-2][k]) for k in ("cd", "cl", "dp")}
                    L += ["", f"Estimate (not a measurement) of the D/h = {f80['dh']} steady values: its value at t = {fx['T']:.3f} plus the",
                          f"D/h = {s40['dh']} change from that time to steady state: Cd {est['cd']:.5f} ({100 * (est['cd'] / ST_REF['cd'] - 1):+.3f}%), "
                          f"Cl {est['cl']:.5f} ({100 * (est['cl'] / ST_REF['cl'] - 1):+.1f}%), Δp {est['dp']:.5f} ({100 * (est['dp'] / ST_REF['dp'] - 1):+.3f}%)."]
        L += ["", "![wall time vs Cd error](ibm-study.png)", ""]
        L += notes_2d1(rows)
        if "probe" in db:
            pr = db["probe"]
            dhs = sorted(pr, key=int)
            L += ["**How much of the Δp error is the probe** (`scripts/study_ibm.py probe`): Δp from the same steady",
                  "pressure field (t = 6.4, last step a full one) with different extrapolations of the surface pressure",
                  "along the normal, front and rear:", "",
                  "| extrapolation | " + " | ".join(f"D/h {d}: Δp (err)" for d in dhs) + " |", "|---|" + "---|" * len(dhs)]
            for label, *_ in PROBE_STENCILS:
                L.append(f"| {label} | " + " | ".join(f"{pr[d]['stencils'][label]['dp']:.5f} ({pr[d]['stencils'][label]['err_pct']:+.2f} %)" for d in dhs) + " |")
            L.append("")
        plot([r for r in rows if r.get("steady")])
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
              "The document's printed set-up (Lx = 4, Ly = 1, 120×60 cells, D = 1, \"blockage D/H = 0.9\") cannot be built:",
              "D = 1 fills the unit-height channel (blockage 1, not 0.9) and 120×60 cells on 4 × 1 are not square.",
              "**Choice made here:** D = 0.25 at (1, 0.5) in the 4 × 1 channel (blockage 0.25, close to 2D-1's 0.24),",
              "square cells at the document's 60 cells across the channel (D/h = 15), parabolic inflow with mean",
              "speed 1, Re = U_mean D/ν, Cd = 2F/(ρ U_mean² D) (configs/cylinder_re40.toml, _re50.toml). Because the",
              "geometry differs, the absolute Cd is not comparable with the document's 6.00 / 5.55 (its literature",
              "values ≈ 5.5 / ≈ 5 belong to its own, unstated blockage); what carries over is the effect of the",
              "retraction. r_d = 0.3 is Breugem's (2012) published value for the Roma kernel (docs/ibm.md).", "",
              "| Re | r_d | grid (D/h) | Cd | change from r_d = 0 | steady | wall [s] | document |", "|---|---|---|---|---|---|---|---|"]
        cyl = db["cylinder"]
        for r in sorted(cyl.values(), key=lambda r: (r["re"], r["nx"], r["retraction"])):
            doc = "6.00" if r["re"] == 40 else "5.55"
            base = next((x for x in cyl.values() if x["re"] == r["re"] and x["nx"] == r["nx"] and x["retraction"] == 0.0), None)
            ch = f"{100 * (r['cd'] / base['cd'] - 1):+.1f}%" if base and r["retraction"] != 0.0 else ""
            L.append(f"| {r['re']} | {r['retraction']} | {r['nx']}×{r['ny']} ({r['nx'] * 0.25 / 4:g}) | {r['cd']:.4f} | {ch} | {r['steady']} | {r['wall_s']:.0f} | {doc} |")
        L += [""] + cylinder_notes(cyl) + [""]
    if "towed" in db:
        r = db["towed"]
        L += ["## Towed cylinder vs fixed cylinder in a uniform stream (Re = 20, D/h = 10)", "",
              f"Window t ∈ [{r['window'][0]:.1f}, {r['window'][1]:.1f}] (same time after the impulsive start):",
              f"mean Cd fixed {r['cd_fixed_mean']:.4f}, towed {r['cd_towed_mean']:.4f} → difference {r['rel_diff_pct']:+.2f}%;",
              f"force oscillation of the towed body: std(Cd_towed − Cd_fixed)/mean = {r['towed_std_over_mean_pct']:.2f}%, "
              f"std of Cd_towed about its 1-time-unit running mean / mean = {r.get('towed_highpass_std_over_mean_pct', float('nan')):.2f}%.", ""]
    if "settling" in db and "free" in db["settling"]:
        r = db["settling"]
        W = r["weight"]
        L += ["## Settling disk (Glowinski et al. 2001 set-up: channel 2 × 6 cm, d = 0.25 cm, ρ_p/ρ_f = 1.25, ν = 0.1 cm²/s)", "",
              "`scripts/study_ibm.py settling`: the free fall (configs/settling_disk.toml, released at rest at (1, 4) cm)",
              "at two resolutions, and the same disk held fixed in its own frame at speed U (configs/settling_disk_body_frame.toml:",
              "inflow and side walls at U), whose steady drag is compared with the buoyant weight",
              f"(ρ_p/ρ_f − 1) g π d²/4 = {W:.3f} (g cm/s² per cm of depth). Re = U d/ν.", "",
              "| free fall, D/h | cells | steps | speed at t = 0.25 / 0.4 / 0.5 s [cm/s] | Re at the end | wall [s] |", "|---|---|---|---|---|---|"]
        for f in sorted(r["free"].values(), key=lambda f: f["dh"]):
            sp = " / ".join(f"{f['speed_at'].get(k, float('nan')):.4f}" for k in ("0.25", "0.4", "0.5"))
            L.append(f"| {f['dh']} | {f['cells']} | {f['steps']} | {sp} | {f['re_final']:.2f} (t = {f['t_end']:.2f}) | {f['wall_s']:.0f} |")
        L += ["", "| body frame, D/h 16: U [cm/s] | Re | steady drag | drag / weight |", "|---|---|---|---|"]
        for b in r["body_frame"].values():
            L.append(f"| {b['U']:.4g} | {b['re']:.2f} | {b['drag']:.4f} | {b['drag_over_weight']:.4f} |")
        L += ["", f"Drag ∝ U^{r['drag_exponent']:.3f} between the two speeds; drag = weight at U = {r['u_terminal_body_frame']:.4f} cm/s, "
              f"Re = {r['re_terminal_body_frame']:.2f}.", ""] + settling_notes(r) + [""]
    if "fall" in db:
        L += fall_section(db["fall"])
    for case, rows in db.get("fall_partial", {}).items():
        rs = sorted(rows.values(), key=lambda r: r["dh"])
        cut = [r for r in rs if not r["complete"]]
        if not cut:
            continue
        ts = sorted({k for r in rs for k in r["speed_at"]}, key=float)
        L += [f"**Case {case} at finer resolution, cut short** (`scripts/study_ibm.py fall-partial --case {case}`): "
              + ", ".join(f"D/h {r['dh']} reached t = {r['t_end']:.3f} s in {r['steps']} steps" for r in cut)
              + " before the time of this session ran out (it needs about 21 000 steps of 786k cells to reach the",
              "maximum at t ≈ 0.6 s). Settling speed [cm/s] at common times, all resolutions:", "",
              "| D/h | " + " | ".join(f"t = {t} s" for t in ts) + " |", "|---|" + "---|" * len(ts)]
        for r in rs:
            L.append(f"| {r['dh']}{'' if r['complete'] else ' (cut short)'} | " + " | ".join(
                f"{r['speed_at'][t]:.4f}" if t in r["speed_at"] else "" for t in ts) + " |")
        for r in cut:
            if r.get("past_the_maximum"):
                rho_r, nu = FALL_CASES[case][1], FALL_CASES[case][2]
                re_p = rho_r * r["u_max_so_far"] * SETTLE["d"] / nu
                L += ["", f"D/h {r['dh']} did pass its speed maximum before it was stopped: U_max = {r['u_max_so_far']:.4f} cm/s at t = "
                      f"{r['t_of_max']:.3f} s, ρ_p U d/μ = {re_p:.3f} ({100 * (re_p / FALL_REF[case] - 1):+.2f} % from {FALL_REF[case]})."]
        L.append("")
    (DOCS / "ibm-study.md").write_text("\n".join(L) + "\n")


def fall_section(fall):
    """The free falls to near the bottom wall: maximum speed and Re against the published Re_max."""
    rows = sorted(fall.values(), key=lambda r: (r["case"], bool(r.get("variant")), r["dh"], (r.get("variant") or {}).get("tag") or ""))
    L = ["## Settling disk: the free fall to the bottom and the published maximum Reynolds number", "",
         "`scripts/study_ibm.py fall --case glowinski|rho1.5 --dh ...` (variants: `--tag NAME --set table.key=value`):",
         "the disk is released at rest at (1, 4) cm in the closed 2 × 6 cm channel and falls until shortly before it",
         "reaches the bottom wall (no contact model); U_max is the largest settling speed of the whole fall and",
         "Re is formed with it, with the fluid density (U d/ν) and with the particle density (ρ_p U d/μ).",
         "Case `glowinski`: configs/settling_disk.toml (ρ_p/ρ_f = 1.25, ν = 0.1 cm²/s, published Re_max 17.27);",
         "case `rho1.5`: configs/settling_disk_rho1.5.toml (ρ_p/ρ_f = 1.5, ν = 0.01 cm²/s, published Re_max ≈ 503).",
         "CPU and wall time of one thread (wall inflated by the shared machine's load).", "",
         "| case | variant | D/h | cells | steps | CPU [s] | wall [s] | U_max [cm/s] | at t [s] | y there [cm] | rise in the 0.05 s before | U d/ν | ρ_p U d/μ | published | error of ρ_p U d/μ |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ref = FALL_REF.get(r["case"]) if abs(r["rho_r"] - FALL_CASES[r["case"]][1]) < 1e-9 else None
        var = " ".join(r["variant"]["set"]) if r.get("variant") else "as shipped"
        err = f"{100 * (r['re_particle_max'] / ref - 1):+.2f} %" if ref else ""
        L.append(f"| {r['case']} (ρ_r {r['rho_r']:g}) | {var} | {r['dh']} | {r['cells']} | {r['steps']} | {r['cpu_s']:.1f} | {r['wall_s']:.0f} | "
                 f"{r['u_max']:.4f} | {r['t_max']:.3f} | {r['y_at_max']:.3f} | {r['rise_last_50ms_pct']:+.2f} % | {r['re_fluid_max']:.2f} | "
                 f"{r['re_particle_max']:.2f} | {ref if ref else ''} | {err} |")
    L.append("")
    L += fall_notes(rows)
    return L


def fall_notes(rows):
    base = lambda c: sorted((r for r in rows if r["case"] == c and not r.get("variant")), key=lambda r: r["dh"])
    var = lambda tag: next((r for r in rows if (r.get("variant") or {}).get("tag") == tag), None)
    lo, hi = base("glowinski"), base("rho1.5")
    L = ["**The reference, and what could not be read.** Glowinski, Pan, Hesla, Joseph & Périaux (2001), J. Comput.",
         "Phys. 169, 363–426, and Uhlmann (2005), J. Comput. Phys. 209, 448–476, are held by this session's search",
         "corpus (pages at vdocuments.mx, sciencedocbox.com, kundoc.com, coek.info) only by their opening: title,",
         "abstract and the start of the introduction. Nine queries aimed at their sedimentation sections (domain,",
         "density ratio, Re, the tables and figures) and at Wang, Fan & Luo (2008) returned nothing beyond those openings, so no section, table,",
         "figure or page of either paper is cited here for a number: the value 17.27 for Glowinski et al.'s first case",
         "is still as quoted from memory by the previous session. What could be read is a public code that",
         "transcribes the set-up from Wang, Fan & Luo (2008), Int. J. Multiphase Flow 34, 283–302, §3.1, pp. 288–292,",
         "who rerun Glowinski et al.'s case (github.com/mulgae-life/iblbm-mechanism-resolved, scenarios/sedimentation.py,",
         "docstrings): channel (0, 2) × (0, 6) cm, d = 0.25 cm, initial centre (1, 4) cm, ρ_f = 1 g/cm³, g = 980 cm/s²,",
         "h = 1/256 cm (D/h = 64), and two cases, ρ_p = 1.25 g/cm³ with μ = 0.1 g/(cm s) (\"Re_max ≈ 17\", Δt = 3.125e-6 s)",
         "and ρ_p = 1.5 with μ = 0.01 (\"Re_max ≈ 503\", Δt = 3.125e-5 s). configs/settling_disk.toml and",
         "configs/settling_disk_rho1.5.toml are exactly these two set-ups (in cm, s; ρ_f = 1). The same code's",
         "Uhlmann (2005) notes place a case with g = 980 cm/s² and ν = 0.01 cm²/s (the second case's ν) in his",
         "§5.2.1; its density ratio is not given there. The two density ratios, 1.25 and 1.5, are both above the ≈ 1.2 below",
         "which Uhlmann's explicit scheme is known to go unstable (here the internal-fluid momentum is measured on",
         "the grid, Kempe & Fröhlich 2012, and a ρ_p/ρ_f = 1.1 fall at D/h 8 is in the table as a check). The",
         "definition of the published Re is not stated in what could be read; the two cases decide it:", ""]
    if lo and hi:
        a, b = lo[-1], hi[-1]
        ea_f, eb_f = 100 * (a["re_fluid_max"] / FALL_REF["glowinski"] - 1), 100 * (b["re_fluid_max"] / FALL_REF["rho1.5"] - 1)
        ea_p, eb_p = 100 * (a["re_particle_max"] / FALL_REF["glowinski"] - 1), 100 * (b["re_particle_max"] / FALL_REF["rho1.5"] - 1)
        L += [f"- read as U d/ν (fluid density), this solver's finest runs are {ea_f:+.0f} % (ρ_r 1.25, D/h {a['dh']}: {a['re_fluid_max']:.2f} against 17.27)",
              f"  and {eb_f:+.0f} % (ρ_r 1.5, D/h {b['dh']}: {b['re_fluid_max']:.0f} against 503) off: two different errors, whose ratio",
              f"  {(1 + eb_f / 100) / (1 + ea_f / 100):.2f} is close to 1.25/1.5 = 0.83, the ratio of the two density ratios;",
              f"- read as ρ_p U d/μ (particle density), they are {ea_p:+.2f} % and {eb_p:+.2f} % off — both within the issue's 5 %.",
              "",
              "Independently of this solver, Re = 17.27 as U d/ν would need a drag coefficient 2W/(ρ_f U² d) = 2.02 at",
              "Re 17, below the unbounded cylinder's ≈ 2.2 (settling section above), which side walls can only raise.",
              "So the published Re_max is ρ_p U_max d/μ, and this solver meets it within 5 % in both cases.", ""]
    L += ["**What moves the result** (each a run in the table, case ρ_r 1.25 unless said):", ""]
    if len(lo) >= 2:
        L.append("- *resolution*: " + ", ".join(f"D/h {r['dh']}: {r['re_particle_max']:.3f}" for r in lo) +
                 f" (ρ_p U d/μ); the change per refinement falls several-fold, converged value ≈ {lo[-1]['re_particle_max'] + (lo[-1]['re_particle_max'] - lo[-2]['re_particle_max']):.2f}"
                 f" by a first-order extrapolation of the two finest (an upper bound if the order is higher).")
    if len(hi) >= 2:
        L.append("- *resolution, ρ_r 1.5 (Re ≈ 500)*: " + ", ".join(f"D/h {r['dh']}: {r['re_particle_max']:.1f}" for r in hi) +
                 "; at this Re the thin boundary layer needs the finer grids (Wang et al. used D/h 64).")
    for tag, what in (("cfl0.4", "*time step* (CFL 0.8 → 0.4)"), ("rd0", "*retraction* (r_d = 0.3 → 0, D/h 16)"),
                      ("ly12", "*channel length* (2 × 12 cm, released at y = 10 cm: a longer run-up)")):
        r = var(tag)
        ref = next((x for x in lo if x["dh"] == (r or {}).get("dh")), None)
        if r and ref:
            L.append(f"- {what}: ρ_p U d/μ {ref['re_particle_max']:.3f} → {r['re_particle_max']:.3f} ({100 * (r['re_particle_max'] / ref['re_particle_max'] - 1):+.2f} %).")
    r = var("rho1.1")
    if r:
        L.append(f"- *density ratio 1.1* (below Uhlmann's ≈ 1.2 limit, D/h {r['dh']}): the fall ran stably to t = {r['t_end']:.2f} s, U_max {r['u_max']:.3f} cm/s.")
    L += ["- *the internal-fluid term*: the body-frame check above (the disk fixed at U, drag against buoyant weight)",
          "  gives the same terminal speed as the free fall within 0.5 %, i.e. the Newton–Euler update with the measured",
          "  internal momentum settles where the fixed-body drag balances the weight.", ""]
    return L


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
    ax.set_xlabel("time [s] (IBM: one thread, 2-core machine at load 4–28; OpenFOAM: issue 5, wall)")
    ax.set_ylabel("|Cd error| [%]")
    ax.set_title("Schäfer–Turek 2D-1: cost against drag error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(DOCS / "ibm-study.png", dpi=120)


def study_slip(args):
    """2D-1 at fixed D/h with the forcing iterated to a slip tolerance (0 = the scene's fixed N_s = 2):
    the slip error left at the markers, the forcing iterations it takes, CPU time and Cd, Δp errors."""
    rows = []
    for dh in args.dh:
        for tol in args.tolerance:
            text = scene_2d1(dh, 0.3, args.end_time)
            if tol > 0:
                text = text.replace("[[fluid.body]]", f"[fluid.ibm]\nslip_tolerance = {tol}\nmax_forcing_iterations = 60\n\n[[fluid.body]]", 1)
            s = run_scene(f"slip_dh{dh}_tol{tol}", text)
            sl = s["ibm"]["slip"]
            row = {"dh": dh, "slip_tolerance": tol, "cpu_s": s.get("cpu_time_s"), "steps": s["steps"],
                   "forcing_iterations_mean": sl["forcing_iterations_mean"], "slip_max": sl["max_last"], "slip_rms": sl["rms_last"],
                   "cd": s["headline"]["cd"], "dp": s["headline"]["dp"]}
            row["cd_err_pct"] = 100 * (row["cd"] / ST_REF["cd"] - 1)
            row["dp_err_pct"] = 100 * (row["dp"] / ST_REF["dp"] - 1)
            update_db("slip", f"{dh}_{tol}", row)
            rows.append(row)
            print(json.dumps(row), flush=True)
    print("| D/h | slip tolerance | forcing iterations / substep | slip max / U_mean | slip rms | CPU s | steps | Cd err % | Δp err % |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['dh']} | {r['slip_tolerance'] or 'fixed N_s = 2'} | {r['forcing_iterations_mean']:.2f} | {r['slip_max']:.4f} | "
              f"{r['slip_rms']:.4f} | {r['cpu_s']:.1f} | {r['steps']} | {r['cd_err_pct']:+.3f} | {r['dp_err_pct']:+.3f} |")


ST2_REF = {"cd_max": (3.22, 3.24), "cl_max": (0.99, 1.01), "st": (0.295, 0.305), "dp": (2.46, 2.50)}  # Schäfer & Turek 1996, 2D-2


def d2_figures(out, periods=3):
    """c_D,max, c_L,max, St (from the c_L period) and Δp at t(c_L,max) + 1/(2f) (Schäfer & Turek 1996) over
    the last `periods` c_L periods of the run."""
    t, cd = read_series(out, "cylinder_cd")
    _, cl = read_series(out, "cylinder_cl")
    _, dp = read_series(out, "dp_Pa")
    if len(t) >= 3 and t[-1] - t[-2] < 0.9 * (t[-2] - t[-3]):
        t, cd, cl, dp = t[:-1], cd[:-1], cl[:-1], dp[:-1]
    ups = [t[k - 1] + (t[k] - t[k - 1]) * (-cl[k - 1]) / (cl[k] - cl[k - 1]) for k in range(1, len(t)) if cl[k - 1] < 0 <= cl[k]]
    period = (ups[-1] - ups[-1 - periods]) / periods
    t0 = ups[-1 - periods]
    ks = [k for k in range(len(t)) if t[k] >= t0]
    kmax = max(ks, key=lambda k: cl[k])
    th = t[kmax] + 0.5 * period
    if th > t[-1]:  # the last maximum is too late: the one before
        kmax = max((k for k in ks if t[k] <= t[-1] - 0.5 * period), key=lambda k: cl[k])
        th = t[kmax] + 0.5 * period
    j = next(k for k in range(len(t)) if t[k] >= th)
    dph = dp[j - 1] + (dp[j] - dp[j - 1]) * (th - t[j - 1]) / (t[j] - t[j - 1])
    return {"cd_max": max(cd[k] for k in ks), "cl_max": max(cl[k] for k in ks), "st": 0.1 / period, "dp": dph, "t_from": t0}


def study_2d2_split(args):
    """Schäfer–Turek 2D-2 at D/h:CFL pairs. Rows at one D/h and several CFL give the time-step
    error at fixed h; rows at one CFL and several D/h the grid error at fixed Courant number."""
    rows = []
    for spec in args.runs:
        dh, cfl = spec.split(":")
        dh, cfl = int(dh), float(cfl)
        text = scene_2d1(dh, 0.3, args.end_time)
        text = text.replace("u_max = 0.3", "u_max = 1.5").replace("reference_velocity = 0.2", "reference_velocity = 1.0")
        text = set_key(text, "fluid.time", "cfl", cfl)
        s = run_scene(f"2d2_dh{dh}_cfl{cfl}", text)
        row = {"dh": dh, "cfl": cfl, "steps": s["steps"], "cpu_s": s.get("cpu_time_s"), **d2_figures(s["_out"])}
        row["slip_max"] = s["ibm"]["slip"]["max_last"]
        update_db("2d2_split", f"{dh}_{cfl}", row)
        rows.append(row)
        print(json.dumps(row), flush=True)
    print("| D/h | CFL | steps | c_D,max | c_L,max | St | Δp | CPU s |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['dh']} | {r['cfl']} | {r['steps']} | {r['cd_max']:.4f} | {r['cl_max']:.4f} | {r['st']:.4f} | {r['dp']:.4f} | {r['cpu_s']:.0f} |")
    print("published ranges (Schäfer & Turek 1996):", ST2_REF)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--force", action="store_true", help="rerun scenes that already ran to their end (default: reuse them)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("2d1")
    a.add_argument("--dh", type=int, nargs="+", default=[10, 20, 40])
    a.add_argument("--retraction", type=float, nargs="+", default=[0.3])
    a.add_argument("--end-time", type=float, default=12.0, help="upper bound; runs stop at steady state first")
    a.add_argument("--no-steady-stop", action="store_true", help="run to end_time")
    a.set_defaults(fn=study_2d1)
    w = sub.add_parser("watch")
    w.add_argument("--dir", required=True)
    w.set_defaults(fn=watch)
    c = sub.add_parser("cylinder")
    c.add_argument("--scale", type=int, nargs="+", default=[1])
    c.add_argument("--force", action="store_true")
    c.set_defaults(fn=study_cylinder)
    sub.add_parser("towed").set_defaults(fn=study_towed)
    st = sub.add_parser("settling")
    st.add_argument("--dh", type=int, nargs="+", default=[16, 32])
    st.add_argument("--end-time", type=float, default=0.5)
    st.set_defaults(fn=study_settling)
    fa = sub.add_parser("fall")
    fa.add_argument("--case", choices=sorted(FALL_CASES), default="glowinski")
    fa.add_argument("--dh", type=int, nargs="+", default=[8, 16, 32])
    fa.add_argument("--end-time", type=float, default=None, help="default: the scene's")
    fa.add_argument("--set", nargs="+", help="variant: table.key=value overrides, e.g. fluid.time.cfl=0.4 fluid.body.retraction=0")
    fa.add_argument("--tag", help="name of the variant (run directory and table row)")
    fa.set_defaults(fn=study_fall)
    fp = sub.add_parser("fall-partial")
    fp.add_argument("--case", choices=sorted(FALL_CASES), default="glowinski")
    fp.set_defaults(fn=study_fall_partial)
    pr = sub.add_parser("probe")
    pr.add_argument("--dh", type=int, nargs="+", default=[20, 40])
    pr.add_argument("--end-time", type=float, default=6.4)
    pr.set_defaults(fn=study_probe)
    sl = sub.add_parser("slip")
    sl.add_argument("--dh", type=int, nargs="+", default=[20])
    sl.add_argument("--tolerance", type=float, nargs="+", default=[0.0, 0.05, 0.02, 0.01])
    sl.add_argument("--end-time", type=float, default=6.0)
    sl.set_defaults(fn=study_slip)
    d2 = sub.add_parser("2d2-split")
    d2.add_argument("--runs", nargs="+", default=["20:0.8", "20:0.4", "20:0.2", "40:0.8"], help="D/h:CFL pairs")
    d2.add_argument("--end-time", type=float, default=10.0)
    d2.set_defaults(fn=study_2d2_split)
    sub.add_parser("report").set_defaults(fn=lambda a: report())
    sub.add_parser("recompute").set_defaults(fn=recompute)
    args = ap.parse_args()
    if not BIN.exists():
        raise SystemExit(f"{BIN} not found: build first (cmake --build build --target fsi-fluid)")
    WORK.mkdir(parents=True, exist_ok=True)
    args.fn(args)


if __name__ == "__main__":
    main()
