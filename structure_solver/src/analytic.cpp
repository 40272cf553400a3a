#include "fsi/structure/analytic.hpp"

#include <cmath>
#include <numbers>

namespace fsi::structure {

double bar_series_displacement(double x, double t, double eps, double L, double c, int terms) {
  const double pi = std::numbers::pi;
  double u = 0;
  for (int n = 0; n < terms; ++n) {  // seed eq. 4.16
    const double k = (2 * n + 1) * pi / (2 * L);
    u += ((n % 2) ? -1.0 : 1.0) / double((2 * n + 1) * (2 * n + 1)) * std::sin(k * x) * std::cos(c * k * t);
  }
  return 8.0 * eps * L / (pi * pi) * u;
}

BarSeriesAt::BarSeriesAt(double x, double eps, double L, double c, int terms) {
  const double pi = std::numbers::pi;
  omega1_ = c * pi / (2 * L);
  scale_ = 8.0 * eps * L / (pi * pi);
  coef_.resize(terms);
  for (int n = 0; n < terms; ++n)
    coef_[n] = ((n % 2) ? -1.0 : 1.0) / double((2 * n + 1) * (2 * n + 1)) * std::sin((2 * n + 1) * pi * x / (2 * L));
}

double BarSeriesAt::operator()(double t) const {
  const double phi = omega1_ * t;
  // z_n = exp(i (2n+1) φ), advanced by exp(2iφ); re-seeded every 256 terms against round-off.
  const double rc = std::cos(2 * phi), rs = std::sin(2 * phi);
  double zc = 0, zs = 0, u = 0;
  for (std::size_t n = 0; n < coef_.size(); ++n) {
    if (n % 256 == 0) { zc = std::cos((2.0 * n + 1) * phi); zs = std::sin((2.0 * n + 1) * phi); }
    u += coef_[n] * zc;
    const double nc = zc * rc - zs * rs;
    zs = zc * rs + zs * rc;
    zc = nc;
  }
  return scale_ * u;
}

namespace {
struct Stiffness { double EI, kGA; };
Stiffness stiffness(const BeamSection& s) {
  double E = s.youngs_modulus_Pa, nu = s.poisson;
  if (s.plane_strain) { E = E / (1 - nu * nu); nu = nu / (1 - nu); }
  const double G = E / (2 * (1 + nu));
  const double kappa = 10 * (1 + nu) / (12 + 11 * nu);
  const double A = s.height_m * s.thickness_m, I = s.thickness_m * std::pow(s.height_m, 3) / 12;
  return {E * I, kappa * G * A};
}
}  // namespace

double timoshenko_tip_deflection_end_load(const BeamSection& s, double P) {
  const auto k = stiffness(s);
  return P * std::pow(s.length_m, 3) / (3 * k.EI) + P * s.length_m / k.kGA;
}

double timoshenko_tip_deflection_uniform(const BeamSection& s, double q) {
  const auto k = stiffness(s);
  return q * std::pow(s.length_m, 4) / (8 * k.EI) + q * s.length_m * s.length_m / (2 * k.kGA);
}

}  // namespace fsi::structure
