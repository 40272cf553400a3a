// Statistics of a force-coefficient time series (possibly with a variable Δt): time-weighted
// mean and standard deviation, half peak-to-peak amplitude and the dominant frequency from the
// mean up-crossings, over the window t ≥ t_from.
#pragma once
#include <vector>

namespace fsi::fluid::ibm {

struct SeriesStats {
  double mean = 0, std = 0, amplitude = 0, frequency = 0, last = 0;
  int samples = 0;
};

SeriesStats series_stats(const std::vector<double>& t, const std::vector<double>& y, double t_from);

}  // namespace fsi::fluid::ibm
