#!/usr/bin/python3
"""The document's flap studies (seed-summary §5): damping c_d = 1e4, 1e5, 1e6 at Re = 125 and
Re = 500 at c_d = 1e5, run one after another through fsi-launch, then tabulated with the
quantified findings into docs/flap-study.md, with the tip plots (Fig. 6.5 / 6.7 style).

usage: /usr/bin/python3 scripts/study_flap.py [--resolution full|coarse] [--out out/study_flap]
                                              [--windows N] [--only c1e4,c1e5,c1e6,re500]

full   : configs/flap_re125_c1e4.toml, flap_re125_c1e5.toml, flap_re125_c1e6.toml, flap_re500_c1e5.toml
coarse : the same physics on the integration test's grids (configs/flap_coarse_test.toml:
         fluid h = 0.05 L0, PD dx = 1e-4 m, 50 PD steps per window), to t = 10 s.
The Re = 125 runs share one fluid start-up (its state file is copied into each run directory).
--report-only rewrites the report from the run directories. Other modes: --refinement, --rigid,
--overshoot, --added-mass (see their functions and scripts/study_flap.sh).
"""
import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = [  # name, re, c_d, full config
    ("c1e4", 125.0, 1.0e4, "flap_re125_c1e4.toml"),
    ("c1e5", 125.0, 1.0e5, "flap_re125_c1e5.toml"),
    ("c1e6", 125.0, 1.0e6, "flap_re125_c1e6.toml"),
    ("re500", 500.0, 1.0e5, "flap_re500_c1e5.toml"),
    ("c0", 125.0, 0.0, "flap_re125_c0.toml"),  # no artificial damping (implicit coupling only)
]
DEFAULT = "c1e4,c1e5,c1e6,re500"


def sub(text, pattern, repl):
    new, n = re.subn(pattern, repl, text, count=1, flags=re.M)
    if n != 1:
        raise SystemExit(f"study_flap: cannot set {pattern!r} in the scene")
    return new


def scene_text(case, resolution, windows):
    name, re_, cd, cfg = case
    if resolution == "full":
        text = open(os.path.join(ROOT, "configs", cfg)).read()
    else:
        text = open(os.path.join(ROOT, "configs", "flap_coarse_test.toml")).read()
        text = sub(text, r"^name = .*$", f'name = "flap_coarse_{name}"')
        text = sub(text, r"^re = .*$", f"re = {re_}")
        text = sub(text, r"^damping_kg_m3_s = \S+", f"damping_kg_m3_s = {cd:.1e}")
        text = sub(text, r"^startup_time = .*$", "startup_time = 30.0")
        text = sub(text, r"^startup_tolerance = .*$", "startup_tolerance = 1.0e-4")
        text = sub(text, r"^interval = .*$", "interval = 2.0")
        text = sub(text, r"^frame_interval_s = .*$", "frame_interval_s = 1.0")
        text = sub(text, r"^windows = .*$", "windows = 6667")
        text = sub(text, r"^end_time_s = 0.3$", "end_time_s = 10.0")
    if windows:
        text = sub(text, r"^windows = .*$", f"windows = {windows}")
    return text


def run_case(case, args, startup_from):
    name = case[0]
    out = os.path.join(args.out, name)
    os.makedirs(out, exist_ok=True)
    scene = os.path.join(args.out, f"{name}.toml")
    with open(scene, "w") as f:
        f.write(scene_text(case, args.resolution, args.windows))
    if startup_from and os.path.exists(startup_from):
        shutil.copy(startup_from, os.path.join(out, "fluid_startup.state"))
    t0 = time.time()
    log = open(os.path.join(args.out, f"{name}.log"), "w")
    rc = subprocess.call([os.path.join(args.bin_dir, "fsi-launch"), scene, "--out", out,
                          "--bin-dir", args.bin_dir], stdout=log, stderr=subprocess.STDOUT)
    wall = time.time() - t0
    summary = {}
    if os.path.exists(os.path.join(out, "summary.json")):
        summary = json.load(open(os.path.join(out, "summary.json")))
    print(f"{name}: exit {rc}, {wall:.0f} s", flush=True)
    subprocess.call(["/usr/bin/python3", os.path.join(ROOT, "scripts", "plot_flap.py"), out])
    return {"name": name, "re": case[1], "cd": case[2], "rc": rc, "wall": wall, "summary": summary, "out": out}


def tip_series(out):
    import csv
    with open(os.path.join(out, "flap_tip.csv")) as f:
        rows = list(csv.reader(f))[1:]
    return [float(r[0]) for r in rows], [float(r[1]) for r in rows]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--resolution", choices=["full", "coarse"], default="full")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "study_flap"))
    ap.add_argument("--windows", type=int, default=0, help="override the number of windows (tests)")
    ap.add_argument("--only", default=DEFAULT)
    ap.add_argument("--tag", default="", help="suffix of the report files (docs/flap-study-<resolution><tag>.md)")
    ap.add_argument("--docs", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--bin-dir", default=os.path.join(ROOT, "build", "bin"),
                    help="where fsi-launch and the participants are (a copy lets a long study survive rebuilds)")
    ap.add_argument("--noise", nargs="+", metavar="DIR",
                    help="run nothing: print the interface force's noise over t = 5-10 s and the coupling "
                         "iterations of these run directories (load_noise)")
    ap.add_argument("--noise-from", type=float, default=5.0)
    ap.add_argument("--noise-to", type=float, default=10.0)
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing: rewrite the report from the run directories of an earlier study")
    a = ap.parse_args()
    if a.noise:
        print("| run | force x std/mean | force y std/mean | iterations / window (run; t window) | windows 1 / 2 / 3+ | slip error (U0) |")
        print("| --- | ---: | ---: | ---: | --- | ---: |")
        for d in a.noise:
            n = load_noise(d, a.noise_from, a.noise_to)
            print(f"| {d} | {100 * n['force_x_rel_std']:.2f} % | {100 * n['force_y_rel_std']:.2f} % | "
                  f"{n['iterations_mean']:.3f}; {n['iterations_mean_window']:.3f} | {' / '.join(map(str, n['iterations_1_2_3plus']))} | "
                  f"{n['slip_error_mean']:.4f} |")
        return 0
    a.out = os.path.join(a.out, a.resolution)
    os.makedirs(a.out, exist_ok=True)
    cases = [c for c in CASES if not a.only or c[0] in a.only.split(",")]
    results = []
    if a.report_only:
        walls = {}  # keep the wall times the study measured (fsi-launch's own differs by the start of python)
        old_csv = os.path.join(a.docs, f"flap-study-{a.resolution + a.tag}.csv")
        if os.path.exists(old_csv):
            for line in open(old_csv).read().splitlines()[1:]:
                f = line.split(",")
                walls[f[0]] = float(f[-1])
        for name, re_, cd, _ in cases:
            out = os.path.join(a.out, name)
            s = json.load(open(os.path.join(out, "summary.json")))
            results.append({"name": name, "re": re_, "cd": cd, "rc": 0 if s.get("status") == "ok" else 1,
                            "wall": walls.get(name, s.get("wall_time_s", 0.0)), "summary": s, "out": out})
        write_report(results, a)
        return 0
    startup = None
    for c in cases:
        r = run_case(c, a, startup if c[1] == 125.0 else None)
        if c[1] == 125.0 and startup is None:
            startup = os.path.join(r["out"], "fluid_startup.state")
        results.append(r)
    write_report(results, a)
    return 0


def write_report(results, a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    tag = a.resolution + a.tag
    by = {r["name"]: r for r in results}
    lines = [f"## Flap study, {tag} resolution\n",
             f"Command: `scripts/study_flap.sh --resolution {tag}` (runs in {a.out}).\n",
             "| run | Re | c_d (N s m^-4) | exit | tip final (mm) | mean (mm) | amplitude (mm) | f (Hz) | max (mm) | jitter (µm rms) | iterations mean / max | comm_share | wall (s) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        s = r["summary"]
        tip = s.get("tip", {}) if isinstance(s.get("tip"), dict) else {}
        def mm(k):
            return f"{1e3 * tip[k]:.4f}" if k in tip else "—"

        def hz(f):  # null: no oscillation, or a ripple below the summary's ripple_threshold
            return "—" if f is None else f"{f:.2f}"
        it = f"{s.get('coupling_iterations_mean', float('nan')):.2f} / {s.get('coupling_iterations_max', '—')}"
        cs = s.get("comm_share")
        jit = tip_jitter(r["out"]) if os.path.exists(os.path.join(r["out"], "structure_watch.csv")) else float("nan")
        lines.append(f"| {r['name']} | {r['re']:.0f} | {r['cd']:.0e} | {r['rc']} | {mm('final')} | {mm('mean')} | {mm('amplitude')} | "
                     f"{hz(tip.get('frequency_hz'))} | {mm('max')} | {1e6 * jit:.2f} | {it} | {cs if cs is None else f'{cs:.3f}'} | {r['wall']:.0f} |")
    lines += ["", "jitter: rms of the tip's motion about its 0.5 s moving mean over the last half (the oscillation "
              "without the slow creep).", ""]
    # quantified findings of the document
    def tipv(n, k):
        try:
            return by[n]["summary"]["tip"][k]
        except Exception:
            return None
    f5 = tipv("c1e5", "final")
    checks = []
    if f5:
        for n in ("c1e4", "c1e6"):
            fn = tipv(n, "final")
            if fn is not None:
                d = abs(fn - f5) / abs(f5)
                checks.append(f"- final tip deflection {n} vs c1e5: {100 * d:.2f}% ({'within' if d < 0.01 else 'NOT within'} 1%)")
        mx, fn = tipv("c1e6", "max"), tipv("c1e6", "final")
        if mx is not None:
            over = (mx - fn) / abs(fn)
            text = f"- c_d = 1e6: (max − final)/final = {100 * over:.3f}%"
            if os.path.exists(os.path.join(by["c1e6"]["out"], "fluid_interface.csv")):
                # the criterion of docs/flap-study.md §2a: the tip against the quasi-static deflection
                # under the current load, beyond that deflection's own equilibrium band
                r = tip_against_load(by["c1e6"]["out"])
                band = max(abs(r["band_lo"]), abs(r["band_hi"]))
                text += (f"; against the load: the tip first reaches the quasi-static deflection u_qs at t = {r['t_meet']:.2f} s and "
                         f"exceeds it by at most {r['approach_excess']:+.2f}% up to one period later, inside u_qs's "
                         f"equilibrium band ±{band:.2f}% ({'no overshoot' if r['approach_excess'] < band else 'overshoots'}); "
                         f"the load itself overshoots by {r['load_over']:+.1f}% at t = {r['t_load_max']:.2f} s")
            else:
                text += f" ({'no overshoot' if over < 1e-3 else 'overshoots'})"
            checks.append(text)
        m500, a500 = tipv("re500", "mean"), tipv("re500", "amplitude")
        if m500 is not None:
            d = abs(m500 - f5) / abs(f5)
            text = (f"- Re = 500: mean {1e3 * m500:.4f} mm, {100 * d:.2f}% from the Re = 125 equilibrium "
                    f"({'within' if d < 0.05 else 'NOT within'} 5%); amplitude {1e3 * a500:.4f} mm over the last half "
                    f"({'above' if a500 > 0.01 * abs(m500) else 'below'} 1% of the mean, f = {tipv('re500', 'frequency_hz') or 0:.2f} Hz; 0: none above the ripple threshold)")
            if "c1e5" in by:  # the oscillation above the coupling's noise floor (the Re = 125 run's)
                def tip_std(out):
                    t, u = watch_series(out)
                    sel = [u[i] for i in range(len(t)) if t[i] >= t[-1] / 2]
                    mu = sum(sel) / len(sel)
                    return (sum((x - mu) ** 2 for x in sel) / len(sel)) ** 0.5
                s5, s1 = tip_std(by["re500"]["out"]), tip_std(by["c1e5"]["out"])
                j5, j1 = tip_jitter(by["re500"]["out"]), tip_jitter(by["c1e5"]["out"])
                text += (f"; tip std {1e6 * s5:.1f} µm against {1e6 * s1:.1f} µm at Re = 125, an excess of "
                         f"{1e6 * max(s5 ** 2 - s1 ** 2, 0) ** 0.5:.1f} µm rms; jitter {1e6 * j5:.2f} against {1e6 * j1:.2f} µm rms "
                         f"({'keeps oscillating' if j5 > 2 * j1 else 'no oscillation above the Re = 125 run'}, docs/flap-study.md §2c)")
            checks.append(text)
    lines += ["Quantified findings (document §6):", ""] + (checks or ["- (runs missing)"]) + [""]
    # figures
    for fig_name, names, title in ((f"flap-damping-{tag}.png", ["c1e4", "c1e5", "c1e6"], "Re = 125, damping study (cf. Fig. 6.5)"),
                                   (f"flap-reynolds-{tag}.png", ["c1e5", "re500"], "c_d = 1e5, Re = 125 and 500 (cf. Fig. 6.7)")):
        fig, ax = plt.subplots(figsize=(8, 4.2))
        for n in names:
            if n in by and os.path.exists(os.path.join(by[n]["out"], "flap_tip.csv")):
                t, u = tip_series(by[n]["out"])
                ax.plot(t, [1e3 * v for v in u], lw=1.1, label=f"{n} (Re {by[n]['re']:.0f}, c_d {by[n]['cd']:.0e})")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("point A displacement along the flow (mm)")
        ax.set_title(title + f", {tag} grids")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(a.docs, fig_name), dpi=120)
        plt.close(fig)
        lines.append(f"![{title}]({fig_name})\n")
    path = os.path.join(a.docs, f"flap-study-{tag}.md")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(a.docs, f"flap-study-{tag}.csv"), "w") as f:
        f.write("run,re,c_d,exit,tip_final_m,tip_mean_m,tip_amplitude_m,tip_frequency_hz,tip_max_m,iterations_mean,wall_s\n")
        for r in results:
            tip = r["summary"].get("tip", {}) if isinstance(r["summary"].get("tip"), dict) else {}
            f.write(f"{r['name']},{r['re']},{r['cd']},{r['rc']},{tip.get('final', '')},{tip.get('mean', '')},{tip.get('amplitude', '')},"
                    f"{'' if tip.get('frequency_hz') is None else tip['frequency_hz']},{tip.get('max', '')},{r['summary'].get('coupling_iterations_mean', '')},{r['wall']:.1f}\n")
    print(path)


