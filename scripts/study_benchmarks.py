#!/usr/bin/env /usr/bin/python3
"""The field's benchmarks in one table (issue 15): Turek & Hron (2006) CFD1-3 and FSI1-3 (the flag
as peridynamics and as a beam), Schäfer & Turek (1996) 2D-2, the 2D-1 time to error beside
OpenFOAM's, and the CSM rows of docs/benchmarks-csm.md (or the CSM scenes, when they exist).

  scripts/study_benchmarks.py                 full mode: every case at D/h = 20 and 40 (FSI2/FSI3
                                              for their whole published time: hours on 2 cores)
  scripts/study_benchmarks.py --quick         coarse and short: D/h = 10 and 20, end times cut
  scripts/study_benchmarks.py --cases cfd1 fsi1_beam --levels 10 20 40
  scripts/study_benchmarks.py --report        rewrite docs/benchmarks.md from docs/benchmarks.json

Every run goes through build/bin/fsi-launch (the same path as ./fsi run) under `nice`, with its
scene and output in build/study_benchmarks/<case>_dh<D/h>[_quick]/; a run whose scene is unchanged
and finished is reused (--force reruns). Results accumulate in docs/benchmarks.json (one entry per
run: the figures, wall and CPU time, the machine's load before and after); the table shows the
latest run of each case and level. A run that fails or times out is in the table as such.
"""
import argparse, json, math, os, re, subprocess, sys, time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "build" / "bin"
WORK = ROOT / "build" / "study_benchmarks"
DOCS = ROOT / "docs"
DB = DOCS / "benchmarks.json"
TH = ROOT / "configs" / "turek_hron"

# ---- published values (Turek & Hron 2006 Tables; Schäfer & Turek 1996) ------------------------------
# (quantity, part, published mean, published amplitude or None, published frequency Hz or None, unit)
# quantity: key in summary.json (drag, lift: composite body N/m; u_x, u_y: point A, m -> shown in mm)
PUBLISHED = {
    "cfd1": [("drag", 14.29, None, None), ("lift", 1.119, None, None)],
    "cfd2": [("drag", 136.7, None, None), ("lift", 10.53, None, None)],
    "cfd3": [("drag", 439.45, 5.6183, 4.3956), ("lift", -11.893, 437.81, 4.3956)],
    "fsi1": [("u_x", 0.0227e-3, None, None), ("u_y", 0.8209e-3, None, None), ("drag", 14.295, None, None),
             ("lift", 0.7638, None, None)],
    "fsi2": [("u_x", -14.58e-3, 12.44e-3, 3.8), ("u_y", 1.23e-3, 80.6e-3, 2.0), ("drag", 208.83, 73.75, 3.8),
             ("lift", 0.88, 234.2, 2.0)],
    "fsi3": [("u_x", -2.69e-3, 2.53e-3, 10.9), ("u_y", 1.48e-3, 34.38e-3, 5.3), ("drag", 457.3, 22.66, 10.9),
             ("lift", 2.22, 149.78, 5.3)],
}
# Turek & Hron give no drag/lift frequency for FSI2/FSI3 beyond the displacement ones; the drag
# oscillates at the u_x frequency and the lift at the u_y frequency (their Fig. 12-13), which the
# table uses as the published figure.
CSM = {  # Turek & Hron 2006, Table 4-5: point A, m
    "csm1": [("u_x", -7.187e-3, None, None), ("u_y", -66.10e-3, None, None)],
    "csm2": [("u_x", -0.469e-3, None, None), ("u_y", -16.97e-3, None, None)],
    "csm3": [("u_x", -14.305e-3, 14.305e-3, 1.0995), ("u_y", -63.607e-3, 65.160e-3, 1.0995)],
}
ST2D2 = {"cd_max": (3.22, 3.24), "cl_max": (0.99, 1.01), "st": (0.295, 0.305), "dp_half": (2.46, 2.50)}
ST2D1_CD = 5.57953523384
OPENFOAM_2D1 = [("simpleFoam, body-fitted O-grid", 1.4e3, -0.21, 0.50), ("simpleFoam, body-fitted O-grid", 5.3e3, -0.083, 1.13)]

