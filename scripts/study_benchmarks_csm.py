#!/usr/bin/python3
"""Turek & Hron (2006) CSM1-CSM3: the shipped scenes (configs/turek_hron/csm*.toml) at several
lattice spacings with the linear peridynamic solid, and the co-rotational beam variants; writes
docs/benchmarks-csm.md (published value, project value, error, spacing, cost, observed order).

    /usr/bin/python3 scripts/study_benchmarks_csm.py                 # everything (about an hour of CPU)
    /usr/bin/python3 scripts/study_benchmarks_csm.py --reuse         # keep runs whose summary exists
    /usr/bin/python3 scripts/study_benchmarks_csm.py --spacings 0.004 0.002 --csm3-spacings 0.004
    /usr/bin/python3 scripts/study_benchmarks_csm.py --reuse --cases csm3 --csm3-spacings 0.0005 --csm3-long-spacings 0.004 0.002 0.001 --doc /tmp/csm3.md
                                                                     # one case at one spacing, with the window table

Runs go to out/study_csm/<case>_dx<spacing>/ (scene copy beside it). Needs build/bin/fsi-structure
and build/bin/fsi-beam. CSM3 runs to --csm3-end seconds (default 2.6; the paper runs 10) and reports
mean, amplitude and frequency of u_x(A), u_y(A) over --csm3-window (default 0-2.6 s, 2.8 periods).
With --csm3-long-spacings, CSM3 also runs to --csm3-long-end (default 10 s, the paper's span) at those
spacings (out/study_csm/csm3_t<end>_dx<spacing>/) and a second table gives u_y(A) over three windows
(0-2.6 s, the whole run, its last 2.6 s) beside the beam's: where the max and min of the published
mean +- amplitude come from.
"""
import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PUBLISHED = {  # Turek & Hron 2006, Tables (mm, Hz)
    "csm1": {"ux": -7.187, "uy": -66.10},
    "csm2": {"ux": -0.469, "uy": -16.97},
    "csm3": {"ux_mean": -14.305, "ux_amplitude": 14.305, "uy_mean": -63.607, "uy_amplitude": 65.160,
             "ux_frequency": 1.0995, "uy_frequency": 1.0995},
}


def scene_text(case, spacing, end_time):
    with open(os.path.join(ROOT, "configs", "turek_hron", case + ".toml")) as f:
        text = f.read()
    text = re.sub(r"\nspacing_m = [^\n]*", "\nspacing_m = %g" % spacing, text)
    if end_time is not None:
        text = re.sub(r"\nend_time_s = [^\n]*", "\nend_time_s = %g" % end_time, text)
    return text


def run(exe, scene, out, reuse):
    summary = os.path.join(out, "structure.summary.json")
    if reuse and os.path.exists(summary):
        return json.load(open(summary))
    t0 = time.time()
    with open(out + ".log", "w") as log:
        rc = subprocess.call([exe, "--scene", scene, "--out", out], stdout=log, stderr=subprocess.STDOUT)
    if rc != 0:
        sys.exit("%s failed (exit %d): see %s.log" % (scene, rc, out))
    d = json.load(open(summary))
    d.setdefault("wall_time_s", time.time() - t0)
    return d


def stats(t, u, t_from, t_to=float("inf")):
    """mean, amplitude, frequency over t_from <= t <= t_to (upward crossings of the mean)."""
    sel = [(a, b) for a, b in zip(t, u) if t_from <= a <= t_to]
    lo, hi = min(b for _, b in sel), max(b for _, b in sel)
    mean, amp = 0.5 * (hi + lo), 0.5 * (hi - lo)
    ups = []
    for (t0, u0), (t1, u1) in zip(sel, sel[1:]):
        if u0 < mean <= u1:
            ups.append(t0 + (t1 - t0) * (mean - u0) / (u1 - u0))
    f = (len(ups) - 1) / (ups[-1] - ups[0]) if len(ups) >= 2 else float("nan")
    return mean, amp, f


def err(v, ref):
    """relative error in per cent: positive where the project's value is larger in magnitude"""
    return 100.0 * (v - ref) / ref


def order(errors):
    """observed order from the errors at spacings h, h/2 (successive pairs)."""
    out = []
    for (h1, e1), (h2, e2) in zip(errors, errors[1:]):
        if e1 != 0 and e2 != 0 and (e1 > 0) == (e2 > 0):
            out.append("%.2f" % (math.log(abs(e1) / abs(e2)) / math.log(h1 / h2)))
        else:
            out.append("sign change")
    return ", ".join(out) if out else "-"


def second_mode(t, u, end):
    """the largest spectral peak of u between 4 and 10 Hz (the flag's second bending mode), from a
    Hann-windowed FFT of u resampled on [0, end]: frequency resolution 1/end"""
    import numpy as np
    tt = np.linspace(0.0, end, 20001)
    uu = np.interp(tt, t, u)
    w = np.hanning(len(tt))
    amp = np.abs(np.fft.rfft((uu - uu.mean()) * w)) * 2 / w.sum()
    fr = np.fft.rfftfreq(len(tt), tt[1] - tt[0])
    band = (fr > 4) & (fr < 10)
    k = np.argmax(amp[band])
    return "%.2f ± %.2f, %.2f" % (fr[band][k], 0.5 / end, amp[band][k])


