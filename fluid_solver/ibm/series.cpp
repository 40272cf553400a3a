#include "ibm/series.hpp"

#include <algorithm>
#include <cmath>

namespace fsi::fluid::ibm {

SeriesStats series_stats(const std::vector<double>& t, const std::vector<double>& y, double t_from) {
  SeriesStats s;
  const std::size_t n = std::min(t.size(), y.size());
  if (n == 0) return s;
  s.last = y[n - 1];
  std::size_t k0 = 0;
  while (k0 < n && t[k0] < t_from) ++k0;
  if (k0 + 1 >= n) { s.mean = s.last; s.samples = int(n - k0); return s; }
  s.samples = int(n - k0);
  double w = 0, m = 0, lo = y[k0], hi = y[k0];
  for (std::size_t k = k0 + 1; k < n; ++k) {  // trapezoidal time average
    const double dt = t[k] - t[k - 1];
    w += dt;
    m += 0.5 * dt * (y[k] + y[k - 1]);
    lo = std::min(lo, y[k]);
    hi = std::max(hi, y[k]);
  }
  s.mean = w > 0 ? m / w : s.last;
  double var = 0;
  for (std::size_t k = k0 + 1; k < n; ++k) {
    const double dt = t[k] - t[k - 1], a = y[k] - s.mean, b = y[k - 1] - s.mean;
    var += 0.5 * dt * (a * a + b * b);
  }
  s.std = w > 0 ? std::sqrt(var / w) : 0;
  s.amplitude = 0.5 * (hi - lo);
  // Dominant frequency from up-crossings of the mean (linearly interpolated crossing times);
  // ignore crossings from noise far below the oscillation amplitude.
  const double band = 0.05 * s.amplitude;
  std::vector<double> ups;
  bool below = y[k0] < s.mean - band;
  for (std::size_t k = k0 + 1; k < n; ++k) {
    if (y[k] < s.mean - band) below = true;
    else if (below && y[k] >= s.mean) {
      const double f = (s.mean - y[k - 1]) / (y[k] - y[k - 1]);
      ups.push_back(t[k - 1] + std::clamp(f, 0.0, 1.0) * (t[k] - t[k - 1]));
      below = false;
    }
  }
  if (ups.size() >= 2) s.frequency = double(ups.size() - 1) / (ups.back() - ups.front());
  return s;
}

}  // namespace fsi::fluid::ibm
