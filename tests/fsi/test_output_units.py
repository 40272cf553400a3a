#!/usr/bin/python3
"""Issue 20: one unit system in every output file, and the figures a person reads.

A short copy of configs/flap_coarse_test.toml (the demo's flap on coarse grids: fluid h = 0.05 L0,
L0 = 1 cm, T0 = 0.5 s) runs through fsi-launch with frames every 15 ms. Its .pvd series are then
read with Python's XML parser (scripts/fsi_output.py) and must overlay as written:
  - the fluid's, the markers' and the structure's frame times are the same seconds, and equal the
    coupled windows' times (coupling.csv time_s), not the fluid's T0 units;
  - the fluid grid spans the channel in metres (lx = 4.5 L0 = 45 mm, ly = 15 mm);
  - every IBM marker lies on the structure's deformed surface: within one fluid cell (0.5 mm) of a
    structure node of the frame at the same time (a marker set in L0 would be 100x off);
  - the fluid's speed is that of the inflow in m/s (u_max = 1.5 U0 = 0.03 m/s, so the largest
    |u| lies between 0.02 and 0.1 m/s), and the structure's displacement_m array at its last
    frame, fitted linearly over the nodes within 2 spacings of the watch point, equals the watch
    point's displacement in structure_watch.csv;
  - array names carry units and are the same across solvers (displacement_m, velocity_m_s);
  - the CSVs are SI with the unit in every column name: fluid_interface.csv, fluid_bodies.csv and
    fluid_monitors.csv (a probe upstream of the flap is added to the scene) are on the structure's
    time axis in s (structure_watch.csv, coupling.csv), the probe reads the inflow in m/s, the
    interface force in N/m times the 1 m depth is the structure's load in N, the bodies CSV holds
    the interface CSV's drag at each window, and the summary's drag/lift (N/m) are those columns'
    (max + min)/2 over the statistics window;
  - the summary reports no frequency (null, with the threshold) for the tip's ripple below the
    threshold, and the fluid's progress line ends at the coupled run's end (windows x window =
    0.045 s), not at [fluid.time] end_time (20 T0 = 10 s in the shortened scene);
  - the same scene without [structure.time] dt_s and [coupling] substeps runs with the structure's
    step derived from its stability limit (29 steps per window, printed) and the coupler accepts it.
Then scripts/plot_run.py must write flow.png, flow.gif, flap_tip.png, forces.png, coupling.png and
timing.png from that folder. No empty folders are left in it.
Usage: test_output_units.py BIN_DIR SOURCE_DIR
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

BIN, SRC = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(SRC, "scripts"))
import fsi_output as fo  # noqa: E402

L0, T0 = 1.0e-2, 0.5


def scene_text():
    with open(os.path.join(SRC, "configs", "flap_coarse_test.toml")) as f:
        text = f.read()
    edits = [("windows = 200", "windows = 30"),                    # 45 ms
             ("interval = 0.0 ", "interval = 0.03 "),              # fluid frames every 0.03 T0 = 15 ms
             ("frame_interval_s = 0.3", "frame_interval_s = 0.015"),
             ("startup_time = 3.0", "startup_time = 0.3"),
             ("end_time_s = 0.3", "end_time_s = 0.045")]
    for a, b in edits:
        assert text.count(a) == 1, f"flap_coarse_test.toml changed: '{a}'"
        text = text.replace(a, b)
    # a probe of u upstream of the flap (x = 0.5 L0, mid-height): fluid_monitors.csv
    assert "\n[fluid.output]\n" in text
    text = text.replace("\n[fluid.output]\n", '\n[[fluid.monitor]]\nname = "u_inflow"\nfield = "u"\nx = 0.5\ny = 0.75\n'
                        "\n[fluid.output]\n", 1)
    return text


class OutputUnits(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="fsi_units_")
        scene = os.path.join(cls.work, "scene.toml")
        with open(scene, "w") as f:
            f.write(scene_text())
        cls.out = os.path.join(cls.work, "out")
        r = subprocess.run([os.path.join(BIN, "fsi-launch"), scene, "--out", cls.out, "--bin-dir", BIN, "--root", SRC,
                            "--timeout", "300"], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
        cls.log = r.stdout + r.stderr

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def series(self, name):
        return fo.read_pvd(os.path.join(self.out, name + ".pvd"))

    def test_series_share_one_time_axis_in_seconds(self):
        fluid, markers, structure = self.series("fluid"), self.series("fluid_markers"), self.series("structure")
        self.assertGreaterEqual(len(fluid), 3)
        tf = np.array([t for t, _ in fluid])
        np.testing.assert_allclose(tf, [t for t, _ in markers], rtol=0, atol=1e-12)
        ts = np.array([t for t, _ in structure])
        for t in tf:  # every fluid frame has a structure frame at the same second
            self.assertLess(np.min(np.abs(ts - t)), 1e-9, f"no structure frame at t = {t} s (have {ts})")
        window_t = fo.read_csv(os.path.join(self.out, "coupling.csv"))["time_s"]
        for t in tf[1:]:
            self.assertLess(np.min(np.abs(window_t - t)), 1e-9, f"fluid frame at t = {t}: not a window's time in s")
        self.assertAlmostEqual(tf[-1], 30 * 1.5e-3, places=9)
        for t, path in fluid + structure:  # the TimeValue inside each frame: the same seconds
            self.assertAlmostEqual(fo.read_vtk(path).time, t, delta=1e-12)

    def test_fluid_grid_and_speed_in_si(self):
        f = fo.read_vtk(self.series("fluid")[-1][1])
        self.assertAlmostEqual(f.x_nodes[0], 0.0)
        self.assertAlmostEqual(f.x_nodes[-1], 4.5 * L0, places=12)
        self.assertAlmostEqual(f.y_nodes[-1], 1.5 * L0, places=12)
        self.assertEqual(sorted(f.cell_data), ["divergence_1_s", "pressure_Pa", "velocity_m_s"])
        self.assertEqual(sorted(f.point_data), ["vorticity_1_s"])
        speed = np.hypot(f.cell_data["velocity_m_s"][:, 0], f.cell_data["velocity_m_s"][:, 1])
        self.assertGreater(speed.max(), 0.02)
        self.assertLess(speed.max(), 0.1)

    def test_markers_lie_on_the_deformed_structure(self):
        structure = self.series("structure")
        for t, path in self.series("fluid_markers"):
            m = fo.read_vtk(path)
            s = fo.read_vtk(min(structure, key=lambda e: abs(e[0] - t))[1])
            self.assertIn("velocity_m_s", m.point_data)
            self.assertIn("force_on_fluid_N_m", m.point_data)
            d = np.sqrt(((m.points[:, None, :2] - s.points[None, :, :2]) ** 2).sum(-1)).min(axis=1)
            self.assertLess(d.max(), 0.05 * L0, f"a marker at t = {t} s is {d.max()} m from the structure")

    def test_structure_frames_are_deformed_and_match_the_watch_point(self):
        t, path = self.series("structure")[-1]
        s = fo.read_vtk(path)
        self.assertEqual(sorted(s.point_data), ["damage", "displacement_m", "velocity_m_s"])
        w = fo.read_csv(os.path.join(self.out, "structure_watch.csv"))
        k = int(np.argmin(np.abs(w["t_s"] - t)))
        self.assertLess(abs(w["t_s"][k] - t), 1e-9)
        u = s.point_data["displacement_m"]
        ref = s.points[:, :2] - u[:, :2]  # points are deformed: reference = points - displacement
        tip = fo.read_summary(self.out)["tip"]
        px, py = tip["point_m"]  # [[structure.watch]] A's requested point, on the flap's top face
        self.assertEqual((px, py), (0.0155, 0.01))
        self.assertEqual(tip["method"], "least_squares")
        # u(A) is the linear least-squares fit over the nodes within fit_radius_m (2 spacings) of A:
        # refit it here from the frame's nodes
        near = np.hypot(ref[:, 0] - px, ref[:, 1] - py) <= tip["fit_radius_m"] * (1 + 1e-9)
        self.assertEqual(int(near.sum()), tip["fit_nodes"])
        basis = np.column_stack([np.ones(near.sum()), ref[near, 0] - px, ref[near, 1] - py])
        fit_ux = np.linalg.lstsq(basis, u[near, 0], rcond=None)[0][0]
        self.assertGreater(abs(w["A_ux_m"][k]), 1e-9)  # the flap has moved
        self.assertAlmostEqual(fit_ux, w["A_ux_m"][k], delta=1e-6 * abs(w["A_ux_m"][k]) + 1e-15)

    def csv(self, name):
        return fo.read_csv(os.path.join(self.out, name))

    def test_every_csv_names_its_units(self):
        # a column is a count/index/coefficient or carries a unit suffix
        unitless = {"step", "window", "iterations", "residual", "nodes", "fragment_id", "anchored", "detached", "cd", "cl",
                    "damage", "broken_bonds"}
        units = ("_s", "_m", "_m_s", "_N", "_N_m", "_Pa", "_1_s", "_rad", "_rad_s", "_J", "_kg", "_Nm_m")
        csvs = [f for f in os.listdir(self.out) if f.endswith(".csv")]
        for name in ("fluid_interface.csv", "fluid_bodies.csv", "fluid_monitors.csv", "structure_watch.csv", "coupling.csv"):
            self.assertIn(name, csvs)
        for name in csvs:
            for col in self.csv(name):
                base = col.rsplit("_", 1)[-1] if col.endswith(("_cd", "_cl")) else col
                self.assertTrue(base in unitless or col.endswith(units), f"{name}: column '{col}' names no unit")
                self.assertFalse(col.endswith("_nd"), f"{name}: column '{col}' is in the fluid's units")

    def test_fluid_csvs_share_the_structures_time_axis_in_seconds(self):
        fi, st, cp = self.csv("fluid_interface.csv"), self.csv("structure_watch.csv"), self.csv("coupling.csv")
        self.assertEqual(len(fi["t_s"]), 30)
        np.testing.assert_allclose(fi["t_s"], st["t_s"], rtol=1e-9, atol=0)
        np.testing.assert_allclose(fi["t_s"], cp["time_s"], rtol=1e-9, atol=0)
        self.assertAlmostEqual(fi["t_s"][-1], 30 * 1.5e-3, places=12)
        window_t = np.concatenate([[0.0], cp["time_s"]])
        for name, c in (("fluid_bodies.csv", self.csv("fluid_bodies.csv")), ("fluid_monitors.csv", self.csv("fluid_monitors.csv"))):
            self.assertGreaterEqual(len(c["t_s"]), 2, name)
            self.assertAlmostEqual(c["t_s"][-1], 30 * 1.5e-3, places=12, msg=name)
            for t in c["t_s"]:  # every row at a window's end, in s (in T0 it would be 2x)
                self.assertLess(np.min(np.abs(window_t - t)), 1e-12, f"{name}: t_s = {t} is not a window's time in s")

    def test_fluid_csv_values_are_si(self):
        m = self.csv("fluid_monitors.csv")
        u = m["u_inflow_m_s"][1:]  # the probe upstream: the parabolic inflow (u_max 1.5 U0 = 0.03 m/s) in m/s, not in U0
        self.assertTrue(np.all((u > 0.01) & (u < 0.035)), u)
        fi, st = self.csv("fluid_interface.csv"), self.csv("structure_watch.csv")
        # the reaction: the structure's load in N = the fluid's force in N/m x 1 m depth (thickness_m)
        f = np.hypot(fi["force_on_structure_x_N_m"], fi["force_on_structure_y_N_m"]).max()
        self.assertGreater(f, 1e-4)  # loaded: ~ rho_f U0^2 L0 = 4e-3 N/m (in the fluid's units it would be ~ 1)
        self.assertLess(f, 1e-1)
        np.testing.assert_allclose(st["load_x_N"][1:], fi["force_on_structure_x_N_m"][1:], rtol=0, atol=1e-9 * f)
        np.testing.assert_allclose(fi["force_on_fluid_x_N_m"], -fi["force_on_structure_x_N_m"], rtol=1e-9, atol=0)
        # the bodies CSV holds the interface CSV's drag at each window (its last row there: the accepted iterate)
        b = self.csv("fluid_bodies.csv")
        last = {t: k for k, t in enumerate(b["t_s"])}
        for t, d in zip(fi["t_s"], fi["drag_N_m"]):
            k = min(last, key=lambda x: abs(x - t))
            self.assertLess(abs(k - t), 1e-12)
            self.assertAlmostEqual(b["drag_N_m"][last[k]], d, delta=1e-9 * abs(d))
        self.assertTrue(np.all(b["dt_s"] > 0) and np.all(b["dt_s"] <= 1.5e-3 * (1 + 1e-9)))  # steps in s, window 1.5 ms

    def test_summary_forces_match_the_csv(self):
        s = fo.read_summary(self.out)
        fi = self.csv("fluid_interface.csv")
        for key, col in (("drag", "drag_N_m"), ("lift", "lift_N_m")):
            h = s[key]
            self.assertEqual(h["unit"], "N/m")
            sel = fi["t_s"] >= h["from"] - 1e-12
            self.assertAlmostEqual(h["mean"], 0.5 * (fi[col][sel].max() + fi[col][sel].min()), delta=1e-8 * abs(h["mean"]))

    def test_no_frequency_below_the_ripple_threshold(self):
        # 45 ms: the tip has not oscillated twice, so no frequency anywhere is a number: null, never 0
        s = fo.read_summary(self.out)
        for key in ("tip", "u_x", "u_y", "drag", "lift"):
            h = s[key]
            self.assertIn("ripple_threshold", h, key)
            f = h["frequency_hz"]
            self.assertTrue(f is None or f > 0, f"{key}: frequency_hz = {f!r} (no frequency is null)")
            scale = abs(h["mean"]) if key == "tip" else max(abs(h["max"]), abs(h["min"]))
            if h["amplitude"] < h["ripple_threshold"] * scale:
                self.assertIsNone(f, f"{key}: a ripple of {h['amplitude']} on {scale} has a frequency")
        self.assertIsNone(s["tip"]["frequency_hz"])

    def test_progress_line_ends_at_the_coupled_end(self):
        lines = [ln for ln in self.log.splitlines() if "fluid: t = " in ln]
        self.assertTrue(lines, self.log[-2000:])
        self.assertIn("/ 0.045 s", lines[-1])  # windows x window, not [fluid.time] end_time = 20 T0 = 10 s

    def test_structure_step_derived_when_the_scene_omits_it(self):
        # issue 20 item 6: without [structure.time] dt_s and [coupling] substeps the PD participant
        # takes the fewest steps per window within 0.9 of its stability limit (dx/sqrt(E/rho) =
        # 5.77e-5 s here: 29 steps), and the coupler's ratio check accepts them
        text = re.sub(r"\nsubsteps = [^\n]*", "", scene_text(), count=1)
        text = re.sub(r"\ndt_s = [^\n]*", "", text, count=1)
        self.assertNotIn("\nsubsteps", text)
        scene = os.path.join(self.work, "derived.toml")
        with open(scene, "w") as f:
            f.write(text)
        out = os.path.join(self.work, "derived")
        r = subprocess.run([os.path.join(BIN, "fsi-launch"), scene, "--out", out, "--bin-dir", BIN, "--root", SRC,
                            "--timeout", "300"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        m = re.search(r"structure: dt_s = ([0-9.e+-]+) s = window ([0-9.e+-]+) s / (\d+) substeps \(derived", r.stdout + r.stderr)
        self.assertIsNotNone(m, (r.stdout + r.stderr)[-3000:])
        dt, window, n = float(m.group(1)), float(m.group(2)), int(m.group(3))
        self.assertEqual(n, 29)
        self.assertAlmostEqual(window, 1.5e-3, places=12)
        self.assertAlmostEqual(dt * n, window, delta=1e-12)
        self.assertLessEqual(dt, 0.9 * 1.0e-4 / (7340.0 / 2440.0) ** 0.5 * (1 + 1e-9))
        self.assertEqual(len(fo.read_csv(os.path.join(out, "structure_watch.csv"))["t_s"]), 30)

    def test_plots_and_no_empty_folders(self):
        r = subprocess.run(["/usr/bin/python3", os.path.join(SRC, "scripts", "plot_run.py"), self.out],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for name in ("flow.png", "flow.gif", "flap_tip.png", "forces.png", "coupling.png", "timing.png"):
            p = os.path.join(self.out, name)
            self.assertTrue(os.path.exists(p), f"{name} not written:\n{r.stdout}{r.stderr}")
            with open(p, "rb") as f:
                magic = f.read(6)
            self.assertIn(magic[:4], (b"\x89PNG", b"GIF8"), name)
        for root, dirs, files in os.walk(self.out):
            for d in dirs:
                self.assertTrue(os.listdir(os.path.join(root, d)), f"empty folder {os.path.join(root, d)}")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
