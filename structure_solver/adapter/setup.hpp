// Scene → model steps of the coupled peridynamics participant (coupled.cpp, for intact bodies
// and bodies that break alike): its checks, messages and exit codes (docs/conventions.md).
#pragma once
#include <optional>
#include <participant/participant.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "checkpoint/checkpoint.hpp"
#include "fsi/structure/structure_run.hpp"

namespace fsi::structure::adapter::setup {

using Clock = std::chrono::steady_clock;
using io::fmt;
using io::since;

// A coupled structure runs in time and takes its loads from the coupler.
inline void require_coupled_structure(const scene::Table& st, const RunConfig& cfg) {
  if (cfg.static_solve) st.fail("static", "a coupled structure runs in time; remove [structure.static]");
  if (!cfg.loads.empty()) st.fail("load", "a coupled structure gets its loads from the coupler; remove [[structure.load]]");
}

// Nodes held by the scene's boundary conditions (never part of the wetted interface).
inline std::vector<int> constrained_nodes(const PdModel& model, const RunConfig& cfg) {
  std::vector<int> constrained;
  for (const auto& b : cfg.boundaries) {
    const auto n = select_nodes(model, b.region);
    constrained.insert(constrained.end(), n.begin(), n.end());
  }
  return constrained;
}

// The structure's step: the scene's dt_s, or derived from the stable step `stable_s` and the
// coupling window (coupled_time_step: window / N, printed by make_participant); beyond the
// stability limit (`limit_s()`, evaluated only when the step exceeds stable_s) refused unless
// force_dt. `limit` names what bounds it (in the message).
template <class Limit>
double structure_dt(const RunConfig& cfg, double stable_s, Limit limit_s, const std::string& limit = "") {
  unsigned n = 0;
  const double dt_s = coupled_time_step(cfg, stable_s, n);
  if (dt_s > stable_s) stable_s = std::max(stable_s, double(limit_s()));
  if (n > 0 && cfg.coupling_substeps > 0 && dt_s > stable_s && !cfg.force_dt)
    throw TimeStepRefused((cfg.substeps_where.empty() ? "" : cfg.substeps_where + ": ") + "coupling.substeps = " + std::to_string(n) + " gives the structure dt_s = window " + fmt(cfg.coupling_window_s) +
                          " s / " + std::to_string(n) + " = " + fmt(dt_s) + " s, beyond its stable time step " + fmt(stable_s) + " s" +
                          (limit.empty() ? "" : " (" + limit + ")") + ": raise substeps to at least " +
                          std::to_string(unsigned(std::ceil(cfg.coupling_window_s / stable_s))) + " or omit it (derived)");
  if (dt_s > stable_s && !cfg.force_dt)
    throw TimeStepRefused((cfg.dt_where.empty() ? "" : cfg.dt_where + ": ") + "structure.time.dt_s = " + fmt(dt_s) + " s exceeds the stable time step " + fmt(stable_s) +
                          " s" + (limit.empty() ? "" : " (" + limit + ")") + ": lower dt_s or set force_dt = true");
  return dt_s;
}

// [structure.coupling] tip_watch must name one of the [[structure.watch]] points.
inline void require_tip_watch(const scene::Table& st, const std::string& tip_watch, const RunConfig& cfg) {
  if (tip_watch.empty()) return;
  for (const auto& w : cfg.watches)
    if (w.name == tip_watch) return;
  st.fail("coupling", "tip_watch = '" + tip_watch + "' names no [[structure.watch]]");
}

// Inside `catch (...)` of the set-up: the exit code and message of the exception in flight
// (2 bad scene or refused step, 1 anything else).
inline std::pair<int, std::string> setup_failure(const std::string& scene_path) {
  try {
    throw;
  } catch (const scene::SceneError& e) {
    return {2, e.what()};
  } catch (const TimeStepRefused& e) {
    return {2, e.what()};
  } catch (const std::invalid_argument& e) {
    return {2, std::string(e.what()) + " (" + scene_path + ")"};
  } catch (const std::exception& e) {
    return {1, e.what()};
  }
}

// The participant's way out on a failure: the message on stderr and DIR/<name>.summary.json with
// "failed" (a --check run writes nothing). fail(code, message) returns the exit code.
class Failure {
 public:
  Failure(io::PartSummary& summary, std::string out_dir, std::string name, bool check)
      : summary_(summary), out_dir_(std::move(out_dir)), name_(std::move(name)), check_(check) {}
  int operator()(int code, const std::string& msg) const {
    std::cerr << "fsi-structure: " << msg << "\n";
    if (!check_) {
      try {
        std::filesystem::create_directories(out_dir_);
        summary_.write(out_dir_, name_, "failed", msg, since(start_));
      } catch (...) {
      }
    }
    return code;
  }
  double elapsed_s() const { return since(start_); }
  // Inside `catch (...)` of the set-up (setup_failure): 2 bad scene or refused step, 1 else.
  int set_up_failed(const std::string& scene_path) const {
    const auto [code, message] = setup_failure(scene_path);
    return (*this)(code, message);
  }

