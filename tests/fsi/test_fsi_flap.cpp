// A short coupled flap over loopback with real processes (fsi-launch, fsi-coupler, fsi-fluid,
// fsi-structure): configs/flap_coarse_test.toml, 200 implicit-serial windows on coarse grids.
// Checks the tip deflection against the value docs/flap-study.md records for this resolution,
// the conservation of the exchanged force in every window (the total force leaving the fluid,
// converted by hand, against the total load the structure applies), and that no process is left.
// The explicit variant must diverge, be detected and stop with exit code 3 and a clear message.
#include <algorithm>
#include <cstdio>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include <sstream>
#include <thread>

#include "common/process.hpp"
#include "csv_table.hpp"

#include "common/scratch.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const std::string src = FSI_SOURCE_DIR;

using fsi::testing::Table;
using fsi::testing::read_csv;

struct LaunchResult {
  int code = -1;
  std::string log;
  json summary;
  fs::path out;
};

// fsi-launch configs/SCENE into a private output directory (kept for inspection).
LaunchResult launch(const std::string& scene, const std::string& tag) {
  LaunchResult r;
  r.out = fs::temp_directory_path() / ("fsi-flap-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(r.out);
  fsi::testing::remove_at_exit(r.out);
  fsi::testing::remove_at_exit(r.out.string() + ".log");
  const auto done = fsi::testing::Launch(src + "/configs/" + scene, r.out, r.out.string() + ".log", {"--timeout", "150"}).finish(600);
  r.code = done.code;
  r.log = done.output;
  r.summary = done.summary;
  return r;
}

// The coarse flap's tip deflection at t = 0.3 s (summary `tip.final` of
// configs/flap_coarse_test.toml): a REGRESSION value, the code's own output, not a reference.
// Made at commit 4d3a93a (main, 2026-12-23) with `./fsi run configs/flap_coarse_test.toml --out
// DIR`: 2.635938708e-3 m, bitwise the same with OMP_NUM_THREADS=1 and 2. Its history: 2.638e-3 at
// 061fcd8 (2026-12-13), 2.6359e-3 since; the implicit-parallel scheme gives 2.632e-3 (-0.15 %:
// two solutions converged to the coupling tolerance 1e-3 differ by this much). The band, 0.3 %,
// is twice that spread; the former 2 % was 25 times the drift. An intended change of the solvers
// or of the scene (e.g. issue 17's settings) moves it: rerun the command above and put the new
// value and commit here. Since the watch probe (issue 15: u at the requested point A = (0.0155,
// 0.01) on the flap's top face by the least-squares fit, not at the nearest node (0.01545,
// 0.00995) half a spacing inside) it is 2.649873691e-3 m (+0.529 %) with the coupled solution
// bitwise unchanged (fluid_interface.csv identical); OMP_NUM_THREADS=1 and 2 give the same value;
// implicit parallel 2.645968e-3 (-0.15 %, as before).
constexpr double kRegressionTip_m = 2.649873691e-3, kRegressionBand = 3e-3;

bool no_process_left(const fs::path& out) { return fsi::testing::no_process_left(out.string()); }

}  // namespace

