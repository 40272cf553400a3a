#include "core/scheme.hpp"

#include <cmath>
#include <functional>
#include <stdexcept>

#include <fsi/acceleration/acceleration.hpp>
#include <fsi/acceleration/state.hpp>
#include <fsi/styles.hpp>

namespace fsi::coupler {

void ExplicitSerial::start(Exchange& x) {
  x.send(Side::Fluid, {});  // window 0: the structure at rest (zero displacement and velocity)
}

WindowReport ExplicitSerial::run_window(unsigned, bool last, Exchange& x) {
  x.receive(Side::Fluid);                     // fluid advanced window k: marker forces
  x.send(Side::Structure, {.end = false});    // forces of window k -> structure, N sub-steps
  x.receive(Side::Structure);                 // displacements and velocities at t_{k+1}
  x.send(Side::Fluid, {.end = last});         // -> fluid, input of window k+1
  if (last) x.send(Side::Structure, {.end = true});
  return {};
}

void ExplicitParallel::start(Exchange& x) {
  x.send(Side::Fluid, {});
  x.send(Side::Structure, {});
}

WindowReport ExplicitParallel::run_window(unsigned, bool last, Exchange& x) {
  x.receive(Side::Fluid);      // both advance window k concurrently on window k-1 data
  x.receive(Side::Structure);
  x.send(Side::Fluid, {.end = last});
  x.send(Side::Structure, {.end = last});
  return {};
}

// The scene's [coupling.acceleration] choice, for either implicit scheme.
static std::unique_ptr<acceleration::Acceleration> make_acceleration(const ImplicitOptions& o) {
  acceleration::Options a;
  a.relaxation = o.relaxation;
  a.reused_windows = o.reused_windows;
  a.max_columns = o.max_columns;
  a.filter = acceleration::filter_from_string(o.filter);
  a.filter_limit = o.filter_limit;
  return acceleration::make(o.acceleration, a);
}

ImplicitScheme::ImplicitScheme(ImplicitOptions o) : opt_(std::move(o)), accel_(make_acceleration(opt_)) {}
ImplicitScheme::~ImplicitScheme() = default;

void ImplicitSerial::start(Exchange& x) {
  x.send(Side::Fluid, {.checkpoint = wire::Checkpoint::Write});  // window 0 from rest
}

// Relative residual of the displacement half of x = [d; v]: ‖d̃ − d‖ / ‖d̃‖ (absolute if d̃ = 0).
static double displacement_residual(const Eigen::VectorXd& in, const Eigen::VectorXd& out) {
  const Eigen::Index n = out.size() / 2;
  const double num = (out.head(n) - in.head(n)).norm(), den = out.head(n).norm();
  return den > 0 ? num / den : num;
}

// Root-mean-square residual of the velocity half of x = [d; v] per node (absolute, the
// structure's units): ‖ṽ − v‖ / √N.
static double velocity_residual_rms(const Eigen::VectorXd& in, const Eigen::VectorXd& out) {
  const Eigen::Index n = out.size() / 2;
  if (n < 2) return 0;
  return (out.tail(n) - in.tail(n)).norm() / std::sqrt(0.5 * double(n));
}

// The first iterate of the next window from the accepted x̃_k (and x̃_{k−1}): constant, or linear in
// the displacements, d^0 = 2 d̃_k − d̃_{k−1}, with v^0 = ṽ_k. The velocity half is kept: ṽ_k is the
// window mean (d̃_k − d̃_{k−1})/Δt, exactly the velocity of the extrapolated step.
static Eigen::VectorXd first_iterate(const Eigen::VectorXd& accepted, const Eigen::VectorXd& previous, bool linear) {
  if (!linear || previous.size() != accepted.size()) return accepted;
  Eigen::VectorXd x = accepted;
  const Eigen::Index n = x.size() / 2;
  x.head(n) = 2.0 * accepted.head(n) - previous.head(n);
  return x;
}

WindowReport ImplicitSerial::run_window(unsigned, bool last, Exchange& x) {
  for (unsigned it = 0;; ++it) {
    x.receive(Side::Fluid);  // the fluid ran the window on x^i: marker forces
    x.send(Side::Structure, {.checkpoint = it == 0 ? wire::Checkpoint::Write : wire::Checkpoint::Read});
    x.receive(Side::Structure);  // x̃^i = H(x^i)
    const Eigen::VectorXd x_tilde = x.structure_output();
    if (!initialized_) {
      accel_->initialize(x_tilde.size());
      x_in_ = Eigen::VectorXd::Zero(x_tilde.size());  // window 0 started from rest
      initialized_ = true;
      generation_ = x.interface_generation();
    }
    if (x.interface_generation() != generation_) {
      // The structure re-meshed at the start of this window (fracture): x^i lives on the old
      // interface, so there is no residual; forget the secant history and repeat the window once
      // from x̃^i (plain substitution), the fluid then on the new interface too.
      generation_ = x.interface_generation();
      accel_->initialize(x_tilde.size());
      x.record_iteration(it, 1.0);
      x_in_ = x_tilde;
      x.send(Side::Fluid, {.checkpoint = wire::Checkpoint::Read});
      continue;
    }
    const double r = displacement_residual(x_in_, x_tilde);
    x.record_iteration(it, r);
    const bool converged =
        r < opt_.tolerance && (opt_.velocity_tolerance <= 0 || velocity_residual_rms(x_in_, x_tilde) < opt_.velocity_tolerance);
    if (converged || it + 1 >= opt_.max_iterations) {
      accel_->end_window();
      const bool linear = opt_.extrapolation == "linear";
      x_in_ = first_iterate(x_tilde, x_accepted_, linear);  // the next window starts from the accepted values
      if (linear) {
        x_accepted_ = x_tilde;
        if (!last) x.set_structure_output(x_in_);
      }
      x.send(Side::Fluid, {.checkpoint = last ? wire::Checkpoint::None : wire::Checkpoint::Write, .converged = true, .end = last});
      if (last) x.send(Side::Structure, {.end = true});
      return {it + 1, converged};
    }
    x_next_ = accel_->iterate(x_in_, x_tilde);  // x^{i+1}
    x.set_structure_output(x_next_);
    x_in_ = x_next_;
    x.send(Side::Fluid, {.checkpoint = wire::Checkpoint::Read});  // repeat the window
  }
}

void ImplicitSerial::resume(const Eigen::VectorXd& x) {
  // the next window starts from the accepted values of the last one (as after end_window());
  // restore_state() then brings back the acceleration's history
  accel_->initialize(x.size());
  x_in_ = x;
  initialized_ = true;
}

// ---- implicit parallel ---------------------------------------------------------------------
void ImplicitParallel::start(Exchange& x) {
  // window 0 from rest: the fluid sees zero motion, the structure zero load
  x.send(Side::Fluid, {.checkpoint = wire::Checkpoint::Write});
  x.send(Side::Structure, {.checkpoint = wire::Checkpoint::Write});
}

// ‖b̃ − b‖ / ‖b̃‖ of one block (absolute if b̃ = 0).
static double block_residual(const Eigen::VectorXd& in, const Eigen::VectorXd& out, Eigen::Index first, Eigen::Index n) {
  const double num = (out.segment(first, n) - in.segment(first, n)).norm(), den = out.segment(first, n).norm();
  return den > 0 ? num / den : num;
}

WindowReport ImplicitParallel::run_window(unsigned, bool last, Exchange& x) {
  for (unsigned it = 0;; ++it) {
    x.receive(Side::Fluid);      // F̃^i = Fluid(d^i)     both ran the window concurrently
    x.receive(Side::Structure);  // s̃^i = Structure(F^i)
    const Eigen::VectorXd f = x.fluid_output(), s = x.structure_output();
    if (!initialized_) {
      nf_ = f.size(), ns_ = s.size();
      accel_->initialize(nf_ + ns_);
      x_in_ = Eigen::VectorXd::Zero(nf_ + ns_);  // window 0 started from rest
      weights_ = Eigen::VectorXd::Ones(nf_ + ns_);
      initialized_ = true;
      generation_ = x.interface_generation(), generation_known_ = true;
    }
    if (!generation_known_) generation_ = x.interface_generation(), generation_known_ = true;
    // A participant re-meshed (fracture: the structure announced a new interface, the fluid
    // re-placed its markers on it): x^i and the secant history live on the old interfaces, and
    // the lengths of F and [d; v] may have changed. Forget the history and repeat the window once
    // from the new outputs (plain substitution), as the serial scheme does.
    const bool remeshed = f.size() != nf_ || s.size() != ns_ || x.interface_generation() != generation_;
    if (remeshed) {
      generation_ = x.interface_generation();
      nf_ = f.size(), ns_ = s.size();
      accel_->initialize(nf_ + ns_);
      weights_ = Eigen::VectorXd::Ones(nf_ + ns_);
      block_weight_ = {1.0, 1.0};
    }
    x_tilde_.resize(nf_ + ns_);
    x_tilde_ << f, s;
    const Eigen::Index nd = ns_ / 2;  // s = [d; v]
    if (it == 0 || remeshed) {
      // preCICE's value preconditioner: D_b = 1/rms(x̃_b) for b = F and s = [d; v], at a window's
      // first iteration (within s the serial scheme's unweighted [d; v] is kept); a block that is
      // still zero (the structure's output in window 0) keeps its weight
      const Eigen::Index first[2] = {0, nf_}, len[2] = {nf_, ns_};
      bool changed = false;
      for (int b = 0; b < 2; ++b) {
        const double rms = x_tilde_.segment(first[b], len[b]).norm() / std::sqrt(double(len[b]));
        if (rms > 0 && std::isfinite(rms)) {
          changed |= 1.0 / rms != block_weight_[b];
          block_weight_[b] = 1.0 / rms;
        }
        weights_.segment(first[b], len[b]).setConstant(block_weight_[b]);
      }
      if (changed || remeshed) accel_->set_weights(weights_);
    }
    if (remeshed) {
      x.record_iteration(it, 1.0);  // no residual across two interfaces
      x_in_ = x_tilde_;
      x.send(Side::Fluid, {.checkpoint = wire::Checkpoint::Read});
      x.send(Side::Structure, {.checkpoint = wire::Checkpoint::Read});
      continue;
    }
    const double r_f = block_residual(x_in_, x_tilde_, 0, nf_), r_d = block_residual(x_in_, x_tilde_, nf_, nd);
    const double r = std::max(r_f, r_d);
    x.record_iteration(it, r);
    const bool converged = r < opt_.tolerance;
    if (converged || it + 1 >= opt_.max_iterations) {
      accel_->end_window();
      x_in_ = x_tilde_;  // the next window starts from the accepted values (both sides)
      const auto ck = last ? wire::Checkpoint::None : wire::Checkpoint::Write;
      x.send(Side::Fluid, {.checkpoint = ck, .converged = true, .end = last});
      x.send(Side::Structure, {.checkpoint = ck, .converged = true, .end = last});
      return {it + 1, converged};
    }
    x_next_.resize(nf_ + ns_);
    accel_->iterate(x_in_, x_tilde_, x_next_);  // x^{i+1} = [F^{i+1}; s^{i+1}]
    x.set_fluid_output(x_next_.head(nf_));
    x.set_structure_output(x_next_.tail(ns_));
    x_in_ = x_next_;
    x.send(Side::Fluid, {.checkpoint = wire::Checkpoint::Read});  // both repeat the window
    x.send(Side::Structure, {.checkpoint = wire::Checkpoint::Read});
  }
}

// The coupling schemes by name ([coupling] scheme = "..."), in the registry that mappings and
// accelerations use (coupler/styles).
namespace {
using SchemeFactory = std::function<std::unique_ptr<CouplingScheme>(const ImplicitOptions&)>;
template <class Scheme>
SchemeFactory explicit_scheme() {
  return [](const ImplicitOptions&) -> std::unique_ptr<CouplingScheme> { return std::make_unique<Scheme>(); };
}
template <class Scheme>
SchemeFactory implicit_scheme() {
  return [](const ImplicitOptions& o) -> std::unique_ptr<CouplingScheme> { return std::make_unique<Scheme>(o); };
}
StyleRegistry<SchemeFactory>& schemes() {
  static StyleRegistry<SchemeFactory> r("coupling scheme", {{"explicit-serial", explicit_scheme<ExplicitSerial>()},
                                                             {"explicit-parallel", explicit_scheme<ExplicitParallel>()},
                                                             {"implicit-serial", implicit_scheme<ImplicitSerial>()},
                                                             {"implicit-parallel", implicit_scheme<ImplicitParallel>()}});
  return r;
}
}  // namespace

std::vector<std::string> scheme_names() { return schemes().names(); }

std::unique_ptr<CouplingScheme> make_scheme(SchemeKind kind, const ImplicitOptions& implicit) {
  return schemes().find(scheme_name(kind))(implicit);  // throws naming the accepted schemes
}

// ---- checkpoint/restart of the implicit schemes (docs/reliability.md) ------------------------
namespace {
[[noreturn]] void refuse_state(const std::string& what) { throw std::invalid_argument("scheme state: " + what); }
Eigen::VectorXd as_vector(const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), Eigen::Index(v.size())); }
}  // namespace

