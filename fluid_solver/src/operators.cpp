// MAC-grid finite differences (operators.hpp). Row loops over j (OpenMP), contiguous i inside.
#include "fsi/fluid/operators.hpp"

#include <algorithm>
#include <cmath>

namespace fsi::fluid {

void momentum_rhs(const Field& u, const Field& v, double inv_re, Field& ru, Field& rv) {
  const Grid& g = *u.grid;
  const int nx = g.nx, ny = g.ny;
  const std::ptrdiff_t s = g.stride();
  const double idx = 1.0 / g.dx, idy = 1.0 / g.dy;
  const double nux = inv_re * idx * idx, nuy = inv_re * idy * idy;
  const double* U = u.data.data();
  const double* V = v.data.data();
  double* RU = ru.data.data();
  double* RV = rv.data.data();
#pragma omp parallel for schedule(static) if (omp_worth(g))
  for (int j = 0; j < ny; ++j) {
    const std::size_t row = g.idx(0, j);
#pragma omp simd
    for (int i = 0; i < nx; ++i) {
      const std::size_t c = row + i;
      // u at (i+1, j+½)Δ: −∂(uu)/∂x with u averaged to the cell centres i and i+1,
      // −∂(vu)/∂y with u and v averaged to the corners (i+1, j) and (i+1, j+1).
      const double ue = 0.5 * (U[c] + U[c + 1]), uw = 0.5 * (U[c - 1] + U[c]);
      const double un = 0.5 * (U[c] + U[c + s]), us = 0.5 * (U[c - s] + U[c]);
      const double vn = 0.5 * (V[c] + V[c + 1]), vs = 0.5 * (V[c - s] + V[c - s + 1]);
      const double conv_u = (ue * ue - uw * uw) * idx + (vn * un - vs * us) * idy;
      const double lap_u = nux * (U[c + 1] - 2 * U[c] + U[c - 1]) + nuy * (U[c + s] - 2 * U[c] + U[c - s]);
      RU[c] = lap_u - conv_u;
      // v at (i+½, j+1)Δ: −∂(uv)/∂x at the corners (i, j+1) and (i+1, j+1), −∂(vv)/∂y at the centres.
      const double vN = 0.5 * (V[c] + V[c + s]), vS = 0.5 * (V[c - s] + V[c]);
      const double ve = 0.5 * (V[c] + V[c + 1]), vw = 0.5 * (V[c - 1] + V[c]);
      const double uE = 0.5 * (U[c] + U[c + s]), uW = 0.5 * (U[c - 1] + U[c - 1 + s]);
      const double conv_v = (uE * ve - uW * vw) * idx + (vN * vN - vS * vS) * idy;
      const double lap_v = nux * (V[c + 1] - 2 * V[c] + V[c - 1]) + nuy * (V[c + s] - 2 * V[c] + V[c - s]);
      RV[c] = lap_v - conv_v;
    }
  }
}

void divergence(const Field& u, const Field& v, double scale, Field& div) {
  const Grid& g = *u.grid;
  const std::ptrdiff_t s = g.stride();
  const double idx = scale / g.dx, idy = scale / g.dy;
  const double* U = u.data.data();
  const double* V = v.data.data();
  double* D = div.data.data();
#pragma omp parallel for schedule(static) if (omp_worth(g))
  for (int j = 0; j < g.ny; ++j) {
    const std::size_t row = g.idx(0, j);
#pragma omp simd
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t c = row + i;
      D[c] = (U[c] - U[c - 1]) * idx + (V[c] - V[c - s]) * idy;
    }
  }
}

void subtract_gradient(const Field& phi, double c, Field& u, Field& v) {
  const Grid& g = *u.grid;
  const std::ptrdiff_t s = g.stride();
  const double cx = c / g.dx, cy = c / g.dy;
  const double* P = phi.data.data();
  double* U = u.data.data();
  double* V = v.data.data();
#pragma omp parallel for schedule(static) if (omp_worth(g))
  for (int j = 0; j < g.ny; ++j) {
    const std::size_t row = g.idx(0, j);
#pragma omp simd
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = row + i;
      U[k] -= cx * (P[k + 1] - P[k]);
      V[k] -= cy * (P[k + s] - P[k]);
    }
  }
}

double max_abs_divergence(const Field& u, const Field& v) {
  const Grid& g = *u.grid;
  double m = 0;
#pragma omp parallel for reduction(max : m) schedule(static) if (omp_worth(g))
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      m = std::max(m, std::abs((u(i, j) - u(i - 1, j)) / g.dx + (v(i, j) - v(i, j - 1)) / g.dy));
  return m;
}

void vorticity_nodes(const Field& u, const Field& v, double* out) {
  const Grid& g = *u.grid;
  for (int J = 0; J <= g.ny; ++J)
    for (int I = 0; I <= g.nx; ++I)
      out[std::size_t(J) * (g.nx + 1) + I] =
          (v(I, J - 1) - v(I - 1, J - 1)) / g.dx - (u(I - 1, J) - u(I - 1, J - 1)) / g.dy;
}

}  // namespace fsi::fluid
