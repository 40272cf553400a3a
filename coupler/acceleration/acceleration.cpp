#include "fsi/acceleration/acceleration.hpp"
#include "fsi/styles.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>

#include "builtin.hpp"
#include "fsi/acceleration/state.hpp"

namespace fsi::acceleration {

double relative_residual(ConstVectorRef x_in, ConstVectorRef x_tilde) {
  if (x_in.size() != x_tilde.size())
    throw std::invalid_argument("relative_residual: x_in has " + std::to_string(x_in.size()) +
                                " entries, x_tilde " + std::to_string(x_tilde.size()));
  const double r = (x_tilde - x_in).norm(), scale = x_tilde.norm();
  return scale > 0 ? r / scale : r;
}

Filter filter_from_string(std::string_view s) {
  std::string l(s);
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
  if (l == "none") return Filter::none;
  if (l == "qr1") return Filter::qr1;
  if (l == "qr2") return Filter::qr2;
  throw std::invalid_argument("IQN filter '" + std::string(s) + "' is unknown; accepted: none, QR1, QR2");
}

std::string_view to_string(Filter f) {
  switch (f) {
    case Filter::none: return "none";
    case Filter::qr1: return "QR1";
    case Filter::qr2: return "QR2";
  }
  return "?";
}

void Acceleration::initialize(Eigen::Index n) {
  if (n <= 0)
    throw std::invalid_argument("acceleration '" + std::string(name()) + "': initialize(" +
                                std::to_string(n) + "); the interface vector needs at least one unknown");
  n_ = n;
  iteration_ = 0;
  weights_.resize(0);
  do_initialize();
}

void Acceleration::check(ConstVectorRef v, const char* what) const {
  if (v.size() != n_)
    throw std::invalid_argument("acceleration '" + std::string(name()) + "': " + what + " has " +
                                std::to_string(v.size()) + " entries, initialize() said " + std::to_string(n_));
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v(i)))
      throw std::domain_error("acceleration '" + std::string(name()) + "': " + what + "[" +
                              std::to_string(i) + "] = " + std::to_string(v(i)) + " in coupling iteration " +
                              std::to_string(iteration_ + 1) + "; a solver diverged");
}

void Acceleration::iterate(ConstVectorRef x_in, ConstVectorRef x_tilde, VectorRef x_next) {
  if (n_ == 0) throw std::logic_error("acceleration '" + std::string(name()) + "': iterate() before initialize()");
  check(x_in, "x_in");
  check(x_tilde, "x_tilde");
  if (x_next.size() != n_)
    throw std::invalid_argument("acceleration '" + std::string(name()) + "': x_next has " +
                                std::to_string(x_next.size()) + " entries, expected " + std::to_string(n_));
  do_iterate(x_in, x_tilde, x_next);
  ++iteration_;
}

Eigen::VectorXd Acceleration::iterate(ConstVectorRef x_in, ConstVectorRef x_tilde) {
  Eigen::VectorXd x_next(n_);
  iterate(x_in, x_tilde, x_next);
  return x_next;
}

void Acceleration::set_weights(ConstVectorRef d) {
  if (d.size() == 0) {
    weights_.resize(0);
    do_weights_changed();
    return;
  }
  if (d.size() != n_)
    throw std::invalid_argument("acceleration '" + std::string(name()) + "': set_weights got " +
                                std::to_string(d.size()) + " weights for " + std::to_string(n_) + " unknowns");
  for (Eigen::Index i = 0; i < d.size(); ++i)
    if (!(d(i) > 0) || !std::isfinite(d(i)))
      throw std::invalid_argument("acceleration '" + std::string(name()) + "': weight[" + std::to_string(i) +
                                  "] = " + std::to_string(d(i)) + "; weights must be positive and finite");
  weights_ = d;
  do_weights_changed();
}

void Acceleration::end_window() {
  do_end_window();
  iteration_ = 0;
}

void Acceleration::reset() {
  do_reset();
  iteration_ = 0;
}

