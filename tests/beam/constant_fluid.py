#!/usr/bin/python3
"""A fluid stand-in for coupled structure tests: SI units, markers on the structure's surface
(the peer mesh of the Welcome, sent back in phase (c)), and marker forces chosen so that the
structure receives the uniform body-force density [stub] body_force_N_m3 (with the reaction sign
and b_i = F_l dV_l / dV_i of the coupler, seed §4). It checks nothing itself; the structure's
summary is compared with its analytic equilibrium by test_python_participant.py."""
import numpy as np

from stub_args import parse
from fsi_participant import ROLE_FLUID, Participant  # noqa: E402

a, stub = parse("stub")
p = Participant(a.name or "fluid", a.endpoint)
p.set_role(ROLE_FLUID)
p.set_units_si()
p.set_time_step(stub["dt_s"])
p.initialize()  # no mesh in the Hello: take the structure's surface as the markers
p.set_mesh(p.peer_points, p.peer_volumes)
b = np.array(stub["body_force_N_m3"], dtype=float)
forces = -b[None, :] * p.peer_volumes[:, None] / p.depth_m  # on the fluid: the reaction of b dV (N/m per depth)
while p.coupling_ongoing():
    p.read("displacements")
    p.write("marker_forces", forces)
    p.advance(min(stub["dt_s"], p.max_time_step()))
p.finalize()
