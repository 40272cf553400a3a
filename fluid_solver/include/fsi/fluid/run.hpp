// Fluid-only runs from a scene's [fluid] table: scene → FlowSolver → output, monitors, progress,
// part summary. A library class so that the coupled adapter can drive the same loop window by
// window (begin(), advance(dt) / run_until(t), finish()); the fsi-fluid main is a thin wrapper.
//
// Units: the fluid is nondimensional — lengths in L0, velocities in U0, times in L0/U0, pressure
// in ρ_f U0². [fluid.reference] gives L0 (m), U0 (m/s), ρ_f (kg/m³) for the coupled mode.
#pragma once
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <io/io.hpp>
#include <scene/scene.hpp>

#include "flow_solver.hpp"

namespace fsi::fluid {

// A bad input detected after parsing (e.g. a fixed Δt beyond the stability limit): exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Monitor {
  std::string name;
  std::string field;  // "u", "v", "p" or "vorticity"
  double x = 0, y = 0;
};

struct Reference {
  bool given = false;
  double length_m = 1, velocity_m_s = 1, density_kg_m3 = 1;
  double time_s() const { return length_m / velocity_m_s; }
  double pressure_pa() const { return density_kg_m3 * velocity_m_s * velocity_m_s; }
};

struct InitialCondition {
  std::string kind = "rest";  // "rest", "uniform" (u0, v0), "taylor_green", "manufactured"
  double u0 = 0, v0 = 0;
};

struct TimeControl {
  double dt = 0;        // fixed step (0: adaptive)
  std::string dt_where; // "file:line:col" of [fluid.time] dt (for the stability refusal)
  double cfl = 0;       // adaptive: safety factor on stable_dt()
  double end_time = 0;
  long max_steps = -1;  // stop after this many steps even before end_time (-1: no limit)
  bool force_dt = false;
  bool exact_end = true;  // shorten the last step to land on end_time (false: the last full step passes it)
};

struct OutputControl {
  double interval = 0;     // simulated time between VTK frames (0: first and last only)
  bool vtk = true;
  long monitor_every = 1;  // steps between CSV rows
};

// What the run checks against an analytic answer at the end (headline keys of the summary).
struct CaseCheck {
  std::string kind;  // "", "poiseuille", "taylor_green", "cavity_ghia", "manufactured"
  double x = 15.1;   // poiseuille: where the profile is checked
};

struct FluidSetup {
  FlowConfig flow;
  TimeControl time;
  OutputControl output;
  InitialCondition initial;
  CaseCheck check;
  Reference reference;
  std::vector<Monitor> monitors;
};

// Reads and validates [fluid] (calls finish() on every table it reads; [[fluid.body]] is left to
// the IBM factory). Throws scene::SceneError naming file:line:key.
FluidSetup read_fluid_scene(const scene::Table& fluid);

class FluidRun {
 public:
  // Builds the solver and the initial condition; throws InputError for a fixed Δt beyond the
  // stability limit unless time.force_dt.
  explicit FluidRun(FluidSetup setup, std::string name = "fluid");
  ~FluidRun();

  FlowSolver& solver() { return *solver_; }
  const FluidSetup& setup() const { return setup_; }
  // A coupled run's end (the coupler's windows x window, the fluid's time units): the progress
  // line's "t / end" from it, not from [fluid.time] end_time (call before begin() or resume()).
  void set_progress_end_time(double t_end) { progress_end_time_ = t_end; }
  void set_forcing(std::unique_ptr<ImmersedForcing> forcing);
  ImmersedForcing* forcing() const { return forcing_.get(); }

  // Output lifecycle. begin() writes frame 0 and opens the CSV; advance() takes one step (checks
  // finiteness and the CFL, writes monitors and frames when due); finish() writes the last frame
  // and the part summary with status "ok" or "failed".
  void begin(const std::filesystem::path& out_dir);
  double next_dt() const;  // the fixed Δt, or cfl · stable_dt()
  void advance(double dt);
  void run_until(double t_end);
  void finish(const std::string& status = "ok", const std::string& error = "");
  // Implicit coupling repeats a step until the coupler accepts it: with deferred output advance()
  // writes no monitors and frames, and write_step_output() writes those due after the accepted
  // step (so a frame shows the converged iterate; docs/fsi.md §6).
  void defer_output(bool on) { defer_output_ = on; }
  void write_step_output();

  // Checkpoint/restart (docs/reliability.md): the run's output bookkeeping at a step boundary,
  // and begin() for a run that continues from it (no frame 0; the CSV and the .pvd series go on
  // from where the checkpoint saw them). The solver's fields are saved and restored separately.
  struct Progressed {
    double next_output_t = 0, last_frame_t = -1, last_dt = 0, max_div = 0, max_div_rel = 0, step_wall_s = 0;
    int frame = 0;
    std::uint64_t csv_bytes = 0;
    std::string frames;  // PvdSeries::entries_text()
  };
  Progressed progressed() const;
  void resume(const std::filesystem::path& out_dir, const Progressed& state);

  // The whole standalone run; returns the process exit code (0, 1, 2 or 3, docs/conventions.md).
  int run(const std::filesystem::path& out_dir);

  // Headline figures of the case check (also in the summary).
  nlohmann::json headline() const;
  double sample(const std::string& field, double x, double y) const;  // monitors, bilinear
  // The scales of the output files: [fluid.reference], or 1 m, 1 m/s, 1 kg/m³ without it.
  OutputUnits output_units() const {
    return {setup_.reference.length_m, setup_.reference.velocity_m_s, setup_.reference.density_kg_m3};
  }

 private:
  void write_frame();
  void write_monitors();

  FluidSetup setup_;
  std::string name_;
  std::unique_ptr<FlowSolver> solver_;
  std::unique_ptr<ImmersedForcing> forcing_;
  std::filesystem::path out_;
  io::PvdSeries pvd_;
  io::CsvWriter csv_;
  std::vector<double> monitor_row_;
  double progress_end_time_ = -1;  // < 0: [fluid.time] end_time  // one monitors CSV row (reused: no allocation per step)
  std::unique_ptr<io::Progress> progress_;
  double next_output_t_ = 0;
  double last_frame_t_ = -1;
  int frame_ = 0;  // frames written (also when vtk = false: the forcing's own output counts them)
  double last_dt_ = 0;
  double max_div_ = 0, max_div_rel_ = 0;
  double step_wall_s_ = 0;
  bool begun_ = false;
  bool defer_output_ = false;
};

}  // namespace fsi::fluid
