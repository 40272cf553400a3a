#!/usr/bin/python3
"""A structure stand-in that re-meshes mid-run through the Python participant API (as a breaking
body does): a line of [remesh] points_before nodes, replaced at the start of window
[remesh] at_window by points_after nodes spread over the same length. Each window it reads the
body-force density, checks it has one value per current node and is finite, and writes zero
motion. It records the input length of every window in OUT/remesh_structure.json, which
test_python_participant.py compares with the expected sequence."""
import json
import os

import numpy as np

from stub_args import parse
from fsi_participant import ROLE_STRUCTURE, Participant  # noqa: E402

a, cfg = parse("remesh")


def line(n):
    y = np.linspace(0.0, cfg["length_m"], n)
    return np.column_stack([np.zeros(n), y]), np.full(n, cfg["node_volume_m3"])


p = Participant(a.name or "structure", a.endpoint)
p.set_role(ROLE_STRUCTURE)
p.set_units_si()
p.set_time_step(cfg["dt_s"])
p.set_depth_m(cfg["depth_m"])
pts, vol = line(cfg["points_before"])
p.set_mesh(pts, vol)
p.initialize()
lengths, window = [], 0
while p.coupling_ongoing():
    if window == cfg["at_window"]:
        pts, vol = line(cfg["points_after"])
        p.set_mesh(pts, vol)  # waits for this window's input on the new mesh
    b = p.read("body_force_density")
    if len(b) != len(pts) or not np.all(np.isfinite(b)):
        raise SystemExit(f"window {window}: {len(b)} body-force values for {len(pts)} nodes")
    lengths.append(len(b))
    zero = np.zeros((len(pts), 2))
    p.write("displacements", zero)
    p.write("velocities", zero)
    for _ in range(p.substeps):  # the window in the coupler's substeps
        p.advance(p.window_length / p.substeps)
    window += 1
p.finalize()
with open(os.path.join(a.out, "remesh_structure.json"), "w") as f:
    json.dump({"input_lengths": lengths, "mesh_updates": p.mesh_updates}, f)
