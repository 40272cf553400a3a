// A structure-only run: the [structure] table of a scene → a PdModel with its boundary conditions,
// loads and initial fields → a time loop (or dynamic relaxation) with .vtp/.pvd frames, CSV watch
// points, the progress line and the part summary. `main` is a thin shell around this class; the
// coupled adapter builds the same RunConfig/PdModel and drives the model window by window.
#pragma once
#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <io/io.hpp>
#include <scene/scene.hpp>

#include "fsi/structure/analytic.hpp"
#include "fsi/structure/pd_model.hpp"

namespace fsi::structure {

struct Region {  // node selection by reference position
  enum class Kind { all, box, disk } kind = Kind::all;
  double lo[2]{0, 0}, hi[2]{0, 0}, center[2]{0, 0}, radius = 0;
};

struct BoundarySpec {
  enum class Type { clamp, displacement, velocity } type = Type::clamp;
  Region region;
  bool fix_x = true, fix_y = true;
  double value[2]{0, 0};  // m or m/s
  bool antisymmetric = false;  // clamp: u(x, y) = −u(2 plane_x − x, y) (PdModel::clamp_antisymmetric)
  double plane_x_m = 0;
};

struct LoadSpec {
  Region region;
  double body_force_N_m3[2]{0, 0};  // or, with total, the total force (N) spread over the nodes
  bool total = false;
};

struct WatchSpec {
  std::string name;
  double point_m[2]{0, 0};
  // fit = "linear" (the default): u at the point itself from a least-squares linear fit over the
  // nodes within 2Δx (the point may lie on the body's edge, half a cell beyond the last node);
  // "nearest": the nearest node's u, asked for explicitly (WatchProbe).
  bool linear_fit = true;
};

// Affine initial fields: u = u0 + G x, v = v0 + H x (e.g. the bar's u = εx: G = [[ε,0],[0,0]]).
struct InitialSpec {
  double u0[2]{0, 0}, grad_u[4]{0, 0, 0, 0}, v0[2]{0, 0}, grad_v[4]{0, 0, 0, 0};
};

// Headline checks against reference solutions.
struct BarCheck {  // seed eq. 4.16 at x; headline midpoint_error, period_error
  bool enabled = false;
  double strain = 0, length_m = 0, x_m = 0;
};
struct CantileverCheck {  // Timoshenko tip deflection; headline tip_deflection_error
  bool enabled = false;
  double length_m = 0, height_m = 0, tip_point_m[2]{0, 0};
  double load_N = 0;        // total end load (N) or uniform load per length (N/m)
  bool uniform = false;
  bool continuum_reference = false;  // also solve the 2D continuum (Q9 FE); end load only
};

struct RunConfig {
  PdConfig pd;
  std::vector<BoundarySpec> boundaries;
  std::vector<LoadSpec> loads;
  std::vector<WatchSpec> watches;
  InitialSpec initial;
  bool static_solve = false;       // adaptive dynamic relaxation instead of a time loop
  double static_tolerance = 1e-6;  // relative residual
  long static_max_iterations = 200000;
  bool static_linear = false;      // method = "linear": one sparse direct solve (PdModel::solve_linear_static)
  double dt_s = 0;                 // 0: dt_safety × stable dt
  std::string dt_where;            // "file:line:col" of [structure.time] dt_s (for the refusal)
  double dt_safety = 0.5;
  bool dt_safety_given = false;    // [structure.time] dt_safety in the scene (else a coupled run derives at 0.9)
  bool force_dt = false;           // allow dt beyond the stable bound
  // A coupled run (read_coupling_window): the coupler's window in s and [coupling] substeps (0: not
  // given), from which coupled_time_step() derives dt_s when [structure.time] dt_s is omitted.
  double coupling_window_s = 0;
  unsigned coupling_substeps = 0;
  std::string substeps_where;      // "file:line:col" of [coupling] substeps (for the refusal)
  double end_time_s = 0;
  long max_steps = 0;              // 0: from end_time
  int frames = 10;                 // .vtp frames over the run (0: none)
  long csv_every = 1;              // watch-point CSV row every N steps
  double max_stretch = 1.0;        // |s| beyond this is a numerical failure (exit 3)
  long check_every = 100;
  double statistics_from_s = -1;   // watch mean/amplitude/frequency over t >= this (< 0: the second half)
  double gravity_m_s2[2]{0, 0};    // b = ρ_s g on every node
  BarCheck bar;
  CantileverCheck cantilever;
};

// Read and validate the [structure] table (solver = "peridynamics"); relative paths are resolved
// against `scene_dir`. Throws scene::SceneError naming file:line:key.
RunConfig read_run_config(const scene::Table& structure, const std::filesystem::path& scene_dir);

// The window the coupler fixes, read from the scene's root where it is known: the fluid's step
// [fluid.time] dt in s (x T0 = [fluid.reference] length_m / velocity_m_s), and [coupling] substeps.
// Leaves cfg.coupling_window_s = 0 where the scene does not give them (another fluid participant).
void read_coupling_window(const scene::Table& root, RunConfig& cfg);

// The coupled structure's step. [structure.time] dt_s when given; else, with the window known,
// N = [coupling] substeps or the fewest steps per window within the stability limit,
// N = ceil(window / (dt_safety x stable_s)) (dt_safety 0.9 unless the scene gives it), and
// dt_s = window / N, so the coupler's ratio check holds by construction. `substeps` gets N (0
// when dt_s is not derived); no window: dt_safety x stable_s, as a standalone run.
double coupled_time_step(const RunConfig& cfg, double stable_s, unsigned& substeps);
inline constexpr double coupled_dt_safety = 0.9;  // the shipped flap's 0.90 of the limit (configs/flap_re125_c1e5.toml)

// Apply the boundary conditions, loads and initial fields of `cfg` to a model made from cfg.pd.
std::vector<int> select_nodes(const PdModel& model, const Region& r);
// with_gravity: also b = ρ_s g (cfg.gravity_m_s2) on every node; the coupled adapters pass false and
// add it to the coupler's load themselves (InterfaceLoad::set_uniform_load).
void apply_setup(PdModel& model, const RunConfig& cfg, bool with_gravity = true);

// The displacement at a watch point X_p, for every peridynamic watch (standalone and coupled, any
// model): u(X_p) = a of the least-squares fit u ≈ a + B (X − X_p) over the nodes within 2Δx of X_p,
// exact for an affine field u = u0 + G X (docs/benchmarks-csm.md). The nearest node's u only where
// the fit is ill-conditioned (fewer than three nodes not on a line within 2Δx, e.g. a one-row bar,
// or a point off the body) or where the scene asks fit = "nearest"; `method` says which.
struct WatchProbe {
  enum class Method { least_squares, nearest_node };
  Method method = Method::nearest_node;
  std::vector<int> nodes;
  std::vector<double> weight;  // u(X_p) = Σ_k w_k u(node_k); the same weights give v(X_p)
  int nearest = -1;
  double point_m[2]{0, 0};     // the requested point X_p
  double fit_radius_m = 0;     // 2Δx (0: nearest node)
  std::array<double, 2> displacement_m(const PdModel& m) const;
  std::array<double, 2> velocity_m_s(const PdModel& m) const;
  const char* method_name() const { return method == Method::least_squares ? "least_squares" : "nearest_node"; }
  // point_m (the requested point), method, fit_nodes, fit_radius_m, node and node_m (the nearest node)
  nlohmann::json describe(const PdModel& m) const;
};
WatchProbe make_watch_probe(const PdModel& model, const WatchSpec& w);

// Refused time step (exit 2 by convention: the scene asks for it).
class TimeStepRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class StructureRun {
 public:
  StructureRun(RunConfig cfg, std::filesystem::path out_dir, std::string name = "structure");
  // Runs to the end; writes frames, CSV and fills the summary (caller writes it). Throws
  // TimeStepRefused, NumericalFailure or std::exception on failure.
  void run();
  PdModel& model() { return *model_; }
  const RunConfig& config() const { return cfg_; }
  nlohmann::json& summary() { return summary_.data; }
  io::PartSummary& part_summary() { return summary_; }
  double dt_used_s() const { return dt_; }

 private:
  void write_frame();
  void record_watch();
  RunConfig cfg_;
  std::filesystem::path out_;
  std::string name_;
  std::unique_ptr<PdModel> model_;
  io::PvdSeries pvd_;
  io::CsvWriter csv_;
  io::PartSummary summary_;
  std::vector<WatchProbe> probes_;
  std::vector<std::vector<double>> watch_t_, watch_ux_, watch_uy_;  // for the statistics
  std::vector<double> row_;
  double dt_ = 0;
  // bar check
  int bar_node_ = -1;
  double bar_max_err_ = 0, bar_prev_u_ = 0, bar_prev_t_ = 0;
  std::vector<double> bar_down_crossings_;
  std::unique_ptr<BarSeriesAt> bar_series_;
};

}  // namespace fsi::structure