// The scheme's values, then the acceleration's history; nothing before the first window's end.
void ImplicitScheme::save_state(acceleration::State& s) const {
  if (!initialized_) return;
  save_values(s);
  accel_->save(s);
}

void ImplicitScheme::restore_state(acceleration::State& s) {
  if (s.at_end())
    refuse_state(std::string("holds no ") + scheme_name(kind()) + " state (the interface values and acceleration history)");
  accel_->initialize(restore_values(s));
  accel_->restore(s);
  initialized_ = true;
}

void ImplicitSerial::save_values(acceleration::State& s) const {
  s.put("implicit-serial.x_in", x_in_);
  s.put("implicit-serial.generation", double(generation_));
  if (opt_.extrapolation == "linear") s.put("implicit-serial.x_accepted", x_accepted_);
}

Eigen::Index ImplicitSerial::restore_values(acceleration::State& s) {
  const auto x = s.take("implicit-serial.x_in");
  if (initialized_ && x.size() != std::size_t(x_in_.size()))
    refuse_state("'implicit-serial.x_in' holds " + std::to_string(x.size()) + " values, this run's interface needs " +
                 std::to_string(x_in_.size()));
  if (x.empty()) refuse_state("'implicit-serial.x_in' is empty");
  x_in_ = as_vector(x);
  generation_ = unsigned(s.take_integer("implicit-serial.generation"));
  if (s.peek_key() && *s.peek_key() == "implicit-serial.x_accepted") x_accepted_ = as_vector(s.take("implicit-serial.x_accepted"));
  return x_in_.size();
}

