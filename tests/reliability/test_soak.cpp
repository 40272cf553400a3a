// Soak: many coupling windows with the analytic dummies at 10^3 points. Checks that nothing is
// lost or reordered (the coupler and every participant refuse a sequence number that is not the
// previous one + 1; the dummies check every window's input against its analytic value, which
// depends on the window number) and that memory stays bounded (resident set sampled from /proc
// during the run; growth between the first fifth and the end reported and bounded).
// Windows: FSI_SOAK_WINDOWS at build time (1000 in the default suite, 100000 for label `slow`),
// or the environment variable FSI_SOAK_WINDOWS.
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <map>

#include "util.hpp"

using namespace fsi::reliability;

namespace {
struct Series {
  std::vector<std::pair<double, long>> samples;  // (t, KiB)
  // min or max over the samples [lo, hi) of the run (fractions of the sample count)
  long at_fraction(double lo, double hi, bool max) const {
    const std::size_t n = samples.size(), a = std::size_t(lo * double(n)), b = std::max(a + 1, std::size_t(hi * double(n)));
    if (n == 0) return -1;
    long v = max ? 0 : std::numeric_limits<long>::max();
    for (std::size_t i = a; i < std::min(b, n); ++i) v = max ? std::max(v, samples[i].second) : std::min(v, samples[i].second);
    return v;
  }
};
}  // namespace

TEST(Soak, ManyWindowsWithoutLossAndWithBoundedMemory) {
  long windows = FSI_SOAK_WINDOWS;
  if (const char* e = std::getenv("FSI_SOAK_WINDOWS")) windows = std::atol(e);
  const int points = 1000;
  TempDir d;
  Launch l(d, dummies_scene(int(windows), points, 30), {"--grace", "1"});
  std::map<std::string, Series> rss;
  std::map<std::string, pid_t> pids;
  const auto t0 = std::chrono::steady_clock::now();
  while (l.running()) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (auto [name, exe] : {std::pair{"coupler", "fsi-coupler"}, {"fluid", "fsi-dummy"}, {"structure", "fsi-dummy"}}) {
      if (!pids.count(name) || pids[name] < 0) pids[name] = find_process(l.out.string(), exe, name);
      if (pids[name] > 0) {
        long k = rss_kib(pids[name]);
        if (k > 0) rss[name].samples.push_back({t, k});
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(windows > 10000 ? 250 : 20));
  }
  auto r = l.finish(3600);
  ASSERT_EQ(r.code, 0) << r.output.substr(0, 4000);
  EXPECT_EQ(r.summary["windows_done"], windows);
  EXPECT_EQ(r.summary["fluid_windows"], windows);
  EXPECT_EQ(r.summary["structure_windows"], windows);
  EXPECT_EQ(r.summary["participants"]["structure"]["steps"], windows * 10);
  EXPECT_LT(r.summary["fluid_max_rel_error"].get<double>(), 1e-12);
  EXPECT_LT(r.summary["structure_max_rel_error"].get<double>(), 1e-12);
  // bytes: every window's payload arrived (Hello + window outputs + Finalize, both sides)
  const double in = r.summary["participants"]["coupler"]["comm"]["bytes_in"].get<double>();
  EXPECT_GT(in, double(windows) * points * 16 * 3);  // forces + displacements + velocities, 16 B each
  std::ostringstream rep;
  rep << "soak: " << windows << " windows, " << points << " points, " << r.seconds << " s ("
      << double(windows) / r.seconds << " windows/s); resident memory (KiB) max over the second tenth of the samples -> max over the last fifth:";
  for (auto& [name, s] : rss) {
    const long a = s.at_fraction(0.1, 0.2, true), b = s.at_fraction(0.8, 1.0, true);
    rep << "  " << name << " " << a << " -> " << b << " (" << (b - a >= 0 ? "+" : "") << (b - a) << ", " << s.samples.size()
        << " samples)";
    if (s.samples.size() >= 10 && a > 0) {
      // bounded: a leak of 100 bytes per window over 10^5 windows is 10 MB
      EXPECT_LT(b - a, 4096 + a / 20) << name << " grew from " << a << " to " << b << " KiB";
    }
    ::testing::Test::RecordProperty(name + "_rss_growth_kib", std::to_string(b - a));
  }
  std::cout << rep.str() << std::endl;
  EXPECT_GE(rss.size(), 3u) << "could not sample the processes' memory";
}
