// fsi-beam: the scene section `[structure] solver = "beam"`, the output files, and the standalone run.
// The beam core (fsi/beam/beam.hpp) knows nothing of scenes, files or messages; this layer does.
#pragma once
#include <io/io.hpp>
#include <scene/scene.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "fsi/beam/beam.hpp"

namespace fsi::beam_app {

// A point whose motion the run reports (`[[structure.watch]]`): it rides rigidly on the
// cross-section of the centreline node nearest to it.
struct Watch {
  std::string name;
  beam::Vec2 point_m = beam::Vec2::Zero();
};

// The coupled beam's default spectral radius at ωΔt → ∞ (generalised-α, Chung & Hulbert 1993):
// asymptotic annihilation. Second order still; at the flag's modes (ωΔt ≈ 0.003 on FSI3) its
// numerical damping is negligible (docs/beam.md "Stability at ρ_s/ρ_f = 1").
inline constexpr double kCoupledRhoInf = 0.0;

// `[structure.coupling]`, the keys of the peridynamics participant's table (docs/fsi.md §2) that a
// beam can honour; the stabilisations it does not implement are refused unless zero.
struct CouplingOptions {
  bool linear_load = false;          // load_hold = "linear": ramp from the previous window's load
  bool window_mean_velocity = true;  // write (u_{k+1} − u_k)/Δt_w, else the instantaneous velocity
  std::string tip_watch;             // the watch reported as `tip` (default: the first, else the tip)
  double stats_fraction = 0.5;       // tip statistics over the last fraction of the run
  double max_displacement_m = 0.0;   // divergence guard; 0: the beam's length
  double frame_interval_s = -1.0;    // ParaView frames; < 0: not given ([structure.output] decides)
};

struct BeamScene {
  std::string vocabulary = "beam";   // "beam" (docs/beam.md) or "peridynamics" (a PD scene read as a beam)
  std::vector<std::string> ignored;  // peridynamics keys read but meaningless for a beam (lattice numerics)
  std::vector<Watch> watches;
  CouplingOptions coupling;
  beam::Geometry geometry;
  beam::Material material;
  beam::Damping damping;
  int elements = 20;
  std::string analysis = "dynamic";      // "dynamic" | "static"
  std::string scheme = "newmark";        // "newmark" | "generalized-alpha"
  double rho_inf = 1.0;
  double dt_s = 0.0, end_time_s = 0.0;   // dynamic
  int load_steps = 10;                   // static
  beam::Vec2 tip_force_N = beam::Vec2::Zero();
  beam::Vec2 uniform_load_N_m = beam::Vec2::Zero();
  beam::Vec2 body_force_N_m3 = beam::Vec2::Zero();  // on the surface points (the coupling path)
  beam::Vec2 gravity_m_s2 = beam::Vec2::Zero();     // [structure] gravity_m_s2 (already in body_force_N_m3 as ρ_s g)
  double release_time_s = std::numeric_limits<double>::infinity();  // loads removed from this time on
  bool initial_static = false;           // start from the static equilibrium under the loads
  double frame_interval_s = 0.0;         // 0: first and last frame only
  int csv_every = 1;                     // CSV row every N steps
  bool vtp = true;

  beam::Integrator integrator() const;
};

// Reads `[structure]` (solver must be "beam") and its sub-tables; finish() on each, so typos are
// refused with file:line:key. `coupled` relaxes what the coupler decides (end time).
// A `[structure]` written for the peridynamics participant (it has `spacing_m`) is read by
// read_peridynamics_scene instead, so a coupled scene swaps solvers by its `solver` key alone.
BeamScene read_beam_scene(const scene::Table& structure, bool coupled);

// The peridynamics vocabulary (structure_solver/src/scene_config.cpp, docs/fsi.md §2) read as a
// beam: one rectangle `[[structure.geometry.shapes]]` and one clamp `[[structure.boundary]]` that
// covers one end of it across its whole width give the centreline (root on the clamp's inner
// edge, towards the free end), the length and the in-plane thickness; `thickness_m` (the PD's
// out-of-plane extent) is the depth; `dimension` chooses the modulus (plane_strain: E/(1−ν²) with
// ν = 1/4, plane_stress: E, as bond-based PD fixes ν); `damping_kg_m3_s` is c_d; `[structure.time]
// dt_s` the step; watches and `[structure.coupling]` as for the PD. Elements: max(20, ⌈4L/t⌉), so
// the outline is sampled at ≤ t/4 (the root gap t then exceeds 2.5 samples and a fluid sees the
// wetted outline as one open chain). Coupled runs only.
BeamScene read_peridynamics_scene(const scene::Table& structure, bool coupled);

// `[structure.coupling]` (both vocabularies).
CouplingOptions read_coupling_options(const scene::Table& structure);

// Displacement (m) of a watch point under the state d: rigid cross-section of the nearest node.
beam::Vec2 watch_displacement(const beam::BeamModel& model, const beam::Vec& d, const beam::Vec2& point_m);

// Everything one run writes: the .pvd series of the surface outline, DIR/<name>_tip.csv, and the
// values for the part summary.
class BeamOutput {
 public:
  struct Saved;
  // `resume`: continue the output of a checkpoint (restart) instead of starting it.
  BeamOutput(const BeamScene& sc, const beam::BeamModel& model, const std::filesystem::path& out_dir,
             const std::string& name, const Saved* resume = nullptr);
  // One CSV row (every csv_every steps) and a frame when due (force: always).
  void record(const beam::BeamSolver& s, int newton_iterations, bool force_frame = false);
  void frame(const beam::BeamSolver& s);
  // Headline and details for DIR/<name>.summary.json.
  void fill_summary(io::PartSummary& sum, const beam::BeamSolver& s) const;

  // Checkpoint/restart (docs/reliability.md): what the output carries from window to window; the
  // constructor continues from it (the CSV cut back to its length then, the .pvd to its frames).
  struct Saved {
    std::string frames;  // PvdSeries::entries_text()
    std::uint64_t csv_bytes = 0;
    double next_frame_t = 0.0, max_deflection = 0.0;
    std::vector<double> t_hist, defl_hist;
  };
  Saved saved() const;

 private:
  const BeamScene& sc_;
  const beam::BeamModel& model_;
  io::PvdSeries pvd_;
  io::CsvWriter csv_;
  double next_frame_t_ = 0.0;
  double max_deflection_ = 0.0;
  std::vector<double> t_hist_, defl_hist_;  // tip deflection history (dominant frequency)
  std::vector<beam::Vec2> x_, u_, w_, n_;
  std::vector<int> lines_;
};

// Build the model, solver and loads of a scene (shared by standalone and coupled runs).
struct BeamRun {
  std::unique_ptr<beam::BeamModel> model;
  std::unique_ptr<beam::BeamSolver> solver;
};
BeamRun make_run(const BeamScene& sc);
void apply_scene_loads(const BeamScene& sc, beam::BeamModel& model, double t_s);  // loads of time t_s
void set_scene_loads(const BeamScene& sc, beam::BeamModel& model, bool on);       // all on / all off

// Standalone run (no [coupling]): static solve or time loop to end_time_s. Returns the exit code.
int run_standalone(const BeamScene& sc, const std::filesystem::path& out_dir, const std::string& name,
                   io::PartSummary& summary);

}  // namespace fsi::beam_app
