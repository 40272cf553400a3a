// Study (ctest label `study`): interpolation error of the consistent mappings against the
// structure's node count, fluid markers 5x coarser, smooth field on an ellipse; RBF with the
// automatic radius (support_factor x spacing, stationary) for several factors and with a fixed
// radius (non-stationary). Prints the table of docs/coupling-math.md §1.4.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "fsi/mapping/mapping.hpp"

namespace fm = fsi::mapping;

namespace {
fm::Vec2Array ellipse(int n, double phase) {
  fm::Vec2Array p(n, 2);
  for (int k = 0; k < n; ++k) {
    const double s = 2.0 * std::numbers::pi * (k + phase) / n;
    p(k, 0) = 0.6 * std::cos(s) + 0.2, p(k, 1) = 0.35 * std::sin(s) - 0.1;
  }
  return p;
}
fm::Vec2Array field(const fm::Vec2Array& x) {
  fm::Vec2Array f(x.rows(), 2);
  f.col(0) = (2.0 * x.col(0) + x.col(1)).array().sin();
  f.col(1) = 0.5 * (x.col(0) - 3.0 * x.col(1)).array().cos();
  return f;
}
double error(const std::string& name, fm::Options o, int n) {
  auto m = fm::make(name, o);
  const fm::Vec2Array s = ellipse(n, 0.0), t = ellipse(n / 5, 0.37);
  m->compute(s, t);
  return (m->map(field(s)) - field(t)).cwiseAbs().maxCoeff();
}
}  // namespace

TEST(MappingStudy, InterpolationErrorTable) {
  const int sizes[] = {200, 400, 800, 1600};
  std::printf("| mapping | n = 200 | 400 | 800 | 1600 |\n|---|---|---|---|---|\n");
  auto row = [&](const std::string& label, const std::string& name, fm::Options o) {
    std::printf("| %s |", label.c_str());
    for (int n : sizes) {
      const double e = error(name, o, n);
      std::printf(" %.2e |", e);
      EXPECT_TRUE(std::isfinite(e) && e < 0.1) << label << ", n = " << n;
    }
    std::printf("\n");
  };
  row("nearest-neighbor", "nearest-neighbor", {});
  row("nearest-projection", "nearest-projection", {});
  for (double f : {4.0, 6.0, 8.0, 12.0}) {
    fm::Options o;
    o.support_factor = f;
    char label[64];
    std::snprintf(label, sizeof label, "rbf, support_factor %.0f", f);
    row(label, "rbf", o);
  }
  fm::Options fixed;
  fixed.support_radius = 0.2;
  row("rbf, support_radius 0.2", "rbf", fixed);
}