# Case -> scene, whether it is coupled, the window at D/h = 20 (s), end time (full, quick)
CASES = {
    "cfd1": dict(scene=TH / "cfd1.toml", coupled=False, end=(10.0, 10.0)),
    "cfd2": dict(scene=TH / "cfd2.toml", coupled=False, end=(8.0, 6.0)),
    "cfd3": dict(scene=TH / "cfd3.toml", coupled=False, end=(12.0, 6.0)),  # D/h 40 periodic from t ≈ 10 s; D/h 20 steady
    "fsi1": dict(scene=TH / "fsi1.toml", coupled=True, window=2e-3, end=(10.0, 6.0)),
    "fsi1_beam": dict(scene=TH / "fsi1_beam.toml", coupled=True, window=2e-3, end=(10.0, 6.0)),
    "fsi2": dict(scene=TH / "fsi2.toml", coupled=True, window=1e-3, end=(15.0, 3.0)),
    "fsi2_beam": dict(scene=TH / "fsi2_beam.toml", coupled=True, window=1e-3, end=(15.0, 3.0)),
    "fsi3": dict(scene=TH / "fsi3.toml", coupled=True, window=5e-4, end=(8.0, 3.0)),
    "fsi3_beam": dict(scene=TH / "fsi3_beam.toml", coupled=True, window=5e-4, end=(8.0, 3.0)),
    # Variants that chose the shipped setting (docs/benchmarks.md): the flag without retraction
    # (r_d = 0) and the coupling without the velocity test (displacements only, no extrapolation).
    "fsi2_rd0": dict(scene=TH / "fsi2.toml", coupled=True, window=1e-3, end=(15.0, 3.0), base="fsi2",
                     label="FSI2 (PD, LPS, flag r_d 0, displacement test only: not shipped)",
                     set={("fluid.coupling", "retraction"): "0.0", ("coupling", "velocity_tolerance_m_s"): "0.0",
                          ("coupling", "extrapolation"): '"none"'}),
    "fsi3_rd0": dict(scene=TH / "fsi3.toml", coupled=True, window=5e-4, end=(8.0, 3.0), base="fsi3",
                     label="FSI3 (PD, LPS, flag r_d 0, displacement test only: not shipped)",
                     set={("fluid.coupling", "retraction"): "0.0", ("coupling", "velocity_tolerance_m_s"): "0.0",
                          ("coupling", "extrapolation"): '"none"'}),
    "fsi2_novt": dict(scene=TH / "fsi2.toml", coupled=True, window=1e-3, end=(15.0, 3.0), base="fsi2",
                      label="FSI2 (PD, LPS, displacement test only: not shipped)",
                      set={("coupling", "velocity_tolerance_m_s"): "0.0", ("coupling", "extrapolation"): '"none"'}),
    "fsi3_novt": dict(scene=TH / "fsi3.toml", coupled=True, window=5e-4, end=(8.0, 3.0), base="fsi3",
                      label="FSI3 (PD, LPS, displacement test only: not shipped)",
                      set={("coupling", "velocity_tolerance_m_s"): "0.0", ("coupling", "extrapolation"): '"none"'}),
    # The coupling's momentum balance and time accuracy (docs/benchmarks-notes.md): the flag's
    # enclosed fluid in its load ([fluid.coupling] enclosed_fluid), the markers at the window's
    # midpoint (marker_position), both, and half the window (the temporal error).
    **{f"{c}_{v}": dict(scene=TH / f"{c}.toml", coupled=True, window=w * (0.5 if v.endswith("dt2") else 1.0), end=(e, 3.0),
                        base=c, label=f"{c.upper()} (PD, LPS, {lab}: study)", set=st)
       for c, w, e in (("fsi2", 1e-3, 15.0), ("fsi3", 5e-4, 8.0))
       for v, lab, st in (
           ("enc", "enclosed fluid measured", {("fluid.coupling", "enclosed_fluid"): '"measured"'}),
           ("mp", "markers at the window midpoint", {("fluid.coupling", "marker_position"): '"midpoint"'}),
           ("encmp", "enclosed fluid, midpoint markers",
            {("fluid.coupling", "enclosed_fluid"): '"measured"', ("fluid.coupling", "marker_position"): '"midpoint"'}),
           ("encmp_dt2", "enclosed fluid, midpoint markers, half the window",
            {("fluid.coupling", "enclosed_fluid"): '"measured"', ("fluid.coupling", "marker_position"): '"midpoint"'}))},
    "csm1": dict(scene=TH / "csm1.toml", structure_only=True),
    "csm2": dict(scene=TH / "csm2.toml", structure_only=True),
    "csm3": dict(scene=TH / "csm3.toml", structure_only=True, full_only=True),
    "st2d2": dict(scene=ROOT / "configs" / "schafer_turek_2d2.toml", coupled=False, end=(10.0, 8.0), lx=2.2),
    "st2d1": dict(scene=ROOT / "configs" / "schafer_turek_2d1.toml", coupled=False, end=(8.0, 8.0), lx=2.2),
}

