// fsi-beam: the scene section `[structure] solver = "beam"`, the output files, and the standalone run.
// The beam core (fsi/beam/beam.hpp) knows nothing of scenes, files or messages; this layer does.
#pragma once
#include <io/io.hpp>
#include <scene/scene.hpp>

#include <filesystem>
#include <memory>
#include <string>

#include "fsi/beam/beam.hpp"

namespace fsi::beam_app {

struct BeamScene {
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
  double release_time_s = std::numeric_limits<double>::infinity();  // loads removed from this time on
  bool initial_static = false;           // start from the static equilibrium under the loads
  double frame_interval_s = 0.0;         // 0: first and last frame only
  int csv_every = 1;                     // CSV row every N steps
  bool vtp = true;

  beam::Integrator integrator() const;
};

// Reads `[structure]` (solver must be "beam") and its sub-tables; finish() on each, so typos are
// refused with file:line:key. `coupled` relaxes what the coupler decides (end time).
BeamScene read_beam_scene(const scene::Table& structure, bool coupled);

// Everything one run writes: the .pvd series of the surface outline, DIR/<name>_tip.csv, and the
// values for the part summary.
class BeamOutput {
 public:
  BeamOutput(const BeamScene& sc, const beam::BeamModel& model, const std::filesystem::path& out_dir,
             const std::string& name);
  // One CSV row (every csv_every steps) and a frame when due (force: always).
  void record(const beam::BeamSolver& s, int newton_iterations, bool force_frame = false);
  void frame(const beam::BeamSolver& s);
  // Headline and details for DIR/<name>.summary.json.
  void fill_summary(io::PartSummary& sum, const beam::BeamSolver& s) const;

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
