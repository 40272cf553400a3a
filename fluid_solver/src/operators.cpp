// MAC-grid finite differences (operators.hpp). Row loops over j (OpenMP), contiguous i inside.
#include "fsi/fluid/operators.hpp"

#include <algorithm>
#include <cmath>

namespace fsi::fluid {

namespace {

// The y direction of the momentum balance, row by row. A uniform grid: its one spacing Δy, u and v
// averaged midway, the 3-point Laplacian with ν/Δy². A grid stretched in y (grid.hpp; CaNS's
// mom_xyz_ad/…_diff in z): a u row sits at yc(j), midway between the v faces j−1 and j, so its y
// fluxes at those faces are divided by dyc(j) and u is interpolated to them linearly (weights from
// the two cell heights); a v row sits at yf(j): its y fluxes at the centres j and j+1 are divided
// by dyf(j), and v averaged to a centre is exact (midway).
struct UniformY {
  double idy, nuy;
  UniformY row(int) const { return *this; }
  double u_north(double uc, double un) const { return 0.5 * (uc + un); }  // u at the v face above
  double u_south(double us, double uc) const { return 0.5 * (us + uc); }
  double idy_u() const { return idy; }  // 1/height of a u row's control volume
  double idy_v() const { return idy; }
  double lap_u(double us, double uc, double un) const { return nuy * (un - 2 * uc + us); }
  double lap_v(double vs, double vc, double vn) const { return nuy * (vn - 2 * vc + vs); }
};
struct StretchedY {
  const Grid* g;
  double inv_re;
  double wn0 = 0, wn1 = 0, ws0 = 0, ws1 = 0, idyc = 0, idyf = 0, idyf_s = 0, hn = 0;
  StretchedY row(int j) const {
    const double hs = g->dyc(j - 1), h = g->dyc(j), hn_ = g->dyc(j + 1);
    // u at the v face j (between rows j, j+1) and j−1: linear in y
    return {g, inv_re, hn_ / (h + hn_), h / (h + hn_), h / (hs + h), hs / (hs + h), 1.0 / h, 1.0 / g->dyf(j),
            1.0 / g->dyf(j - 1), hn_};
  }
  double u_north(double uc, double un) const { return wn0 * uc + wn1 * un; }
  double u_south(double us, double uc) const { return ws0 * us + ws1 * uc; }
  double idy_u() const { return idyc; }
  double idy_v() const { return idyf; }
  double lap_u(double us, double uc, double un) const { return inv_re * ((un - uc) * idyf - (uc - us) * idyf_s) * idyc; }
  double lap_v(double vs, double vc, double vn) const { return inv_re * ((vn - vc) / hn - (vc - vs) * idyc) * idyf; }
};

// ru = −∇·(u u) + ν ∇²u on the MAC grid, the y direction from `Y`.
template <class Y>
void momentum_rhs_rows(const Field& u, const Field& v, double inv_re, const Y& y, Field& ru, Field& rv) {
  const Grid& g = *u.grid;
  const int nx = g.nx, ny = g.ny;
  const std::ptrdiff_t s = g.stride();
  const double idx = 1.0 / g.dx, nux = inv_re * idx * idx;
  const double* U = u.data.data();
  const double* V = v.data.data();
  double* RU = ru.data.data();
  double* RV = rv.data.data();
#pragma omp parallel for schedule(static) if (omp_worth(g))
  for (int j = 0; j < ny; ++j) {
    const Y r = y.row(j);
    const double idy_u = r.idy_u(), idy_v = r.idy_v();
    const std::size_t row = g.idx(0, j);
#pragma omp simd
    for (int i = 0; i < nx; ++i) {
      const std::size_t c = row + i;
      // u at (i+1, j+½)Δ: −∂(uu)/∂x with u averaged to the cell centres i and i+1,
      // −∂(vu)/∂y with u and v at the corners (i+1, j) and (i+1, j+1).
      const double ue = 0.5 * (U[c] + U[c + 1]), uw = 0.5 * (U[c - 1] + U[c]);
      const double un = r.u_north(U[c], U[c + s]), us = r.u_south(U[c - s], U[c]);
      const double vn = 0.5 * (V[c] + V[c + 1]), vs = 0.5 * (V[c - s] + V[c - s + 1]);
      const double conv_u = (ue * ue - uw * uw) * idx + (vn * un - vs * us) * idy_u;
      const double lap_u = nux * (U[c + 1] - 2 * U[c] + U[c - 1]) + r.lap_u(U[c - s], U[c], U[c + s]);
      RU[c] = lap_u - conv_u;
      // v at (i+½, j+1)Δ: −∂(uv)/∂x at the corners (i, j+1) and (i+1, j+1), −∂(vv)/∂y at the centres.
      const double vN = 0.5 * (V[c] + V[c + s]), vS = 0.5 * (V[c - s] + V[c]);
      const double ve = 0.5 * (V[c] + V[c + 1]), vw = 0.5 * (V[c - 1] + V[c]);
      const double uE = r.u_north(U[c], U[c + s]), uW = r.u_north(U[c - 1], U[c - 1 + s]);
      const double conv_v = (uE * ve - uW * vw) * idx + (vN * vN - vS * vS) * idy_v;
      const double lap_v = nux * (V[c + 1] - 2 * V[c] + V[c - 1]) + r.lap_v(V[c - s], V[c], V[c + s]);
      RV[c] = lap_v - conv_v;
    }
  }
}

}  // namespace

void momentum_rhs(const Field& u, const Field& v, double inv_re, Field& ru, Field& rv) {
  const Grid& g = *u.grid;
  if (g.stretched) return momentum_rhs_rows(u, v, inv_re, StretchedY{&g, inv_re}, ru, rv);
  const double idy = 1.0 / g.dy;
  momentum_rhs_rows(u, v, inv_re, UniformY{idy, inv_re * idy * idy}, ru, rv);
}

void divergence(const Field& u, const Field& v, double scale, Field& div) {
  const Grid& g = *u.grid;
  const std::ptrdiff_t s = g.stride();
  const double idx = scale / g.dx, idy_uniform = scale / g.dy;
  const double* U = u.data.data();
  const double* V = v.data.data();
  double* D = div.data.data();
#pragma omp parallel for schedule(static) if (omp_worth(g))
  for (int j = 0; j < g.ny; ++j) {
    const std::size_t row = g.idx(0, j);
    const double idy = g.stretched ? scale / g.dyc(j) : idy_uniform;  // (v_j − v_{j−1}) / dyc(j)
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
  const double cx = c / g.dx, cy_uniform = c / g.dy;
  const double* P = phi.data.data();
  double* U = u.data.data();
  double* V = v.data.data();
#pragma omp parallel for schedule(static) if (omp_worth(g))
  for (int j = 0; j < g.ny; ++j) {
    const std::size_t row = g.idx(0, j);
    const double cy = g.stretched ? c / g.dyf(j) : cy_uniform;  // (φ_{j+1} − φ_j) / dyf(j)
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
      m = std::max(m, std::abs((u(i, j) - u(i - 1, j)) / g.dx + (v(i, j) - v(i, j - 1)) / g.dyc(j)));
  return m;
}

void vorticity_nodes(const Field& u, const Field& v, double* out) {
  const Grid& g = *u.grid;
  for (int J = 0; J <= g.ny; ++J)
    for (int I = 0; I <= g.nx; ++I)
      out[std::size_t(J) * (g.nx + 1) + I] =
          (v(I, J - 1) - v(I - 1, J - 1)) / g.dx - (u(I - 1, J) - u(I - 1, J - 1)) / g.dyf(J - 1);
}

}  // namespace fsi::fluid
