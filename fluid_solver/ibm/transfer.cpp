#include "ibm/transfer.hpp"

#include <algorithm>
#include <cmath>

#include "ibm/kernel.hpp"

namespace fsi::fluid::ibm {

namespace {
// Kernel weights along one axis: grid points at x0 + i·d, i in [lo, hi] (the stored range).
void axis_weights(double pos, double x0, double d, int lo, int hi, int& i0, std::array<double, 3>& w) {
  const double r = (pos - x0) / d;             // marker position in grid-index units
  i0 = int(std::lround(r)) - 1;                // nearest point and its two neighbours
  for (int a = 0; a < 3; ++a) {
    const int i = i0 + a;
    w[a] = (i < lo || i > hi) ? 0.0 : roma_phi(r - i);
  }
  // Keep the 3-point block inside storage; the weights of points outside are already 0.
  const int i0c = std::clamp(i0, lo, hi - 2), shift = i0c - i0;
  std::array<double, 3> ws{};
  for (int a = 0; a < 3; ++a) ws[a] = (a + shift >= 0 && a + shift < 3) ? w[a + shift] : 0.0;
  w = ws;
  i0 = i0c;
}
}  // namespace

Stencil make_stencil(const Grid& g, Stagger s, double x, double y) {
  Stencil st;
  const double x0 = x_of(g, s, 0), y0 = y_of(g, s, 0);
  axis_weights(x, x0, g.dx, -Grid::ghost, g.nx + Grid::ghost - 1, st.i0, st.wx);
  axis_weights(y, y0, g.dy, -Grid::ghost, g.ny + Grid::ghost - 1, st.j0, st.wy);
  return st;
}

void make_stencils(const Grid& g, Stagger s, std::span<const double> x, std::span<const double> y,
                   std::vector<Stencil>& out) {
  out.resize(x.size());
  for (std::size_t l = 0; l < x.size(); ++l) out[l] = make_stencil(g, s, x[l], y[l]);
}

void interpolate_all(const Field& f, std::span<const Stencil> st, std::span<double> out) {
  for (std::size_t l = 0; l < st.size(); ++l) out[l] = interpolate(f, st[l]);
}

void spread_all(Field& f, std::span<const Stencil> st, std::span<const double> force, std::span<const double> volume) {
  const double inv_area = 1.0 / (f.grid->dx * f.grid->dy);
  for (std::size_t l = 0; l < st.size(); ++l) spread(f, st[l], force[l] * volume[l], inv_area);
}

}  // namespace fsi::fluid::ibm
