// What a kind of peridynamic body adds to the one coupled loop (coupled.cpp), as a LAMMPS fix adds
// to the time integration: its [structure.coupling] keys, its model set-up, how the coupler's load
// enters its step, its rows per accepted window, its checkpoint records and, for a body that
// breaks, the changes of its wetted interface. Two kinds, chosen by make_body_hooks:
//   - an intact body (intact_body.cpp): the load held or interpolated over the window
//     (InterfaceLoad), the surface filter, the fictitious mass and damping, the watch CSV and the
//     tip statistics;
//   - a body that breaks (coupled_fracture.cpp, docs/fracture.md "Coupled fracture"), when the
//     scene asks for fracture: bond breaking, pre-cracks, contact, fragments, the interface with
//     the crack faces re-announced when cracks change it.
// Units SI (m, s, N/m^3).
#pragma once
#include <participant/participant.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "checkpoint/checkpoint.hpp"
#include "fsi/structure/structure_run.hpp"

namespace fsi::structure::adapter {

// [structure.coupling] keys of every coupled body (docs/fsi.md §2).
struct CouplingOptions {
  double frame_interval_s = 0;       // 0: about 20 frames over the run
  std::string tip_watch;             // the watch point reported first (default: the first)
  double max_displacement_m = 0;     // divergence guard; 0: the body's default
  long check_every = 1;              // windows between the finiteness / stretch checks
  bool window_mean_velocity = true;  // write (u_{k+1} - u_k)/dt_window: filters sub-window vibrations
};

// What the loop carries from one window to the next; every body's checkpoint holds it.
struct LoopRecord {
  double next_frame_t = 0;
  std::int64_t windows_done = 0, iterations_total = 0, iterations_max = 0;
  std::string frames;  // the .pvd series
};

// What the hooks learn at the start-up: the scene, the outputs' place, the coupler's window.
struct LoopContext {
  const RunConfig& cfg;
  const CouplingOptions& opt;
  const std::filesystem::path& out;
  const std::string& name;
  double window_s = 0;
  bool resumed = false;
};

// An accepted window as the hooks see it.
struct AcceptedWindow {
  unsigned window = 0, iterations = 0;
  long windows_done = 0;
  std::span<const double> ux_m, uy_m;  // the interface's displacements at the window's end
};

class BodyHooks {
 public:
  virtual ~BodyHooks() = default;

  // ---- scene ----
  virtual void read_options(const scene::Table& coupling) = 0;  // its [structure.coupling] keys
  virtual void read_scene(const scene::Table&) {}                // [structure] tables of its own
  virtual void adjust(const scene::Table& st, RunConfig& cfg) = 0;  // before the model is built
  virtual void set_up(const scene::Table& st, PdModel& m, std::span<const int> constrained) = 0;
  // The step derived when dt_s is omitted comes from stable_dt_s (the conservative bound); a
  // scene's dt_s is refused beyond stability_limit_dt_s (the integrator's own limit).
  virtual double stable_dt_s(const PdModel& m) const { return m.stable_dt(); }
  virtual double stability_limit_dt_s(const PdModel& m) const { return m.stable_dt_spectral(); }
  virtual std::string stable_dt_limit() const { return "2/ω_max of the lattice"; }  // what bounds it (messages)

  // ---- restart (the checkpoint's records after the model's, in the body's own order) ----
  virtual LoopRecord restore(checkpoint::Reader& r, PdModel& m) = 0;
  virtual void save(checkpoint::Writer& w, const PdModel& m, const LoopRecord& loop) const = 0;

  // ---- initialize ----
  virtual void initialize(const PdModel&, std::span<const int> /*constrained*/, bool /*resumed*/) {}
  virtual const std::vector<int>& interface() const = 0;  // the wetted nodes the coupler has now
  virtual bool body_surface() const { return false; }     // interface_points(..., body_surface)

  // ---- start-up: outputs opened or resumed, the load's state, the guards ----
  virtual void start(const PdModel& m, const LoopContext& c) = 0;
  virtual std::string resume_note() const { return ""; }  // added to "resuming at window ..."

  // ---- every window ----
  virtual void read_load(const PdModel& m, std::span<const fsi::Vec2> b_N_m3) = 0;
  // one sub-step of dt ending at fraction theta of the window, the load applied
  virtual void step(PdModel& m, double dt_s, double theta) = 0;
  // the motion written to the coupler from the raw interleaved x,y (a filter, or a copy)
  virtual void smooth(std::span<const double> in_xy, std::span<double> out_xy) const {
    std::copy(in_xy.begin(), in_xy.end(), out_xy.begin());
  }
  virtual void on_window_repeated() {}  // the model's state was restored (implicit iteration)
  virtual void after_window(PdModel& m, const AcceptedWindow& w) = 0;  // guards and rows
  // after the window's checkpoint: true when interface() changed and must be re-announced
  virtual bool remesh(const PdModel&, fsi::Participant&) { return false; }

  // ---- output ----
  virtual void frame_fields(const PdModel&, std::vector<double>& /*scratch*/, std::vector<io::VtkArray>&) const {}
  virtual bool final_frame_due(const io::PvdSeries&, double /*t_s*/) const { return true; }
  virtual void summarize(const PdModel& m, const RunConfig& cfg, nlohmann::json& data, nlohmann::json& headline) const = 0;
};

// The hooks of the scene's body: a body that breaks when [structure] breaks bonds or uses a
// fracture key (precrack, contact, fragments, [structure.fracture]), else an intact one.
bool scene_asks_for_fracture(const scene::Scene& scene);
std::unique_ptr<BodyHooks> make_intact_body();
std::unique_ptr<BodyHooks> make_fracture_hooks();

}  // namespace fsi::structure::adapter