TEST(CoupledFlap, ImplicitCoarseFlapDeflectsConservesTheForceAndLeavesNoProcess) {
  const LaunchResult r = launch("flap_coarse_test.toml", "implicit");
  ASSERT_EQ(r.code, 0) << r.log;
  ASSERT_EQ(r.summary.value("status", ""), "ok") << r.summary.dump(2);
  EXPECT_EQ(r.summary["windows_done"], 200);

  // deflection of point A at t = 0.3 s: a regression value (kRegressionTip_m), not a reference
  const double tip = r.summary["tip"]["final"];
  std::printf("[ flap     ] implicit serial: tip %.10e m (regression value %.10e m, %+.3f %%)\n", tip, kRegressionTip_m,
              100 * (tip / kRegressionTip_m - 1));
  EXPECT_NEAR(tip, kRegressionTip_m, kRegressionBand * kRegressionTip_m);
  EXPECT_GE(double(r.summary["coupling_iterations_mean"]), 1.0);
  EXPECT_LT(double(r.summary["coupling_iterations_mean"]), 10.0);

  // the exchanged force, every window: F_structure = -depth * (the fluid's force on itself in N/m,
  // rho_f U0^2 L0 sum_l F_l dV_l, written by the fluid in SI)
  const Table fl = read_csv(r.out / "fluid_interface.csv"), st = read_csv(r.out / "structure_watch.csv");
  ASSERT_EQ(fl.rows.size(), 200u);
  ASSERT_EQ(st.rows.size(), 200u);
  const double scale = 1.0;  // N per N/m: the structure is 1 m deep
  double fmax = 0;
  for (auto& row : fl.rows) fmax = std::max(fmax, std::hypot(row[fl.col("force_on_fluid_x_N_m")], row[fl.col("force_on_fluid_y_N_m")]));
  // the CSV files carry 10 significant digits: agreement to 1e-9 of the largest force is round-off
  const double tol = 1e-9 * scale * fmax;
  for (std::size_t k = 0; k < 200; ++k) {
    ASSERT_EQ(fl.rows[k][fl.col("window")], st.rows[k][st.col("window")]);
    EXPECT_NEAR(st.rows[k][st.col("load_x_N")], -scale * fl.rows[k][fl.col("force_on_fluid_x_N_m")], tol) << k;
    EXPECT_NEAR(st.rows[k][st.col("load_y_N")], -scale * fl.rows[k][fl.col("force_on_fluid_y_N_m")], tol) << k;
  }
  EXPECT_GT(fmax, 1000.0 * 2e-2 * 2e-2 * 1e-2);  // the flap is loaded: above rho_f U0^2 L0 (1 nondimensional unit ~ the drag)
  EXPECT_TRUE(no_process_left(r.out));
  if (!::testing::Test::HasFailure()) fs::remove_all(r.out);
}

TEST(CoupledFlap, ExplicitDivergenceIsDetectedAndStoppedWithoutNaN) {
  const LaunchResult r = launch("flap_coarse_test_explicit.toml", "explicit");
  EXPECT_EQ(r.code, 3) << r.log;  // numerical failure (conventions.md)
  EXPECT_EQ(r.summary.value("status", ""), "failed");
  const std::string err = r.summary.value("error", "");
  for (const char* csv : {"fluid_interface.csv", "structure_watch.csv"}) {
    const Table t = read_csv(r.out / csv);
    EXPECT_GT(t.rows.size(), 3u) << csv;
    for (auto& row : t.rows)
      for (double v : row) EXPECT_TRUE(std::isfinite(v)) << csv;
  }
  // The added-mass instability, read from the CSVs (not from the message): the interface force
  // and the tip's window-to-window motion swing with a growing amplitude. Over the last nine
  // accepted windows in three blocks of three, each block's largest swing is at least 1.5 times
  // the previous block's (measured 2026-12-23: force 4.9x and 3.0x, tip 6.9x and 7.6x).
  auto block_growth = [](const std::vector<double>& swing, const char* what) {
    ASSERT_GE(swing.size(), 9u) << what;
    double prev = 0;
    for (std::size_t b = 0; b < 3; ++b) {
      const auto first = swing.end() - 9 + long(3 * b);
      const double m = *std::max_element(first, first + 3);
      if (b > 0) { EXPECT_GE(m, 1.5 * prev) << what << ": block " << b << " of the last nine windows"; }
      prev = m;
    }
    std::printf("[ flap     ] explicit: %s swing grows %.3g -> %.3g over the last nine windows\n", what,
                *std::max_element(swing.end() - 9, swing.end() - 6), prev);
  };
  const Table fl = read_csv(r.out / "fluid_interface.csv"), st = read_csv(r.out / "structure_watch.csv");
  std::vector<double> force_swing, tip_swing;
  for (std::size_t k = 1; k < fl.rows.size(); ++k)
    force_swing.push_back(std::hypot(fl.rows[k][fl.col("force_on_fluid_x_N_m")] - fl.rows[k - 1][fl.col("force_on_fluid_x_N_m")],
                                     fl.rows[k][fl.col("force_on_fluid_y_N_m")] - fl.rows[k - 1][fl.col("force_on_fluid_y_N_m")]));
  for (std::size_t k = 1; k < st.rows.size(); ++k)
    tip_swing.push_back(std::hypot(st.rows[k][st.col("A_ux_m")] - st.rows[k - 1][st.col("A_ux_m")],
                                   st.rows[k][st.col("A_uy_m")] - st.rows[k - 1][st.col("A_uy_m")]));
  block_growth(force_swing, "interface force");
  block_growth(tip_swing, "tip displacement");
  // ... and only then is the failure reported as added mass (the fluid checks the same history,
  // fluid_solver/adapter/include/fsi/fluid/added_mass.hpp; a failure without it is not, unit test
  // AddedMassSignature)
  EXPECT_NE(err.find("added-mass instability"), std::string::npos) << err;
  EXPECT_NE(err.find("implicit-serial"), std::string::npos) << err;
  EXPECT_TRUE(no_process_left(r.out));
  if (!::testing::Test::HasFailure()) fs::remove_all(r.out);
}

