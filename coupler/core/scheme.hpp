// Coupling schemes (preCICE-style), independent of the transport: a scheme only decides who
// receives what, when, through the Exchange the coupler implements.
//
//   explicit serial (the document's staggered scheme), per window k:
//       fluid window k -> forces to the structure -> N structure steps -> displacements back
//   explicit parallel: both advance window k on the other's window k-1 output, then swap.
//
// Seams for implicit schemes: Exchange::send() takes a WindowControl (checkpoint write/read,
// converged), and Exchange exposes the interface values as Eigen vectors so that a scheme can
// compute residuals and apply an Acceleration (fsi/acceleration/acceleration.hpp).
#pragma once
#include "schema/codec.hpp"

#include <Eigen/Core>

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace fsi::acceleration {
class Acceleration;  // <fsi/acceleration/acceleration.hpp>
class State;         // <fsi/acceleration/state.hpp>
}

namespace fsi::coupler {

enum class Side { Fluid = 0, Structure = 1 };

struct WindowControl {
  wire::Checkpoint checkpoint = wire::Checkpoint::None;
  bool converged = false;
  bool end = false;  // the run is over after this input
};

class Exchange {
 public:
  virtual ~Exchange() = default;
  // Implicit schemes: the structure's latest output [displacements; velocities] (its own units,
  // interleaved x, y per node), and replacing it (the accelerated iterate) before it is sent on.
  virtual Eigen::VectorXd structure_output() const { return {}; }
  virtual void set_structure_output(const Eigen::VectorXd&) {}
  // Implicit parallel: the fluid's latest output (marker forces, its units, interleaved x, y per
  // marker), and replacing it by the accelerated iterate before it is sent to the structure.
  virtual Eigen::VectorXd fluid_output() const { return {}; }
  virtual void set_fluid_output(const Eigen::VectorXd&) {}
  // The iteration just finished had this displacement residual (coupling log).
  virtual void record_iteration(unsigned iteration, double residual) {}
  // Counts the structure's mid-run re-meshes (fracture): a change invalidates an accelerator's history.
  virtual unsigned interface_generation() const { return 0; }
  // Wait for `side`'s output of the window (iteration) whose input it was sent last.
  virtual void receive(Side side) = 0;
  // Send `side` its next input, computed from the other side's latest output (mapped and
  // converted to `side`'s units); zero before the other side produced anything.
  virtual void send(Side side, const WindowControl& control) = 0;
};

struct WindowReport {
  unsigned iterations = 1;
  bool converged = true;
};

class CouplingScheme {
 public:
  virtual ~CouplingScheme() = default;
  virtual SchemeKind kind() const = 0;
  virtual void start(Exchange& x) = 0;                                  // the first inputs
  virtual WindowReport run_window(unsigned window, bool last, Exchange& x) = 0;
  // Restart (docs/reliability.md): the run continues after a completed window whose accepted
  // structure output was `structure_output` (Exchange::structure_output() layout). Schemes that
  // carry a value from window to window take it from here.
  virtual void resume(const Eigen::VectorXd& structure_output) {}
  // Checkpoint/restart: everything the scheme carries from one window to the next (accepted
  // interface values, block weights, the acceleration's history; scheme.cpp), written at a
  // window boundary and restored after resume(), so that a restarted implicit run iterates bit
  // for bit as the uninterrupted one. restore_state() throws std::invalid_argument naming the
  // field when the state does not fit this scheme.
  virtual void save_state(acceleration::State&) const {}
  virtual void restore_state(acceleration::State&) {}
};

class ExplicitSerial final : public CouplingScheme {
 public:
  SchemeKind kind() const override { return SchemeKind::ExplicitSerial; }
  void start(Exchange& x) override;
  WindowReport run_window(unsigned window, bool last, Exchange& x) override;
};

class ExplicitParallel final : public CouplingScheme {
 public:
  SchemeKind kind() const override { return SchemeKind::ExplicitParallel; }
  void start(Exchange& x) override;
  WindowReport run_window(unsigned window, bool last, Exchange& x) override;
};

// Implicit serial (preCICE's serial-implicit), per window k, iterations i = 0, 1, ...:
//   fluid(x^i) -> forces -> structure -> x̃^i = H(x^i)   (x: structure displacements, velocities)
//   r = ‖d̃ − d‖/‖d̃‖ on the displacements; r < tol (and, if set, the velocities' rms residual
//   ‖ṽ − v‖/√N < velocity_tolerance) or i + 1 = max: accept x̃, next window
//   else x^{i+1} = acceleration(x^i, x̃^i) and both solvers restore their checkpoint of window k.
// The first input of a window carries Checkpoint::Write, a repeat Checkpoint::Read. It is the
// last window's accepted x̃_k, or with extrapolation = "linear" the displacements 2 d̃_k − d̃_{k−1}
// with the velocities ṽ_k (the window-mean velocity of that very extrapolation, (d̃_k − d̃_{k−1})/Δt).
struct ImplicitOptions {
  double tolerance = 1e-3;
  // An IBM fluid is forced to the marker velocities, so a velocity error δv of the accepted
  // iterate becomes a force error ~ m_a δv/Δt: an absolute bound on it (structure units, m/s;
  // 0 = displacements only).
  double velocity_tolerance = 0;
  std::string extrapolation = "none";  // first iterate of a window: "none" (x̃_k) or "linear
  unsigned max_iterations = 30;
  std::string acceleration = "iqn-ils";
  double relaxation = 0.5;
  int reused_windows = 8, max_columns = 100;
  std::string filter = "QR2";
  double filter_limit = 1e-2;
};

// What the two implicit schemes share: the options, the scene's acceleration, the interface
// generation its history belongs to, and the checkpoint of what a scheme carries from window to
// window (save_state/restore_state: the scheme's values, then the acceleration's history).
class ImplicitScheme : public CouplingScheme {
 public:
  ~ImplicitScheme() override;
  void save_state(acceleration::State& s) const final;
  void restore_state(acceleration::State& s) final;

