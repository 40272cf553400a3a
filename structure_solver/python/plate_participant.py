#!/usr/bin/python3
"""plate_participant.py --scene FILE.toml --out DIR [--endpoint E] [--name NAME] [--check] [--restart WINDOW]

A structure participant in Python (`[structure] solver = "python-plate"`): a rigid plate hinged at its
root on a torsional spring k (N m/rad) with a torsional damper c (N m s/rad),

    I_h phi'' + c phi' + k phi = M(phi),   I_h = m (L^2 + t^2)/12 + m |x_c - x_h|^2  (about the hinge x_h),
    M(phi) = sum_k (x_k(phi) - x_h) x F_k = cos(phi) A - sin(phi) B,  F_k = b_k dV_k,

integrated with the average-acceleration Newmark rule and a scalar Newton iteration per step. The
hinge is the leeward root corner (from the first load; `pivot = "centre"` in [structure.plate]).
The surface is the beam's outline (faces at +-t/2 and the tip face), with tributary volumes.
Reads the beam's [structure] keys or the peridynamics participant's (docs/beam.md).
With a `[dummies]` table instead of `[structure]`, it is the analytic structure dummy of
tests/dummies/dummy.cpp (the same values and checks), so it runs the same loopback test.
Docs: docs/writing-a-participant.md. Output: DIR/NAME.summary.json and DIR/NAME_tip.csv.
Checkpoints (coupled, [coupling] checkpoint_every = K): DIR/checkpoints/NAME.wW.ckpt every K windows
and at the coupler's checkpoint stop, in the C++ format (protocol/python/fsi_checkpoint.py); --restart W resumes
(docs/reliability.md "Checkpoint/restart").
"""
import argparse
import difflib
import json
import math
import os
import re
import sys
import time
import tomllib

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                "protocol", "python"))

EXIT_OK, EXIT_RUNTIME, EXIT_BAD_SCENE, EXIT_NUMERICAL, EXIT_COUPLING = 0, 1, 2, 3, 4


class SceneError(ValueError):
    pass


class Table:
    """A scene table with the rules of protocol/scene/scene.hpp: key paths in errors, ranges, finish()."""

    def __init__(self, data, path, file):
        self.data, self.path, self.file, self.read = data, path, file, set()

    def key(self, k):
        return f"{self.path}.{k}" if self.path else k

    def fail(self, k, msg):
        raise SceneError(f"{self.file}{scene_line(self.file, self.path, k)}: key '{self.key(k)}': {msg}")

    def has(self, k):
        return k in self.data

    def _get(self, k, default, required):
        self.read.add(k)
        if k not in self.data:
            if required:
                # a misspelling of the required key is named as unknown first (as scene.cpp does)
                for have in self.data:
                    if have not in self.read and difflib.get_close_matches(k, [have], 1, 0.8):
                        self.fail(have, f"unknown key; did you mean '{k}'? ('{self.key(k)}' is required)")
                self.fail(k, "missing (required)")
            return default
        return self.data[k]

    def number(self, k, default=None, lo=-math.inf, hi=math.inf, lo_open=False, required=False):
        v = self._get(k, default, required or default is None)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(k, f"expected a number, found {v!r}")
        if v < lo or v > hi or (lo_open and v == lo):
            self.fail(k, f"value {v} is out of range; accepted: {'>' if lo_open else '>='} {lo} and <= {hi}")
        return float(v)

    def integer(self, k, default, lo=-math.inf):
        v = self._get(k, default, default is None)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            self.fail(k, f"expected an integer >= {lo}, found {v!r}")
        return v

    def string(self, k, default=None, choices=()):
        v = self._get(k, default, default is None)
        if not isinstance(v, str) or (choices and v not in choices):
            self.fail(k, f"found {v!r}; accepted: {', '.join(repr(c) for c in choices) or 'a string'}")
        return v

    def boolean(self, k, default):
        v = self._get(k, default, default is None)
        if not isinstance(v, bool):
            self.fail(k, f"expected true or false, found {v!r}")
        return v

    def vec2(self, k, default):
        v = self._get(k, default, default is None)
        if not (isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v)):
            self.fail(k, f"expected an array of 2 numbers, found {v!r}")
        return np.array(v, dtype=float)

    def sub(self, k, required=True):
        self.read.add(k)
        if k not in self.data:
            if required:
                self.fail(k, "missing table (required)")
            return None
        if not isinstance(self.data[k], dict):
            self.fail(k, "expected a table")
        return Table(self.data[k], self.key(k), self.file)

    def finish(self, ignore=()):
        for k in self.data:
            if k not in self.read and k not in ignore:
                close = difflib.get_close_matches(k, sorted(self.read), 1, 0.75)
                hint = f"did you mean '{close[0]}'?" if close else "typo?"
                self.fail(k, f"unknown key ({hint}); it is not read by python-plate")


