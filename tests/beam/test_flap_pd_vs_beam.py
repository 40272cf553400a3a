#!/usr/bin/python3
"""Issue 7 acceptance: the document's flap at small deflection, as bond-based peridynamics
(configs/beam_flap_pd_reference.toml, plane strain, nu = 1/4) and as the co-rotational beam
(configs/beam_flap_static.toml, E' = E/(1 - nu^2)), under the same uniform load. The steady tip
deflections must agree within 5 %; the wall and CPU time ratio is printed.
Usage: test_flap_pd_vs_beam.py BIN_DIR SOURCE_DIR   (ctest label `slow`: the PD solve takes ~35 s)
"""
import atexit
import json
import os
import shutil
import subprocess
import sys
import tempfile

BIN, SRC = sys.argv[1], sys.argv[2]


def run(exe, scene):
    out = tempfile.mkdtemp(prefix="fsi-flap-")
    atexit.register(shutil.rmtree, out, True)  # removed when the test process ends, pass or fail
    subprocess.run([os.path.join(BIN, exe), "--scene", os.path.join(SRC, "configs", scene), "--out", out],
                   check=True, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "structure.summary.json")) as f:
        return json.load(f)


pd = run("fsi-structure", "beam_flap_pd_reference.toml")
beam = run("fsi-beam", "beam_flap_static.toml")
w_pd = pd["watch"]["tip"]["uy_m"]             # the PD watch at the tip centre x = L (least-squares fit)
w_beam = beam["headline"]["tip_deflection_m"]  # centreline at x = L
diff = abs(w_beam - w_pd) / abs(w_pd)
print(f"tip deflection: PD {w_pd:.6e} m (at x = {pd['watch']['tip']['x_m']:.6g} m, {pd['watch']['tip']['method']}), beam {w_beam:.6e} m, "
      f"relative difference {diff:.2%}")
print(f"wall time: PD {pd['wall_time_s']:.3g} s, beam {beam['wall_time_s']:.3g} s, ratio {pd['wall_time_s'] / beam['wall_time_s']:.0f}; "
      f"CPU time: PD {pd['cpu_time_s']:.3g} s, beam {beam['cpu_time_s']:.3g} s, ratio {pd['cpu_time_s'] / beam['cpu_time_s']:.0f}")
sys.exit(0 if diff < 0.05 else 1)