void ImplicitParallel::save_values(acceleration::State& s) const {
  s.put("implicit-parallel.sizes", std::vector<double>{double(nf_), double(ns_)});
  s.put("implicit-parallel.x_in", x_in_);
  s.put("implicit-parallel.weights", weights_);
  s.put("implicit-parallel.block_weights", std::vector<double>{block_weight_[0], block_weight_[1]});
  s.put("implicit-parallel.generation", double(generation_));
}

Eigen::Index ImplicitParallel::restore_values(acceleration::State& s) {
  const auto sizes = s.take("implicit-parallel.sizes", 2);
  nf_ = Eigen::Index(sizes[0]), ns_ = Eigen::Index(sizes[1]);
  if (nf_ <= 0 || ns_ <= 0 || ns_ % 4 != 0) refuse_state("'implicit-parallel.sizes' are not interface sizes");
  x_in_ = as_vector(s.take("implicit-parallel.x_in", std::size_t(nf_ + ns_)));
  weights_ = as_vector(s.take("implicit-parallel.weights", std::size_t(nf_ + ns_)));
  const auto bw = s.take("implicit-parallel.block_weights", 2);
  block_weight_ = {bw[0], bw[1]};
  // absent from checkpoints written before it existed: then adopt the run's generation
  generation_known_ = s.peek_key() && *s.peek_key() == "implicit-parallel.generation";
  generation_ = generation_known_ ? unsigned(s.take_integer("implicit-parallel.generation")) : 0;
  return nf_ + ns_;
}

}  // namespace fsi::coupler
