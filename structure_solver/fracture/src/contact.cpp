#include "fsi/fracture/contact.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace fsi::fracture {

ShortRangeContact::ShortRangeContact(const structure::PdModel& model, ContactConfig config) : cfg_(std::move(config)) {
  if (!(cfg_.stiffness_factor > 0)) throw std::invalid_argument("contact: stiffness_factor must be > 0 (15 after Silling & Askari 2005)");
  if (!(cfg_.distance_factor > 0)) throw std::invalid_argument("contact: distance_factor must be > 0 (1.35 after Silling & Askari 2005)");
  if (!(cfg_.reference_fraction > 0 && cfg_.reference_fraction < 1))
    throw std::invalid_argument("contact: reference_fraction must lie in (0, 1) (0.9 after Silling & Askari 2005)");
  for (auto& w : cfg_.walls) {
    const double n = std::hypot(w.normal[0], w.normal[1]);
    if (!(n > 0)) throw std::invalid_argument("contact: a wall normal must be a non-zero vector");
    w.normal[0] /= n; w.normal[1] /= n;
  }
  d_s_ = cfg_.distance_factor * model.dx_m();
  c_s_ = cfg_.stiffness_factor * model.micromodulus();
  delta_ = model.horizon_m();
  dV_ = model.node_volume_m3(0);
  all_nodes_.resize(model.num_nodes());
  std::iota(all_nodes_.begin(), all_nodes_.end(), 0);
}

void ShortRangeContact::compute(const structure::PdModel& model, std::span<const int> label, std::vector<double>& bx,
                                std::vector<double>& by) {
  const int n = model.num_nodes();
  if (cfg_.between_fragments_only && label.size() != std::size_t(n))
    throw std::invalid_argument("contact: between_fragments_only needs one fragment label per node (find_fragments)");
  bx.assign(n, 0.0);
  by.assign(n, 0.0);
  pairs_ = 0; wall_nodes_ = 0;
  // Current positions y = x + u and their bounding box.
  y_x_.resize(n); y_y_.resize(n);
  double lo[2]{1e300, 1e300}, hi[2]{-1e300, -1e300};
  for (int i = 0; i < n; ++i) {
    y_x_[i] = model.ref_x(i) + model.ux(i);
    y_y_[i] = model.ref_y(i) + model.uy(i);
    if (!std::isfinite(y_x_[i]) || !std::isfinite(y_y_[i]))
      throw structure::NumericalFailure("contact: non-finite position of node " + std::to_string(i) + " at step " +
                                        std::to_string(model.steps()) + ": the run diverged; reduce dt");
    lo[0] = std::min(lo[0], y_x_[i]); hi[0] = std::max(hi[0], y_x_[i]);
    lo[1] = std::min(lo[1], y_y_[i]); hi[1] = std::max(hi[1], y_y_[i]);
  }
  // Cell list with cells of size d_S: every pair closer than d_S sits in the same or adjacent cells.
  const double h = d_s_;
  const long cx = long((hi[0] - lo[0]) / h) + 1, cy = long((hi[1] - lo[1]) / h) + 1;
  if (cx * cy > 64L * n + 1024)
    throw structure::NumericalFailure("contact: the body spread over " + std::to_string(cx) + " x " + std::to_string(cy) +
                                      " contact cells at step " + std::to_string(model.steps()) +
                                      " (nodes flew apart): reduce dt or check the loads");
  head_.assign(std::size_t(cx * cy), -1);
  next_.resize(n);
  auto cell_of = [&](int i, long& ix, long& iy) {
    ix = std::min(cx - 1, long((y_x_[i] - lo[0]) / h));
    iy = std::min(cy - 1, long((y_y_[i] - lo[1]) / h));
  };
  for (int i = 0; i < n; ++i) {
    long ix, iy;
    cell_of(i, ix, iy);
    next_[i] = head_[iy * cx + ix];
    head_[iy * cx + ix] = i;
  }
  const double k = c_s_ / delta_ * dV_;  // N/m³ per metre of overlap (the ΔV_j of the pair law)
  const double ref_fraction2 = cfg_.reference_fraction * cfg_.reference_fraction;
  auto pair = [&](int i, int j) {
    const double ex = y_x_[j] - y_x_[i], ey = y_y_[j] - y_y_[i];
    const double r2 = ex * ex + ey * ey;
    if (r2 >= d_s_ * d_s_) return;
    if (cfg_.between_fragments_only && label[i] == label[j]) return;
    const double X = model.ref_x(j) - model.ref_x(i), Y = model.ref_y(j) - model.ref_y(i);
    const double d = std::min(std::sqrt(ref_fraction2 * (X * X + Y * Y)), d_s_);  // d_ij
    const double r = std::sqrt(r2);
    if (r >= d || r == 0) return;
    ++pairs_;
    const double g = k * (r - d) / r;  // < 0: pushes i away from j
    bx[i] += g * ex; by[i] += g * ey;
    bx[j] -= g * ex; by[j] -= g * ey;
  };
  // Each pair once: own cell (j after i in the chain) and 4 of the 8 neighbour cells.
  static constexpr int nb[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  for (long iy = 0; iy < cy; ++iy)
    for (long ix = 0; ix < cx; ++ix)
      for (int i = head_[iy * cx + ix]; i >= 0; i = next_[i]) {
        for (int j = next_[i]; j >= 0; j = next_[j]) pair(i, j);
        for (const auto& o : nb) {
          const long jx = ix + o[0], jy = iy + o[1];
          if (jx < 0 || jx >= cx || jy >= cy) continue;
          for (int j = head_[jy * cx + jx]; j >= 0; j = next_[j]) pair(i, j);
        }
      }
  // Walls: the mirror node at distance 2g.
  for (const auto& w : cfg_.walls)
    for (int i = 0; i < n; ++i) {
      const double gap = (y_x_[i] - w.point_m[0]) * w.normal[0] + (y_y_[i] - w.point_m[1]) * w.normal[1];
      if (gap >= 0.5 * d_s_) continue;
      ++wall_nodes_;
      const double push = k * (d_s_ - 2.0 * gap);
      bx[i] += push * w.normal[0];
      by[i] += push * w.normal[1];
    }
}

void ShortRangeContact::apply(structure::PdModel& model, std::span<const int> label, std::span<const double> ext_bx,
                              std::span<const double> ext_by) {
  compute(model, label, fx_, fy_);
  const std::size_t n = fx_.size();
  if (!ext_bx.empty() || !ext_by.empty()) {
    if (ext_bx.size() != n || ext_by.size() != n)
      throw std::invalid_argument("contact: the external body force needs one value per node (" + std::to_string(n) + ")");
    for (std::size_t i = 0; i < n; ++i) { fx_[i] += ext_bx[i]; fy_[i] += ext_by[i]; }
  }
  model.set_body_force(all_nodes_, fx_, fy_);
}

double ShortRangeContact::stable_dt(const structure::PdModel& model, int max_partners) const {
  // Silling & Askari (2005), eq. 8 with the contact springs c_S ΔV/δ added to the row sum.
  const double rho = model.config().density_kg_m3;
  const double row_bonds = 2.0 * rho / std::pow(model.stable_dt_silling_askari(), 2);
  const double row = row_bonds + max_partners * c_s_ * dV_ / delta_ + (cfg_.walls.empty() ? 0.0 : 2.0 * c_s_ * dV_ / delta_);
  return std::min(std::sqrt(2.0 * rho / row), model.stable_dt_simple());
}

}  // namespace fsi::fracture
