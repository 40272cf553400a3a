#include "fsi/fluid/analytic.hpp"

#include <cmath>
#include <numbers>

namespace fsi::fluid::analytic {

double tg_u(double x, double y, double t, double re) { return -std::cos(x) * std::sin(y) * std::exp(-2 * t / re); }
double tg_v(double x, double y, double t, double re) { return std::sin(x) * std::cos(y) * std::exp(-2 * t / re); }
double tg_p(double x, double y, double t, double re) {
  return -(std::cos(2 * x) + std::cos(2 * y)) * std::exp(-4 * t / re) / 4;
}

double poiseuille_u(double y, double h, double u_bulk) { return 6 * u_bulk * y * (h - y) / (h * h); }

namespace {
constexpr double pi = std::numbers::pi;
}

double Manufactured::u(double x, double y, double t) const {
  const double sx = std::sin(pi * x);
  return pi * sx * sx * std::sin(2 * pi * y) * std::cos(t);
}
double Manufactured::v(double x, double y, double t) const {
  const double sy = std::sin(pi * y);
  return -pi * std::sin(2 * pi * x) * sy * sy * std::cos(t);
}
double Manufactured::p(double x, double y, double t) const { return std::cos(pi * x) * std::cos(pi * y) * std::cos(t); }

std::array<double, 2> Manufactured::force(double x, double y, double t) const {
  const double g = std::cos(t), dg = -std::sin(t);
  const double X = pi * x, Y = pi * y;
  const double sx = std::sin(X), sy = std::sin(Y), s2x = std::sin(2 * X), s2y = std::sin(2 * Y);
  const double c2x = std::cos(2 * X), c2y = std::cos(2 * Y);
  const double p2 = pi * pi, p3 = p2 * pi;
  const double uu = pi * sx * sx * s2y * g, vv = -pi * s2x * sy * sy * g;
  const double u_t = pi * sx * sx * s2y * dg, v_t = -pi * s2x * sy * sy * dg;
  const double u_x = p2 * s2x * s2y * g, u_y = 2 * p2 * sx * sx * c2y * g;
  const double v_x = -2 * p2 * c2x * sy * sy * g, v_y = -p2 * s2x * s2y * g;
  const double lap_u = 2 * p3 * c2x * s2y * g - 4 * p3 * sx * sx * s2y * g;
  const double lap_v = 4 * p3 * s2x * sy * sy * g - 2 * p3 * s2x * c2y * g;
  const double p_x = -pi * std::sin(X) * std::cos(Y) * g, p_y = -pi * std::cos(X) * std::sin(Y) * g;
  // f = ∂u/∂t + (u·∇)u + ∇p − ∇²u/Re   ((u·∇)u = ∇·(uu) since ∇·u = 0)
  return {u_t + uu * u_x + vv * u_y + p_x - lap_u / re, v_t + uu * v_x + vv * v_y + p_y - lap_v / re};
}

// Ghia, Ghia & Shin, J. Comput. Phys. 48 (1982) 387–411, Tables I and II, Re = 100.
const std::array<GhiaPoint, 17> ghia_re100_u{{{0.0000, 0.00000},  {0.0547, -0.03717}, {0.0625, -0.04192},
                                               {0.0703, -0.04775}, {0.1016, -0.06434}, {0.1719, -0.10150},
                                               {0.2813, -0.15662}, {0.4531, -0.21090}, {0.5000, -0.20581},
                                               {0.6172, -0.13641}, {0.7344, 0.00332},  {0.8516, 0.23151},
                                               {0.9531, 0.68717},  {0.9609, 0.73722},  {0.9688, 0.78871},
                                               {0.9766, 0.84123},  {1.0000, 1.00000}}};
const std::array<GhiaPoint, 17> ghia_re100_v{{{0.0000, 0.00000},  {0.0625, 0.09233},  {0.0703, 0.10091},
                                               {0.0781, 0.10890},  {0.0938, 0.12317},  {0.1563, 0.16077},
                                               {0.2266, 0.17507},  {0.2344, 0.17527},  {0.5000, 0.05454},
                                               {0.8047, -0.24533}, {0.8594, -0.22445}, {0.9063, -0.16914},
                                               {0.9453, -0.10313}, {0.9531, -0.08864}, {0.9609, -0.07391},
                                               {0.9688, -0.05906}, {1.0000, 0.00000}}};

}  // namespace fsi::fluid::analytic