def scene_line(file, table_path, key):
    """":LINE" of `key` in the scene's table `table_path` ("structure.coupling"; "" for the root),
    or of the table's header when the key is absent; "" when neither is found (tomllib keeps no
    source positions, so the file is scanned: `[table]` headers, then `key =` lines)."""
    try:
        with open(file, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError:
        return ""
    want = re.sub(r"\[\d+\]", "", table_path)
    current, header_line = "", 0 if want else None
    for n, line in enumerate(lines, 1):
        m = re.match(r"\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*(#.*)?$", line)
        if m:
            current = m.group(1).replace(" ", "").replace('"', "")
            if current == want and header_line is None:
                header_line = n
            continue
        if current == want and re.match(r"\s*%s\s*=" % re.escape(key), line):
            return f":{n}"
    return f":{header_line}" if header_line else ""


# ---------------------------------------------------------------------------------------------
# The plate model (SI)
# ---------------------------------------------------------------------------------------------
def rotate(phi, a):
    c, s = math.cos(phi), math.sin(phi)
    return np.stack([c * a[..., 0] - s * a[..., 1], s * a[..., 0] + c * a[..., 1]], axis=-1)


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def outline(root, direction, L, t, depth, elements):
    """The beam's interface outline (structure_solver/beam/src/beam.cpp): face +n0 root -> tip,
    m = ceil(t/h) - 1 points across the tip face, face -n0 tip -> root (h = L/elements), with
    tributary volumes that sum to L t depth (the tip node's share split over its 2 + m points)."""
    n0 = np.array([-direction[1], direction[0]])
    h = L / elements
    s = np.linspace(0.0, L, elements + 1)
    cap = max(0, int(math.ceil(t / h - 1e-9)) - 1)
    tip_v = 0.5 * h * t * depth / (2 + cap)
    face_v = np.full(elements + 1, h * 0.5 * t * depth)
    face_v[0] *= 0.5
    face_v[-1] = tip_v
    plus = root + s[:, None] * direction + 0.5 * t * n0
    caps = root + L * direction + (0.5 * t - t * np.arange(1, cap + 1) / (cap + 1))[:, None] * n0
    minus = root + s[::-1, None] * direction - 0.5 * t * n0
    X = np.vstack([plus, caps.reshape(-1, 2), minus])
    V = np.concatenate([face_v, np.full(cap, tip_v), face_v[::-1]])
    return X, V


def read_beam_vocabulary(t):
    """[structure] in the beam's keys (docs/beam.md): geometry, elements, material, damping, plus the
    optional [structure.plate] overrides (spring, hinge damper, density)."""
    g = t.sub("geometry")
    root = g.vec2("root_m", [0.0, 0.0])
    d = g.vec2("direction", [0.0, 1.0])
    if np.linalg.norm(d) == 0:
        g.fail("direction", "must be a non-zero vector")
    L = g.number("length_m", lo=0, lo_open=True)
    th = g.number("thickness_m", lo=0, lo_open=True)
    depth = g.number("depth_m", 1.0, lo=0, lo_open=True)
    g.finish()
    elements = t.integer("elements", 20, lo=1)
    m, pl = t.sub("material", required=False), t.sub("plate", required=False)
    if m is None and pl is None:
        t.fail("plate", "missing: give [structure.material] (E, nu, rho) or [structure.plate] (spring, density)")
    rho = E_bend = k_beam = None
    if m:
        E = m.number("youngs_modulus_Pa", lo=0, lo_open=True)
        nu = m.number("poisson_ratio", 0.25, lo=-1, hi=0.5)
        rho = m.number("density_kg_m3", lo=0, lo_open=True)
        strain = m.boolean("plane_strain", True)
        m.boolean("timoshenko", False)  # a rigid plate has no shear flexibility to model
        m.finish()
        E_bend = E / (1 - nu * nu) if strain else E
        k_beam = 3 * E_bend * depth * th ** 3 / 12 / L  # the cantilever's tip-load stiffness
    k, c, pivot = k_beam, 0.0, "leeward_corner"
    if pl:
        rho = pl.number("density_kg_m3", rho, lo=0, lo_open=True)
        k = pl.number("spring_N_m_rad", k_beam, lo=0, lo_open=True)
        c = pl.number("damping_N_m_s_rad", 0.0, lo=0)
        pivot = pl.string("pivot", "leeward_corner", ("leeward_corner", "centre"))
        pl.finish()
    dm = t.sub("damping", required=False)
    c_d = alpha = beta = 0.0
    if dm:
        c_d = dm.number("c_d_N_s_m4", 0.0, lo=0)
        alpha = dm.number("rayleigh_alpha_1_s", 0.0, lo=0)
        beta = dm.number("rayleigh_beta_s", 0.0, lo=0)
        dm.finish()
    plate = Plate(root, d, L, th, depth, elements, rho, E_bend, spring=k, hinge_damping=c,
                  c_d=c_d, rayleigh_alpha=alpha, rayleigh_beta=beta)
    plate.pivot_rule = pivot
    return plate


def read_peridynamics_vocabulary(t):
    """[structure] in the peridynamics participant's keys (structure_solver/src/scene_config.cpp), as
    fsi-beam reads it (docs/beam.md): one rectangle and one clamp covering one end of it across its
    width give the hinge (the clamp's inner edge), the direction, L and t; `thickness_m` is the
    depth; `dimension` the modulus (plane_strain: E/(1 - nu^2), nu = 1/4; plane_stress: E);
    damping_kg_m3_s is c_d. Lattice numerics (spacing_m, horizon_factor, ...) are read and unused."""
    dim = t.string("dimension", choices=("1d", "plane_stress", "plane_strain"))
    if dim == "1d":
        t.fail("dimension", "a 1d chain is no plate; use solver = \"peridynamics\"")
    depth = t.number("thickness_m", lo=0, lo_open=True)
    t.number("spacing_m", lo=0, lo_open=True)
    t.number("horizon_factor", 3.0, lo=1)
    t.string("integrator", "verlet", ("verlet", "rk3"))
    t.boolean("surface_correction", True)
    t.integer("threads", 0, lo=0)
    E = t.number("youngs_modulus_Pa", lo=0, lo_open=True)
    rho = t.number("density_kg_m3", lo=0, lo_open=True)
    c_d = t.number("damping_kg_m3_s", 0.0, lo=0)
    E_bend = E / (1 - 0.25 ** 2) if dim == "plane_strain" else E
    g = t.sub("geometry")
    if g.has("points_file"):
        g.fail("points_file", "python-plate derives the plate from one rectangle")
    shapes = g._get("shapes", None, True)
    if not isinstance(shapes, list) or len(shapes) != 1:
        g.fail("shapes", "python-plate needs exactly one rectangle")
    sh = Table(shapes[0], g.key("shapes"), g.file)
    sh.string("kind", choices=("rectangle",))
    sh.string("op", "add", ("add",))
    lo, hi = sh.vec2("min_m", None), sh.vec2("max_m", None)
    sh.finish()
    g.finish()
    bcs = t._get("boundary", [], False)
    if not isinstance(bcs, list) or len(bcs) != 1:
        t.fail("boundary", "python-plate needs exactly one [[structure.boundary]] of type \"clamp\"")
    bc = Table(bcs[0], t.key("boundary"), t.file)
    bc.string("type", choices=("clamp",))
    cmin, cmax = bc.vec2("min_m", None), bc.vec2("max_m", None)
    bc.finish()
    found = []
    for axis in (0, 1):
        other = 1 - axis
        if not (cmin[other] <= lo[other] and cmax[other] >= hi[other]):
            continue
        d = np.zeros(2)
        r = np.zeros(2)
        r[other] = 0.5 * (lo[other] + hi[other])
        if cmin[axis] <= lo[axis] < cmax[axis] < hi[axis]:
            r[axis], d[axis], L = cmax[axis], 1.0, hi[axis] - cmax[axis]
        elif cmax[axis] >= hi[axis] > cmin[axis] > lo[axis]:
            r[axis], d[axis], L = cmin[axis], -1.0, cmin[axis] - lo[axis]
        else:
            continue
        found.append((r, d, L, hi[other] - lo[other]))
    if len(found) != 1:
        bc.fail("min_m", "the clamp must cover one end of the rectangle across its whole width")
    root, d, L, th = found[0]
    for k in ("fracture", "static", "load", "initial", "check"):
        if t.has(k):
            t.fail(k, "not meaningful for a rigid plate; remove it (or use solver = \"peridynamics\")")
    for w in t._get("watch", [], False):
        wt = Table(w, t.key("watch"), t.file)
        wt.string("name")
        wt.vec2("point_m", None)
        wt.finish()
    o = t.sub("output", required=False)
    if o:
        o.integer("frames", 10, lo=0)
        o.integer("csv_every", 1, lo=1)
        o.number("max_stretch", 1.0)
        o.integer("check_every", 100)
        o.finish()
    elements = min(2000, max(20, int(math.ceil(4 * L / th - 1e-9))))
    return Plate(root, d, L, th, depth, elements, rho, E_bend, c_d=c_d)


class Plate:
    """A rigid plate (length L, thickness t, depth b) hinged at `root` on a torsional spring.
    Default spring k = 3 E'I/L, the cantilever's tip-load stiffness; damping c_d per unit volume
    (as the PD and beam damping) gives c_d/rho * I_h about the hinge."""

    def __init__(self, root, direction, L, t, depth, elements, rho, E_bend, spring=None, hinge_damping=0.0,
                 c_d=0.0, rayleigh_alpha=0.0, rayleigh_beta=0.0):
        self.root = np.asarray(root, dtype=float)
        self.dir = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
        self.n0 = np.array([-self.dir[1], self.dir[0]])
        self.L, self.t, self.depth, self.rho = L, t, depth, rho
        self.k = spring if spring else 3 * E_bend * depth * t ** 3 / 12 / L
        self.c_coef = (hinge_damping, c_d / rho + rayleigh_alpha, rayleigh_beta)
        self.pivot_rule = "leeward_corner"
        self.set_pivot(self.root)
        self.X, self.V = outline(self.root, self.dir, L, t, depth, elements)  # reference points, m^3
        self.phi = self.omega = self.alpha = 0.0
        self.time_s = 0.0
        self.forces = np.zeros_like(self.X)                    # F_k = b_k dV_k (N)
        self.tip_force = np.zeros(2)
        self._moment_terms()

    def set_pivot(self, pivot):
        """The hinge: the root's centre by default; choose_pivot() moves it to a root corner."""
        self.pivot = np.asarray(pivot, dtype=float)
        m = self.rho * self.depth * self.t * self.L
        centroid = self.root + 0.5 * self.L * self.dir
        # moment of inertia about the hinge: rigid rectangle L x t (depth b), parallel axes
        self.I = m * (self.L ** 2 + self.t ** 2) / 12 + m * float((centroid - self.pivot) @ (centroid - self.pivot))
        hinge, per_volume, beta = self.c_coef
        self.c = hinge + per_volume * self.I + beta * self.k
        if hasattr(self, "forces"):
            self._moment_terms()

    def choose_pivot(self):
        """A rigid plate standing on a wall tips about its leeward root corner: put the hinge at the
        corner on the side the first load turns it to (the centre hinge would swing the other
        corner into the wall). Called once, with the first load."""
        M, _ = self.moment(0.0)
        if self.pivot_rule == "leeward_corner" and M != 0.0 and np.array_equal(self.pivot, self.root):
            self.set_pivot(self.root + math.copysign(0.5 * self.t, M) * self.n0)

    def set_body_force(self, b):
        self.forces = np.asarray(b, dtype=float).reshape(-1, 2) * self.V[:, None]
        self._moment_terms()

    def _moment_terms(self):
        # M(phi) = sum_k (R(phi) r_k) x F_k = cos(phi) A - sin(phi) B, A = sum r x F, B = sum r . F
        r = self.X - self.pivot
        rt = self.root + self.L * self.dir - self.pivot
        self._A = cross(r, self.forces).sum() + cross(rt, self.tip_force)
        self._B = (r * self.forces).sum() + rt @ self.tip_force

    def moment(self, phi):
        """M(phi) and dM/dphi of the loads about the hinge (dead loads, arms rotating with the plate)."""
        c, s = math.cos(phi), math.sin(phi)
        return c * self._A - s * self._B, -s * self._A - c * self._B

    def step(self, dt):
        """Newmark average acceleration (beta = 1/4, gamma = 1/2) with Newton on the hinge equation."""
        p0, w0, a0 = self.phi, self.omega, self.alpha
        phi = p0
        for it in range(50):
            a = 4.0 / dt ** 2 * (phi - p0 - dt * w0) - a0
            w = w0 + 0.5 * dt * (a0 + a)
            M, dM = self.moment(phi)
            R = self.I * a + self.c * w + self.k * phi - M
            K = 4.0 * self.I / dt ** 2 + 2.0 * self.c / dt + self.k - dM
            dphi = -R / K
            phi += dphi
            if not math.isfinite(phi):
                raise FloatingPointError(f"python-plate: rotation became {phi} at t = {self.time_s + dt} s")
            if abs(dphi) <= 1e-13 * max(1.0, abs(phi)):
                break
        else:
            raise FloatingPointError(f"python-plate: Newton did not converge at t = {self.time_s + dt} s")
        self.alpha = 4.0 / dt ** 2 * (phi - p0 - dt * w0) - a0
        self.omega = w0 + 0.5 * dt * (a0 + self.alpha)
        self.phi = phi
        self.time_s += dt

    def initial_acceleration(self):
        M, _ = self.moment(self.phi)
        self.alpha = (M - self.c * self.omega - self.k * self.phi) / self.I

    def positions(self):
        return self.pivot + rotate(self.phi, self.X - self.pivot)

    def displacements(self):
        return self.positions() - self.X

    def velocities(self):
        r = self.positions() - self.pivot
        return self.omega * np.stack([-r[:, 1], r[:, 0]], axis=-1)

    def tip_displacement(self, phi=None):
        """Displacement of the centreline tip root + L dir, turned by phi about the pivot."""
        phi = self.phi if phi is None else phi
        r0 = self.root + self.L * self.dir - self.pivot
        return rotate(phi, r0) - r0

    def spring_equilibrium(self):
        """The analytic static rotation under the current loads: k phi = M(phi) (Newton)."""
        phi = self.phi
        for _ in range(100):
            M, dM = self.moment(phi)
            d = -(self.k * phi - M) / (self.k - dM)
            phi += d
            if abs(d) < 1e-14:
                break
        return phi

    def state(self):
        return (self.phi, self.omega, self.alpha, self.time_s)

    def restore(self, s):
        self.phi, self.omega, self.alpha, self.time_s = s


def load_toml(path):
    """The scene document; a syntax error as scene.cpp words it: file:line:col, the line, a caret."""
    with open(path, "rb") as f:
        try:
            return tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            m = re.search(r"\(at line (\d+), column (\d+)\)", str(e))
            if not m:
                raise SceneError(f"{path}: TOML syntax error: {e}") from e
            n, col = int(m.group(1)), int(m.group(2))
            with open(path, encoding="utf-8", errors="replace") as t:
                lines = t.read().splitlines()
            shown = lines[n - 1] if 0 < n <= len(lines) else ""
            raise SceneError(f"{path}:{n}:{col}: TOML syntax error: {str(e)[:m.start()].strip()}\n"
                             f"  {n} | {shown}\n  {' ' * len(str(n))} | {' ' * max(0, col - 1)}^") from e


def read_plate_scene(path, coupled):
    doc = load_toml(path)
    root = Table(doc, "", path)
    st = root.sub("structure")
    st.string("solver", choices=("python-plate",))
    st.string("analysis", "dynamic", ("dynamic",))
    pd = st.has("spacing_m")  # a peridynamics [structure]: the same scene swaps solvers by `solver` alone
    plate = read_peridynamics_vocabulary(st) if pd else read_beam_vocabulary(st)
    cfg = {"csv_every": 1, "vocabulary": "peridynamics" if pd else "beam", "coupling": {}, "body_force": np.zeros(2)}
    if st.has("coupling"):
        c = st.sub("coupling")
        cfg["coupling"]["velocity"] = c.string("velocity", "window_mean", ("window_mean", "instantaneous"))
        cfg["coupling"]["load_hold"] = c.string("load_hold", "constant", ("constant",))
        cfg["coupling"]["stats_fraction"] = c.number("stats_fraction", 0.5, lo=0, hi=1, lo_open=True)
        c.string("tip_watch", "")
        c.number("frame_interval_s", 0.0, lo=0)
        c.integer("check_every", 1, lo=1)
        c.number("max_displacement_m", 0.0, lo=0)
        for k in ("fictitious_mass_kg_m3", "fictitious_damping_kg_m3_s", "filter_length_m"):
            if c.number(k, 0.0, lo=0) != 0:
                c.fail(k, "python-plate does not implement this stabilisation; remove it")
        c.finish()
    if pd:
        tt = st.sub("time")
        cfg["dt_s"] = tt.number("dt_s", lo=0, lo_open=True)
        tt.number("dt_safety", 0.5), tt.boolean("force_dt", False), tt.integer("steps", 0)
        tt.number("end_time_s", 0.0)
        tt.finish()
        if not coupled:
            st.fail("spacing_m", "python-plate reads a peridynamics [structure] only in a coupled scene")
        st.finish()
        return plate, cfg
    tt = st.sub("time")
    cfg["dt_s"] = tt.number("dt_s", lo=0, lo_open=True)
    # the plate always integrates with the average-acceleration rule; it accepts the beam's keys
    cfg["scheme_requested"] = tt.string("scheme", "newmark", ("newmark", "generalized-alpha"))
    tt.number("rho_inf", 1.0, lo=0, hi=1)
    if coupled:
        tt.finish(ignore=("end_time_s",))
    else:
        cfg["end_time_s"] = tt.number("end_time_s", lo=0, lo_open=True)
        tt.finish()
    ld = st.sub("loads", required=False)
    cfg["body_force"] = np.zeros(2)
    if ld:
        cfg["body_force"] = ld.vec2("body_force_N_m3", [0.0, 0.0])
        # a uniform line load q (N/m) is the body force q/(t depth) on the plate's volume
        cfg["body_force"] = cfg["body_force"] + ld.vec2("uniform_load_N_m", [0.0, 0.0]) / (plate.t * plate.depth)
        plate.tip_force = ld.vec2("tip_force_N", [0.0, 0.0])
        plate._moment_terms()
        ld.finish()
    out = st.sub("output", required=False)
    if out:
        cfg["csv_every"] = out.integer("csv_every", 1, lo=1)
        out.number("frame_interval_s", 0.0, lo=0)  # no VTK frames from the Python participant
        out.boolean("vtp", True)
        out.finish()
    st.finish()
    return plate, cfg


def write_summary(out_dir, name, summary):
    os.makedirs(out_dir, exist_ok=True)
    tmp = os.path.join(out_dir, name + ".summary.json.tmp")
    with open(tmp, "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    os.replace(tmp, os.path.join(out_dir, name + ".summary.json"))


class TipCsv:
    def __init__(self, path, resume_bytes=None):
        if resume_bytes is None:
            self.f = open(path, "w")
            self.f.write("t_s,tip_ux_m,tip_uy_m,rotation_rad,angular_velocity_rad_s,hinge_moment_N_m\n")
        else:  # a restart: the rows up to the checkpoint stay, later ones go
            from fsi_checkpoint import truncate_to
            truncate_to(path, resume_bytes)
            self.f = open(path, "a")

    def bytes(self):
        self.f.flush()
        return self.f.tell()

    def row(self, p):
        u = p.tip_displacement()
        M, _ = p.moment(p.phi)
        self.f.write(f"{p.time_s:.10g},{u[0]:.10g},{u[1]:.10g},{p.phi:.10g},{p.omega:.10g},{M:.10g}\n")
        self.f.flush()


def headline(p, mean_moment=None):
    """Tip motion beside the analytic spring value: the rotation theta = M/k of the moment M the
    loads exert about the hinge (coupled: its mean over the statistics interval, since the fluid's
    marker forces fluctuate from window to window; standalone: in the final configuration), and
    the tip deflection it implies about the pivot, L sin(theta) + (t/2)(1 - cos theta) with the
    corner pivot (L sin(theta) alone is given too). Equal to the computed ones once at rest."""
    u = p.tip_displacement()
    M_final, _ = p.moment(p.phi)
    M = M_final if mean_moment is None else mean_moment
    theta = M / p.k
    return {"tip_ux_m": float(u[0]), "tip_uy_m": float(u[1]), "tip_deflection_m": float(u @ p.n0),
            "spring_N_m_rad": p.k, "hinge_moment_N_m": float(M), "hinge_moment_final_N_m": float(M_final),
            "tip_rotation_rad": float(p.phi), "spring_rotation_rad": float(theta),
            "tip_deflection_spring_m": float(p.tip_displacement(theta) @ p.n0),
            "tip_deflection_L_sin_theta_m": float(p.L * math.sin(theta)),
            "pivot_m": [float(p.pivot[0]), float(p.pivot[1])],
            "spring_frequency_hz": math.sqrt(p.k / p.I) / (2 * math.pi)}


def tip_stats(t, ux, uy, fraction):
    """The peridynamics participant's `tip` headline (x displacement of the tip), for swapped runs."""
    t, ux, uy = np.asarray(t), np.asarray(ux), np.asarray(uy)
    sel = t >= t[-1] * (1 - fraction)
    x = ux[sel]
    m = float(x.mean())
    up = np.flatnonzero((x[:-1] - m < 0) & (x[1:] - m >= 0))
    ts = t[sel]
    ripple = 0.5 * (x.max() - x.min()) < 0.005 * abs(m)  # no frequency below 0.5 % of |mean| (as series_stats)
    f = float((len(up) - 1) / (ts[up[-1]] - ts[up[0]])) if len(up) >= 3 and not ripple else None  # JSON null
    return {"watch": "tip", "final": float(ux[-1]), "mean": m, "amplitude": float(0.5 * (x.max() - x.min())),
            "frequency_hz": f, "ripple_threshold": 0.005,
            "frequency_threshold": "null (none) when the amplitude is below 0.5 % of |mean|",
            "max": float(ux.max()), "min": float(ux.min()),
            "uy_final": float(uy[-1]), "uy_mean": float(uy[sel].mean()),
            "stats_from_s": float(t[-1] * (1 - fraction)), "units": "m (x displacement of the tip), Hz"}


def run_standalone(plate, cfg, out_dir, name, summary):
    plate.set_body_force(np.tile(cfg["body_force"], (len(plate.X), 1)))
    plate.choose_pivot()
    plate.initial_acceleration()
    csv = TipCsv(os.path.join(out_dir, name + "_tip.csv"))
    csv.row(plate)
    steps = int(math.ceil(cfg["end_time_s"] / cfg["dt_s"] - 1e-9))
    for n in range(steps):
        plate.step(min(cfg["dt_s"], cfg["end_time_s"] - plate.time_s))
        if (n + 1) % cfg["csv_every"] == 0 or n + 1 == steps:
            csv.row(plate)
    summary.update(steps=steps, headline=headline(plate))


# ---- checkpoint/restart (docs/reliability.md): the plate's state and what the loop carries ----
def save_loop_state(w, plate, loop):
    w.numbers("plate.state", [plate.phi, plate.omega, plate.alpha, plate.time_s])
    w.numbers("plate.pivot", plate.pivot)
    w.integer("steps", loop["steps"])
    w.numbers("u_start", loop["u_start"])
    for key in ("tip_t", "tip_ux", "tip_uy", "tip_M", "tip_rot"):
        w.numbers(key, loop[key])
    w.integer("csv_bytes", loop["csv_bytes"])


def load_loop_state(r, plate):
    plate.phi, plate.omega, plate.alpha, plate.time_s = (float(v) for v in r.numbers("plate.state", 4))
    plate.set_pivot(r.numbers("plate.pivot", 2))  # recomputes the hinge inertia and damping as the run did
    loop = {"steps": r.integer("steps"), "u_start": r.numbers("u_start", plate.X.size).reshape(-1, 2)}
    loop["tip_t"] = [float(v) for v in r.numbers("tip_t")]
    for key in ("tip_ux", "tip_uy", "tip_M", "tip_rot"):
        loop[key] = [float(v) for v in r.numbers(key, len(loop["tip_t"]))]
    loop["csv_bytes"] = r.integer("csv_bytes")
    r.finish()
    return loop


def run_coupled(plate, cfg, out_dir, name, endpoint, summary, scene_path="", restart=-1):
    import fsi_checkpoint as ck
    from fsi_participant import ROLE_STRUCTURE, Participant
    window_mean = cfg["coupling"].get("velocity", "window_mean") == "window_mean"
    every = cfg.get("checkpoint_every", 0)
    shash = ck.scene_hash(scene_path) if every or restart >= 0 else 0
    resumed = None
    if restart >= 0:  # a checkpoint of another model is refused before the coupling starts (exit 2)
        resumed = load_loop_state(ck.open_checkpoint(ck.file_name(out_dir, name, restart), name, shash, restart), plate)
    p = Participant(name, endpoint)
    try:
        p.set_role(ROLE_STRUCTURE)
        p.set_units_si()
        p.set_time_step(cfg["dt_s"])
        p.set_depth_m(plate.depth)
        p.set_mesh(plate.X, plate.V)
        p.initialize()
        N, window_s = p.substeps, p.window_length
        csv_path = os.path.join(out_dir, name + "_tip.csv")
        if resumed:
            p.resume_at(restart)
            csv = TipCsv(csv_path, resumed["csv_bytes"])
            steps, u_start = resumed["steps"], resumed["u_start"]
            tip_t, tip_ux, tip_uy, tip_M, tip_rot = (resumed[k] for k in ("tip_t", "tip_ux", "tip_uy", "tip_M", "tip_rot"))
            summary["restarted_from_window"] = restart
            print(f"{name}: resuming at window {restart} (t = {plate.time_s} s)", file=sys.stderr)
        else:
            plate.initial_acceleration()
            csv = TipCsv(csv_path)
            csv.row(plate)
            steps, u_start = 0, plate.displacements()
            tip_t, tip_ux, tip_uy, tip_M, tip_rot = [], [], [], [], []
        checkpoint, k = plate.state(), 0

        def save_checkpoint(window):
            w = ck.Writer()
            save_loop_state(w, plate, {"steps": steps, "u_start": u_start, "tip_t": tip_t, "tip_ux": tip_ux,
                                       "tip_uy": tip_uy, "tip_M": tip_M, "tip_rot": tip_rot, "csv_bytes": csv.bytes()})
            ck.write(ck.file_name(out_dir, name, window), name, shash, window, plate.time_s, w)
            ck.prune(out_dir, name)

        compute_s, output_s, calls_s, t_coupled = 0.0, 0.0, 0.0, time.monotonic()

        def ongoing():  # the coupling calls' time is neither compute, output nor adapter work
            nonlocal calls_s
            t = time.monotonic()
            on = p.coupling_ongoing()
            calls_s += time.monotonic() - t
            return on

        while ongoing():
            if p.requires_writing_checkpoint():
                checkpoint = plate.state()
            if k == 0:  # the window's load (N/m^3 per point), held over its N steps
                plate.set_body_force(p.read("body_force_density") + cfg["body_force"])
                if steps == 0:
                    plate.choose_pivot()
            dt = min(cfg["dt_s"], p.max_time_step())
            t0 = time.process_time()
            plate.step(dt)
            compute_s += time.process_time() - t0
            steps, k = steps + 1, k + 1
            if k == N:
                u = plate.displacements()
                p.write("displacements", u)
                p.write("velocities", (u - u_start) / window_s if window_mean else plate.velocities())
            window = p.window
            t_adv = time.monotonic()
            p.advance(dt)
            calls_s += time.monotonic() - t_adv
            if k < N:
                continue
            k = 0
            if p.requires_reading_checkpoint():
                plate.restore(checkpoint)
                continue
            u_start = u
            tu = plate.tip_displacement()
            tip_t.append(plate.time_s), tip_ux.append(float(tu[0])), tip_uy.append(float(tu[1]))
            tip_M.append(plate.moment(plate.phi)[0]), tip_rot.append(plate.phi)
            t_out = time.monotonic()
            if p.window != window and p.window % cfg["csv_every"] == 0:
                csv.row(plate)
            if ck.due(every, p.window, p.windows) and p.coupling_ongoing():
                save_checkpoint(p.window)
            output_s += time.monotonic() - t_out
        wall = time.monotonic() - t_coupled
        if every and p.window < p.windows:  # the coupler's checkpoint stop: the common checkpoint is here
            save_checkpoint(p.window)
        p.finalize()
        csv.row(plate)
        h = headline(plate)
        if tip_t:
            frac = cfg["coupling"].get("stats_fraction", 0.5)
            t_arr = np.asarray(tip_t)
            M_mean = float(np.mean(np.asarray(tip_M)[t_arr >= t_arr[-1] * (1 - frac)]))
            h = headline(plate, M_mean)
            h["tip"] = tip_stats(tip_t, tip_ux, tip_uy, frac)
            h["tip_rotation_mean_rad"] = float(np.mean(np.asarray(tip_rot)[t_arr >= t_arr[-1] * (1 - frac)]))
        summary.update(steps=steps, windows=p.window, wait_s=p.wait_time_s, headline=h,
                       vocabulary=cfg["vocabulary"], surface_points=len(plate.X), substeps=N,
                       velocity="window_mean" if window_mean else "instantaneous",
                       timing={"compute_s": compute_s, "output_s": output_s,
                               "adapter_s": max(0.0, wall - compute_s - output_s - calls_s),
                               "wait_s": p.wait_time_s, "coupled_wall_s": wall})
    except BaseException as e:
        p.abort(str(e))
        raise


def run_dummy(doc_path, out_dir, name, endpoint, summary):
    """The analytic structure dummy of tests/dummies/dummy.cpp, in Python."""
    from fsi_participant import ROLE_STRUCTURE, Participant
    doc = load_toml(doc_path)
    t = Table(doc, "", doc_path).sub("dummies")
    n = t.integer("points", 8, lo=1)
    spacing = t.number("spacing_m", 1e-3, lo=0, lo_open=True)
    node_volume = t.number("node_volume_m3", 5e-10, lo=0, lo_open=True)
    depth = t.number("depth_m", 1e-3, lo=0, lo_open=True)
    fluid_dt = t.number("fluid_dt", 3e-3, lo=0, lo_open=True)
    dt_s = t.number("structure_dt_s", 1.5e-4, lo=0, lo_open=True)
    L0 = t.number("length_m", 1e-2, lo=0, lo_open=True)
    U0 = t.number("velocity_m_s", 2e-2, lo=0, lo_open=True)
    rho = t.number("density_kg_m3", 1000.0, lo=0, lo_open=True)
    t.number("marker_volume", 1e-2, lo=0, lo_open=True)
    amp = t.number("force_amplitude", 0.5)
    rate = t.number("displacement_rate_m_s", 1e-3)
    t.string("fluid_mesh", "given", ("given", "from-peer"))
    t.finish(ignore=("fault",))
    p = Participant(name, endpoint)
    max_err, windows = 0.0, 0
    try:
        p.set_role(ROLE_STRUCTURE)
        p.set_units_si()
        p.set_time_step(dt_s)
        p.set_depth_m(depth)
        p.set_mesh(np.stack([np.arange(n) * spacing, np.zeros(n)], axis=-1), np.full(n, node_volume))
        p.initialize()
        window_s = fluid_dt * L0 / U0
        if p.substeps != round(window_s / dt_s) or abs(p.window_length - window_s) > 1e-12 * window_s:
            raise RuntimeError(f"Welcome: window {p.window_length} s / {p.substeps} substeps, expected {window_s} s")
        parallel = p.scheme == "explicit-parallel"
        F = -rho * U0 * U0 * L0 * depth  # reaction, N per nondimensional force
        i1 = np.arange(1, n + 1, dtype=float)
        checked = -1
        while p.coupling_ongoing():
            k = p.window
            if checked != k:
                checked = k
                b = p.read("body_force_density")
                kf = k - 1 if parallel else k
                A = amp * (kf + 1)
                want = np.zeros((n, 2)) if kf < 0 else np.stack([F * A * i1 / node_volume,
                                                                 np.full(n, -F * A / node_volume)], axis=-1)
                scale = abs(F * amp * (k + 1) * n / node_volume)
                max_err = max(max_err, float(np.max(np.abs(b - want)) / scale))
                if max_err > 1e-12:
                    raise RuntimeError(f"window {k}: input differs from the analytic value by {max_err} (relative)")
            dt = min(dt_s, p.max_time_step())
            ts = p.time() + dt
            p.write("displacements", np.stack([rate * ts * i1, np.full(n, rate * ts)], axis=-1))
            p.write("velocities", np.stack([rate * i1, np.full(n, rate)], axis=-1))
            p.advance(dt)
            windows = p.window
        p.finalize()
    except BaseException as e:
        p.abort(str(e))
        raise
    finally:
        summary["headline"] = {f"{name}_max_rel_error": max_err, f"{name}_windows": windows}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", required=True)
    ap.add_argument("--out", default="")
    ap.add_argument("--endpoint", default="")
    ap.add_argument("--name", default="structure")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--restart", type=int, default=-1, metavar="WINDOW",
                    help="resume at this window from DIR/checkpoints (fsi-launch --restart picks it)")
    a = ap.parse_args()
    t0 = time.monotonic()
    try:
        doc = load_toml(a.scene)
        coupled = "coupling" in doc
        dummy = "dummies" in doc and "structure" not in doc
        if not coupled and a.endpoint:
            raise SceneError(f"{a.scene}: --endpoint given but the scene has no [coupling] table")
        if not dummy:
            plate, cfg = read_plate_scene(a.scene, coupled)
            from fsi_checkpoint import read_policy_every
            cfg["checkpoint_every"] = read_policy_every(doc) if coupled else 0
        if a.restart >= 0 and (dummy or not coupled):
            raise SceneError(f"{a.scene}: --restart needs a coupled python-plate scene")
    except (SceneError, OSError, tomllib.TOMLDecodeError, RuntimeError) as e:
        print(f"plate_participant: {e}", file=sys.stderr)
        return EXIT_BAD_SCENE
    if a.check:
        return EXIT_OK
    if not a.out or (coupled and not a.endpoint):
        print("plate_participant: --out DIR is required, and --endpoint for a coupled scene", file=sys.stderr)
        return EXIT_BAD_SCENE
    os.makedirs(a.out, exist_ok=True)
    summary, code = {"solver": "python-plate"}, EXIT_OK
    if not dummy:
        summary["scheme"] = "newmark (average acceleration)"
        if cfg.get("scheme_requested") == "generalized-alpha":
            summary["note"] = "time.scheme = generalized-alpha requested; the plate integrates with Newmark"
    try:
        from fsi_checkpoint import CheckpointError
        from fsi_participant import CouplingError, CurveKeyError
    except ImportError as e:
        print(f"plate_participant: {e}", file=sys.stderr)
        return EXIT_RUNTIME
    try:
        if dummy:
            run_dummy(a.scene, a.out, a.name, a.endpoint, summary)
        elif coupled:
            run_coupled(plate, cfg, a.out, a.name, a.endpoint, summary, a.scene, a.restart)
        else:
            run_standalone(plate, cfg, a.out, a.name, summary)
    except CheckpointError as e:
        code, summary["error"] = EXIT_BAD_SCENE, f"cannot restart: {e}"
    except CurveKeyError as e:
        code, summary["error"] = EXIT_BAD_SCENE, str(e)
    except CouplingError as e:
        code, summary["error"] = EXIT_COUPLING, str(e)
    except FloatingPointError as e:
        code, summary["error"] = EXIT_NUMERICAL, str(e)
    except Exception as e:  # noqa: BLE001 - reported in the summary and the exit code
        code, summary["error"] = EXIT_RUNTIME, f"{type(e).__name__}: {e}"
    if code != EXIT_OK:
        print(f"{a.name}: error: {summary['error']}", file=sys.stderr)
    summary["status"] = "ok" if code == EXIT_OK else "failed"
    summary["wall_time_s"] = time.monotonic() - t0
    summary["cpu_time_s"] = time.process_time()
    summary.setdefault("headline", {})
    write_summary(a.out, a.name, summary)
    return code


if __name__ == "__main__":
    sys.exit(main())