// Implicit parallel coupling (both participants run each window at once from the same old data;
// IQN-ILS on the stacked forces and displacements) on the same coarse flap: it must converge in
// every window and reach the serial scheme's deflection at t = 0.3 s within 0.3 % (the same
// regression value as the serial test above; the two schemes converge to the same coupled solution up
// to the tolerance 1e-3). The force exchanged is the accelerated iterate F^i, not the fluid's own
// last output F̃^i: they agree to the convergence tolerance, not to round-off.
TEST(CoupledFlap, ImplicitParallelCoarseFlapReachesTheSerialDeflection) {
  const LaunchResult r = launch("flap_coarse_test_parallel.toml", "parallel");
  ASSERT_EQ(r.code, 0) << r.log;
  ASSERT_EQ(r.summary.value("status", ""), "ok") << r.summary.dump(2);
  EXPECT_EQ(r.summary["windows_done"], 200);
  EXPECT_EQ(r.summary.value("unconverged_windows", -1), 0);
  const double tip = r.summary["tip"]["final"];
  std::printf("[ flap     ] implicit parallel: tip %.10e m (serial regression value %.10e m, %+.3f %%)\n", tip, kRegressionTip_m,
              100 * (tip / kRegressionTip_m - 1));
  EXPECT_NEAR(tip, kRegressionTip_m, kRegressionBand * kRegressionTip_m);
  EXPECT_LT(double(r.summary["coupling_iterations_mean"]), 10.0);
  const Table fl = read_csv(r.out / "fluid_interface.csv"), st = read_csv(r.out / "structure_watch.csv");
  ASSERT_EQ(fl.rows.size(), 200u);
  ASSERT_EQ(st.rows.size(), 200u);
  const double scale = 1.0;  // N per N/m: 1 m deep
  double fmax = 0, worst = 0;
  for (auto& row : fl.rows) fmax = std::max(fmax, std::hypot(row[fl.col("force_on_fluid_x_N_m")], row[fl.col("force_on_fluid_y_N_m")]));
  for (std::size_t k = 1; k < 200; ++k) {  // window 0 starts the structure from zero load
    const double dx = st.rows[k][st.col("load_x_N")] + scale * fl.rows[k][fl.col("force_on_fluid_x_N_m")];
    const double dy = st.rows[k][st.col("load_y_N")] + scale * fl.rows[k][fl.col("force_on_fluid_y_N_m")];
    worst = std::max(worst, std::hypot(dx, dy) / (scale * fmax));
  }
  EXPECT_LT(worst, 5e-3) << "largest mismatch of the exchanged total force against the fluid's own force";
  EXPECT_TRUE(no_process_left(r.out));
  if (!::testing::Test::HasFailure()) fs::remove_all(r.out);
}