 private:
  io::PartSummary& summary_;
  std::string out_dir_, name_;
  bool check_;
  Clock::time_point start_ = Clock::now();
};

// SIGTERM/SIGINT: the participant stops at its next poll (Participant::request_stop, async-signal-safe).
extern "C" inline void on_stop_signal(int) { fsi::Participant::request_stop(); }
inline void install_stop_signals() {
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
}

// The [structure] table of a coupled scene (fsi-structure --endpoint needs [coupling]).
inline scene::Table coupled_structure_table(const scene::Table& root) {
  if (!root.has("coupling"))
    root.fail("structure", "fsi-structure --endpoint needs a scene with a [coupling] table (or run it without --endpoint)");
  return root.sub("structure");
}

inline std::string missing_endpoint_message(const std::string& scene_path) {
  return scene_path + ": the scene has [coupling]; run it with ./fsi run (needs --endpoint)";
}

// The watch points, the tip (tip_watch) first, each with its probe (u at the requested point by the
// least-squares fit, WatchProbe); their CSV columns (NAME_ux_m, NAME_uy_m) are appended to `columns`.
struct WatchPoints {
  std::vector<WatchSpec> specs;
  std::vector<WatchProbe> probes;
};
inline WatchPoints watch_points(const PdModel& m, const RunConfig& cfg, const std::string& tip_watch,
                                std::vector<std::string>& columns) {
  WatchPoints w{cfg.watches, {}};
  if (!tip_watch.empty())
    std::stable_partition(w.specs.begin(), w.specs.end(), [&](const WatchSpec& s) { return s.name == tip_watch; });
  for (const auto& s : w.specs) {
    w.probes.push_back(make_watch_probe(m, s));
    for (const char* c : {"_ux_m", "_uy_m"}) columns.push_back(s.name + c);
  }
  return w;
}

// The coupled body's participant: SI units, its step and its depth declared (mesh next).
inline std::unique_ptr<fsi::Participant> make_participant(const std::string& name, const std::string& endpoint,
                                                          double dt_s, const RunConfig& cfg) {
  if (!(cfg.dt_s > 0) && cfg.coupling_window_s > 0)  // derived (structure_dt): say so
    std::fprintf(stderr, "%s: dt_s = %.10g s = window %.6g s / %.0f substeps (%s)\n", name.c_str(), dt_s, cfg.coupling_window_s,
                 std::round(cfg.coupling_window_s / dt_s),
                 cfg.coupling_substeps > 0 ? "[coupling] substeps"
                                           : (std::string("derived: the fewest steps within ") +
                                              fmt(cfg.dt_safety_given ? cfg.dt_safety : coupled_dt_safety) + " of the stability limit")
                                                 .c_str());
  auto p = std::make_unique<fsi::Participant>(name, endpoint);
  p->set_role(fsi::Role::Structure);
  p->set_units(fsi::UnitSystem::si());
  p->set_time_step(dt_s);
  p->set_depth_m(cfg.pd.dimension == Dimension::chain_1d ? 1.0 : cfg.pd.thickness_m);
  return p;
}

// After initialize(): the coupler's window must be its sub-step count times dt_s.
inline void require_window(const fsi::Participant& p, double dt_s) {
  const unsigned N = p.substeps();
  const double window_s = p.window_length();
  if (std::abs(N * dt_s - window_s) > 1e-9 * window_s)
    throw fsi::CouplingError("the coupler's window " + fmt(window_s) + " s is not " + std::to_string(N) + " steps of " +
                             fmt(dt_s) + " s");
}

// The body's largest extent (reference configuration), the divergence guards' scale.
inline double body_extent(const PdModel& m) {
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (int k = 0; k < m.num_nodes(); ++k) {
    lo[0] = std::min(lo[0], m.ref_x(k)), hi[0] = std::max(hi[0], m.ref_x(k));
    lo[1] = std::min(lo[1], m.ref_y(k)), hi[1] = std::max(hi[1], m.ref_y(k));
  }
  return std::max(hi[0] - lo[0], hi[1] - lo[1]);
}

// Inside `catch (...)` of the coupled loop: the coupler is told (unless the coupling itself
// failed), the summary gets `windows_done`, and the exit code is 4 coupling, 3 numerical, 1 else.
inline int loop_failure(fsi::Participant* p, nlohmann::json& summary_data, long windows_done, const Failure& fail) {
  summary_data["windows_done"] = windows_done;
  try {
    throw;
  } catch (const fsi::CouplingError& e) {
    return fail(4, e.what());
  } catch (const NumericalFailure& e) {
    if (p) p->abort(std::string("fsi-structure: numerical failure: ") + e.what());
    return fail(3, std::string("numerical failure: ") + e.what());
  } catch (const std::exception& e) {
    if (p) p->abort(std::string("fsi-structure: ") + e.what());
    return fail(1, e.what());
  }
}

// ---- checkpoint/restart (docs/reliability.md "Checkpoint/restart") ----------------------------
// The model's full state as records "pd.*" (positions follow from the displacements; Verlet
// needs the accelerations, the bond flags record the damage and the cracks).
inline void save_pd_state(checkpoint::Writer& w, const PdState& s) {
  w.number("pd.time_s", s.time_s);
  w.integer("pd.steps", s.steps);
  w.numbers("pd.ux", s.ux), w.numbers("pd.uy", s.uy), w.numbers("pd.vx", s.vx), w.numbers("pd.vy", s.vy);
  w.numbers("pd.ax", s.ax), w.numbers("pd.ay", s.ay);
  w.numbers("pd.rhs_prev_u_x", s.rhs_prev_u_x), w.numbers("pd.rhs_prev_u_y", s.rhs_prev_u_y);
  w.numbers("pd.rhs_prev_v_x", s.rhs_prev_v_x), w.numbers("pd.rhs_prev_v_y", s.rhs_prev_v_y);
  w.integer("pd.bond_offsets", std::int64_t(s.intact.size()));
  for (const auto& b : s.intact) w.bytes("pd.intact", b);
  w.integer("pd.accel_valid", s.accel_valid);
}

inline void load_pd_state(checkpoint::Reader& r, PdModel& m) {
  const PdState cur = m.save_state();  // the sizes this model needs
  PdState s;
  s.time_s = r.number("pd.time_s");
  s.steps = r.integer("pd.steps");
  const std::size_t ns = cur.ux.size();
  s.ux = r.numbers("pd.ux", ns), s.uy = r.numbers("pd.uy", ns), s.vx = r.numbers("pd.vx", ns), s.vy = r.numbers("pd.vy", ns);
  s.ax = r.numbers("pd.ax", cur.ax.size()), s.ay = r.numbers("pd.ay", cur.ay.size());
  s.rhs_prev_u_x = r.numbers("pd.rhs_prev_u_x", cur.rhs_prev_u_x.size());
  s.rhs_prev_u_y = r.numbers("pd.rhs_prev_u_y", cur.rhs_prev_u_y.size());
  s.rhs_prev_v_x = r.numbers("pd.rhs_prev_v_x", cur.rhs_prev_v_x.size());
  s.rhs_prev_v_y = r.numbers("pd.rhs_prev_v_y", cur.rhs_prev_v_y.size());
  if (std::size_t(r.integer("pd.bond_offsets")) != cur.intact.size()) r.fail("written for a model with another horizon (bond offsets)");
  for (const auto& b : cur.intact) s.intact.push_back(r.bytes("pd.intact", b.size()));
  s.accel_valid = r.integer("pd.accel_valid") != 0;
  m.restore_state(s);
}

// The checkpoint policy of a coupled run ([coupling] checkpoint_every) and the scene hash its
// checkpoints are tied to; with `restart_window` >= 0 also opens that window's checkpoint, loads
// the model's state from it (a checkpoint of another model is refused before the coupling
// starts) and returns `load_rest(reader)`: what the adapter saved after the model. Throws
// checkpoint::CheckpointError naming the file and the reason.
template <class Resumed, class LoadRest>
std::optional<Resumed> open_restart(const std::string& scene_path, const std::string& out_dir, const std::string& name,
                                    long restart_window, PdModel& model, checkpoint::Policy& policy,
                                    std::uint64_t& scene_hash, LoadRest&& load_rest) {
  policy = checkpoint::read_policy(scene_path);
  if (policy.enabled() || restart_window >= 0) scene_hash = checkpoint::scene_hash(scene_path);
  if (restart_window < 0) return std::nullopt;
  const auto w = std::uint64_t(restart_window);
  auto r = checkpoint::open(checkpoint::file_name(out_dir, name, w), name, scene_hash, w);
  load_pd_state(r, model);
  return load_rest(r);
}

}  // namespace fsi::structure::adapter::setup