FORCE = False


def load_db():
    return json.loads(DB.read_text()) if DB.exists() else {"runs": {}}


def save_db(db):
    DB.write_text(json.dumps(db, indent=1, sort_keys=True) + "\n")


def set_key(text, table, key, value):
    """Replace `key = ...` inside [table] (first occurrence after the header), and its comment."""
    start = text.index(f"[{table}]\n")
    m = re.compile(rf"^{re.escape(key)}\s*=\s*[^#\n]*?(\s*#.*)?$", re.M).search(text, start)
    assert m, (table, key)
    return text[:m.start()] + f"{key} = {value}" + text[m.end():]  # the old comment would no longer hold


def put_key(text, table, key, value):
    """set_key, or add `key = value` at the top of [table] when the table does not have it."""
    try:
        return set_key(text, table, key, value)
    except AssertionError:
        i = text.index(f"[{table}]\n") + len(f"[{table}]\n")
        return text[:i] + f"{key} = {value}\n" + text[i:]


def ibm_setting(text):
    """The immersed boundary's forcing as the scene asks for it (every body and the flag): the
    distinct N_s, the slip tolerance, the flag's retraction."""
    ns = sorted(set(re.findall(r"^forcing_iterations\s*=\s*(\d+)", text, re.M)))
    s = "N_s " + "/".join(ns) if ns else "N_s default"
    m = re.search(r"^slip_tolerance\s*=\s*([0-9.e-]+)", text, re.M)
    if m:
        s = f"slip ≤ {m.group(1)}"
    if "[fluid.coupling]" in text:
        m = re.search(r"^retraction\s*=\s*([0-9.e-]+)", text[text.index("[fluid.coupling]"):], re.M)
        if m and text.index("[fluid.coupling]") < text.index(m.group(0)) < text.index("[[fluid.body]]"):
            s += f", flag r_d {float(m.group(1)):g}"
    if "[coupling]" in text:
        seg = text[text.index("[coupling]\n"):]
        seg = seg[:seg.find("\n[", 1)]
        m = re.search(r"^velocity_tolerance_m_s\s*=\s*([0-9.e+-]+)", seg, re.M)
        if m and float(m.group(1)) > 0:
            s += f", rms Δv < {float(m.group(1)):g} m/s"
        if re.search(r'^extrapolation\s*=\s*"linear"', seg, re.M):
            s += ", linear first iterate"
    if re.search(r'^enclosed_fluid\s*=\s*"measured"', text, re.M):
        s += ", enclosed fluid"
    if re.search(r'^marker_position\s*=\s*"midpoint"', text, re.M):
        s += ", midpoint markers"
    return s


def get_key(text, table, key):
    start = text.index(f"[{table}]\n")
    m = re.compile(rf"^{re.escape(key)}\s*=\s*([^#\n]+)", re.M).search(text, start)
    return m.group(1).strip()


def scene_at(case, dh, quick):
    """The case's scene at fluid resolution D/h (h = 0.1/dh; the flag's PD spacing h/2, the window
    scaled with h, the structure's step with the window), end time of the mode."""
    c = CASES[case]
    text = c["scene"].read_text()
    if c.get("structure_only"):  # the CSM scenes as shipped (their own helper studies the spacing)
        return text, {"h_m": None, "cells": 0, "end_s": 0, "pd_spacing_m": float(get_key(text, "structure", "spacing_m"))}
    for (table, key), value in c.get("set", {}).items():
        text = put_key(text, table, key, value)
    h = 0.1 / dh
    lx = c.get("lx", 2.5)
    text = set_key(text, "fluid.domain", "nx", str(round(lx / h)))
    text = set_key(text, "fluid.domain", "ny", str(round(0.41 / h)))
    end = c["end"][1 if quick else 0]
    text = set_key(text, "fluid.output", "interval", repr(end / 2))
    if not c["coupled"]:
        text = set_key(text, "fluid.time", "end_time", repr(end))
        return text, {"h_m": h, "cells": round(lx / h) * round(0.41 / h), "end_s": end, "ibm": ibm_setting(text)}
    window = c["window"] * 20.0 / dh
    windows = round(end / window)
    text = set_key(text, "fluid.time", "dt", repr(window))
    text = set_key(text, "fluid.time", "end_time", repr(end))
    text = set_key(text, "coupling", "windows", str(windows))
    if "_beam" not in case:
        text = set_key(text, "structure.time", "end_time_s", repr(end))
    info = {"h_m": h, "cells": round(lx / h) * round(0.41 / h), "end_s": end, "window_s": window, "ibm": ibm_setting(text)}
    if "_beam" in case:
        sub = int(get_key(text, "coupling", "substeps"))
        text = set_key(text, "structure.time", "dt_s", repr(window / sub))
        info["elements"] = int(get_key(text, "structure", "elements"))
    else:
        dx = h / 2
        E = float(get_key(text, "structure", "youngs_modulus_Pa"))
        rho = float(get_key(text, "structure", "density_kg_m3"))
        nu = float(get_key(text, "structure", "poisson_ratio"))
        cp = math.sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho))  # plane-strain P-wave speed
        sub = math.ceil(window / (0.5 * dx / cp))
        text = set_key(text, "structure", "spacing_m", repr(dx))
        text = set_key(text, "structure.time", "dt_s", repr(window / sub))
        text = re.sub(r"min_m = \[[0-9.e-]+, 0\.19\]", f"min_m = [{0.25 - 3 * dx!r}, 0.19]", text)
        text = set_key(text, "coupling", "substeps", str(sub))
        info["pd_spacing_m"] = dx
    return text, info