 protected:
  explicit ImplicitScheme(ImplicitOptions o);  // makes the [coupling.acceleration] choice
  // The scheme's own carried values (keys "<scheme name>.*"); restore_values() returns the
  // length of the accelerated vector x.
  virtual void save_values(acceleration::State& s) const = 0;
  virtual Eigen::Index restore_values(acceleration::State& s) = 0;

  ImplicitOptions opt_;
  std::unique_ptr<acceleration::Acceleration> accel_;
  bool initialized_ = false;  // after the first window's first output, or a restore
  unsigned generation_ = 0;   // Exchange::interface_generation() the history belongs to
};

class ImplicitSerial final : public ImplicitScheme {
 public:
  explicit ImplicitSerial(ImplicitOptions o) : ImplicitScheme(std::move(o)) {}
  SchemeKind kind() const override { return SchemeKind::ImplicitSerial; }
  void start(Exchange& x) override;
  WindowReport run_window(unsigned window, bool last, Exchange& x) override;
  void resume(const Eigen::VectorXd& structure_output) override;

 private:
  void save_values(acceleration::State& s) const override;
  Eigen::Index restore_values(acceleration::State& s) override;
  Eigen::VectorXd x_in_, x_next_;  // the structure output given to the fluid this iteration
  Eigen::VectorXd x_accepted_;     // the last window's accepted x̃ (linear extrapolation)
};

// Implicit parallel (preCICE's parallel-implicit, its recommended scheme for FSI: Mehl, Uekermann,
// Bijl, Blom, Gatzhammer & van Zuijlen 2016, Comput. Math. Appl. 71, 869–891; Uekermann 2016,
// PhD thesis TU München, §3.2). Per window k, iterations i = 0, 1, ...: both participants run
// the window at the same time from the same old data (a block-Jacobi fixed point), each from
// its checkpoint of window k:
//   F̃^i = Fluid(d^i),  s̃^i = Structure(F^i)          x = [F; s], s = [d; v] (the structure's output)
// The fixed point is on the STACKED vector x (as preCICE accelerates both data of a parallel
// scheme): x^{i+1} = acceleration(x^i, x̃^i). Converged when both relative residuals
// ‖F̃ − F‖/‖F̃‖ and ‖d̃ − d‖/‖d̃‖ are below the tolerance (preCICE: every convergence measure
// must hold); then x̃ is accepted and is the next window's first input (no extrapolation).
// Forces and displacements differ by orders of magnitude, so the acceleration measures
// residuals in ‖D r‖ with block weights D = 1/rms(x̃_b) for b = F and s = [d; v], taken at the
// first iteration of each window (preCICE's "value" preconditioner); IQN re-factors its kept
// columns when they change.
class ImplicitParallel final : public ImplicitScheme {
 public:
  explicit ImplicitParallel(ImplicitOptions o) : ImplicitScheme(std::move(o)) {}
  // The block weights in use (1/rms of F and of [d; v]), for tests and the log.
  std::array<double, 2> block_weights() const { return block_weight_; }
  SchemeKind kind() const override { return SchemeKind::ImplicitParallel; }
  void start(Exchange& x) override;
  WindowReport run_window(unsigned window, bool last, Exchange& x) override;

 private:
  void save_values(acceleration::State& s) const override;
  Eigen::Index restore_values(acceleration::State& s) override;
  Eigen::VectorXd x_in_, x_tilde_, x_next_, weights_;  // x = [F; d; v]
  Eigen::Index nf_ = 0, ns_ = 0;                        // lengths of F and of [d; v]
  std::array<double, 2> block_weight_{1.0, 1.0};
  bool generation_known_ = false;  // false after restoring a state that predates the field
};

// The registered schemes by name (scheme.cpp, fsi::StyleRegistry); throws naming the choices.
std::unique_ptr<CouplingScheme> make_scheme(SchemeKind kind, const ImplicitOptions& implicit = {});
std::vector<std::string> scheme_names();  // sorted: "explicit-parallel", "explicit-serial", ...

}  // namespace fsi::coupler