# ---- the three-resolution refinement (c_d = 1e5, Re = 125) -----------------------------------------
REFINEMENT_LEVELS = (  # name, run directory (relative to ROOT), fluid h (L0), PD dx (m), PD steps per window
    ("coarse", "out/study_flap/coarse/c1e5", 0.05, 1.0e-4, 50),
    ("full", "out/study_flap/full/c1e5", 0.025, 5.0e-5, 100),
    ("fine", "out/refine/fine10", 0.0125, 2.5e-5, 200),  # the full 10 s run (out/refine/fine: the earlier one, stopped at 6.16 s)
)


def tip_jitter(out, width_s=0.5):
    """rms of the tip's motion faster than a width_s moving mean over the last half of the run:
    the oscillation, without the slow creep towards equilibrium (µm-level coupling noise shows
    here too: docs/flap-study.md §1c)."""
    t, u = watch_series(out)
    if len(t) < 10:
        return float("nan")
    dt = (t[-1] - t[0]) / (len(t) - 1)
    w = max(1, int(round(width_s / dt)))
    pref = [0.0]
    for x in u:
        pref.append(pref[-1] + x)
    res = []
    for i in range(len(t)):
        if t[i] < t[-1] / 2 or i - w // 2 < 0 or i + (w - w // 2) > len(u):
            continue
        lo, hi = i - w // 2, i + (w - w // 2)
        res.append(u[i] - (pref[hi] - pref[lo]) / (hi - lo))
    if not res:
        return float("nan")
    return (sum(x * x for x in res) / len(res)) ** 0.5


# The flap scenes' [fluid.reference] (L0 = 1 cm, U0 = 2 cm/s, rho_f = 1000 kg/m^3): the output files are
# SI (docs/conventions.md); the studies report some figures back in the fluid's units.
FLAP_L0_M, FLAP_U0_M_S, FLAP_RHO_KG_M3 = 1.0e-2, 2.0e-2, 1000.0
FLAP_T0_S = FLAP_L0_M / FLAP_U0_M_S                         # 0.5 s
FLAP_F0_N_M = FLAP_RHO_KG_M3 * FLAP_U0_M_S ** 2 * FLAP_L0_M  # rho_f U0^2 L0 = 4e-3 N/m


def load_noise(out, t_from=5.0, t_to=10.0):
    """The interface force's noise (issue 16 item 4): the relative standard deviation std/|mean| of the
    total force on the fluid (fluid_interface.csv: the accepted iterate of each window) in x and y over
    t_from..t_to s, the coupling iterations per window (mean over the whole run and over t_from..t_to,
    and the counts of windows with 1 / 2 / 3+ iterations), and the mean slip error at the markers."""
    import csv
    rows = list(csv.DictReader(open(os.path.join(out, "fluid_interface.csv"))))
    t = [float(r["t_s"]) for r in rows]
    it = [float(r["iterations"]) for r in rows]
    sel = [k for k in range(len(t)) if t_from <= t[k] <= t_to + 1e-9]
    res = {"t_from_s": t_from, "t_to_s": t_to, "windows": len(sel)}
    for c, col in (("x", "force_on_fluid_x_N_m"), ("y", "force_on_fluid_y_N_m")):
        f = [float(rows[k][col]) / FLAP_F0_N_M for k in sel]  # in rho_f U0^2 L0
        m = sum(f) / len(f)
        sd = (sum((x - m) ** 2 for x in f) / len(f)) ** 0.5
        res[f"force_{c}_mean_nd"], res[f"force_{c}_rel_std"] = m, sd / abs(m)
    res["iterations_mean"] = sum(it) / len(it)
    res["iterations_mean_window"] = sum(it[k] for k in sel) / len(sel)
    res["iterations_1_2_3plus"] = [sum(1 for x in it if x == 1), sum(1 for x in it if x == 2), sum(1 for x in it if x >= 3)]
    res["slip_error_mean"] = sum(float(rows[k]["slip_error_m_s"]) / FLAP_U0_M_S for k in sel) / len(sel)  # in U0
    return res


def watch_series(out):
    """(t, ux) of point A from a run directory's structure_watch.csv (also of an unfinished run)."""
    import csv
    with open(os.path.join(out, "structure_watch.csv")) as f:
        rows = list(csv.reader(f))
    h = rows[0]
    it, ix = h.index("t_s"), h.index("A_ux_m")
    t, u = [], []
    for r in rows[1:]:
        if len(r) == len(h):
            t.append(float(r[it]))
            u.append(float(r[ix]))
    return t, u