def load_avg():
    return os.getloadavg()[0]


def run_case(case, dh, quick, timeout_s):
    text, info = scene_at(case, dh, quick)
    tag = f"{case}_dh{dh}" + ("_quick" if quick else "")
    d = WORK / tag
    d.mkdir(parents=True, exist_ok=True)
    scene, out = d / "scene.toml", d / "out"
    db = load_db()
    old = db["runs"].get(tag)
    if not FORCE and old and scene.exists() and scene.read_text() == text and old.get("status") == "ok":
        print(f"{tag}: reused ({old['wall_s']:.0f} s)")
        return old
    scene.write_text(text)
    if out.exists():
        subprocess.run(["rm", "-rf", str(out)], check=True)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    load0, t0 = load_avg(), time.time()
    print(f"{tag}: running ({info['cells']} cells, end {info['end_s']} s), load {load0:.1f}", flush=True)
    cmd = ["nice", "-n", "10", str(BIN / "fsi-launch"), str(scene), "--out", str(out), "--root", str(ROOT), "--bin-dir", str(BIN)]
    status = "ok"
    with open(d / "log", "w") as log:
        try:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, timeout=timeout_s).returncode
            if rc != 0:
                status = f"failed (exit {rc})"
        except subprocess.TimeoutExpired:
            status = f"stopped at the study's time limit ({timeout_s:.0f} s)"
    wall = time.time() - t0
    commit = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True, text=True).stdout.strip()
    row = dict(case=case, dh=dh, quick=quick, status=status, wall_s=wall, load_before=load0, load_after=load_avg(),
               date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), commit=commit, **info)
    sp = out / "summary.json"
    if sp.exists():
        s = json.loads(sp.read_text())
        row["cpu_s"] = sum(p.get("cpu_time_s", 0.0) for p in s.get("processes", {}).values())
        for k in ("drag", "lift", "u_x", "u_y", "coupling_iterations_mean", "coupling_iterations_max", "cd", "cl", "dp",
                  "strouhal", "cl_amplitude"):
            if k in s:
                row[k] = s[k]
        if s.get("status") not in (None, "ok") and status == "ok":
            row["status"] = "failed: " + str(s.get("error", ""))[:200]
        if case.startswith("csm"):  # the standalone structure's watch A (linear fit): static or statistics
            for comp in ("ux", "uy"):
                q = "u_" + comp[1]
                if f"A_{comp}_m" in s:
                    row[q] = {"mean": s[f"A_{comp}_m"], "amplitude": None, "frequency_hz": None}
                elif f"A_{comp}_mean_m" in s:
                    row[q] = {"mean": s[f"A_{comp}_mean_m"], "amplitude": s.get(f"A_{comp}_amplitude_m"),
                              "frequency_hz": s.get(f"A_{comp}_frequency_Hz")}
        if case == "st2d2":
            row.update(st2d2_figures(out / "fluid_bodies.csv", info["end_s"] * 0.8))
        if CASES[case].get("coupled"):
            row.update(filtered_loads(out, s))
    db = load_db()
    db["runs"][tag] = row
    save_db(db)
    print(f"{tag}: {row['status']} in {wall:.0f} s (load {load0:.1f} -> {row['load_after']:.1f})", flush=True)
    return row


