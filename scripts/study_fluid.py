#!/usr/bin/python3
"""Speed against error for the fluid solver: Taylor–Green (periodic box) and Poiseuille (the
document's channel, both wall ghost rules) and the lid-driven cavity against Ghia et al. (1982)
across resolutions. Runs build/bin/fsi-fluid on generated scenes, reads each part summary and writes
docs/fluid-study.md (table) and docs/fluid-study.png (wall time against error).

usage: /usr/bin/python3 scripts/study_fluid.py [--quick] [--bin build/bin/fsi-fluid]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TG = """
[fluid]
re = 100.0
domain = {{ lx = 6.283185307179586, ly = 6.283185307179586, nx = {n}, ny = {n} }}
bc.west = {{ kind = "periodic" }}
bc.east = {{ kind = "periodic" }}
bc.south = {{ kind = "periodic" }}
bc.north = {{ kind = "periodic" }}
time = {{ cfl = 0.5, end_time = 2.0 }}
initial = {{ kind = "taylor_green" }}
check = {{ kind = "taylor_green" }}
output = {{ vtk = false }}
"""

POIS = """
[fluid]
re = 100.0
domain = {{ lx = 20.0, ly = 1.0, nx = {nx}, ny = {ny} }}
bc.west = {{ kind = "inflow", profile = "parabolic", u_max = 1.5 }}
bc.east = {{ kind = "outflow" }}
bc.south = {{ kind = "wall" }}
bc.north = {{ kind = "wall" }}
time = {{ cfl = 0.9, end_time = 40.0 }}
check = {{ kind = "poiseuille", x = 15.1 }}
numerics = {{ wall_ghost = "{ghost}" }}
output = {{ vtk = false }}
"""

CAVITY = """
[fluid]
re = 100.0
domain = {{ lx = 1.0, ly = 1.0, nx = {n}, ny = {n} }}
bc.west = {{ kind = "wall" }}
bc.east = {{ kind = "wall" }}
bc.south = {{ kind = "wall" }}
bc.north = {{ kind = "wall", speed = 1.0 }}
time = {{ cfl = 0.8, end_time = 25.0 }}
check = {{ kind = "cavity_ghia" }}
output = {{ vtk = false }}
"""


def run(binary, text, tag, work):
    scene = os.path.join(work, tag + ".toml")
    out = os.path.join(work, tag)
    with open(scene, "w") as f:
        f.write(text)
    t0 = time.time()
    # One OpenMP thread: the study measures single-thread cost (the shared 2-core machine makes
    # OpenMP barriers unpredictable); set FSI_STUDY_THREADS to change it.
    env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("FSI_STUDY_THREADS", "1"))
    p = subprocess.run([binary, "--scene", scene, "--out", out], stderr=subprocess.DEVNULL, env=env)
    wall = time.time() - t0
    if p.returncode != 0:
        sys.exit(f"{tag}: fsi-fluid exited with {p.returncode}")
    with open(os.path.join(out, "fluid.summary.json")) as f:
        s = json.load(f)
    s["_wall"] = wall
    return s


def bench_table(path):
    """Google Benchmark JSON of bench_fluid → markdown (wall and CPU time per cell per call)."""
    with open(path) as f:
        b = json.load(f)
    ctx = b.get("context", {})
    out = ["## bench_fluid", "",
           f"`build/bin/bench_fluid --benchmark_out={os.path.basename(path)} --benchmark_out_format=json`, "
           f"{ctx.get('num_cpus', '?')} CPUs, load average {ctx.get('load_avg', '?')} at the start (shared machine:"
           " wall time includes waiting for a core; CPU time is the process's own). Lid-driven box, walls on all"
           " sides (REDFT10/01 in x + Thomas in y).", "",
           "| benchmark | n² | threads | wall ms | CPU ms | wall ns/cell | CPU ns/cell |",
           "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    cpu = {}
    for r in b["benchmarks"]:
        name = r["name"].split("/")[0].replace("BM_", "")
        parts = dict(p.split(":") for p in r["name"].split("/")[1:] if ":" in p)
        n, t = int(parts["n"]), int(parts["threads"])
        scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[r.get("time_unit", "ns")]
        wall, c = r["real_time"] * scale, r["cpu_time"] * scale
        cpu[(name, n, t)] = c
        out.append(f"| {name} | {n} | {t} | {wall:.3f} | {c:.3f} | {wall * 1e6 / n / n:.1f} | {c * 1e6 / n / n:.1f} |")
    out += ["", "Poisson solve / its bare transforms (CPU time):"]
    for (name, n, t), c in sorted(cpu.items()):
        if name == "PoissonSolve" and ("PoissonBareTransforms", n, t) in cpu:
            out.append(f"- {n}², {t} thread(s): {c / cpu[('PoissonBareTransforms', n, t)]:.2f}×")
    return out + [""]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller grids (a minute)")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin", "fsi-fluid"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--bench", help="bench_fluid --benchmark_out=FILE.json result to tabulate as well")
    a = ap.parse_args()
    tg_sizes = [16, 32, 64, 128] if a.quick else [16, 32, 64, 128, 256, 512]
    pois_sizes = [10, 20, 40] if a.quick else [10, 20, 40, 80]
    cav_sizes = [16, 32, 64] if a.quick else [16, 32, 64, 128]
    rows = []
    with tempfile.TemporaryDirectory(prefix="fsi_fluid_study_") as work:
        for n in tg_sizes:
            s = run(a.bin, TG.format(n=n), f"tg{n}", work)
            rows.append(("Taylor-Green", "", n * n, s, s["headline"]["velocity_error"]))
            print(f"taylor-green {n}^2: error {rows[-1][4]:.3e}, {s['wall_time_s']:.2f} s", flush=True)
        for ghost in ("quadratic", "linear"):
            for ny in pois_sizes:
                nx = int(2.5 * ny)
                s = run(a.bin, POIS.format(nx=nx, ny=ny, ghost=ghost), f"pois_{ghost}{ny}", work)
                rows.append(("Poiseuille", ghost, nx * ny, s, s["headline"]["profile_error"]))
                print(f"poiseuille ({ghost}) {nx}x{ny}: error {rows[-1][4]:.3e}, "
                      f"dp/dx {s['headline']['dpdx']:.12f}, {s['wall_time_s']:.2f} s", flush=True)
        for n in cav_sizes:
            s = run(a.bin, CAVITY.format(n=n), f"cav{n}", work)
            e = max(s["headline"]["ghia_u_max_error"], s["headline"]["ghia_v_max_error"])
            rows.append(("cavity vs Ghia", "", n * n, s, e))
            print(f"cavity {n}^2: max centreline difference {e:.3e}, {s['wall_time_s']:.2f} s", flush=True)

    os.makedirs(a.out, exist_ok=True)
    lines = ["# Fluid solver: speed against error", "",
             "Generated by `scripts/study_fluid.py`" + (" --quick" if a.quick else "") +
             " on the 2-core shared development machine, one OpenMP thread (other builds running: wall times are noisy;"
             " CPU time is given too). Errors: Taylor–Green max |u − u_exact| / amplitude at t = 2 (Re = 100,"
             " cfl 0.5); Poiseuille max relative profile error at x = 15.1 (Re = 100, t = 40, cfl 0.9) with the"
             " quadratic (default) and the linear (the document's) no-slip ghost; cavity: max |u − Ghia| over both"
             " centrelines (Re = 100, t = 25).", "",
             "| case | variant | cells | steps | wall time (s) | CPU time (s) | ns/cell/step | error | order |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    prev = {}
    for case, var, cells, s, e in rows:
        key = (case, var)
        order = ""
        if key in prev and e > 1e-13 and prev[key][1] > 1e-13:
            order = f"{math.log(prev[key][1] / e) / math.log(math.sqrt(cells / prev[key][0])):.2f}"
        prev[key] = (cells, e)
        lines.append(f"| {case} | {var} | {cells} | {s['steps']} | {s['wall_time_s']:.2f} | {s['cpu_time_s']:.2f} | "
                     f"{s['ns_per_cell_step']:.0f} | {e:.3e} | {order} |")
    lines += ["", "![wall time against error](fluid-study.png)", ""]
    if a.bench:
        lines += bench_table(a.bench)
    with open(os.path.join(a.out, "fluid-study.md"), "w") as f:
        f.write("\n".join(lines) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    for key, marker in ((("Taylor-Green", ""), "o-"), (("Poiseuille", "quadratic"), "s-"),
                        (("Poiseuille", "linear"), "s--"), (("cavity vs Ghia", ""), "^-")):
        pts = [(r[3]["wall_time_s"], max(r[4], 1e-17)) for r in rows if (r[0], r[1]) == key]
        if pts:
            ax.loglog(*zip(*pts), marker, label=" ".join(k for k in key if k))
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("error")
    ax.set_title("fsi-fluid: wall time against error (2-core shared machine)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "fluid-study.png"), dpi=120)
    print("wrote", os.path.join(a.out, "fluid-study.md"), "and fluid-study.png")


if __name__ == "__main__":
    main()
