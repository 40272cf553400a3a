// The regularised delta function of the immersed-boundary method: Roma, Peskin & Berger (1999)
// 3-cell kernel (seed eq. 3.13), δ_h(x, y) = φ(x/h) φ(y/h) / h².
//
//   φ(r) = (1 + sqrt(1 − 3r²)) / 3                     |r| ≤ 1/2
//   φ(r) = (5 − 3|r| − sqrt(1 − 3(1 − |r|)²)) / 6      1/2 ≤ |r| ≤ 3/2
//   φ(r) = 0                                            |r| ≥ 3/2
//
// Discrete moment conditions (seed §2, tested in tests/ibm/test_kernel.cpp): for any offset,
// Σ_i φ(r − i) = 1, Σ_i (r − i) φ(r − i) = 0, Σ_i φ(r − i)² = 1/2.
#pragma once
#include <cmath>

namespace fsi::fluid::ibm {

inline constexpr double kernel_half_width = 1.5;  // support of φ in cells, each side

inline double roma_phi(double r) {
  const double a = std::fabs(r);
  if (a <= 0.5) return (1.0 + std::sqrt(1.0 - 3.0 * a * a)) / 3.0;
  if (a <= 1.5) {
    const double b = 1.0 - a;
    return (5.0 - 3.0 * a - std::sqrt(std::fmax(0.0, 1.0 - 3.0 * b * b))) / 6.0;
  }
  return 0.0;
}

}  // namespace fsi::fluid::ibm
