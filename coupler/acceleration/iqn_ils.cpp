// "iqn-ils": interface quasi-Newton with an inverse Jacobian from least squares
// (Degroote, Bathe & Vierendeels 2009, Comput. Struct. 87; preCICE's BaseQNAcceleration/IQNILS).
//
// Iteration k of a window, residual r_k = x̃_k − x_k. Differences with the previous iteration
//   v = r_k − r_{k−1},   w = x̃_k − x̃_{k−1}
// enter the difference matrices V, W as their first (newest) column; columns of the last
// `reused_windows` windows stay. With V = Q R (updated, never recomputed):
//   α = argmin ‖V α + r_k‖ = −R⁻¹ Qᵀ r_k                       (Degroote 2009, eq. 14–16)
// (with weights D: argmin ‖D (V α + r_k)‖, i.e. D V = Q R and α = −R⁻¹ Qᵀ D r_k)
//   x_{k+1} = x̃_k + W α                                        (eq. 17, x_k + r_k = x̃_k)
// Before any column exists (first iteration of the first window, or reused_windows = 0):
// x_{k+1} = x_k + ω r_k. Columns are dropped by the QR filter, beyond max_columns (oldest
// first), and when they would exceed the number of unknowns.
#include <deque>
#include <stdexcept>
#include <string>
#include <vector>

#include "builtin.hpp"
#include "fsi/acceleration/incremental_qr.hpp"
#include "fsi/acceleration/state.hpp"

namespace fsi::acceleration::detail {
namespace {

class IqnIls final : public Acceleration {
 public:
  using Acceleration::Acceleration;
  Eigen::Index columns() const override { return qr_.cols(); }

 protected:
  void do_initialize() override {
    capacity_ = std::min<Eigen::Index>(options_.max_columns, n_);
    qr_.resize(n_, capacity_);
    w_store_.setZero(n_, capacity_);
    v_store_.setZero(n_, capacity_);
    r_.setZero(n_), r_prev_.setZero(n_), x_tilde_prev_.setZero(n_), v_.setZero(n_), dr_.setZero(n_);
    z_.setZero(capacity_);
    do_reset();
  }

  void do_reset() override {
    qr_.clear();
    w_slot_.clear();
    free_slots_.clear();
    for (Eigen::Index s = capacity_ - 1; s >= 0; --s) free_slots_.push_back(static_cast<int>(s));
    window_columns_.assign(1, 0);
    have_previous_ = false;
  }

  void do_iterate(ConstVectorRef x, ConstVectorRef x_tilde, VectorRef x_next) override {
    r_ = x_tilde - x;
    const bool weighted = weights_.size() > 0;
    if (weighted) dr_ = weights_.cwiseProduct(r_);  // D r_k
    bool projected = false;  // z = Qᵀ D r_k known from the insertion
    if (have_previous_) {
      // New newest column: v = r_k − r_{k−1} into V (QR), w = x̃_k − x̃_{k−1} into W.
      while (qr_.cols() >= capacity_) remove_column(qr_.cols() - 1);  // oldest
      v_ = r_ - r_prev_;
      const int slot = free_slots_.back();
      free_slots_.pop_back();
      v_store_.col(slot) = v_;  // unweighted: re-factored when the weights change
      if (weighted) v_.array() *= weights_.array();  // D v: least squares in ‖D ·‖
      qr_.insert_tracking(0, v_, weighted ? dr_ : r_);  // also Qᵀ (D r_k), from the same pass over Q
      w_store_.col(slot) = x_tilde - x_tilde_prev_;
      w_slot_.insert(w_slot_.begin(), slot);
      ++window_columns_.front();
      apply_filter();
      projected = qr_.tracking();
    }
    r_prev_ = r_;
    x_tilde_prev_ = x_tilde;
    have_previous_ = true;

    const Eigen::Index m = qr_.cols();
    if (m == 0) {
      x_next = x + options_.relaxation * r_;
      return;
    }
    auto alpha = z_.head(m);
    if (projected)
      alpha = qr_.tracked();   // Qᵀ r_k, kept through insert and filter
    else
      qr_.apply_qt(weighted ? dr_ : r_, alpha);
    qr_.solve_r(alpha);        // R⁻¹ Qᵀ r_k
    x_next = x_tilde;
    for (Eigen::Index j = 0; j < m; ++j)  // x̃_k + W α, α = −R⁻¹ Qᵀ r_k
      x_next -= alpha(j) * w_store_.col(w_slot_[static_cast<std::size_t>(j)]);
  }

  // New weights D: V's kept columns are re-factored as D V = Q R (newest first), then filtered.
  void do_weights_changed() override {
    const Eigen::Index m = qr_.cols();
    if (m == 0) return;
    qr_.clear();
    for (Eigen::Index j = 0; j < m; ++j) {  // appended in order: no rotations
      v_ = v_store_.col(w_slot_[static_cast<std::size_t>(j)]);
      if (weights_.size() > 0) v_.array() *= weights_.array();
      qr_.insert(j, v_);
    }
    apply_filter();
  }

  void do_end_window() override {
    have_previous_ = false;
    window_columns_.push_front(0);  // the next window
    // Keep the columns of the last `reused_windows` completed windows (they are the oldest,
    // i.e. last, columns, so dropping them costs nothing).
    while (static_cast<int>(window_columns_.size()) - 1 > options_.reused_windows) {
      for (int c = window_columns_.back(); c > 0; --c) remove_column(qr_.cols() - 1);
      window_columns_.pop_back();
    }
  }

