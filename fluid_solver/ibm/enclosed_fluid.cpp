#include "ibm/enclosed_fluid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace fsi::fluid::ibm {

void EnclosedFluid::build(const Grid& g, const MarkerSet& m, double outline_offset) {
  const std::size_t n = m.size();
  if (n < 3) throw std::invalid_argument("enclosed fluid: needs a marker chain of at least 3 markers (got " + std::to_string(n) + ")");
  markers_ = n;
  // Orientation from the signed area (shoelace): outward normal of a counter-clockwise chain is
  // the tangent turned clockwise.
  double a2 = 0;
  for (std::size_t l = 0; l < n; ++l) {
    const std::size_t k = (l + 1) % n;
    a2 += m.x[l] * m.y[k] - m.x[k] * m.y[l];
  }
  const double orient = a2 >= 0 ? 1.0 : -1.0;
  px_.resize(n), py_.resize(n);
  double ymin = 1e300, ymax = -1e300;  // rows to scan
  for (std::size_t l = 0; l < n; ++l) {
    // an open chain's ends take one-sided tangents (its closing segment is not a surface)
    const std::size_t a = m.closed || l > 0 ? (l + n - 1) % n : l, b = m.closed || l + 1 < n ? (l + 1) % n : l;
    const double tx = m.x[b] - m.x[a], ty = m.y[b] - m.y[a], len = std::hypot(tx, ty);
    const double nx = len > 0 ? orient * ty / len : 0.0, ny = len > 0 ? -orient * tx / len : 0.0;
    px_[l] = m.x[l] + outline_offset * nx;
    py_[l] = m.y[l] + outline_offset * ny;
    ymin = std::min(ymin, py_[l]), ymax = std::max(ymax, py_[l]);
  }
  face_.clear(), owner_.clear(), is_v_.clear(), volume_.clear();
  area_[0] = area_[1] = 0;
  for (const Stagger st : {Stagger::u_face, Stagger::v_face}) {
    const bool v = st == Stagger::v_face;
    const int i_max = v ? g.nx - 1 : g.nx - 2, j_max = v ? g.ny - 2 : g.ny - 1;  // interior faces only
    const double x0 = x_of(g, st, 0);
    for (int j = 0; j <= j_max; ++j) {
      const double y = y_of(g, st, j);
      if (y < ymin || y > ymax) continue;
      // The outline's crossings of this row (even-odd rule), sorted: faces between pairs are inside.
      cross_.clear();
      for (std::size_t l = 0; l < n; ++l) {
        const std::size_t k = (l + 1) % n;
        if ((py_[l] > y) != (py_[k] > y)) cross_.push_back(px_[l] + (y - py_[l]) * (px_[k] - px_[l]) / (py_[k] - py_[l]));
      }
      std::sort(cross_.begin(), cross_.end());
      const double vol = g.dx * dy_of(g, st, j);
      for (std::size_t c = 0; c + 1 < cross_.size(); c += 2) {
        const int i_lo = std::max(0, int(std::ceil((cross_[c] - x0) / g.dx)));
        const int i_hi = std::min(i_max, int(std::ceil((cross_[c + 1] - x0) / g.dx)) - 1);
        for (int i = i_lo; i <= i_hi; ++i) {
          const double x = x0 + i * g.dx;
          int best = 0;
          double d2 = std::numeric_limits<double>::max();
          for (std::size_t l = 0; l < n; ++l) {  // nearest marker owns the face
            const double e = (m.x[l] - x) * (m.x[l] - x) + (m.y[l] - y) * (m.y[l] - y);
            if (e < d2) d2 = e, best = int(l);
          }
          face_.push_back(g.idx(i, j));
          owner_.push_back(best);
          is_v_.push_back(v ? 1 : 0);
          volume_.push_back(vol);
          area_[v ? 1 : 0] += vol;
        }
      }
    }
  }
}

void EnclosedFluid::momentum(const Field& u, const Field& v, std::vector<double>& p) const {
  p.assign(2 * markers_, 0.0);
  for (std::size_t f = 0; f < face_.size(); ++f) {
    const double q = (is_v_[f] ? v.data[face_[f]] : u.data[face_[f]]) * volume_[f];
    p[2 * std::size_t(owner_[f]) + is_v_[f]] += q;
  }
}

}  // namespace fsi::fluid::ibm