def window_table(a, pd_exe):
    """u_y(A) of CSM3 over three statistics windows, LPS at --csm3-long-spacings and the beam."""
    T, end = 2.6, a.csm3_long_end
    windows = [(0.0, T), (0.0, end), (end - T, end)]
    pub_max, pub_min = PUBLISHED["csm3"]["uy_mean"] + PUBLISHED["csm3"]["uy_amplitude"], \
        PUBLISHED["csm3"]["uy_mean"] - PUBLISHED["csm3"]["uy_amplitude"]
    lines = ["", "CSM3 u_y(A) over other statistics windows (runs to t = %g s; published max %+.3f mm, min %.3f mm, "
             "i.e. mean %.3f ± %.3f):" % (end, pub_max, pub_min, PUBLISHED["csm3"]["uy_mean"], PUBLISHED["csm3"]["uy_amplitude"]), "",
             "| model, spacing | window (s) | max (mm) | min (mm) | mean (mm) | mean error | amplitude error | frequency error | "
             "2nd mode: f (Hz), amplitude (mm), FFT of the whole run | cost |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    series = []
    for h in sorted(a.csm3_long_spacings, reverse=True):
        name = "csm3_t%g_dx%g" % (end, h)
        scene = os.path.join(a.out, name + ".toml")
        if not (a.reuse and os.path.exists(os.path.join(a.out, name, "structure.summary.json"))):
            with open(scene, "w") as f:
                f.write(scene_text("csm3", h, end))
        d = run(pd_exe, scene, os.path.join(a.out, name), a.reuse)
        with open(os.path.join(a.out, name, "structure_watch.csv")) as f:
            r = list(csv.DictReader(f))
        series.append(("LPS, dx = %g m" % h, [float(x["t_s"]) for x in r], [1e3 * float(x["A_uy_m"]) for x in r],
                       "%d steps, %.0f s CPU" % (d["steps"], d.get("cpu_time_s", float("nan")))))
    with open(os.path.join(a.out, "csm3_beam", "structure_tip.csv")) as f:
        r = list(csv.DictReader(f))
    beam = json.load(open(os.path.join(a.out, "csm3_beam", "structure.summary.json")))
    series.append(("beam, 80 elements", [float(x["t_s"]) for x in r], [1e3 * float(x["tip_uy_m"]) for x in r],
                   "%.1f s CPU" % beam.get("cpu_time_s", float("nan"))))
    for how, t, uy, cost in series:
        if t[-1] < end - 1e-9:
            sys.exit("%s ends at t = %g s, before %g s" % (how, t[-1], end))
        for w in windows:
            sel = [u for tt, u in zip(t, uy) if w[0] <= tt <= w[1]]
            mean, amp, f = stats(t, uy, *w)
            lines.append("| %s | %g–%g | %+.3f | %.3f | %.3f | %+.2f %% | %+.2f %% | %+.2f %% | %s | %s |" % (
                how, w[0], w[1], max(sel), min(sel), mean, err(mean, PUBLISHED["csm3"]["uy_mean"]),
                err(amp, PUBLISHED["csm3"]["uy_amplitude"]), err(f, PUBLISHED["csm3"]["uy_frequency"]),
                second_mode(t, uy, end) if w == (0.0, end) else "", cost))
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=["csm1", "csm2", "csm3"], choices=["csm1", "csm2", "csm3"])
    ap.add_argument("--spacings", type=float, nargs="+", default=[0.004, 0.002, 0.001])
    ap.add_argument("--csm3-spacings", type=float, nargs="+", default=[0.004, 0.002, 0.001])
    ap.add_argument("--csm3-end", type=float, default=2.6, help="end time of new CSM3 runs (s)")
    ap.add_argument("--csm3-window", type=float, nargs=2, default=[0.0, 2.6],
                    help="CSM3 statistics over this time window (s); from rest the undamped motion is periodic at once")
    ap.add_argument("--csm3-long-spacings", type=float, nargs="*", default=[],
                    help="also run CSM3 to --csm3-long-end at these spacings: the statistics-window table")
    ap.add_argument("--csm3-long-end", type=float, default=10.0, help="end time of the long CSM3 runs (s)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "study_csm"))
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "benchmarks-csm.md"))
    ap.add_argument("--reuse", action="store_true", help="keep runs whose summary exists")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    pd_exe = os.path.join(ROOT, "build", "bin", "fsi-structure")
    beam_exe = os.path.join(ROOT, "build", "bin", "fsi-beam")

    rows, orders = [], []
    for case in a.cases:
        spacings = a.csm3_spacings if case == "csm3" else a.spacings
        errs = {}
        for h in sorted(spacings, reverse=True):
            name = "%s_dx%g" % (case, h)
            scene = os.path.join(a.out, name + ".toml")
            if not (a.reuse and os.path.exists(os.path.join(a.out, name, "structure.summary.json"))):
                with open(scene, "w") as f:  # (a reused run keeps the scene copy it ran with)
                    f.write(scene_text(case, h, a.csm3_end if case == "csm3" else None))
            d = run(pd_exe, scene, os.path.join(a.out, name), a.reuse)
            w = d["watch"]["A"]
            cost = "%d nodes, %d bonds, %d %s, %.0f s CPU" % (
                d["nodes"], d["bonds"], d["steps"], "ADR iterations" if case != "csm3" else "steps", d.get("cpu_time_s", float("nan")))
            if case == "csm3":
                with open(os.path.join(a.out, name, "structure_watch.csv")) as f:
                    r = list(csv.DictReader(f))
                t = [float(x["t_s"]) for x in r]
                if t[-1] < a.csm3_window[1] - 1e-9:
                    sys.exit("%s ends at t = %g s, before the statistics window's end %g s" % (name, t[-1], a.csm3_window[1]))
                mx, ax, fx = stats(t, [1e3 * float(x["A_ux_m"]) for x in r], *a.csm3_window)
                my, ay, fy = stats(t, [1e3 * float(x["A_uy_m"]) for x in r], *a.csm3_window)
                vals = {"ux_mean": mx, "ux_amplitude": ax, "ux_frequency": fx, "uy_mean": my, "uy_amplitude": ay, "uy_frequency": fy}
            else:
                vals = {"ux": w["ux_m"] * 1e3, "uy": w["uy_m"] * 1e3}
            for q, v in vals.items():
                e = err(v, PUBLISHED[case][q])
                errs.setdefault(q, []).append((h, e))
                rows.append((case.upper(), q, PUBLISHED[case][q], v, e, "LPS, dx = %g m (h/dx = %g)" % (h, 0.02 / h), cost))
        for q, es in errs.items():
            orders.append((case.upper(), q, ", ".join("%+.2f %%" % e for _, e in es), order(es)))

    # the co-rotational beam
    for case in a.cases:
        name = case + "_beam"
        d = run(beam_exe, os.path.join(ROOT, "configs", "turek_hron", name + ".toml"), os.path.join(a.out, name), a.reuse)
        h = d["headline"]
        cost = "%.1f s CPU" % d["cpu_time_s"] if d.get("cpu_time_s", 0) > 0 else "under 0.1 s CPU"
        if case == "csm3":
            with open(os.path.join(a.out, name, "structure_tip.csv")) as f:
                r = list(csv.DictReader(f))
            t = [float(x["t_s"]) for x in r]
            ux = [1e3 * float(x["tip_ux_m"]) for x in r]
            uy = [1e3 * float(x["tip_uy_m"]) for x in r]
            mx, ax, fx = stats(t, ux, *a.csm3_window)
            my, ay, fy = stats(t, uy, *a.csm3_window)
            vals = {"ux_mean": mx, "ux_amplitude": ax, "ux_frequency": fx, "uy_mean": my, "uy_amplitude": ay, "uy_frequency": fy}
        else:
            vals = {"ux": 1e3 * h["tip_ux_m"], "uy": 1e3 * h["tip_uy_m"]}
        for q, v in vals.items():
            rows.append((case.upper(), q, PUBLISHED[case][q], v, err(v, PUBLISHED[case][q]), "beam, 80 elements", cost))

    unit = lambda q: "Hz" if "frequency" in q else "mm"
    lines = ["# Turek–Hron CSM1–CSM3 (structure only)", "",
             "Generated by `/usr/bin/python3 scripts/study_benchmarks_csm.py%s` on %s (load average %.1f on %d cores: "
             "CPU seconds are the process's own)." % (" --reuse" if a.reuse else "", time.strftime("%d %b %Y"), os.getloadavg()[0], os.cpu_count()),
             "", "Published values: Turek & Hron (2006). Set-up: configs/turek_hron/csm*.toml (flag 0.35 × 0.02 m clamped on the "
             "cylinder, ρ_s = 1000, μ_s = 0.5e6 (CSM1, CSM3) / 2.0e6 Pa (CSM2), ν_s = 0.4, plane strain, g = 2 m/s² down). "
             "Peridynamics: the linear peridynamic solid with the deformation-gradient dilatation (docs/structure.md), "
             "δ = 3Δx; u(A) from a linear least-squares fit over the nodes within 2Δx of A. CSM3 statistics over "
             "%g s ≤ t ≤ %g s (from rest the undamped flag oscillates periodically at once)." % tuple(a.csm3_window), "",
             "| case | quantity | published | project | error | model, spacing | cost |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for c, q, ref, v, e, how, cost in rows:
        lines.append("| %s | %s (%s) | %.4g | %.4g | %+.2f %% | %s | %s |" % (c, q, unit(q), ref, v, e, how, cost))
    lines += ["", "Observed convergence order of the LPS error (successive spacing pairs, errors coarse → fine):", "",
              "| case | quantity | errors | observed order |", "| --- | --- | --- | --- |"]
    for c, q, es, o in orders:
        lines.append("| %s | %s | %s | %s |" % (c, q, es, o))
    if a.csm3_long_spacings and "csm3" in a.cases:
        lines += window_table(a, pd_exe)
    with open(a.doc, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