def refinement_table(docs, times, cost, mean_windows=()):
    """Tip of point A at the given times on the three levels, the change between levels, the
    observed order, and the cost per simulated second (`cost`: name -> (wall s, CPU s, windows,
    load note)). Writes docs/flap-refinement.md, .csv and flap-refinement.png."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    series = {}
    for name, d, h, dx, n in REFINEMENT_LEVELS:
        path = os.path.join(ROOT, d)
        if os.path.exists(os.path.join(path, "structure_watch.csv")):
            series[name] = watch_series(path)

    def at(name, T):
        t, u = series[name]
        if not t or t[-1] < T - 1e-9:
            return None
        k = min(range(len(t)), key=lambda i: abs(t[i] - T))
        return u[k]

    lines = ["| t (s) | coarse (mm) | full (mm) | fine (mm) | coarse→full | full→fine | observed order p |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    csv_rows = ["t_s,coarse_m,full_m,fine_m"]
    import math
    for T in times:
        v = [at(n, T) if n in series else None for n in ("coarse", "full", "fine")]
        def mm(x):
            return f"{1e3 * x:.4f}" if x is not None else "—"
        c1 = f"{100 * (v[1] - v[0]) / v[1]:+.2f} %" if v[0] is not None and v[1] is not None else "—"
        c2 = f"{100 * (v[2] - v[1]) / v[2]:+.2f} %" if v[1] is not None and v[2] is not None else "—"
        p = "—"
        if None not in v and abs(v[2] - v[1]) > 0 and (v[1] - v[0]) / (v[2] - v[1]) > 0:
            p = f"{math.log((v[1] - v[0]) / (v[2] - v[1])) / math.log(2.0):.2f}"
        lines.append(f"| {T:g} | {mm(v[0])} | {mm(v[1])} | {mm(v[2])} | {c1} | {c2} | {p} |")
        csv_rows.append(f"{T},{v[0] if v[0] is not None else ''},{v[1] if v[1] is not None else ''},{v[2] if v[2] is not None else ''}")
    for a, b in mean_windows:
        def mean(name):
            if name not in series:
                return None
            tt, uu = series[name]
            if not tt or tt[-1] < b - 1e-9:
                return None
            sel = [uu[i] for i in range(len(tt)) if a - 1e-9 <= tt[i] <= b + 1e-9]
            return sum(sel) / len(sel) if sel else None
        v = [mean(n) for n in ("coarse", "full", "fine")]
        def mm(x):
            return f"{1e3 * x:.4f}" if x is not None else "—"
        c1 = f"{100 * (v[1] - v[0]) / v[1]:+.2f} %" if v[0] is not None and v[1] is not None else "—"
        c2 = f"{100 * (v[2] - v[1]) / v[2]:+.2f} %" if v[1] is not None and v[2] is not None else "—"
        p = "—"
        if None not in v and abs(v[2] - v[1]) > 0 and (v[1] - v[0]) / (v[2] - v[1]) > 0:
            p = f"{math.log((v[1] - v[0]) / (v[2] - v[1])) / math.log(2.0):.2f}"
        lines.append(f"| mean {a:g}–{b:g} | {mm(v[0])} | {mm(v[1])} | {mm(v[2])} | {c1} | {c2} | {p} |")
    lines += ["", "| level | fluid h (L0) | PD dx (m) | PD steps / window | windows run | wall (s) | wall per simulated s | CPU (s) | CPU per simulated s | note |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, d, h, dx, n in REFINEMENT_LEVELS:
        wall, cpu, windows, note = cost.get(name, (None, None, 0, ""))
        sim = windows * 1.5e-3
        f = lambda x: f"{x:.0f}" if x is not None else "—"
        g = lambda x: f"{x / sim:.0f}" if x is not None and sim > 0 else "—"
        lines.append(f"| {name} | {h:g} | {dx:g} | {n} | {windows} | {f(wall)} | {g(wall)} | {f(cpu)} | {g(cpu)} | {note} |")
    fig, ax = plt.subplots(figsize=(8, 4.2))
    for name in ("coarse", "full", "fine"):
        if name in series:
            t, u = series[name]
            tmax = max(times)
            k = [i for i in range(len(t)) if t[i] <= tmax + 1e-9]
            ax.plot([t[i] for i in k], [1e3 * u[i] for i in k], lw=1.1, label=name)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("point A displacement along the flow (mm)")
    ax.set_title("Grid refinement, Re = 125, c_d = 1e5 (fluid h and PD dx halved per level)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(docs, "flap-refinement.png"), dpi=120)
    plt.close(fig)
    with open(os.path.join(docs, "flap-refinement.csv"), "w") as f:
        f.write("\n".join(csv_rows) + "\n")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(docs, "flap-refinement.md"), "w") as f:
        f.write("## Grid refinement (generated by `scripts/study_flap.py --refinement`)\n\n" + text +
                "\n![refinement](flap-refinement.png)\n")
    print(text)


# ---- the added-mass table: scheme x density ratio (coarse grids, 200 windows) -------------------------
ADDED_MASS_SCHEMES = (("explicit-serial", None), ("implicit-serial", "constant"), ("implicit-serial", "aitken"),
                      ("implicit-serial", "iqn-ils"), ("implicit-parallel", "aitken"), ("implicit-parallel", "iqn-ils"))


def added_mass_name(ratio, scheme, accel):
    return f"rho{ratio:g}_{accel or 'explicit'}" + ("_parallel" if scheme == "implicit-parallel" else "")


def added_mass_table(out_root, docs, run_schemes):
    """ρ_s/ρ_f = 10, 2.44 (the document's) and 1 with explicit serial, implicit serial (constant
    relaxation 0.1, Aitken, IQN-ILS) and implicit parallel (Aitken, IQN-ILS) coupling, c_d = 0 for
    the implicit ones (no artificial damping), on the integration test's coarse grids for 200
    windows (0.3 s). Runs the rows whose scheme is in run_schemes (all if empty) and reads the
    others from their earlier run directories. Writes docs/flap-added-mass.md."""
    base = open(os.path.join(ROOT, "configs", "flap_coarse_test.toml")).read()
    os.makedirs(out_root, exist_ok=True)
    rows = []
    for ratio in (10.0, 2.44, 1.0):
        for scheme, accel in ADDED_MASS_SCHEMES:
            name = added_mass_name(ratio, scheme, accel)
            out = os.path.join(out_root, name)
            wall = None
            if not run_schemes or scheme in run_schemes:
                t = sub(base, r"^name = .*$", f'name = "flap_added_mass_{name}"')
                t = sub(t, r"^density_kg_m3 = 2440.0", f"density_kg_m3 = {1000.0 * ratio}")
                if scheme == "explicit-serial":
                    t = sub(t, r'^scheme = "implicit-serial"\ntolerance = .*\nmax_iterations = .*$', 'scheme = "explicit-serial"')
                    t = re.sub(r"\n\[coupling.acceleration\]\n(.*?\n)\n", "\n", t, flags=re.S)
                else:
                    t = sub(t, r'^scheme = "implicit-serial"', f'scheme = "{scheme}"')
                    t = sub(t, r"^damping_kg_m3_s = \S+", "damping_kg_m3_s = 0.0")
                    t = sub(t, r'^type = "iqn-ils"', f'type = "{accel}"')
                    t = sub(t, r"^max_iterations = 30", "max_iterations = 50")
                scene = os.path.join(out_root, name + ".toml")
                open(scene, "w").write(t)
                shutil.rmtree(out, ignore_errors=True)
                t0 = time.time()
                rc = subprocess.call([os.path.join(ROOT, "build", "bin", "fsi-launch"), scene, "--out", out, "--bin-dir",
                                      os.path.join(ROOT, "build", "bin"), "--timeout", "600"],
                                     stdout=open(out + ".log", "w"), stderr=subprocess.STDOUT)
                wall = time.time() - t0
            if not os.path.exists(os.path.join(out, "summary.json")):
                rows.append((ratio, scheme, accel or "—", None, 0, None, None, 0, None, wall or 0, "not run"))
                continue
            s = json.load(open(os.path.join(out, "summary.json")))
            if wall is None:
                wall = s.get("wall_time_s", 0.0)
            rc = 0 if s.get("status") == "ok" else (3 if "numerical" in (s.get("error") or "") else 1)
            it = s.get("coupling_iterations_mean")
            err = (s.get("error") or "")[:160]
            rows.append((ratio, scheme, accel or "—", rc, s.get("windows_done", 0), it, s.get("coupling_iterations_max"),
                         s.get("unconverged_windows", 0),
                         (s.get("tip") or {}).get("final") if isinstance(s.get("tip"), dict) else None, wall, err))
            print(name, rc, it, flush=True)
    lines = ["## Added-mass table (coarse grids, 200 windows = 0.3 s)", "",
             "Command: `scripts/study_flap.sh --added-mass [--schemes implicit-parallel]` (configs/flap_coarse_test.toml with "
             "ρ_s changed; implicit runs with c_d = 0, explicit with the scene's c_d = 1e5; tolerance 1e-3 on the relative "
             "residual: displacements (serial), displacements and forces (parallel)). `--schemes` reruns only those rows "
             "and reads the others from their run directories (out/study_flap/added_mass). Wall times are from a loaded "
             "2-core machine (see docs/flap-study.md §4 for the load).", "",
             "| ρ_s/ρ_f | scheme | acceleration | exit | windows done | stable? | iterations mean / max | unconverged windows | tip at end (mm) | wall (s) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (ratio, scheme, accel, rc, wd, it, itmax, unconv, tip, wall, err) in rows:
        stable = "—" if rc is None else ("yes" if rc == 0 else "no (stopped: exit %d)" % rc)
        its = f"{it:.2f} / {itmax}" if isinstance(it, (int, float)) and it else "—"
        tips = f"{1e3 * tip:.3f}" if isinstance(tip, (int, float)) else "—"
        lines.append(f"| {ratio:g} | {scheme} | {accel} | {rc if rc is not None else '—'} | {wd} | {stable} | {its} | {unconv} | {tips} | {wall:.0f} |")
    lines.append("")
    for (ratio, scheme, accel, rc, wd, it, itmax, unconv, tip, wall, err) in rows:
        if rc:
            lines.append(f"- ρ_s/ρ_f = {ratio:g}, {scheme} {accel}: {err}…")
    path = os.path.join(docs, "flap-added-mass.md")
    open(path, "w").write("\n".join(lines) + "\n")
    print(path)


if __name__ == "__main__" and "--added-mass" in sys.argv:
    schemes = sys.argv[sys.argv.index("--schemes") + 1].split(",") if "--schemes" in sys.argv else []
    added_mass_table(os.path.join(ROOT, "out", "study_flap", "added_mass"), os.path.join(ROOT, "docs"), schemes)


if __name__ == "__main__" and "--refinement" in sys.argv:
    # --refinement [--times 0.1,0.2,0.3] [--cost name=wall:cpu:windows:note;...]
    times = [float(x) for x in sys.argv[sys.argv.index("--times") + 1].split(",")] if "--times" in sys.argv else [0.1, 0.2, 0.3]
    cost = {}
    if "--cost" in sys.argv:
        for item in sys.argv[sys.argv.index("--cost") + 1].split(";"):
            name, rest = item.split("=", 1)
            wall, cpu, windows, note = rest.split(":", 3)
            cost[name] = (float(wall) if wall else None, float(cpu) if cpu else None, int(windows), note)
    # --mean 3,6;5,10: rows of the means over those intervals
    mw = [tuple(float(x) for x in w.split(",")) for w in sys.argv[sys.argv.index("--mean") + 1].split(";")] if "--mean" in sys.argv else []
    refinement_table(os.path.join(ROOT, "docs"), times, cost, mw)


# ---- fluid only: the flap held rigid at Re = 500 (does the wake shed? docs/flap-study.md §2c) ----------
# name: (fluid h (L0), lx (L0), dt (T0), Re, geometry). geometry "straight": the undeformed flap's
# wetted surface; "deflected": the marker positions of a coupled run's last frame (the flap bent by
# the flow, as the coupled run sees it for most of its time).
RIGID_VARIANTS = {
    "coarse": (0.05, 4.5, 3.0e-3, 500.0, "straight"),
    "full": (0.025, 4.5, 3.0e-3, 500.0, "straight"),
    "fine": (0.0125, 4.5, 3.0e-3, 500.0, "straight"),
    "full_dt": (0.025, 4.5, 1.5e-3, 500.0, "straight"),
    "full_long": (0.025, 9.0, 3.0e-3, 500.0, "straight"),
    "full_re125": (0.025, 4.5, 3.0e-3, 125.0, "straight"),
    "full_deflected": (0.025, 4.5, 3.0e-3, 500.0, "deflected"),
    "fine_deflected": (0.0125, 4.5, 3.0e-3, 500.0, "deflected"),
    "full_long_deflected": (0.025, 9.0, 3.0e-3, 500.0, "deflected"),
    "full_re125_deflected": (0.025, 4.5, 3.0e-3, 125.0, "deflected125"),
    "coarse_deflected": (0.05, 4.5, 3.0e-3, 500.0, "deflected_coarse"),
    "full_dt_deflected": (0.025, 4.5, 1.5e-3, 500.0, "deflected"),
}
RIGID_DEFLECTED_FROM = {"deflected": "out/study_flap/full/re500",  # coupled runs whose last marker frame gives the bent flap
                        "deflected125": "out/study_flap/full/c1e5",
                        "deflected_coarse": "out/study_flap/coarse/re500"}


def vtp_points(path, length_m=1.0e-2):
    """(x, y) of the points of a fluid_markers_*.vtp frame (binary, UInt64 header, Float64), in L0
    (the frames are in metres since issue 20: divided by the flap scenes' L0 = 1 cm)."""
    import base64
    import struct
    s = open(path).read()
    seg = s[s.find("<Points>"):]
    m = re.search(r'<DataArray[^>]*format="binary"[^>]*>([^<]*)<', seg)
    raw = base64.b64decode(m.group(1).strip())
    n = struct.unpack("<Q", raw[:8])[0]
    v = struct.unpack(f"<{n // 8}d", raw[8:8 + n])
    return [(v[3 * k] / length_m, v[3 * k + 1] / length_m) for k in range(n // 24)]


def resample_open_chain(chain, h):
    """Markers along an open polyline as the fluid adapter places them (resample_chain): n =
    round(length / h) points at (l + 1/2) Δs of arc length."""
    import math
    seg = [math.hypot(chain[k + 1][0] - chain[k][0], chain[k + 1][1] - chain[k][1]) for k in range(len(chain) - 1)]
    cum = [0.0]
    for s in seg:
        cum.append(cum[-1] + s)
    n = max(1, round(cum[-1] / h))
    ds = cum[-1] / n
    out, k = [], 0
    for l in range(n):
        sl = (l + 0.5) * ds
        while k + 1 < len(seg) and cum[k + 1] < sl:
            k += 1
        w = min(max((sl - cum[k]) / seg[k], 0.0), 1.0) if seg[k] > 0 else 0.0
        out.append((chain[k][0] + w * (chain[k + 1][0] - chain[k][0]), chain[k][1] + w * (chain[k + 1][1] - chain[k][1])))
    return out


def rigid_chain(geometry):
    if geometry == "straight":
        dx = 5.0e-5 / 1.0e-2  # the full level's PD surface nodes (L0): x = 1.5 + dx/2 ... 1.6 - dx/2
        x0, x1, y0, y1 = 1.5 + dx / 2, 1.6 - dx / 2, dx / 2, 1.0 - dx / 2
        return [(x0, y0), (x0, y1), (x1, y1), (x1, y0)]
    d = os.path.join(ROOT, RIGID_DEFLECTED_FROM[geometry], "fluid_markers")
    last = sorted(f for f in os.listdir(d) if f.endswith(".vtp"))[-1]
    p = vtp_points(os.path.join(d, last))
    # The frame's markers sit Δs/2 inside the ends of the PD surface; extend the chain down to the
    # first PD node row (y = dx/2, where the clamped foot stays) so that a finer grid sees no gap
    # between the wall and the flap (a gap wider than a cell lets a jet through under the flap).
    foot = 5.0e-5 / 1.0e-2 / 2
    return [(p[0][0], foot)] + p + [(p[-1][0], foot)]


def rigid_scene(name, end_time):
    h, lx, dt, re_, geometry = RIGID_VARIANTS[name]
    text = open(os.path.join(ROOT, "configs", "flap_rigid_re500.toml")).read()
    nx, ny = round(lx / h), round(1.5 / h)
    text = sub(text, r"^name = .*$", f'name = "flap_rigid_{name}"')
    text = sub(text, r"^re = .*$", f"re = {re_}")
    text = sub(text, r"^lx = .*$", f"lx = {lx}")
    text = sub(text, r"^nx = .*$", f"nx = {nx}")
    text = sub(text, r"^ny = .*$", f"ny = {ny}")
    text = sub(text, r"^dt = .*$", f"dt = {dt}\nexact_end = false")
    text = sub(text, r"^end_time = .*$", f"end_time = {end_time}")
    pts = resample_open_chain(rigid_chain(geometry), h)
    text = sub(text, r"^points = \[.*\]$", "points = [" + ", ".join(f"{x:.6f}, {y:.6f}" for x, y in pts) + "]")
    if lx != 4.5:  # a longer outlet: the probes stay where they are, two more near the new outlet
        text += (f'\n[[fluid.monitor]]\nname = "v_far"\nfield = "v"\nx = {lx - 0.3}\ny = 0.75\n'
                 f'\n[[fluid.monitor]]\nname = "u_far_wall"\nfield = "u"\nx = {lx - 0.05}\ny = 0.1\n')
    return text


def spectrum_peak(t, x):
    """Dominant frequency (1/T0) of x(t) (uniform t) from its Hann-windowed periodogram, and its resolution."""
    import numpy as np
    x = np.asarray(x) - np.mean(x)
    f = np.fft.rfftfreq(len(x), t[1] - t[0])
    p = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    k = int(np.argmax(p[1:])) + 1
    return f[k], f[1]


def vtr_field(path, name):
    """A cell-data array of a fluid_*.vtr frame (binary, UInt64 header, Float64) as rows of components."""
    import base64
    import struct
    s = open(path).read()
    m = re.search(r'<DataArray[^>]*Name="%s"[^>]*NumberOfComponents="(\d+)"[^>]*format="binary"[^>]*>([^<]*)<' % name, s)
    nc = int(m.group(1))
    raw = base64.b64decode(m.group(2).strip())
    n = struct.unpack("<Q", raw[:8])[0]
    v = struct.unpack(f"<{n // 8}d", raw[8:8 + n])
    return [v[k * nc:(k + 1) * nc] for k in range(n // 8 // nc)]


def coupled_wake(d, lx=4.5, ly=1.5, points=((2.6, 1.0), (4.2, 0.75)), t_from=5.0):
    """v at the rigid study's probe points (nearest cell centre) in the ParaView frames of a coupled
    run with t >= t_from (s): (frames, [(min, max, std) per point]), and the tip's standard deviation
    over the same interval (m)."""
    import numpy as np
    pvd = open(os.path.join(d, "fluid.pvd")).read()
    frames = [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd)]  # seconds (SI frames)
    with open(os.path.join(d, "fluid.summary.json")) as f:
        cells = json.load(f)["cells"]
    ny = round((cells * ly / lx) ** 0.5)
    nx = cells // ny
    vals = []
    for t, f in frames:
        if t < t_from - 1e-9:
            continue
        v = vtr_field(os.path.join(d, f), "velocity_m_s")
        U0 = 2.0e-2  # the flap scenes' [fluid.reference] velocity_m_s: back to U0 units, as the rigid study's probes
        vals.append([v[int(y / ly * ny) * nx + int(x / lx * nx)][1] / U0 for x, y in points])
    a = np.array(vals)
    w = np.genfromtxt(os.path.join(d, "structure_watch.csv"), delimiter=",", names=True)
    tip_std = w["A_ux_m"][w["t_s"] >= t_from].std()
    return len(vals), [(a[:, k].min(), a[:, k].max(), a[:, k].std()) for k in range(len(points))], tip_std


def rigid_study(names, end_time, out_root, docs, run=True):
    """Runs the fluid-only rigid-flap variants and tabulates the flap force and the wake probes:
    docs/flap-rigid-re500.md/.csv/.png."""
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = []
    fig, axes = plt.subplots(3, 2, figsize=(13, 8.5), sharex=True)  # columns: undeformed flap, bent flap
    for name in names:
        out = os.path.join(out_root, name)
        if run:
            scene = os.path.join(out_root, name + ".toml")
            os.makedirs(out_root, exist_ok=True)
            open(scene, "w").write(rigid_scene(name, end_time))
            shutil.rmtree(out, ignore_errors=True)
            t0, c0 = time.time(), os.times()
            rc = subprocess.call([os.path.join(ROOT, "build", "bin", "fsi-fluid"), "--scene", scene, "--out", out],
                                 stdout=open(out + ".log", "w"), stderr=subprocess.STDOUT)
            c1 = os.times()
            print(f"{name}: exit {rc}, {time.time() - t0:.0f} s wall, {c1.children_user - c0.children_user:.0f} s CPU", flush=True)
        b = np.genfromtxt(os.path.join(out, "fluid_bodies.csv"), delimiter=",", names=True)
        m = np.genfromtxt(os.path.join(out, "fluid_monitors.csv"), delimiter=",", names=True)
        # the CSVs are SI: back to the fluid's units (T0, rho_f U0^2 L0, U0) for this study's figures
        t, fx, fy = b["t_s"] / FLAP_T0_S, b["flap_fx_N_m"] / FLAP_F0_N_M, b["flap_fy_N_m"] / FLAP_F0_N_M
        mon = lambda c: m[c + "_m_s"] / FLAP_U0_M_S
        tm, vw, uo = m["t_s"] / FLAP_T0_S, mon("v_wake"), mon("u_outlet_wall")
        T = t[-1]
        half = t >= T / 2
        # unsteady from: the start of the last stretch, reaching the end of the run, in which the wake
        # probe's standard deviation over a sliding 2 T0 exceeds 0.02 U0 (None: steady at the end)
        dtm = tm[1] - tm[0]
        nw = max(2, int(round(2.0 / dtm)))
        rolling = np.array([vw[max(0, i - nw + 1):i + 1].std() for i in range(len(vw))])
        quiet = np.nonzero((rolling <= 0.02) & (tm >= 5.0))[0]  # after the start-up transient
        if len(quiet) and quiet[-1] == len(vw) - 1:
            onset = None
        else:
            onset = max(5.0, tm[quiet[-1]] - 2.0 + dtm) if len(quiet) else 5.0  # 5.0: never quiet after t = 5
        fpk, df = spectrum_peak(tm[tm >= T / 2], vw[tm >= T / 2])
        ffx, _ = spectrum_peak(t[half], fx[half])
        h, lx, dt, re_, geometry = RIGID_VARIANTS[name]
        sp = os.path.join(out, "fluid.summary.json")
        s = json.load(open(sp)) if os.path.exists(sp) else {}  # a run stopped early has no summary
        rows.append(dict(name=name, h=h, lx=lx, dt=dt, re=re_, geometry=geometry, T=T, onset=onset,
                         fx_mean=fx[half].mean(), fx_std=fx[half].std(), fx_ptp=np.ptp(fx[half]), fx_f=ffx,
                         fy_std=fy[half].std(), vw_std=vw[tm >= T / 2].std(), vw_f=fpk, df=df,
                         uo_min=uo[tm >= T / 2].min(), vo_std=mon("v_outlet")[tm >= T / 2].std(),
                         far=mon("u_far_wall")[tm >= T / 2].std() if "u_far_wall_m_s" in m.dtype.names else None,
                         steps=s.get("steps"), cpu=s.get("cpu_time_s")))
        ax = axes[:, 0 if geometry == "straight" else 1]
        ax[0].plot(t, 100 * (fx / fx[half].mean() - 1), lw=0.6, label=name)
        ax[1].plot(tm, vw, lw=0.6)
        ax[2].plot(tm, mon("v_outlet"), lw=0.6)
    for c, title in ((0, "undeformed flap"), (1, "bent flap (a coupled run's last frame)")):
        ax = axes[:, c]
        ax[0].set_ylim(-3, 3)
        ax[0].set_ylabel("flap drag $F_x$: % from its mean")
        ax[1].set_ylabel("$v$ at (2.6, 1.0) ($U_0$)")
        ax[2].set_ylabel("$v$ at (4.2, 0.75) ($U_0$)")
        ax[2].set_xlabel("t ($T_0$ = 0.5 s)")
        ax[0].legend(fontsize=7, ncol=3)
        ax[0].set_title(f"Rigid flap, fluid only, {title}")
    for a_ in axes.flat:
        a_.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(docs, "flap-rigid-re500.png"), dpi=110)
    plt.close(fig)
    hdr = ["variant", "Re", "h (L0)", "Lx (L0)", "dt (T0)", "flap", "T (T0)", "unsteady from (T0)", "F_x mean", "F_x std",
           "F_x std/mean", "F_x peak f (1/T0)", "F_y std", "probe v std (U0)", "probe v peak f (1/T0)", "v(4.2, 0.75) std",
           "u(4.45, 0.1) min", "u(Lx − 0.05, 0.1) std", "CPU (s)"]
    lines = ["| " + " | ".join(hdr) + " |", "|" + " --- |" * len(hdr)]
    csv = [",".join(["variant", "re", "h", "lx", "dt", "flap", "T", "onset", "fx_mean", "fx_std", "fx_peak_f", "fy_std",
                     "probe_v_std", "probe_v_peak_f", "v_4.2_std", "u_4.45_min", "u_far_std", "cpu_s"])]
    for r in rows:
        on = "steady" if r["onset"] is None else ("≤ 5" if r["onset"] <= 5.0 else f"{r['onset']:.1f}")
        lines.append(f"| {r['name']} | {r['re']:g} | {r['h']:g} | {r['lx']:g} | {r['dt']:g} | {r['geometry']} | {r['T']:.0f} | {on} | "
                     f"{r['fx_mean']:.4f} | {r['fx_std']:.2e} | {100 * r['fx_std'] / r['fx_mean']:.2f} % | {r['fx_f']:.3f} | "
                     f"{r['fy_std']:.2e} | {r['vw_std']:.3f} | {r['vw_f']:.3f} | {r['vo_std']:.3f} | {r['uo_min']:+.3f} | "
                     f"{'—' if r['far'] is None else format(r['far'], '.3f')} | "
                     f"{'— (stopped)' if r['cpu'] is None else format(r['cpu'], '.0f')} |")
        csv.append(",".join(str(x) for x in (r["name"], r["re"], r["h"], r["lx"], r["dt"], r["geometry"], r["T"],
                                             r["onset"] if r["onset"] is not None else "", r["fx_mean"], r["fx_std"],
                                             r["fx_f"], r["fy_std"], r["vw_std"], r["vw_f"], r["vo_std"], r["uo_min"],
                                             "" if r["far"] is None else r["far"], r["cpu"] or "")))
    text = "\n".join(lines) + "\n"
    head = ("## Rigid flap, fluid only (generated by `scripts/study_flap.py --rigid`)\n\n"
            f"Statistics over the last half of each run (t = T/2 … T); frequency resolution 1/(T/2) = {rows[0]['df']:.3f} / T0. "
            "Forces in ρ U0² L0 per unit depth, frequencies in 1/T0 (= Strouhal number f L0/U0). unsteady from: the start of the "
            "last stretch (reaching the end of the run) in which the wake probe v(2.6, 1.0) varies by more than 0.02 U0 "
            "(standard deviation over a sliding 2 T0); steady: the probe is within that band at the end.\n\n")
    coupled = [("c1e5 (Re = 125)", "out/study_flap/full/c1e5"), ("re500", "out/study_flap/full/re500"),
               ("re500, whole start-up", "out/re500_su/run")]
    wl = ["", "Coupled runs (full grids): v at the same probes in the ParaView frames of t = 5 s to the end "
          "(every 0.5 s), and the tip's standard deviation over the same time.", "",
          "| coupled run | frames | v(2.6, 1.0) min … max (std) | v(4.2, 0.75) min … max (std) | tip std (µm) |",
          "| --- | --- | --- | --- | --- |"]
    for label, d in coupled:
        path = os.path.join(ROOT, d)
        if not os.path.exists(os.path.join(path, "fluid.pvd")):
            continue
        n, probes, tip_std = coupled_wake(path, t_from=5.0 if "whole" not in label else 2.5)
        cells = " | ".join(f"{lo:+.3f} … {hi:+.3f} ({sd:.3f})" for lo, hi, sd in probes)
        wl.append(f"| {label}{' (t ≥ 2.5 s)' if 'whole' in label else ''} | {n} | {cells} | {1e6 * tip_std:.1f} |")
    text += "\n".join(wl) + "\n"
    open(os.path.join(docs, "flap-rigid-re500.md"), "w").write(head + text + "\n![rigid flap](flap-rigid-re500.png)\n")
    open(os.path.join(docs, "flap-rigid-re500.csv"), "w").write("\n".join(csv) + "\n")
    print(text)


if __name__ == "__main__" and "--rigid" in sys.argv:
    # --rigid [--variants coarse,full,...] [--end-time 60] [--no-run]
    # default: all but fine_deflected (~40 min of CPU at h = 0.0125 over 60 T0; not run in this session)
    names = (sys.argv[sys.argv.index("--variants") + 1].split(",") if "--variants" in sys.argv
             else [n for n in RIGID_VARIANTS if n != "fine_deflected"])
    end = float(sys.argv[sys.argv.index("--end-time") + 1]) if "--end-time" in sys.argv else 60.0
    rigid_study(names, end, os.path.join(ROOT, "out", "study_flap", "rigid"), os.path.join(ROOT, "docs"),
                run="--no-run" not in sys.argv)


# ---- overshoot: the tip against the quasi-static deflection under the current load ---------------------
def tip_against_load(d, period=0.36):
    """The tip of a coupled run against the quasi-static deflection under its current load (see
    overshoot_study). Returns the figures and the series."""
    import numpy as np
    w = np.genfromtxt(os.path.join(d, "structure_watch.csv"), delimiter=",", names=True)
    a = np.genfromtxt(os.path.join(d, "fluid_interface.csv"), delimiter=",", names=True)
    t, u = w["t_s"], 1e3 * w["A_ux_m"]
    ta, load = a["t_s"], -a["force_on_fluid_x_N_m"]  # the load on the structure = − the force on the fluid
    if len(t) != len(ta) or not np.allclose(t, ta):
        raise SystemExit(f"overshoot: {d}: the tip and the load are not on the same windows")
    dt = t[1] - t[0]
    eq = t >= 5.0
    u_eq, f_eq, u_fin = u[eq].mean(), load[eq].mean(), u[-1]
    k = f_eq / u_eq
    m = int(round(period / dt))
    fbar = np.convolve(load, np.ones(m) / m, "same")
    ok = (t >= period / 2) & (t <= t[-1] - period / 2)  # the centred average is complete
    u_qs = fbar / k
    meet = np.nonzero(ok & (u >= u_qs))[0]
    t_meet = t[meet[0]] if len(meet) else float("nan")
    approach = ok & (t <= t_meet + period)
    excess = u - u_qs
    return dict(u_eq=u_eq, u_fin=u_fin, u_max=u.max(), t_max=t[np.argmax(u)],
                load_over=100 * (fbar[ok].max() / f_eq - 1), t_load_max=t[ok][np.argmax(fbar[ok])],
                t_meet=t_meet, approach_excess=100 * excess[approach].max() / u_eq,
                t_excess=t[approach][np.argmax(excess[approach])],
                band_lo=100 * (u_qs[ok & eq].min() / u_eq - 1), band_hi=100 * (u_qs[ok & eq].max() / u_eq - 1),
                over_final=100 * (u.max() - u_fin) / u_fin, over_mean=100 * (u.max() - u_eq) / u_eq,
                amp=100 * 0.5 * np.ptp(u[eq]) / u_eq,
                t=t, u=u, u_qs=u_qs, ok=ok, eq=eq, load=load, k=k, dt=dt, u_eq_=u_eq)


def overshoot_study(runs, docs, period=0.36, rho_s=2440.0, omega1=17.6):
    """For each coupled run (name -> (run directory, c_d)): the load on the flap F(t) (x force per unit
    depth, from fluid_interface.csv, the converged iterate of each window) averaged over one period of
    the flap's first bending mode (`period`, docs/flap-scene.md) -> F̄; the structure's stiffness
    against that load k = F_eq / u_eq (means over t = 5-10 s); the quasi-static deflection under the
    current load u_qs(t) = F̄(t) / k. Reported: the load's own overshoot, when the tip first reaches
    u_qs, how far the tip exceeds u_qs before that (+ one period), the equilibrium band of u_qs, and,
    for a strongly overdamped run (ζ = c_d / (2 rho_s omega1) > 5), the first-order response of the quasi-static
    deflection with the overdamped mode's time constant tau = c_d / (rho_s omega1^2).
    Writes docs/flap-overshoot.md and flap-overshoot.png."""
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = []
    fig, axs = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 4.0), squeeze=False)
    for ax, (name, (d, cd)) in zip(axs[0], runs.items()):
        r = tip_against_load(os.path.join(ROOT, d), period)
        r.update(name=name, cd=cd)
        t, u, u_qs, ok, eq, load, k, dt, u_eq = (r.pop(x) for x in ("t", "u", "u_qs", "ok", "eq", "load", "k", "dt", "u_eq_"))
        ax.plot(t, u, lw=1.2, label="tip (point A)")
        ax.plot(t[ok], u_qs[ok], lw=0.5, label=f"u_qs = F̄/k (F̄: {period:g} s mean)")
        if cd > 10 * rho_s * omega1:  # damping ratio ζ = c_d / (2 ρ_s ω₁) > 5: one slow real pole
            tau = cd / (rho_s * omega1 ** 2)
            lp, x = np.zeros_like(u), 0.0
            for i in range(len(u)):
                x += (load[i] / k - x) * (1 - np.exp(-dt / tau))
                lp[i] = x
            r.update(tau=tau, lp_excess=100 * np.max(u - lp) / u_eq, lp_excess_eq=100 * np.max((u - lp)[eq]) / u_eq,
                     lp_lo=100 * (lp[eq].min() / u_eq - 1), lp_hi=100 * (lp[eq].max() / u_eq - 1),
                     lp_at_max=lp[np.argmax(u)])
            ax.plot(t, lp, lw=0.9, label=f"first-order response of F/k, τ = {tau:.2f} s")
        ax.axhline(u_eq, color="k", lw=0.5)
        ax.set_ylim(0.85 * u_eq, 1.12 * u_eq)
        ax.set_xlabel("t (s)")
        ax.set_title(f"{name}: c_d = {cd:g}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
        rows.append(r)
    axs[0][0].set_ylabel("point A displacement along the flow (mm)")
    fig.tight_layout()
    fig.savefig(os.path.join(docs, "flap-overshoot.png"), dpi=110)
    plt.close(fig)
    lines = ["| run | c_d | tip max (mm) at t (s) | (max − final)/final | (max − mean)/mean | equilibrium amplitude | "
             "load F̄ overshoot (at t) | tip first reaches u_qs at t (s) | max (u − u_qs)/u_eq up to then + one period | "
             "u_qs band at equilibrium |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['cd']:g} | {r['u_max']:.4f} at {r['t_max']:.2f} | {r['over_final']:+.3f} % | "
                     f"{r['over_mean']:+.3f} % | {r['amp']:.2f} % | {r['load_over']:+.1f} % ({r['t_load_max']:.2f} s) | "
                     f"{r['t_meet']:.2f} | {r['approach_excess']:+.2f} % (t = {r['t_excess']:.2f} s) | "
                     f"{r['band_lo']:+.2f} … {r['band_hi']:+.2f} % |")
    for r in rows:
        if "tau" in r:
            lines.append("")
            lines.append(f"{r['name']} (overdamped): first-order response of the quasi-static deflection with τ = c_d/(ρ_s ω₁²) = "
                         f"{r['tau']:.2f} s: its band over t = 5–10 s {r['lp_lo']:+.3f} … {r['lp_hi']:+.3f} % of u_eq, its value at "
                         f"the tip's maximum {r['lp_at_max']:.4f} mm (tip {r['u_max']:.4f} mm); max (tip − it) over the run "
                         f"{r['lp_excess']:+.2f} % of u_eq, over t = 5–10 s {r['lp_excess_eq']:+.2f} %.")
    text = "\n".join(lines) + "\n"
    head = ("## Overshoot against the load (generated by `scripts/study_flap.py --overshoot`)\n\n"
            f"Load F(t): x force on the flap per window (fluid_interface.csv, converged iterate), F̄ its centred mean over "
            f"{period:g} s (one period of the first bending mode); k = F_eq/u_eq (means over t = 5–10 s); u_qs = F̄/k, the "
            "quasi-static tip deflection under the current load. Percentages of u_eq (tip mean over t = 5–10 s) unless "
            "stated.\n\n")
    open(os.path.join(docs, "flap-overshoot.md"), "w").write(head + text + "\n![overshoot](flap-overshoot.png)\n")
    print(text)


# ---- the error budget: one discretisation at a time (issue 16 item 1, issue 17 items 1 and 6) ---------
# Each run starts from the demo scene (configs/flap_re125_c1e5.toml) and changes ONE setting: fluid h,
# PD dx (with and without the surface correction), PD step (fraction of its stability limit), window
# dt, marker spacing. Runs go to t = BUDGET_T_S (the tip is within 0.1 % of its t = 5-10 s mean from
# t = 1.5 s on in the demo, docs/flap-demo-tip.csv); tip and drag are means over BUDGET_MEAN_S.
BUDGET_T_S = 2.0
BUDGET_MEAN_S = (1.5, 2.0)
BUDGET_BASE = {"h": 0.025, "dx": 5.0e-5, "sc": True, "frac": 1.5e-5 / 2.88282e-5, "window": 1.5e-3, "markers": 1.0, "iface": "nodes",
               "ns": 2, "slip": 0.0, "retraction": 0.0, "mp": False, "enc": False}
# the demo's dt_s = 1.5e-5 s; ns, slip, retraction: the IBM forcing; mp: markers at the window's
# midpoint ([fluid.coupling] marker_position); enc: the enclosed fluid in the load (enclosed_fluid)
BUDGET_RUNS = (  # name, group, overrides of BUDGET_BASE
    ("base", "base", {}),
    ("dx2e-4", "PD dx (surface correction)", {"dx": 2.0e-4}),
    ("dx1e-4", "PD dx (surface correction)", {"dx": 1.0e-4}),
    ("nosc-dx2e-4", "PD dx (no surface correction)", {"dx": 2.0e-4, "sc": False}),
    ("nosc-dx1e-4", "PD dx (no surface correction)", {"dx": 1.0e-4, "sc": False}),
    ("nosc-dx5e-5", "PD dx (no surface correction)", {"sc": False}),
    ("frac0.9", "PD step / stability limit", {"frac": 0.9}),
    ("frac0.7", "PD step / stability limit", {"frac": 0.7}),
    ("frac0.97", "PD step / stability limit", {"frac": 0.97}),
    ("window3e-3", "window dt (s)", {"window": 3.0e-3}),
    ("window7.5e-4", "window dt (s)", {"window": 7.5e-4}),
    ("markers2", "marker spacing (h)", {"markers": 2.0}),
    ("markers0.5", "marker spacing (h)", {"markers": 0.5}),
    ("h0.05", "fluid h (L0)", {"h": 0.05}),
    ("h0.0125", "fluid h (L0)", {"h": 0.0125}),
    ("dx2.5e-5", "PD dx (surface correction)", {"dx": 2.5e-5}),
    ("bs-dx2e-4", "PD dx, interface on the body surface", {"dx": 2.0e-4, "iface": "body_surface"}),
    ("bs-dx1e-4", "PD dx, interface on the body surface", {"dx": 1.0e-4, "iface": "body_surface"}),
    ("bs-dx5e-5", "PD dx, interface on the body surface", {"iface": "body_surface"}),
    ("bs-dx1e-4-frac0.9", "shipped candidate", {"dx": 1.0e-4, "iface": "body_surface", "frac": 0.9}),
) + tuple((name, "IBM forcing (shipped PD step 0.9)", dict(over, frac=0.9)) for name, over in (
    ("ibm-ns2", {}), ("ibm-ns4", {"ns": 4}), ("ibm-ns8", {"ns": 8}), ("ibm-slip0.02", {"slip": 0.02}),
    ("ibm-slip0.01", {"slip": 0.01}), ("ibm-retract0.3", {"retraction": 0.3}), ("ibm-ns8-retract0.3", {"ns": 8, "retraction": 0.3})))
BUDGET_RUNS += (("dx1e-4-f0.9", "PD dx at the shipped PD step 0.9", {"dx": 1.0e-4, "frac": 0.9}),
                ("dx2.5e-5-f0.9", "PD dx at the shipped PD step 0.9", {"dx": 2.5e-5, "frac": 0.9}),
                ("bs-dx5e-5-f0.9", "interface on the body surface at the shipped PD step 0.9", {"iface": "body_surface", "frac": 0.9}),
                ("bs-dx1e-4-f0.9", "interface on the body surface at the shipped PD step 0.9", {"dx": 1.0e-4, "iface": "body_surface", "frac": 0.9}),
                ("bs-h0.05-f0.9", "fluid h, the shipped demo", {"h": 0.05, "iface": "body_surface", "frac": 0.9}),
                ("bs-h0.0125-f0.9", "fluid h, the shipped demo", {"h": 0.0125, "iface": "body_surface", "frac": 0.9}))
SHIPPED = {"iface": "body_surface", "frac": 0.9}
BUDGET_RUNS += tuple((name, "window dt at the shipped settings", dict(SHIPPED, **over)) for name, over in (
    ("bs-w3e-3", {"window": 3.0e-3}), ("bs-w7.5e-4", {"window": 7.5e-4}), ("bs-w3.75e-4", {"window": 3.75e-4}),
    ("mp-w3e-3", {"window": 3.0e-3, "mp": True}), ("mp-w1.5e-3", {"mp": True}), ("mp-w7.5e-4", {"window": 7.5e-4, "mp": True}),
    ("mp-w3.75e-4", {"window": 3.75e-4, "mp": True}), ("enc-w1.5e-3", {"enc": True}), ("mpenc-w1.5e-3", {"mp": True, "enc": True})))
SLIP_RUNS = ("ibm-ns2", "ibm-ns4", "ibm-ns8", "ibm-slip0.02", "ibm-slip0.01", "ibm-retract0.3", "ibm-ns8-retract0.3")
BUDGET_GROUPS = (  # group, parameter, levels coarse -> fine (None: the base value), run names
    ("fluid h (L0)", "h", ("h0.05", "base", "h0.0125")),
    ("PD dx (m), surface correction", "dx", ("dx2e-4", "dx1e-4", "base")),
    ("PD dx (m), surface correction, finest three", "dx", ("dx1e-4", "base", "dx2.5e-5")),
    ("PD dx (m), no surface correction", "dx", ("nosc-dx2e-4", "nosc-dx1e-4", "nosc-dx5e-5")),
    ("PD dx (m), surface correction, interface on the body surface", "dx", ("bs-dx2e-4", "bs-dx1e-4", "bs-dx5e-5")),
    ("PD step / stability limit", "frac", ("frac0.9", "frac0.7", "base")),
    ("window dt (s)", "window", ("window3e-3", "base", "window7.5e-4")),
    ("marker spacing (h)", "markers", ("markers2", "base", "markers0.5")),
    ("PD dx (m) at the shipped PD step 0.9", "dx", ("dx1e-4-f0.9", "ibm-ns2", "dx2.5e-5-f0.9")),
    ("fluid h (L0), the shipped demo (outline interface, PD step 0.9)", "h", ("bs-h0.05-f0.9", "bs-dx5e-5-f0.9", "bs-h0.0125-f0.9")),
    ("window dt (s), the shipped demo (markers at the window's end)", "window", ("bs-w3e-3", "bs-dx5e-5-f0.9", "bs-w7.5e-4")),
    ("window dt (s), the shipped demo, finest three", "window", ("bs-dx5e-5-f0.9", "bs-w7.5e-4", "bs-w3.75e-4")),
    ("window dt (s), markers at the window's midpoint", "window", ("mp-w3e-3", "mp-w1.5e-3", "mp-w7.5e-4")),
    ("window dt (s), markers at the window's midpoint, finest three", "window", ("mp-w1.5e-3", "mp-w7.5e-4", "mp-w3.75e-4")),
)


def pd_stable_dt(text, bin_dir):
    """The structure's stable step for a scene (fsi-structure --check with a too large dt_s names it)."""
    import tempfile
    probe = sub(text, r"^dt_s = \S+", "dt_s = 1.0")
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(probe)
    r = subprocess.run([os.path.join(bin_dir, "fsi-structure"), "--scene", f.name, "--check"],
                       capture_output=True, text=True)
    os.unlink(f.name)
    m = re.search(r"exceeds the stable time step (\S+) s", r.stdout + r.stderr)
    if not m:
        raise SystemExit("study_flap: fsi-structure --check named no stable time step:\n" + r.stdout + r.stderr)
    return float(m.group(1))


def budget_scene(p, name, cpu, bin_dir):
    """The demo scene with the settings p (see BUDGET_BASE) to t = BUDGET_T_S, on CPU `cpu`."""
    text = open(os.path.join(ROOT, "configs", "flap_re125_c1e5.toml")).read()
    t0 = 0.5  # s, T0 = L0 / U0
    windows = int(round(BUDGET_T_S / p["window"]))
    text = sub(text, r"^name = .*$", f'name = "budget_{name}"')
    text = sub(text, r"^cpus = .*$", f"cpus = [{cpu}]")
    text = sub(text, r"^windows = .*$", f"windows = {windows}")
    text = sub(text, r"^nx = .*$", f"nx = {int(round(4.5 / p['h']))}")
    text = sub(text, r"^ny = .*$", f"ny = {int(round(1.5 / p['h']))}")
    text = sub(text, r"^dt = .*$", f"dt = {p['window'] / t0:.6g}")
    text = sub(text, r"^end_time = .*$", f"end_time = {BUDGET_T_S / t0:g}")
    text = sub(text, r"^marker_spacing = .*$", f"marker_spacing = {p['markers']:g}")
    text = sub(text, r"^spacing_m = .*$", f"spacing_m = {p['dx']:.6g}\nsurface_correction = {'true' if p['sc'] else 'false'}")
    # the clamp layer: one horizon (3 dx) below the wall
    text = sub(text, r"min_m = \[0.015, -1.5e-4\]", f"min_m = [0.015, {-3 * p['dx']:.6g}]")
    text = sub(text, r"^end_time_s = .*$", f"end_time_s = {BUDGET_T_S:g}")
    text = sub(text, r"^forcing_iterations = \S+", f"forcing_iterations = {p['ns']}")
    if p["retraction"] > 0:
        text = sub(text, r"^forcing_iterations = \S+", f"forcing_iterations = {p['ns']}\nretraction = {p['retraction']:g}")
    if p["mp"] or p["enc"]:
        extra = ('\nmarker_position = "midpoint"' if p["mp"] else "") + ('\nenclosed_fluid = "measured"' if p["enc"] else "")
        text = sub(text, r"^forcing_iterations = \S+", f"forcing_iterations = {p['ns']}{extra}")
    if p["slip"] > 0:  # Breugem iterations to a slip tolerance (docs/ibm.md), at most 50
        text = sub(text, r"^\[fluid.coupling\]$", f"[fluid.ibm]\nslip_tolerance = {p['slip']:g}\nmax_forcing_iterations = 50\n\n[fluid.coupling]")
    # the shipped scene's interface line (and its comment) goes; BUDGET_BASE names the interface
    text = re.sub(r'^interface = "[a-z_]+".*\n(?:^ +#.*\n)*', "", text, count=1, flags=re.M)
    if p["iface"] != "nodes":
        text = sub(text, r"^load_hold = .*$", f'load_hold = "constant"\ninterface = "{p["iface"]}"')
    text = sub(text, r"^interval = .*$", "interval = 100.0")
    text = sub(text, r"^frame_interval_s = .*$", "frame_interval_s = 100.0")
    limit = pd_stable_dt(text, bin_dir)
    substeps = max(1, int(round(p["window"] / (p["frac"] * limit))))
    if p["window"] / substeps > limit:
        substeps += 1
    text = sub(text, r"^substeps = .*$", f"substeps = {substeps}")
    text = sub(text, r"^dt_s = \S+", f"dt_s = {p['window'] / substeps!r}")
    return text, substeps, limit


def budget_key(p):
    """Runs with equal fluid grid, window, markers and outline share one fluid start-up."""
    return (p["h"], p["window"], p["markers"], p["dx"], p["iface"], p["ns"], p["slip"], p["retraction"])


def run_budget(names, out_root, bin_dir, workers=2):
    """Runs the budget cases, two at a time (CPU 0 and CPU 1); a case whose fluid start-up another
    case computes waits for it and copies its state."""
    import threading
    todo = [r for r in BUDGET_RUNS if r[0] in names]
    lock = threading.Lock()
    started, done = {}, {}
    def params(over):
        p = dict(BUDGET_BASE); p.update(over); return p
    def worker(cpu):
        while True:
            with lock:
                pick = None
                for r in todo:
                    k = budget_key(params(r[2]))
                    if k not in started or k in done:
                        pick = r; break
                if pick is None:
                    if not todo:
                        return
                else:
                    todo.remove(pick)
                    k = budget_key(params(pick[2]))
                    src = done.get(k)
                    started.setdefault(k, pick[0])
            if pick is None:
                time.sleep(5); continue
            name, _, over = pick
            p = params(over)
            out = os.path.join(out_root, name)
            os.makedirs(out, exist_ok=True)
            text, substeps, limit = budget_scene(p, name, cpu, bin_dir)
            scene = os.path.join(out_root, f"{name}.toml")
            open(scene, "w").write(text)
            if src and not os.path.exists(os.path.join(out, "fluid_startup.state")):
                shutil.copy(src, os.path.join(out, "fluid_startup.state"))
            t0 = time.time()
            with open(os.path.join(out_root, f"{name}.log"), "w") as log:
                rc = subprocess.call(["nice", os.path.join(bin_dir, "fsi-launch"), scene, "--out", out, "--bin-dir", bin_dir],
                                     stdout=log, stderr=subprocess.STDOUT)
            wall = time.time() - t0
            load = os.getloadavg()[0]
            json.dump({"rc": rc, "wall_s": wall, "load_1min_end": load, "substeps": substeps, "pd_stable_dt_s": limit,
                       "params": p}, open(os.path.join(out, "budget.json"), "w"))
            print(f"{name}: exit {rc}, {wall:.0f} s wall, load {load:.1f}, {substeps} PD steps/window", flush=True)
            with lock:
                k = budget_key(p)
                st = os.path.join(out, "fluid_startup.state")
                if k not in done and os.path.exists(st):
                    done[k] = st
                elif k not in done:
                    done[k] = None
    threads = [threading.Thread(target=worker, args=(c,)) for c in range(workers)]
    for t in threads: t.start()
    for t in threads: t.join()


def budget_result(out):
    """Tip (point A, x) and drag (−force on the fluid, x, nondimensional) means over BUDGET_MEAN_S,
    the participants' CPU time, coupling iterations per window, from one run directory."""
    import numpy as np
    a, b = BUDGET_MEAN_S
    r = {"out": out}
    meta = os.path.join(out, "budget.json")
    if not os.path.exists(os.path.join(out, "summary.json")) or not os.path.exists(meta):
        return None
    r.update(json.load(open(meta)))
    s = json.load(open(os.path.join(out, "summary.json")))
    if s.get("status") != "ok":
        r["failed"] = s.get("error", "failed")
        return r
    w = np.genfromtxt(os.path.join(out, "structure_watch.csv"), delimiter=",", names=True)
    sel = (w["t_s"] >= a - 1e-9) & (w["t_s"] <= b + 1e-9)
    r["tip_m"] = float(np.mean(w["A_ux_m"][sel]))
    f = np.genfromtxt(os.path.join(out, "fluid_interface.csv"), delimiter=",", names=True)
    sel = (f["t_s"] >= a - 1e-9) & (f["t_s"] <= b + 1e-9)
    if "force_on_fluid_x_N_m" in f.dtype.names:
        r["drag_nd"] = float(np.mean(-f["force_on_fluid_x_N_m"][sel])) / FLAP_F0_N_M
    else:  # a run directory written before the fluid's CSVs were in SI
        r["drag_nd"] = float(np.mean(-f["force_on_fluid_x_nd"][sel]))
    procs = s.get("processes", {})
    r["cpu"] = {k: v.get("cpu_time_s", 0.0) for k, v in procs.items()}
    r["cpu_total_s"] = sum(r["cpu"].values())
    r["wall_launch_s"] = s.get("wall_time_s", 0.0)
    r["iterations"] = s.get("mean_iterations", s.get("coupling_iterations_mean"))
    r["comm_share"] = s.get("comm_share")
    r["slip_max"], r["slip_rms"] = s.get("slip_error_max"), s.get("slip_error_rms")
    return r


def observed_order(v, ratio):
    """p = ln((v1 − v0)/(v2 − v1))/ln(ratio) and the Richardson value from the finest two (None if not monotone)."""
    d1, d2 = v[1] - v[0], v[2] - v[1]
    if d2 == 0 or d1 / d2 <= 0:
        return None, None
    p = math.log(d1 / d2) / math.log(ratio)
    return p, v[2] + d2 / (ratio ** p - 1.0)


def slip_table(res):
    """Cost against slip (issue 16): the Breugem forcing iterations N_s, forcing to a slip tolerance,
    and retraction, each on the shipped demo settings: slip error at the markers (end of the run,
    in U0), the fluid's CPU time, and the tip against N_s = 2 (the demo)."""
    ok = lambda n: res.get(n) is not None and "tip_m" in res[n]
    if not ok("ibm-ns2"):
        return ""
    base = res["ibm-ns2"]
    lines = ["Generated by `scripts/study_flap.py --budget --only ibm-ns2,ibm-ns4,ibm-ns8,ibm-slip0.02,ibm-slip0.01,ibm-retract0.3,ibm-ns8-retract0.3`.\n",
             "The shipped demo (PD step 0.9 of its limit) to t = 2 s with the IBM forcing changed: N_s Breugem iterations, "
             "or iterations to a slip tolerance (at most 50), or markers retracted r_d h into the flap (Breugem 2012). "
             "Slip = max and rms over the markers of |U_marker − I u|, in U0, at the last step (the summary's "
             "`slip_error_max`/`_rms`). Fluid CPU: the whole run, start-up included.\n",
             "| forcing | slip max (U0) | slip rms (U0) | tip (mm, t = 1.5–2 s) | tip vs N_s = 2 | drag (nd) | fluid CPU (s) | iterations / window |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    label = {"ibm-ns2": "N_s = 2 (shipped)", "ibm-ns4": "N_s = 4", "ibm-ns8": "N_s = 8", "ibm-slip0.02": "slip tolerance 0.02",
             "ibm-slip0.01": "slip tolerance 0.01", "ibm-retract0.3": "N_s = 2, retraction 0.3 h",
             "ibm-ns8-retract0.3": "N_s = 8, retraction 0.3 h"}
    for n in SLIP_RUNS:
        if not ok(n):
            if res.get(n) is not None:
                lines.append(f"| {label[n]} | {res[n].get('failed', 'failed')} | | | | | | |")
            continue
        r = res[n]
        f = lambda v: "—" if v is None else f"{v:.4f}"
        it = r.get("iterations")
        lines.append(f"| {label[n]} | {f(r['slip_max'])} | {f(r['slip_rms'])} | {1e3 * r['tip_m']:.4f} | "
                     f"{100 * (r['tip_m'] - base['tip_m']) / base['tip_m']:+.3f} % | {r['drag_nd']:.4f} | "
                     f"{r['cpu'].get('fluid', 0.0):.1f} | {'—' if it is None else f'{it:.3f}'} |")
    return "\n".join(lines) + "\n"


def budget_table(out_root, docs):
    """Writes docs/flap-budget.md: each discretisation's three levels, tip and drag, change, observed order."""
    res = {name: budget_result(os.path.join(out_root, name)) for name, _, _ in BUDGET_RUNS}
    par = {name: dict(BUDGET_BASE, **over) for name, _, over in BUDGET_RUNS}
    lines = ["| discretisation | levels (coarse → fine) | PD steps/window | tip (mm) | drag (F_x, nd) | tip change coarse→mid, mid→fine | "
             "observed order (tip) | tip: finest − Richardson | drag change | observed order (drag) | CPU s (coupler+fluid+structure) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for group, key, names in BUDGET_GROUPS:
        rs = [res.get(n) for n in names]
        lv = [par[n][key] for n in names]
        if any(r is None or "tip_m" not in r for r in rs):
            miss = [n for n, r in zip(names, rs) if r is None or "tip_m" not in r]
            lines.append(f"| {group} | {' / '.join(f'{x:g}' for x in lv)} | — | — | — | — | — | — | — | — | (not run: {', '.join(miss)}) |")
            continue
        ratio = lv[0] / lv[1]
        tip = [r["tip_m"] for r in rs]
        drag = [r["drag_nd"] for r in rs]
        pt, rt = observed_order(tip, ratio) if key != "frac" else (None, None)  # uneven level ratios: changes only
        pd_, _ = observed_order(drag, ratio) if key != "frac" else (None, None)
        ch = f"{100 * (tip[1] - tip[0]) / tip[2]:+.3f} %, {100 * (tip[2] - tip[1]) / tip[2]:+.3f} %"
        chd = f"{100 * (drag[1] - drag[0]) / drag[2]:+.3f} %, {100 * (drag[2] - drag[1]) / drag[2]:+.3f} %"
        lines.append(f"| {group} | {' / '.join(f'{x:g}' for x in lv)} | {' / '.join(str(r['substeps']) for r in rs)} | "
                     f"{' / '.join(f'{1e3 * x:.4f}' for x in tip)} | {' / '.join(f'{x:.4f}' for x in drag)} | {ch} | "
                     f"{f'{pt:.2f}' if pt is not None else 'not monotone'} | "
                     f"{f'{100 * (tip[2] - rt) / rt:+.3f} %' if rt is not None else '—'} | {chd} | "
                     f"{f'{pd_:.2f}' if pd_ is not None else 'not monotone'} | "
                     f"{' / '.join('%.0f' % r['cpu_total_s'] for r in rs)} |")
    runs = ["", "| run | settings | exit | PD steps/window | tip (mm) | drag | CPU coupler / fluid / structure (s) | wall (s) | load at end |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, _, over in BUDGET_RUNS:
        r = res.get(name)
        if r is None:
            continue
        cpu = r.get("cpu", {})
        cs = " / ".join(f"{cpu.get(k, 0):.1f}" for k in ("coupler", "fluid", "structure")) if cpu else "—"
        tipv = f"{1e3 * r['tip_m']:.4f}" if "tip_m" in r else r.get("failed", "—")
        dr = f"{r['drag_nd']:.4f}" if "drag_nd" in r else "—"
        setting = ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in over.items()) or "the demo's"
        runs.append(f"| {name} | {setting} | {r['rc']} | {r['substeps']} | {tipv} | {dr} | {cs} | {r['wall_s']:.0f} | {r['load_1min_end']:.1f} |")
    head = ("## Error budget: one discretisation at a time (generated by `scripts/study_flap.py --budget`)\n\n"
            f"Every run is the demo scene (`configs/flap_re125_c1e5.toml`: fluid h = {BUDGET_BASE['h']:g} L0, PD dx = "
            f"{BUDGET_BASE['dx']:g} m with the surface correction, PD step {BUDGET_BASE['frac']:g} of its stability limit, window "
            f"{BUDGET_BASE['window']:g} s, markers every {BUDGET_BASE['markers']:g} h) with ONE setting changed, run to t = "
            f"{BUDGET_T_S:g} s; tip = point A's x displacement and drag = the x force on the flap (−`force_on_fluid_x_N_m` / ρ_f U0² L0, "
            f"nondimensional), both means over t = {BUDGET_MEAN_S[0]:g}–{BUDGET_MEAN_S[1]:g} s (the demo's tip is within 0.1 % "
            "of its t = 5–10 s mean from t = 1.5 s on). Changes are relative to the finest level. Observed order "
            "p = ln((v₁ − v₀)/(v₂ − v₁))/ln(r), r the level ratio; 'finest − Richardson' is the finest level's distance "
            "from the Richardson extrapolation with that p. CPU times are per process (load-independent up to cache "
            "effects); wall times were measured on the shared 2-core machine under the load shown.\n\n")
    study = os.path.join(docs, "flap-study.md")
    slip = slip_table(res)
    if slip:  # §6c has its own markers: the forcing runs can be redone without the one-at-a-time runs
        body = open(study).read()
        a, b = "<!-- slip:begin (scripts/study_flap.py --budget --only ibm-...) -->", "<!-- slip:end -->"
        if a in body and b in body:
            body = body[:body.index(a) + len(a)] + "\n" + slip + body[body.index(b):]
            open(study, "w").write(body)
    if res.get("base") is None:  # only the forcing runs here: leave §6a/6b (their runs are elsewhere) alone
        print("\n".join(l for l in lines if "not run" not in l))
        print(slip)
        return slip
    text = head + "\n".join(lines) + "\n" + "\n".join(runs) + "\n\n" + speed_error_table(res, par)
    open(os.path.join(docs, "flap-budget.md"), "w").write(text)
    # the same text in docs/flap-study.md §6, between its markers
    body = open(study).read()
    a, b = "<!-- budget:begin (scripts/study_flap.py --budget) -->", "<!-- budget:end -->"
    if a in body and b in body:
        body = body[:body.index(a) + len(a)] + "\n" + text.replace("## Error budget", "### 6a. Error budget", 1) + body[body.index(b):]
        open(study, "w").write(body)
    print(text)
    return res


# Settings of the speed-against-error table: run name, label.
SPEED_ROWS = (("dx2e-4", "PD dx 2e-4 m", "PD dx"), ("dx1e-4", "PD dx 1e-4 m", "PD dx"),
              ("h0.05", "fluid h 0.05 L0", "fluid h"), ("window3e-3", "window 3e-3 s", "window"),
              ("base", "the demo before (PD step 0.52 of its limit)", None),
              ("frac0.9", "PD step 0.9 of its limit (shipped)", "PD step"), ("frac0.97", "PD step 0.97 of its limit", "PD step"),
              ("bs-dx1e-4-frac0.9", "PD dx 1e-4 m, body-surface interface, PD step 0.9", "bs"))
# Per discretisation: the group whose levels hold the base run, for the error estimate.
ERROR_GROUPS = (("fluid h", ("h0.05", "base", "h0.0125"), 2.0),
                ("PD dx", ("dx1e-4", "base", "dx2.5e-5"), 2.0),
                ("window", ("window3e-3", "base", "window7.5e-4"), 2.0),
                ("markers", ("markers2", "base", "markers0.5"), 2.0),
                ("PD step", ("frac0.9", "frac0.7", "base"), None))


def speed_error_table(res, par):
    """Speed against error: for each setting, the CPU time of a 10 s run and the estimated tip error.
    Estimate (discretisations taken as independent): each discretisation's reference value is the
    Richardson extrapolation of its three levels when they are monotone, else its finest level (a
    lower bound on that error); the base run's error is the sum of its distances from them, and a
    run that changes one discretisation swaps that term for its own distance."""
    ok = lambda n: res.get(n) is not None and "tip_m" in res[n]
    if not ok("base"):
        return ""
    base = res["base"]["tip_m"]
    err, notes = {}, []
    for name, runs, ratio in ERROR_GROUPS:
        have = [r for r in runs if ok(r)]
        if len(have) < 2:
            notes.append(f"{name}: not measured")
            continue
        v = [res[r]["tip_m"] for r in runs if ok(r)]
        ref, how = v[-1], "finest level"
        if len(v) == 3 and ratio:
            p, rich = observed_order(v, ratio)
            if p is not None and 0.5 <= p <= 4.0:
                ref, how = rich, f"Richardson, p = {p:.2f}"
        finest = [r for r in runs if ok(r)][-1]
        err[name] = (ref, how, finest)
        notes.append(f"{name}: reference {1e3 * ref:.4f} mm ({how}{'' if len(v) == 3 else ', two levels'}); "
                     f"the base's term {100 * (base - ref) / ref:+.2f} %")
    total_base = sum(base - ref for ref, _, _ in err.values())
    star = base - total_base  # the estimated converged tip
    lines = [f"### 6b. Speed against error (generated by `scripts/study_flap.py --budget`)\n",
             "Where a discretisation's levels are not monotone its finest level is the reference, so its term is a "
             "lower bound; with two levels only (a finer one not run) the term is 0, i.e. unknown. "
             f"Estimated converged tip {1e3 * star:.4f} mm = the base's {1e3 * base:.4f} mm minus its estimated errors "
             "(each discretisation independent; " + "; ".join(notes) + "). Cost: CPU seconds of a 10 s run, "
             "5 × the 2 s run's (structure + coupler CPU + the fluid's coupled-phase compute, start-up excluded): "
             "with the serial scheme on one CPU this is about the wall time of the coupled phase on a quiet machine. "
             "Measured under the load shown in §6a, so CPU times carry its cache effects.\n",
             "| setting | tip (mm, t = 1.5–2 s) | estimated tip error | structure CPU per 10 s (s) | total per 10 s (s) |",
             "| --- | --- | --- | --- | --- |"]
    for name, label, group in SPEED_ROWS:
        if not ok(name):
            continue
        r = res[name]
        tip = r["tip_m"]
        e = total_base  # the base; a run changing one discretisation swaps its term
        if group in err:
            ref = err[group][0]
            e = total_base - (base - ref) + (tip - ref)
        elif group is not None:
            e = None  # another interface model: its PD dx levels are its own group (§6a)
        timing = json.load(open(os.path.join(r["out"], "summary.json"))).get("timing", {})
        fluid = timing.get("fluid_s", r["cpu"].get("fluid", 0.0))
        st = 5 * r["cpu"].get("structure", 0.0)
        tot = st + 5 * (r["cpu"].get("coupler", 0.0) + fluid)
        es = f"{100 * e / star:+.2f} %" if e is not None else f"({100 * (tip - star) / star:+.2f} % from the estimate above)"
        lines.append(f"| {label} | {1e3 * tip:.4f} | {es} | {st:.0f} | {tot:.0f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__" and "--budget" in sys.argv:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", action="store_true")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "budget"))
    ap.add_argument("--bin-dir", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--only", default="", help="comma-separated run names (default: all)")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    names = a.only.split(",") if a.only else [r[0] for r in BUDGET_RUNS]
    if not a.report_only:
        run_budget(names, a.out, a.bin_dir, a.workers)
    budget_table(a.out, os.path.join(ROOT, "docs"))
    sys.exit(0)


if __name__ == "__main__" and "--overshoot" in sys.argv:
    base = "out/study_flap/full"
    overshoot_study({"c1e4": (f"{base}/c1e4", 1e4), "c1e5": (f"{base}/c1e5", 1e5), "c1e6": (f"{base}/c1e6", 1e6),
                     "c0": (f"{base}/c0", 0.0)}, os.path.join(ROOT, "docs"))


if __name__ == "__main__" and not {"--added-mass", "--refinement", "--rigid", "--overshoot", "--budget"} & set(sys.argv):
    sys.exit(main())
