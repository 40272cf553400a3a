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
"""
import argparse
import json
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
    rc = subprocess.call([os.path.join(ROOT, "build", "bin", "fsi-launch"), scene, "--out", out,
                          "--bin-dir", os.path.join(ROOT, "build", "bin")], stdout=log, stderr=subprocess.STDOUT)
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
    a = ap.parse_args()
    a.out = os.path.join(a.out, a.resolution)
    os.makedirs(a.out, exist_ok=True)
    cases = [c for c in CASES if not a.only or c[0] in a.only.split(",")]
    results = []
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
             "| run | Re | c_d (N s m^-4) | exit | tip final (mm) | mean (mm) | amplitude (mm) | f (Hz) | max (mm) | iterations mean / max | comm_share | wall (s) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        s = r["summary"]
        tip = s.get("tip", {}) if isinstance(s.get("tip"), dict) else {}
        def mm(k):
            return f"{1e3 * tip[k]:.4f}" if k in tip else "—"
        it = f"{s.get('coupling_iterations_mean', float('nan')):.2f} / {s.get('coupling_iterations_max', '—')}"
        cs = s.get("comm_share")
        lines.append(f"| {r['name']} | {r['re']:.0f} | {r['cd']:.0e} | {r['rc']} | {mm('final')} | {mm('mean')} | {mm('amplitude')} | "
                     f"{tip.get('frequency_hz', 0):.2f} | {mm('max')} | {it} | {cs if cs is None else f'{cs:.3f}'} | {r['wall']:.0f} |")
    lines.append("")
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
            checks.append(f"- c_d = 1e6 overshoot (max − final)/final = {100 * over:.3f}% ({'no overshoot' if over < 1e-3 else 'overshoots'})")
        m500, a500 = tipv("re500", "mean"), tipv("re500", "amplitude")
        if m500 is not None:
            d = abs(m500 - f5) / abs(f5)
            checks.append(f"- Re = 500: mean {1e3 * m500:.4f} mm, {100 * d:.2f}% from the Re = 125 equilibrium "
                          f"({'within' if d < 0.05 else 'NOT within'} 5%); amplitude {1e3 * a500:.4f} mm over the last half "
                          f"({'keeps oscillating' if tipv('re500', 'frequency_hz') and a500 > 0.01 * abs(m500) else 'does not keep oscillating'}, "
                          f"f = {tipv('re500', 'frequency_hz'):.2f} Hz)")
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
                    f"{tip.get('frequency_hz', '')},{tip.get('max', '')},{r['summary'].get('coupling_iterations_mean', '')},{r['wall']:.1f}\n")
    print(path)


if __name__ == "__main__" and "--added-mass" not in sys.argv:
    sys.exit(main())


# ---- the added-mass table: scheme x density ratio (coarse grids, 200 windows) -------------------------
def added_mass_table(out_root, docs):
    """ρ_s/ρ_f = 10, 2.44 (the document's) and 1 with explicit serial and implicit serial coupling
    (constant relaxation 0.1, Aitken, IQN-ILS), c_d = 0 for the implicit ones (no artificial damping),
    on the integration test's coarse grids for 200 windows (0.3 s). Writes docs/flap-added-mass.md."""
    base = open(os.path.join(ROOT, "configs", "flap_coarse_test.toml")).read()
    os.makedirs(out_root, exist_ok=True)
    rows = []
    for ratio in (10.0, 2.44, 1.0):
        for scheme, accel in (("explicit-serial", None), ("implicit-serial", "constant"), ("implicit-serial", "aitken"),
                              ("implicit-serial", "iqn-ils")):
            name = f"rho{ratio:g}_{accel or 'explicit'}"
            t = sub(base, r"^name = .*$", f'name = "flap_added_mass_{name}"')
            t = sub(t, r"^density_kg_m3 = 2440.0", f"density_kg_m3 = {1000.0 * ratio}")
            if scheme == "explicit-serial":
                t = sub(t, r'^scheme = "implicit-serial"\ntolerance = .*\nmax_iterations = .*$', 'scheme = "explicit-serial"')
                t = re.sub(r"\n\[coupling.acceleration\]\n(.*?\n)\n", "\n", t, flags=re.S)
            else:
                t = sub(t, r"^damping_kg_m3_s = \S+", "damping_kg_m3_s = 0.0")
                t = sub(t, r'^type = "iqn-ils"', f'type = "{accel}"')
                t = sub(t, r"^max_iterations = 30", "max_iterations = 50")
            scene = os.path.join(out_root, name + ".toml")
            open(scene, "w").write(t)
            out = os.path.join(out_root, name)
            shutil.rmtree(out, ignore_errors=True)
            t0 = time.time()
            rc = subprocess.call([os.path.join(ROOT, "build", "bin", "fsi-launch"), scene, "--out", out, "--bin-dir",
                                  os.path.join(ROOT, "build", "bin"), "--timeout", "300"],
                                 stdout=open(out + ".log", "w"), stderr=subprocess.STDOUT)
            s = json.load(open(os.path.join(out, "summary.json"))) if os.path.exists(os.path.join(out, "summary.json")) else {}
            it = s.get("coupling_iterations_mean")
            unconv = s.get("unconverged_windows", 0)
            err = (s.get("error") or "")[:160]
            rows.append((ratio, scheme, accel or "—", rc, s.get("windows_done", 0), it, s.get("coupling_iterations_max"), unconv,
                         (s.get("tip") or {}).get("final") if isinstance(s.get("tip"), dict) else None, time.time() - t0, err))
            print(name, rc, it, flush=True)
    lines = ["## Added-mass table (coarse grids, 200 windows = 0.3 s)", "",
             "Command: `scripts/study_flap.sh --added-mass` (configs/flap_coarse_test.toml with ρ_s changed; implicit runs "
             "with c_d = 0, explicit with the scene's c_d = 1e5; tolerance 1e-3 on the displacement residual).", "",
             "| ρ_s/ρ_f | scheme | acceleration | exit | windows done | stable? | iterations mean / max | unconverged windows | tip at end (mm) | wall (s) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (ratio, scheme, accel, rc, wd, it, itmax, unconv, tip, wall, err) in rows:
        stable = "yes" if rc == 0 else "no (stopped: exit %d)" % rc
        its = f"{it:.2f} / {itmax}" if isinstance(it, (int, float)) and it else "—"
        tips = f"{1e3 * tip:.3f}" if isinstance(tip, (int, float)) else "—"
        lines.append(f"| {ratio:g} | {scheme} | {accel} | {rc} | {wd} | {stable} | {its} | {unconv} | {tips} | {wall:.0f} |")
    lines.append("")
    for (ratio, scheme, accel, rc, wd, it, itmax, unconv, tip, wall, err) in rows:
        if rc != 0:
            lines.append(f"- ρ_s/ρ_f = {ratio:g}, {scheme} {accel}: {err}…")
    path = os.path.join(docs, "flap-added-mass.md")
    open(path, "w").write("\n".join(lines) + "\n")
    print(path)


if __name__ == "__main__" and "--added-mass" in sys.argv:
    added_mass_table(os.path.join(ROOT, "out", "study_flap", "added_mass"), os.path.join(ROOT, "docs"))
