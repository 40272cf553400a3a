#!/usr/bin/env /usr/bin/python3
"""Is a Turek–Hron FSI run periodic? Mean ± amplitude and frequency of u_x(A), u_y(A), drag and lift
(Turek & Hron 2006 §4: (max + min)/2 ± (max − min)/2, frequency from the up-crossings of the mean
level) over consecutive blocks of the run's end, so that a still-growing oscillation shows.

  scripts/periodic_blocks.py OUT_DIR [--from T] [--block S]

OUT_DIR: a coupled run's output (structure_watch.csv with A_ux_m, A_uy_m; fluid_bodies.csv with the
composite drag and lift in N/m; of a coupled run only each window's last row, the accepted
iterate, is used). --from: the start of the last window (default: the last 3 blocks);
--block: block length in s (default 1.0). Prints one line per quantity and block and the whole
window [T, end].
"""
import argparse
from pathlib import Path


def read_csv(path):
    lines = Path(path).read_text().splitlines()
    names = lines[0].split(",")
    cols = {n: [] for n in names}
    for ln in lines[1:]:
        v = ln.split(",")
        if len(v) == len(names):
            for n, x in zip(names, v):
                cols[n].append(float(x))
    return cols


def read_fluid_bodies(out_dir):
    """The composite body's drag and lift (N/m) against t (s) from fluid_bodies.csv: the one place
    that knows that file's columns and units."""
    c = read_csv(Path(out_dir) / "fluid_bodies.csv")
    # SI columns (t_s, drag_N_m, lift_N_m); runs written before the SI CSVs have t, drag, lift
    # (already N/m in the scenes with [fluid.reference]).
    t_key, d_key, l_key = ("t_s", "drag_N_m", "lift_N_m") if "t_s" in c else ("t", "drag", "lift")
    # A coupled fluid writes a row per coupling iteration (the same t); the window's accepted
    # iterate is its last row.
    t = c[t_key]
    keep = [k for k in range(len(t)) if k + 1 == len(t) or t[k + 1] != t[k]]
    return [t[k] for k in keep], {"drag": [c[d_key][k] for k in keep], "lift": [c[l_key][k] for k in keep]}


def read_watch(out_dir):
    """Point A's displacement (m) against t (s) from structure_watch.csv."""
    c = read_csv(Path(out_dir) / "structure_watch.csv")
    return c["t_s"], {"u_x": c["A_ux_m"], "u_y": c["A_uy_m"]}


def stats(t, y, t0, t1):
    """mean ± amplitude and the frequency of y over t0 <= t < t1 (up-crossings of the mean level
    with a 5 % hysteresis band, as protocol/io/periodic.hpp)."""
    idx = [k for k in range(len(t)) if t0 <= t[k] < t1]
    if len(idx) < 4:
        return None
    ys = [y[k] for k in idx]
    hi, lo = max(ys), min(ys)
    mean, amp = 0.5 * (hi + lo), 0.5 * (hi - lo)
    ups, armed = [], False
    for a, b in zip(idx, idx[1:]):
        if y[a] < mean - 0.05 * amp:
            armed = True
        if armed and y[a] < mean <= y[b]:
            ups.append(t[a] + (mean - y[a]) / (y[b] - y[a]) * (t[b] - t[a]))
            armed = False
    f = (len(ups) - 1) / (ups[-1] - ups[0]) if len(ups) >= 3 else None
    return mean, amp, f, len(ups) - 1


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--from", dest="t_from", type=float, default=None)
    ap.add_argument("--block", type=float, default=1.0)
    a = ap.parse_args()
    tw, w = read_watch(a.out_dir)
    tf, f = read_fluid_bodies(a.out_dir)
    series = [("u_x", tw, w["u_x"], 1e3, "mm"), ("u_y", tw, w["u_y"], 1e3, "mm"),
              ("drag", tf, f["drag"], 1.0, "N/m"), ("lift", tf, f["lift"], 1.0, "N/m")]
    t_end = min(tw[-1], tf[-1])
    t_from = a.t_from if a.t_from is not None else t_end - 3 * a.block
    for name, t, y, scale, unit in series:
        edges, t0 = [], t_from
        while t0 + 0.5 * a.block < t_end:
            edges.append((t0, min(t0 + a.block, t_end + 1e-12)))
            t0 += a.block
        for t0, t1 in edges + [(t_from, t_end + 1e-12)]:
            s = stats(t, y, t0, t1)
            if s is None:
                continue
            m, amp, fr, n = s
            tag = "whole" if (t0, t1) == (t_from, t_end + 1e-12) else "block"
            print(f"{name:5s} {tag:5s} [{t0:6.3f}, {min(t1, t_end):6.3f}] s: {m * scale:10.5g} ± {amp * scale:10.5g} {unit}"
                  + (f" at {fr:7.4g} Hz ({n} periods)" if fr else " (no frequency)"))


if __name__ == "__main__":
    main()