  // Checkpoint/restart: everything above that a later iteration reads (docs/reliability.md).
  void do_save(State& s) const override {
    s.put("iqn.capacity", double(capacity_));
    qr_.save(s, "iqn.qr.");
    s.put("iqn.w_slot", std::vector<double>(w_slot_.begin(), w_slot_.end()));
    s.put("iqn.free_slots", std::vector<double>(free_slots_.begin(), free_slots_.end()));
    s.put("iqn.window_columns", std::vector<double>(window_columns_.begin(), window_columns_.end()));
    std::vector<double> w, v;  // the live columns of W and V, newest first
    for (int slot : w_slot_) {
      w.insert(w.end(), w_store_.col(slot).data(), w_store_.col(slot).data() + n_);
      v.insert(v.end(), v_store_.col(slot).data(), v_store_.col(slot).data() + n_);
    }
    s.put("iqn.w_columns", std::move(w)), s.put("iqn.v_columns", std::move(v));
    s.put("iqn.r_prev", r_prev_), s.put("iqn.x_tilde_prev", x_tilde_prev_);
    s.put("iqn.have_previous", have_previous_ ? 1.0 : 0.0);
  }

  void do_restore(State& s) override {
    auto bad = [](const std::string& what) { throw std::invalid_argument("acceleration state: iqn-ils " + what); };
    if (s.take_integer("iqn.capacity") != capacity_) bad("was saved with another column capacity (max_columns)");
    qr_.restore(s, "iqn.qr.");
    const auto m = std::size_t(qr_.cols());
    const auto slots = s.take("iqn.w_slot", m), free = s.take("iqn.free_slots", std::size_t(capacity_) - m);
    std::vector<char> seen(std::size_t(capacity_), 0);
    w_slot_.clear(), free_slots_.clear();
    for (const auto* list : {&slots, &free})
      for (double d : *list) {
        const int k = int(d);
        if (d != k || k < 0 || k >= capacity_ || seen[std::size_t(k)]++) bad("column slots are inconsistent");
        (list == &slots ? w_slot_ : free_slots_).push_back(k);
      }
    const auto windows = s.take("iqn.window_columns");
    window_columns_.clear();
    std::size_t total = 0;
    for (double d : windows) window_columns_.push_back(int(d)), total += std::size_t(d);
    if (window_columns_.empty() || total != m) bad("window bookkeeping does not add up to the stored columns");
    const auto w = s.take("iqn.w_columns", m * std::size_t(n_)), v = s.take("iqn.v_columns", m * std::size_t(n_));
    for (std::size_t j = 0; j < m; ++j) {
      w_store_.col(w_slot_[j]) = Eigen::Map<const Eigen::VectorXd>(w.data() + j * std::size_t(n_), n_);
      v_store_.col(w_slot_[j]) = Eigen::Map<const Eigen::VectorXd>(v.data() + j * std::size_t(n_), n_);
    }
    r_prev_ = s.take_vector("iqn.r_prev", n_), x_tilde_prev_ = s.take_vector("iqn.x_tilde_prev", n_);
    have_previous_ = s.take_number("iqn.have_previous") != 0;
  }

 private:
  // Drops column j of V and W, and its count from the window that owns it.
  void remove_column(Eigen::Index j) {
    qr_.remove(j);
    free_slots_.push_back(w_slot_[static_cast<std::size_t>(j)]);
    w_slot_.erase(w_slot_.begin() + j);
    Eigen::Index first = 0;
    for (auto& count : window_columns_) {
      if (j < first + count) {
        --count;
        break;
      }
      first += count;
    }
  }

  // QR1: |R_ii| < ε ‖R‖_F.  QR2: |R_ii| < ε ‖v_i‖ (v_i nearly in the span of the newer columns,
  // checked newest to oldest as preCICE's re-insertion does). Always: |R_ii| ≤ 1e-14 ‖R‖_F
  // (an exactly dependent column would make R singular).
  void apply_filter() {
    const double eps = options_.filter_limit;
    bool removed = true;
    while (removed) {
      removed = false;
      const double r_norm = qr_.r_norm();
      for (Eigen::Index i = 0; i < qr_.cols(); ++i) {
        const double d = std::abs(qr_.r(i, i));
        bool drop = d <= 1e-14 * r_norm;
        if (options_.filter == Filter::qr1 && qr_.cols() > 1) drop = drop || d < eps * r_norm;
        if (options_.filter == Filter::qr2) drop = drop || d < eps * qr_.column_norm(i);
        if (drop) {
          remove_column(i);
          removed = true;
          break;  // R changed: scan again from the newest column
        }
      }
    }
  }

  Eigen::Index capacity_ = 0;
  IncrementalQR qr_;                  // V = Q R, newest column first
  Eigen::MatrixXd w_store_;           // W's columns in slots (no data moves on insert/remove)
  Eigen::MatrixXd v_store_;           // V's columns, unweighted, in the same slots
  std::vector<int> w_slot_;           // slot of W's column j (newest first)
  std::vector<int> free_slots_;
  std::deque<int> window_columns_;    // columns per window, current window first
  Eigen::VectorXd r_, r_prev_, x_tilde_prev_, v_, dr_, z_;  // dr_: D r_k
  bool have_previous_ = false;
};

}  // namespace

constinit const BuiltinAcceleration iqn_ils{"iqn-ils", make_style<IqnIls>};

}  // namespace fsi::acceleration::detail