namespace detail {
namespace {

// x_next = x + ω (x̃ − x)
class Constant final : public Acceleration {
 public:
  using Acceleration::Acceleration;

 protected:
  void do_iterate(ConstVectorRef x, ConstVectorRef x_tilde, VectorRef x_next) override {
    const double w = options_.relaxation;
    x_next = (1.0 - w) * x + w * x_tilde;
  }
};

// Dynamic relaxation, Küttler & Wall 2008, eq. (44):
//   ω_k = −ω_{k−1} · r_{k−1}ᵀ (r_k − r_{k−1}) / ‖r_k − r_{k−1}‖²,   x_{k+1} = x_k + ω_k r_k.
// The first ω of a window is the last one, bounded by the initial one (as preCICE does).
class Aitken final : public Acceleration {
 public:
  using Acceleration::Acceleration;

 protected:
  void do_initialize() override {
    r_prev_.setZero(n_);
    dr_.setZero(n_);
    omega_ = options_.relaxation;
  }
  void do_iterate(ConstVectorRef x, ConstVectorRef x_tilde, VectorRef x_next) override {
    // x_next holds r_k = x̃ − x until the end (no allocation).
    x_next = x_tilde - x;
    if (iteration_ == 0) {
      omega_ = std::copysign(std::min(options_.relaxation, std::abs(omega_)), omega_);
    } else {
      dr_ = x_next - r_prev_;
      // eq. (44), in the weighted inner product <a, b> = aᵀ D² b when weights are set
      const double dr2 = weights_.size() ? (weights_.array() * dr_.array()).matrix().squaredNorm() : dr_.squaredNorm();
      const double num = weights_.size() ? (weights_.array().square() * r_prev_.array() * dr_.array()).sum()
                                         : r_prev_.dot(dr_);
      if (dr2 > 0) omega_ = -omega_ * num / dr2;
    }
    r_prev_ = x_next;
    x_next = x + omega_ * r_prev_;
  }
  void do_reset() override { omega_ = options_.relaxation; }
  void do_save(State& s) const override { s.put("aitken.omega", omega_), s.put("aitken.r_prev", r_prev_); }
  void do_restore(State& s) override { omega_ = s.take_number("aitken.omega"), r_prev_ = s.take_vector("aitken.r_prev", n_); }

 private:
  Eigen::VectorXd r_prev_, dr_;
  double omega_ = 0.5;
};

}  // namespace

constinit const BuiltinAcceleration constant{"constant", make_style<Constant>};
constinit const BuiltinAcceleration aitken{"aitken", make_style<Aitken>};

}  // namespace detail

// ---- registry ----------------------------------------------------------------------------
namespace {
StyleRegistry<Factory>& registry() {
  static StyleRegistry<Factory> r("acceleration", {detail::constant, detail::aitken, detail::iqn_ils});
  return r;
}

void validate(std::string_view name, const Options& o) {
  auto bad = [&](const std::string& what) {
    throw std::invalid_argument("acceleration '" + std::string(name) + "': " + what);
  };
  if (!(o.relaxation > 0) || !std::isfinite(o.relaxation))
    bad("relaxation " + std::to_string(o.relaxation) + " must be > 0 (typically 0.1 ... 1)");
  if (o.reused_windows < 0) bad("reused_windows " + std::to_string(o.reused_windows) + " must be >= 0");
  if (o.max_columns < 1) bad("max_columns " + std::to_string(o.max_columns) + " must be >= 1");
  if (!(o.filter_limit >= 0) || !(o.filter_limit < 1))
    bad("filter_limit " + std::to_string(o.filter_limit) + " must be in [0, 1)");
}
}  // namespace

void register_acceleration(const std::string& name, Factory factory) { registry().add(name, std::move(factory)); }

std::unique_ptr<Acceleration> make(std::string_view name, const Options& options) {
  const Factory f = registry().find(name);
  validate(name, options);
  return f(options);
}

std::vector<std::string> names() { return registry().names(); }

}  // namespace fsi::acceleration
