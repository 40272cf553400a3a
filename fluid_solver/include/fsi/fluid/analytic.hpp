// Exact solutions the tests, the case checks and the study compare with. Nondimensional.
#pragma once
#include <array>

namespace fsi::fluid::analytic {

// Taylor–Green vortex on [0, 2π)², decaying as F = exp(−2t/Re):
//   u = −cos x sin y F,  v = sin x cos y F,  p = −(cos 2x + cos 2y) F² / 4.
double tg_u(double x, double y, double t, double re);
double tg_v(double x, double y, double t, double re);
double tg_p(double x, double y, double t, double re);

// Plane Poiseuille flow between walls y = 0 and y = h with bulk velocity U_b:
//   u = 6 U_b y(h − y)/h²,  dp/dx = −12 U_b / (Re h²)  (−12/Re with L0 = h, U0 = U_b).
double poiseuille_u(double y, double h, double u_bulk);

// A manufactured solution on the unit box with u = v = 0 on all walls, divergence-free and
// with a convective term that is not a gradient:
//   ψ = sin²(πx) sin²(πy) g(t),  u = ∂ψ/∂y,  v = −∂ψ/∂x,  p = cos(πx) cos(πy) g(t),  g = cos t.
// The body force f = ∂u/∂t + ∇·(uu) + ∇p − ∇²u/Re makes it exact.
struct Manufactured {
  double re = 10;
  double u(double x, double y, double t) const;
  double v(double x, double y, double t) const;
  double p(double x, double y, double t) const;
  std::array<double, 2> force(double x, double y, double t) const;
};

// Ghia, Ghia & Shin (1982), lid-driven cavity Re = 100: u on the vertical centreline x = 0.5
// and v on the horizontal centreline y = 0.5 (Table I and II).
struct GhiaPoint { double s, value; };
extern const std::array<GhiaPoint, 17> ghia_re100_u;  // (y, u)
extern const std::array<GhiaPoint, 17> ghia_re100_v;  // (x, v)

}  // namespace fsi::fluid::analytic