def filtered_loads(out, summary):
    """The composite drag and lift over the summary's statistics window after a moving mean over
    FILTER_WINDOWS coupling windows of the accepted iterates (scripts/periodic_blocks.py reads the
    CSV). On FSI3 at D/h 20 the accepted load carries a cycle of 3 windows (660 Hz, ±30–60 N/m in
    the lift) that the published mean ± amplitude definition would count as signal; a 3-window mean
    removes it and attenuates a 5.3 Hz (10.9 Hz) oscillation sampled at 0.5 ms by 0.01 % (0.05 %)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import periodic_blocks as pb
    if not (out / "fluid_bodies.csv").exists() or "drag" not in summary:
        return {}
    t, f = pb.read_fluid_bodies(out)
    t_from = summary["drag"].get("from")
    n = FILTER_WINDOWS
    ts = [sum(t[k:k + n]) / n for k in range(len(t) - n + 1)]
    res = {"filter_windows": n}
    for q in ("drag", "lift"):
        ys = [sum(f[q][k:k + n]) / n for k in range(len(t) - n + 1)]
        st = pb.stats(ts, ys, t_from, ts[-1] + 1.0)
        if st:
            res[q + "_filtered"] = {"mean": st[0], "amplitude": st[1], "frequency_hz": st[2]}
    return res


FILTER_WINDOWS = 3


def read_csv(path):
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    cols = {n: [] for n in names}
    for ln in lines[1:]:
        v = ln.split(",")
        if len(v) != len(names):
            continue
        for n, x in zip(names, v):
            cols[n].append(float(x))
    return cols


def st2d2_figures(csv, t_from):
    """c_D,max, c_L,max, St and Δp(t0 + 1/(2f)) (Schäfer & Turek 1996, t0: a maximum of c_L) over t >= t_from."""
    if not csv.exists():
        return {}
    c = read_csv(csv)
    idx = [k for k, t in enumerate(c["t_s"]) if t >= t_from]  # SI columns; 2D-2 has no [fluid.reference] (L0 = 1 m, U0 = 1 m/s, rho_f = 1)
    if len(idx) < 10:
        return {}
    t = [c["t_s"][k] for k in idx]
    cd = [c["cylinder_cd"][k] for k in idx]
    cl = [c["cylinder_cl"][k] for k in idx]
    dp = [c["dp_Pa"][k] for k in idx]
    mean = 0.5 * (max(cl) + min(cl))
    ups = [t[k - 1] + (mean - cl[k - 1]) / (cl[k] - cl[k - 1]) * (t[k] - t[k - 1])
           for k in range(1, len(t)) if cl[k - 1] < mean <= cl[k]]
    f = (len(ups) - 1) / (ups[-1] - ups[0]) if len(ups) >= 3 else None
    out = {"cd_max": max(cd), "cl_max": max(cl)}
    if f:
        out["st"] = f * 0.1 / 1.0
        # the last maximum of c_L that leaves half a period after it
        kmax = max((k for k in range(1, len(t) - 1) if cl[k] >= cl[k - 1] and cl[k] >= cl[k + 1] and t[k] + 0.5 / f <= t[-1]),
                   key=lambda k: t[k], default=None)
        if kmax is not None:
            tt = t[kmax] + 0.5 / f
            j = next(k for k in range(kmax, len(t)) if t[k] >= tt)
            w = (tt - t[j - 1]) / (t[j] - t[j - 1])
            out["dp_half"] = (1 - w) * dp[j - 1] + w * dp[j]
    return out


# ---- the table -----------------------------------------------------------------------------------
def fmt(x, unit):
    if x is None:
        return "—"
    if unit == "mm":
        return f"{1e3 * x:.4g}"
    return f"{x:.5g}"


def pm(mean, amp, f, unit):
    s = fmt(mean, unit)
    if amp is not None:
        s += f" ± {fmt(amp, unit)}"
    if f is not None:
        s += f" at {f:.4g} Hz"
    return s


def err(a, b):
    return None if a is None or b in (None, 0) else 100.0 * (a - b) / abs(b)


def order(errors):
    """Observed order from the finest two levels of errors against the published value (a factor 2
    in h): log2(|e_coarse| / |e_fine|); None when undefined."""
    e = [x for x in errors if x is not None]
    if len(e) < 2 or e[-1] == 0 or e[-2] == 0:
        return None
    return math.log2(abs(e[-2]) / abs(e[-1]))


def order3(values):
    """Observed order from three levels (h, h/2, h/4) of one figure: log2(|q1 − q2| / |q2 − q3|)."""
    if len(values) < 3 or None in values[-3:]:
        return None
    q1, q2, q3 = values[-3:]
    if q2 == q3 or q1 == q2:
        return None
    r = abs(q1 - q2) / abs(q2 - q3)
    return math.log2(r) if r > 0 else None


def figure(row, key):
    v = row.get(key)
    if not isinstance(v, dict):
        return None, None, None
    return v.get("mean"), v.get("amplitude"), v.get("frequency_hz")


def level_rows(db, case, quick):
    rows = [r for r in db["runs"].values() if r["case"] == case and r["quick"] == quick]
    return sorted(rows, key=lambda r: r["dh"])


def grid_text(r):
    g = f"D/h {r['dh']}"
    if "pd_spacing_m" in r:
        g += f", PD Δx {1e3 * r['pd_spacing_m']:.3g} mm"
    if "elements" in r:
        g += f", beam {r['elements']} el."
    if "window_s" in r:
        g += f", Δt {r['window_s']:.3g} s"
    g += ", " + r.get("ibm", "N_s 2 (before the benchmark setting)")
    return g


def run_cells(r):
    cpu = f", CPU {r['cpu_s']:.0f} s" if r.get("cpu_s") else ""
    wall = f"{r['wall_s']:.0f} s{cpu} (load {r['load_before']:.1f}; {r.get('commit', '?')})"
    it = r.get("coupling_iterations_mean")
    return grid_text(r), f"{r['cells'] / 1e3:.1f}k", wall, (f"{it:.2f}" if it is not None else "—")


def table_mode(db, quick, lines):
    lines.append("| case | quantity | published | project | error | grid | cells | wall time | iterations/window | observed order |")
    lines.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for case in ["cfd1", "cfd2", "cfd3", "fsi1", "fsi1_beam", "fsi2", "fsi2_novt", "fsi2_rd0", "fsi2_beam", "fsi3", "fsi3_novt", "fsi3_rd0", "fsi3_beam"]:
        rows = level_rows(db, case, quick)
        base = CASES[case].get("base", case.replace("_beam", ""))
        label = CASES[case].get("label", base.upper() + (" (beam)" if "_beam" in case else " (PD, LPS)" if base.startswith("fsi") else ""))
        if not rows and "label" in CASES[case]:
            continue  # a variant is listed only once it has run
        if not rows:
            lines.append(f"| {label} | — | — | not run in this mode | | | | | | |")
            continue
        quantities = list(PUBLISHED[base])
        if base.startswith("fsi") and any(r.get("drag_filtered") for r in rows):
            quantities += [(q + "_filtered", m, a, f) for (q, m, a, f) in PUBLISHED[base] if q in ("drag", "lift")]
        for (q, m_ref, a_ref, f_ref) in quantities:
            unit = "mm" if q.startswith("u_") else "N/m"
            errs_m, errs_a, vals = [], [], []
            for r in rows:
                if not r["status"].startswith("ok"):
                    lines.append(f"| {label} | {q} | {pm(m_ref, a_ref, f_ref, unit)} | {r['status']} (t_end {r['end_s']} s) | | "
                                 + " | ".join(run_cells(r)) + " | |")
                    continue
                m, a, f = figure(r, q)
                em, ea = err(m, m_ref), err(a, a_ref) if a_ref else None
                ef = err(f, f_ref) if f_ref else None
                errs_m.append(em), errs_a.append(ea), vals.append(m)
                e = f"{em:+.1f} %" if em is not None else "—"
                if a_ref is not None:
                    e = f"mean {e}; amplitude " + (f"{ea:+.1f} %" if ea is not None else "—") + "; f " + (
                        f"{ef:+.1f} %" if ef is not None else ("none (no oscillation)" if f is None else "—"))
                if r["end_s"] < CASES[case]["end"][0]:
                    e += f" (run to {r['end_s']} s of the scene's {CASES[case]['end'][0]} s" + (
                        ": not the periodic state)" if a_ref is not None else ")")
                proj = pm(m, a if a_ref is not None or (f is not None) else None, f, unit)
                last = r is rows[-1]
                o = order(errs_m if a_ref is None else errs_a) if last else None
                o3 = order3(vals) if last else None
                ot = "—"
                if o is not None:
                    ot = f"{o:.2f} (error vs published, last two levels)"
                if o3 is not None:
                    ot += f"; {o3:.2f} (three levels, self-convergence)"
                lines.append(f"| {label} | {q.replace('_filtered', ', 3-window mean')} [{unit}] | {pm(m_ref, a_ref, f_ref, unit)} | {proj} | {e} | " + " | ".join(run_cells(r))
                             + f" | {ot if last else ''} |")


def table_st(db, quick, lines):
    rows = level_rows(db, "st2d2", quick)
    if not rows:
        lines.append("\n2D-2: not run in this mode.")
        return
    lines.append("\n| case | quantity | published range | project | error (to the range) | grid | cells | wall time | | observed order |")
    lines.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for q, (lo, hi) in ST2D2.items():
        errs = []
        for r in rows:
            v = r.get(q)
            e = None if v is None else (0.0 if lo <= v <= hi else 100.0 * (v - (hi if v > hi else lo)) / (hi if v > hi else lo))
            errs.append(e)
            last = r is rows[-1]
            o = None  # an error to the edge of a published range has no convergence order
            lines.append(f"| 2D-2 | {q} | {lo}–{hi} | {fmt(v, '')} | " + ("—" if e is None else ("inside" if e == 0 else f"{e:+.2f} %"))
                         + f" | {r['status'] if not r['status'].startswith('ok') else ''} " + " | ".join(run_cells(r)[:3])
                         + f" | | {'' if o is None else f'{o:.2f}'} |")


def table_2d1(db, lines):
    rows = sorted([r for r in db["runs"].values() if r["case"] == "st2d1"], key=lambda r: r["dh"])
    lines.append("\n| code | mesh | cells | C_D error | wall time | machine |")
    lines.append("| --- | --- | --- | --- | --- | --- |")
    for name, cells, e, w in OPENFOAM_2D1:
        lines.append(f"| OpenFOAM {name} | body-fitted | {cells / 1e3:.1f}k | {e:+.3f} % | {w:.2f} s | this machine kind (issue 15) |")
    lines.append("| fsi (issue 15's figure) | Cartesian IBM, D/h 40 | 144k | +0.096 % | 52 s | this machine kind, quiet |")
    for r in rows:
        cd = r.get("cd")
        e = err(cd, ST2D1_CD)
        lines.append(f"| fsi (this study) | Cartesian IBM, D/h {r['dh']} | {r['cells'] / 1e3:.1f}k | "
                     + ("—" if e is None else f"{e:+.3f} %") + f" | {r['wall_s']:.1f} s (CPU {r.get('cpu_s', 0):.1f} s) | "
                     + f"2-core VM, load {r['load_before']:.1f} → {r['load_after']:.1f}, {r['date']} |")


def csm_rows(lines, db):
    doc = DOCS / "benchmarks-csm.md"
    csm = sorted(TH.glob("csm*.toml"))
    runs = [r for r in db["runs"].values() if r["case"].startswith("csm")]
    if runs:
        lines.append("| case | quantity | published | project | error | PD spacing | wall time |")
        lines.append("| --- | --- | --- | --- | --- | --- | --- |")
        for r in sorted(runs, key=lambda r: r["case"]):
            for (q, m_ref, a_ref, f_ref) in CSM[r["case"]]:
                if not r["status"].startswith("ok"):
                    lines.append(f"| {r['case'].upper()} | {q} | {pm(m_ref, a_ref, f_ref, 'mm')} | {r['status']} | | | |")
                    continue
                m, a, f = figure(r, q)
                em, ea, ef = err(m, m_ref), err(a, a_ref) if a_ref else None, err(f, f_ref) if f_ref else None
                e = f"{em:+.2f} %" if em is not None else "—"
                if a_ref:
                    e = f"mean {e}; amplitude " + (f"{ea:+.2f} %" if ea is not None else "—") + "; f " + (f"{ef:+.2f} %" if ef is not None else "—")
                lines.append(f"| {r['case'].upper()} (PD, LPS) | {q} [mm] | {pm(m_ref, a_ref, f_ref, 'mm')} | {pm(m, a if a_ref else None, f if f_ref else None, 'mm')} | "
                             f"{e} | {1e3 * r['pd_spacing_m']:.3g} mm | {r['wall_s']:.0f} s (load {r['load_before']:.1f}) |")
    if doc.exists():
        lines.append("\nFrom `docs/benchmarks-csm.md` (the state-based solid's helper; copied as it stands):\n")
        rows = []  # its tables, each kept apart by a blank line (glued, the next header reads as rows)
        for ln in doc.read_text().splitlines():
            if ln.startswith("|"):
                rows.append(ln)
            elif rows and rows[-1] != "":
                rows.append("")
        while rows and rows[-1] == "":
            rows.pop()
        lines.extend(rows if rows else ["(no table in docs/benchmarks-csm.md)"])
    elif csm and not runs:
        lines.append("\nThe CSM scenes exist (" + ", ".join(p.name for p in csm) + ") but neither docs/benchmarks-csm.md "
                     "(written by `scripts/study_benchmarks_csm.py`, the LPS study) nor a run of them here: "
                     "`scripts/study_benchmarks.py --cases csm1 csm2 csm3` runs the shipped scenes and adds their rows.")
    else:
        lines.append("\nCSM1–3: not in this branch yet (issue 15 item 3 builds the state-based solid and the CSM "
                     "scenes, configs/turek_hron/csm*.toml, and docs/benchmarks-csm.md; this table folds them in "
                     "when they exist).")


def report():
    db = load_db()
    lines = ["# The field's benchmarks: Turek–Hron CFD/FSI 1–3, Schäfer–Turek 2D-1/2D-2",
             "",
             "Written by `scripts/study_benchmarks.py` from `docs/benchmarks.json` (do not edit by hand; the",
             "prose sections below the tables are kept in `docs/benchmarks-notes.md`). Every figure comes",
             "from a run listed here with its resolution, wall time and the machine's load at its start",
             "(1-minute load average; this 2-core VM is shared by eight sessions, so the wall times are",
             "upper bounds of what a quiet machine gives).",
             "",
             "Definitions: drag and lift are the total force on the composite body (the fixed IBM cylinder",
             "plus the flag: a fixed IBM rectangle in CFD, the coupled structure in FSI) in N/m; u_x, u_y",
             "the displacement of point A in mm; mean ± amplitude = (max + min)/2 ± (max − min)/2 over the",
             "statistics window at the end of the run, frequency from the up-crossings (no frequency below a",
             "ripple of 0.5 % of the magnitude). Errors are (project − published)/|published|. The observed",
             "order is log2 of the ratio of the errors against the published value at the two finest levels",
             "(h halves between levels), and from three levels the self-convergence order when three exist.",
             "The PD flag is the linear peridynamic solid (model = \"lps\", ν_s = 0.4, plane strain).",
             ""]
    for quick, title in ((False, "Full mode"), (True, "Quick mode (`--quick`: coarse and short)")):
        if not any(r["quick"] == quick and not r["case"].startswith(("csm", "st2d1")) for r in db["runs"].values()):
            lines.append(f"## {title}\n\nNot run yet.\n")
            continue
        lines.append(f"## {title}\n")
        table_mode(db, quick, lines)
        table_st(db, quick, lines)
        lines.append("")
    lines.append("## Schäfer–Turek 2D-1: time to error beside OpenFOAM\n")
    table_2d1(db, lines)
    lines.append("\n## CSM1–3\n")
    csm_rows(lines, db)
    notes = DOCS / "benchmarks-notes.md"
    if notes.exists():
        lines.append("")
        lines.append(notes.read_text())
    (DOCS / "benchmarks.md").write_text("\n".join(lines) + "\n")
    print("wrote docs/benchmarks.md")


def main():
    global FORCE, BIN
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="coarse and short: D/h 10 and 20, end times cut")
    ap.add_argument("--cases", nargs="*", default=None, help="subset of: " + " ".join(CASES))
    ap.add_argument("--levels", nargs="*", type=int, default=None, help="D/h levels (default 10 20 quick, 20 40 full)")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per run (default 1800 quick, 6 h full)")
    ap.add_argument("--report", action="store_true", help="only rewrite docs/benchmarks.md")
    ap.add_argument("--force", action="store_true", help="rerun finished runs")
    ap.add_argument("--bin-dir", default=None, help="the programs (default build/bin; a copy keeps long studies safe from rebuilds)")
    a = ap.parse_args()
    if a.bin_dir:
        BIN = Path(a.bin_dir).resolve()
    FORCE = a.force
    if not a.report:
        if not (BIN / "fsi-launch").exists():
            sys.exit("build first: ./fsi build (build/bin/fsi-launch is missing)")
        levels = a.levels or ([10, 20] if a.quick else [20, 40])
        timeout = a.timeout or (1800.0 if a.quick else 6 * 3600.0)
        for case in a.cases or list(CASES):
            if case not in CASES:
                sys.exit(f"unknown case '{case}'; accepted: {' '.join(CASES)}")
            c = CASES[case]
            if c.get("structure_only"):
                if not c["scene"].exists() or (a.quick and c.get("full_only")):
                    continue
                run_case(case, 0, False, timeout)
                continue
            for dh in (levels if case != "st2d1" else [20, 40]):
                run_case(case, dh, a.quick and case != "st2d1", timeout)
    report()


if __name__ == "__main__":
    main()
