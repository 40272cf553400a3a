// Acceleration of the fixed-point iterations of implicit coupling (docs/coupling-math.md §2).
//
// Within a time window the coupled solvers form a fixed-point map x̃ = H(x) on the interface
// vector x (e.g. the interface displacements, 2 unknowns per Vec2 point: x = [u0x u0y u1x ...]).
// Each coupling iteration the coupler calls
//     x_next = acceleration.iterate(x_in, x_tilde)
// with x_in the value the solvers were given and x_tilde = H(x_in) what came back. Deciding
// convergence is the coupler's business (e.g. relative_residual(x_in, x_tilde) < tol); the
// acceleration never stops iterating by itself. When the window has converged the coupler calls
// end_window() (history is kept for reuse where the method supports it); reset() forgets all.
//
//   "constant"  x_next = x + ω (x̃ − x)
//   "aitken"    the same with ω from Aitken's Δ² (Irons & Tuck 1969; Küttler & Wall 2008, eq. 44)
//   "iqn-ils"   interface quasi-Newton, inverse Jacobian from least squares (Degroote, Bathe &
//               Vierendeels 2009), preCICE's variant: difference matrices V, W over the current and
//               the last `reused_windows` windows, QR filter, incrementally updated QR.
#pragma once
#include <Eigen/Core>

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace fsi::scene {
class Table;
}

namespace fsi::acceleration {

class State;  // state.hpp

using ConstVectorRef = Eigen::Ref<const Eigen::VectorXd>;
using VectorRef = Eigen::Ref<Eigen::VectorXd>;

// ‖x̃ − x‖₂ / ‖x̃‖₂, the relative residual of one coupling iteration (absolute when x̃ = 0).
double relative_residual(ConstVectorRef x_in, ConstVectorRef x_tilde);

// preCICE's QR filters for IQN (preCICE docs "acceleration:IQN-ILS/filter"):
//   qr1  drop column i if |R_ii| < limit · ‖R‖_F                                (scale of all of V)
//   qr2  drop column i if |R_ii| < limit · ‖v_i‖, i.e. if v_i is nearly in the span of the newer
//        columns (preCICE rebuilds Q R from scratch for this; here it is done incrementally).
enum class Filter { none, qr1, qr2 };
Filter filter_from_string(std::string_view s);  // "none" | "QR1" | "QR2" (any case)
std::string_view to_string(Filter f);

struct Options {
  // "constant": ω. "aitken": initial ω (and the bound on the first ω of each window).
  // "iqn-ils": relaxation of the very first iteration, before any column exists.
  double relaxation = 0.5;
  // "iqn-ils"
  int reused_windows = 8;      // windows whose columns are kept after end_window()
  int max_columns = 100;       // preCICE's max-used-iterations; oldest dropped beyond it
  Filter filter = Filter::qr2;
  double filter_limit = 1e-2;  // preCICE's <filter limit=...>
};

// What every method shares (preCICE's BaseQNAcceleration): its name and options, the input
// checks, the weights, the iteration count and the checkpoint frame. A method only states its
// do_* steps; it is registered by a Style entry in its own file (builtin.hpp), which names it.
class Acceleration {
 public:
  Acceleration(std::string_view name, Options options) : name_(name), options_(options) {}
  virtual ~Acceleration() = default;
  Acceleration(const Acceleration&) = delete;
  Acceleration& operator=(const Acceleration&) = delete;

  std::string_view name() const { return name_; }
  const Options& options() const { return options_; }

  // Sizes the workspace for an interface vector of n unknowns; forgets all history.
  void initialize(Eigen::Index n);
  Eigen::Index size() const { return n_; }

  // One coupling iteration: x_next from x_in (given to the solvers) and x_tilde = H(x_in).
  // Throws std::invalid_argument on a wrong length, std::domain_error on a non-finite entry
  // (naming it), std::logic_error before initialize(). x_next may alias neither input.
  void iterate(ConstVectorRef x_in, ConstVectorRef x_tilde, VectorRef x_next);
  Eigen::VectorXd iterate(ConstVectorRef x_in, ConstVectorRef x_tilde);

  // Optional per-unknown weights d (d_i > 0, finite): the methods then measure residuals in
  // the norm ‖D r‖, D = diag(d) — needed when x stacks fields of different units or sizes
  // (e.g. displacements and forces in parallel implicit coupling; preCICE's preconditioners).
  // "constant" ignores them. An empty vector removes them. Takes effect from the next iterate();
  // IQN re-factors its kept columns D V with the new weights (as preCICE does when its
  // preconditioner changes), so the reused windows stay consistent.
  void set_weights(ConstVectorRef d);
  const Eigen::VectorXd& weights() const { return weights_; }

  void end_window();  // the window converged; the next iterate() starts a new one
  void reset();       // forget every window

  int iterations_in_window() const { return iteration_; }
  // Columns currently used (IQN); 0 for the relaxation methods.
  virtual Eigen::Index columns() const { return 0; }

  // Checkpoint/restart (state.cpp, docs/reliability.md): the whole history at a window boundary
  // (after end_window()): the weights and each method's own (Aitken's ω and last residual;
  // IQN-ILS's V and W columns of the reused windows, their QR factors and window bookkeeping).
  // A restored acceleration continues bit for bit. restore() comes after initialize(n) with the
  // saved n and refuses another method, size or layout (std::invalid_argument naming the field).
  void save(State& s) const;
  void restore(State& s);

 protected:
  virtual void do_initialize() {}
  virtual void do_iterate(ConstVectorRef x_in, ConstVectorRef x_tilde, VectorRef x_next) = 0;
  virtual void do_end_window() {}
  virtual void do_reset() {}
  virtual void do_weights_changed() {}  // after set_weights()
  virtual void do_save(State&) const {}  // the method's own history (state.cpp)
  virtual void do_restore(State&) {}

  std::string name_;
  Options options_;
  Eigen::Index n_ = 0;
  int iteration_ = 0;  // iterations done in this window before the current call
  Eigen::VectorXd weights_;  // empty: unweighted

 private:
  void check(ConstVectorRef v, const char* what) const;
};

// ---- registry (by name) --------------------------------------------------------------------
using Factory = std::function<std::unique_ptr<Acceleration>(const Options&)>;
void register_acceleration(const std::string& name, Factory factory);  // throws if taken
// Throws std::invalid_argument naming the accepted names when `name` is unknown, and on
// options out of range (ω ≤ 0, reused_windows < 0, max_columns < 1, filter_limit < 0).
std::unique_ptr<Acceleration> make(std::string_view name, const Options& options = {});
std::vector<std::string> names();  // "aitken", "constant", "iqn-ils"

// An acceleration's settings from a scene table (the coupler decides where it lives, e.g.
// [coupling.acceleration]); from_scene.cpp. Keys, all optional:
//   type           = "iqn-ils" | "aitken" | "constant" | any registered name   ("iqn-ils")
//   relaxation     = 0.5    # constant: ω; aitken: initial ω; iqn-ils: first-iteration ω; in (0, 1]
//   reused_windows = 8      # iqn-ils
//   max_columns    = 100    # iqn-ils
//   filter         = "QR2"  # iqn-ils: "none" | "QR1" | "QR2"
//   filter_limit   = 1e-2   # iqn-ils; in [0, 1)
// Calls table.finish() (unknown keys are refused). The coupler's [coupling.acceleration] is read
// here (coupler/core/config.cpp calls it).
struct SceneSettings {
  std::string type = "iqn-ils";
  Options options;
};
SceneSettings read_scene(const scene::Table& table);

}  // namespace fsi::acceleration
