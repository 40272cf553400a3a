#!/usr/bin/python3
"""plate_participant.py --scene FILE.toml --out DIR [--endpoint E] [--name NAME] [--check]

A structure participant in Python (`[structure] solver = "python-plate"`): a rigid plate hinged at its
root on a torsional spring k (N m/rad) with a torsional damper c (N m s/rad),

    I_h phi'' + c phi' + k phi = M(phi),   I_h = rho b t (L^3/3 + t^2 L/12)  (about the hinge),
    M(phi) = sum_k (x_k(phi) - x_root) x F_k,  F_k = b_k dV_k,

integrated with the average-acceleration Newmark rule and a scalar Newton iteration per step.
The surface is the beam's: the two faces at +-t/2 as one closed outline, with tributary volumes.
With a `[dummies]` table instead of `[structure]`, it is the analytic structure dummy of
tests/dummies/dummy.cpp (the same values and checks), so it runs the same loopback test.
Docs: docs/writing-a-participant.md. Output: DIR/NAME.summary.json and DIR/NAME_tip.csv.
"""
import argparse
import json
import math
import os
import sys
import time
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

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
        raise SceneError(f"{self.file}: key '{self.key(k)}': {msg}")

    def has(self, k):
        return k in self.data

    def _get(self, k, default, required):
        self.read.add(k)
        if k not in self.data:
            if required:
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
                self.fail(k, "unknown key (typo?); it is not read by python-plate")


# ---------------------------------------------------------------------------------------------
# The plate model (SI)
# ---------------------------------------------------------------------------------------------
def rotate(phi, a):
    c, s = math.cos(phi), math.sin(phi)
    return np.stack([c * a[..., 0] - s * a[..., 1], s * a[..., 0] + c * a[..., 1]], axis=-1)


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class Plate:
    """Reads the beam's scene vocabulary (docs/beam.md) so that a scene swaps solvers by its
    `solver` key alone: geometry, material, elements, damping as for `solver = "beam"`, plus the
    optional [structure.plate] overrides (spring, hinge damper, density)."""

    def __init__(self, t):
        g = t.sub("geometry")
        self.root = g.vec2("root_m", [0.0, 0.0])
        d = g.vec2("direction", [0.0, 1.0])
        if np.linalg.norm(d) == 0:
            g.fail("direction", "must be a non-zero vector")
        self.dir = d / np.linalg.norm(d)
        self.n0 = np.array([-self.dir[1], self.dir[0]])
        self.L = g.number("length_m", lo=0, lo_open=True)
        self.t = g.number("thickness_m", lo=0, lo_open=True)
        self.depth = g.number("depth_m", 1.0, lo=0, lo_open=True)
        g.finish()
        n = t.integer("elements", 20, lo=1) + 1  # surface points per face, as the beam's nodes
        m, pl = t.sub("material", required=False), t.sub("plate", required=False)
        if m is None and pl is None:
            t.fail("plate", "missing: give [structure.material] (E, nu, rho) or [structure.plate] (spring, density)")
        rho = k_beam = None
        if m:
            E = m.number("youngs_modulus_Pa", lo=0, lo_open=True)
            nu = m.number("poisson_ratio", 0.25, lo=-1, hi=0.5)
            rho = m.number("density_kg_m3", lo=0, lo_open=True)
            strain = m.boolean("plane_strain", True)
            m.boolean("timoshenko", False)  # a rigid plate has no shear flexibility to model
            m.finish()
            E_bend = E / (1 - nu * nu) if strain else E
            # the spring that gives the cantilever's tip deflection under a tip load: k = 3 E'I/L
            k_beam = 3 * E_bend * self.depth * self.t ** 3 / 12 / self.L
        self.c = 0.0
        if pl:
            rho = pl.number("density_kg_m3", rho, lo=0, lo_open=True)
            self.k = pl.number("spring_N_m_rad", k_beam, lo=0, lo_open=True)
            self.c = pl.number("damping_N_m_s_rad", 0.0, lo=0)
            pl.finish()
        else:
            self.k = k_beam
        self.rho = rho
        # moment of inertia about the hinge (rigid rectangle of length L, thickness t, depth b)
        self.I = rho * self.depth * self.t * (self.L ** 3 / 3 + self.t ** 2 * self.L / 12)
        dm = t.sub("damping", required=False)
        if dm:  # c_d per unit volume (as the PD and beam damping) gives c_d/rho * I about the hinge
            self.c += dm.number("c_d_N_s_m4", 0.0, lo=0) / rho * self.I
            self.c += dm.number("rayleigh_alpha_1_s", 0.0, lo=0) * self.I
            self.c += dm.number("rayleigh_beta_s", 0.0, lo=0) * self.k
            dm.finish()
        s = np.linspace(0.0, self.L, n)
        ds = np.full(n, self.L / (n - 1))
        ds[0] = ds[-1] = 0.5 * self.L / (n - 1)
        plus = self.root + s[:, None] * self.dir + 0.5 * self.t * self.n0
        minus = self.root + s[::-1, None] * self.dir - 0.5 * self.t * self.n0
        self.X = np.vstack([plus, minus])                      # reference surface points (closed outline)
        self.V = np.concatenate([ds, ds[::-1]]) * 0.5 * self.t * self.depth  # tributary volumes, m^3
        self.phi = self.omega = self.alpha = 0.0
        self.time_s = 0.0
        self.forces = np.zeros_like(self.X)                    # F_k = b_k dV_k (N)
        self.tip_force = np.zeros(2)

    def set_body_force(self, b):
        self.forces = np.asarray(b, dtype=float).reshape(-1, 2) * self.V[:, None]

    def moment(self, phi):
        """M(phi) and dM/dphi of the loads about the hinge (dead loads, arms rotating with the plate)."""
        r = rotate(phi, self.X - self.root)
        rt = rotate(phi, self.L * self.dir)
        M = cross(r, self.forces).sum() + cross(rt, self.tip_force)
        dM = -(r * self.forces).sum() - rt @ self.tip_force
        return M, dM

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
        return self.root + rotate(self.phi, self.X - self.root)

    def displacements(self):
        return self.positions() - self.X

    def velocities(self):
        r = self.positions() - self.root
        return self.omega * np.stack([-r[:, 1], r[:, 0]], axis=-1)

    def tip_displacement(self, phi=None):
        phi = self.phi if phi is None else phi
        return rotate(phi, self.L * self.dir) - self.L * self.dir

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


