#!/usr/bin/python3
"""Plots of the fracture validation study (scripts/study_fracture.sh): docs/fracture-griffith.png
(failure stress / LEFM vs δ/a, m = 3 and 4) and docs/fracture-sneddon.png (opening profile and the
mid-crack ratio vs δ/a), plus the markdown tables printed to stdout for docs/fracture.md."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
docs = os.path.join(root, "docs")


def rows(name):
    with open(os.path.join(docs, name)) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


g = rows("fracture-griffith.csv")
fig, ax = plt.subplots(figsize=(6, 4))
for m, mark in ((3, "s"), (4, "o")):
    sel = [r for r in g if r["m"] == m]
    if not sel:
        continue
    ax.plot([r["delta_m"] / r["a_m"] for r in sel], [r["failure_over_tada"] for r in sel], mark + "-", label=f"PD, m = {m}")
ax.axhline(1.0, color="k", lw=1, label="Griffith/LEFM (Tada width factor)")
ax.axhspan(0.9, 1.1, color="0.9", label="±10 %")
ax.set_xlabel("δ / a")
ax.set_ylabel("σ_f / σ_LEFM")
ax.set_title("Centre crack, a/b = 1/3, h/b = 2, plane stress (E′ = E)")
ax.set_xlim(left=0)
ax.legend()
fig.tight_layout()
fig.savefig(os.path.join(docs, "fracture-griffith.png"), dpi=120)

s = rows("fracture-sneddon.csv")
p = rows("fracture-sneddon-profile.csv")
fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
a = max(abs(r["x_m"]) for r in p) + 0.5 * (p[1]["x_m"] - p[0]["x_m"])
a1.plot([r["x_m"] / a for r in p], [r["opening_m"] * 1e6 for r in p], "o", ms=3, label="PD (m = 3, finest)")
a1.plot([r["x_m"] / a for r in p], [r["sneddon_m"] * 1e6 for r in p], "k-", label="Sneddon 4p/E′ √(a²−x²)")
a1.set_xlabel("x / a")
a1.set_ylabel("total opening w (µm)")
a1.legend()
for m, mark in ((3, "s"), (4, "o")):
    sel = [r for r in s if r["m"] == m]
    a2.plot([3 * 0 + m * r["dx_m"] / r["a_m"] for r in sel], [r["ratio_sneddon"] for r in sel], mark + "-", label=f"w(0)/Sneddon, m = {m}")
    a2.plot([m * r["dx_m"] / r["a_m"] for r in sel], [r["ratio_tada"] for r in sel], mark + "--", label=f"w(0)/(Sneddon·V1), m = {m}")
a2.axhline(1.0, color="k", lw=1)
a2.axhspan(0.95, 1.05, color="0.9")
a2.set_xlabel("δ / a")
a2.set_ylabel("mid-crack opening ratio")
a2.set_xlim(left=0)
a2.legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(docs, "fracture-sneddon.png"), dpi=120)

print("| m | n_a | δ/a | nodes | σ_f (MPa) | σ_LEFM Tada (MPa) | σ_f/σ_LEFM | first break / LEFM | wall (s) |")
print("|---|---|---|---|---|---|---|---|---|")
for r in g:
    print(f"| {int(r['m'])} | {int(r['n_a'])} | {r['delta_m']/r['a_m']:.3f} | {int(r['nodes'])} | {r['failure_Pa']/1e6:.4f} | "
          f"{r['lefm_tada_Pa']/1e6:.4f} | {r['failure_over_tada']:.4f} | {r['first_break_Pa']/r['lefm_tada_Pa']:.4f} | {r['wall_s']:.1f} |")
print()
print("| m | n_a | δ/a | nodes | w(0) (µm) | 4pa/E′ (µm) | ratio | ratio to Tada V1 | iterations |")
print("|---|---|---|---|---|---|---|---|---|")
for r in s:
    print(f"| {int(r['m'])} | {int(r['n_a'])} | {r['m']*r['dx_m']/r['a_m']:.3f} | {int(r['nodes'])} | {r['opening_mid_m']*1e6:.5f} | "
          f"{r['sneddon_mid_m']*1e6:.5f} | {r['ratio_sneddon']:.4f} | {r['ratio_tada']:.4f} | {int(r['iterations'])} |")

# The flap-impact scene's detached fragment (fracture_study run --scene configs/pd_crack_flap_impact.toml).
flap = os.path.join(docs, "fracture-flap-impact-fragments.csv")
if os.path.exists(flap):
    f = [r for r in rows("fracture-flap-impact-fragments.csv") if r["detached"] == 1 and r["nodes"] >= 100]
    fig, (b1, b2, b3) = plt.subplots(1, 3, figsize=(12, 3.5))
    for fid in sorted({r["fragment_id"] for r in f}):
        sel = [r for r in f if r["fragment_id"] == fid]
        t = [r["t_s"] * 1e3 for r in sel]
        lab = f"piece {int(fid)}"
        b1.plot(t, [r["y_m"] * 1e3 for r in sel], ".-", ms=3, label=lab)
        b2.plot(t, [r["vy_m_s"] for r in sel], ".-", ms=3, label=lab + " v_y")
        b3.plot(t, [r["rotation_rad"] for r in sel], ".-", ms=3, label=lab)
    b1.set_ylabel("centroid y (mm)")
    b2.set_ylabel("v_y (m/s)")
    b3.set_ylabel("rotation (rad)")
    b1.legend(fontsize=7)
    for b in (b1, b2, b3):
        b.set_xlabel("t (ms)")
    fig.suptitle("pd_crack_flap_impact: the piece that broke off (floor at y = −0.25 mm)")
    fig.tight_layout()
    fig.savefig(os.path.join(docs, "fracture-flap-impact.png"), dpi=120)