def read_plate_scene(path, coupled):
    with open(path, "rb") as f:
        try:
            doc = tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise SceneError(f"{path}: {e}") from e
    root = Table(doc, "", path)
    st = root.sub("structure")
    st.string("solver", choices=("python-plate",))
    st.string("analysis", "dynamic", ("dynamic",))
    plate = Plate(st)
    cfg = {"csv_every": 1}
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
    def __init__(self, path):
        self.f = open(path, "w")
        self.f.write("t_s,tip_ux_m,tip_uy_m,rotation_rad,angular_velocity_rad_s\n")

    def row(self, p):
        u = p.tip_displacement()
        self.f.write(f"{p.time_s:.10g},{u[0]:.10g},{u[1]:.10g},{p.phi:.10g},{p.omega:.10g}\n")
        self.f.flush()


def headline(p):
    u = p.tip_displacement()
    phi_s = p.spring_equilibrium()
    return {"tip_ux_m": float(u[0]), "tip_uy_m": float(u[1]), "tip_deflection_m": float(u @ p.n0),
            "spring_N_m_rad": p.k,
            "tip_rotation_rad": float(p.phi), "spring_rotation_rad": float(phi_s),
            "tip_deflection_spring_m": float(p.tip_displacement(phi_s) @ p.n0),
            "spring_frequency_hz": math.sqrt(p.k / p.I) / (2 * math.pi)}


def run_standalone(plate, cfg, out_dir, name, summary):
    plate.set_body_force(np.tile(cfg["body_force"], (len(plate.X), 1)))
    plate.initial_acceleration()
    csv = TipCsv(os.path.join(out_dir, name + "_tip.csv"))
    csv.row(plate)
    steps = int(math.ceil(cfg["end_time_s"] / cfg["dt_s"] - 1e-9))
    for n in range(steps):
        plate.step(min(cfg["dt_s"], cfg["end_time_s"] - plate.time_s))
        if (n + 1) % cfg["csv_every"] == 0 or n + 1 == steps:
            csv.row(plate)
    summary.update(steps=steps, headline=headline(plate))


def run_coupled(plate, cfg, out_dir, name, endpoint, summary):
    from fsi_participant import ROLE_STRUCTURE, Participant
    p = Participant(name, endpoint)
    try:
        p.set_role(ROLE_STRUCTURE)
        p.set_units_si()
        p.set_time_step(cfg["dt_s"])
        p.set_depth_m(plate.depth)
        p.set_mesh(plate.X, plate.V)
        p.initialize()
        plate.initial_acceleration()
        csv = TipCsv(os.path.join(out_dir, name + "_tip.csv"))
        csv.row(plate)
        checkpoint, steps = plate.state(), 0
        while p.coupling_ongoing():
            if p.requires_writing_checkpoint():
                checkpoint = plate.state()
            plate.set_body_force(p.read("body_force_density") + cfg["body_force"])
            dt = min(cfg["dt_s"], p.max_time_step())
            plate.step(dt)
            steps += 1
            p.write("displacements", plate.displacements())
            p.write("velocities", plate.velocities())
            window = p.window
            p.advance(dt)
            if p.requires_reading_checkpoint():
                plate.restore(checkpoint)
            elif p.window != window and p.window % cfg["csv_every"] == 0:
                csv.row(plate)
        p.finalize()
        csv.row(plate)
        summary.update(steps=steps, windows=p.window, wait_s=p.wait_time_s, headline=headline(plate))
    except BaseException as e:
        p.abort(str(e))
        raise


def run_dummy(doc_path, out_dir, name, endpoint, summary):
    """The analytic structure dummy of tests/dummies/dummy.cpp, in Python."""
    from fsi_participant import ROLE_STRUCTURE, Participant
    with open(doc_path, "rb") as f:
        doc = tomllib.load(f)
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
    a = ap.parse_args()
    t0 = time.monotonic()
    try:
        with open(a.scene, "rb") as f:
            doc = tomllib.load(f)
        coupled = "coupling" in doc
        dummy = "dummies" in doc and "structure" not in doc
        if not coupled and a.endpoint:
            raise SceneError(f"{a.scene}: --endpoint given but the scene has no [coupling] table")
        if not dummy:
            plate, cfg = read_plate_scene(a.scene, coupled)
    except (SceneError, OSError, tomllib.TOMLDecodeError) as e:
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
        from fsi_participant import CouplingError
    except ImportError as e:
        print(f"plate_participant: {e}", file=sys.stderr)
        return EXIT_RUNTIME
    try:
        if dummy:
            run_dummy(a.scene, a.out, a.name, a.endpoint, summary)
        elif coupled:
            run_coupled(plate, cfg, a.out, a.name, a.endpoint, summary)
        else:
            run_standalone(plate, cfg, a.out, a.name, summary)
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
