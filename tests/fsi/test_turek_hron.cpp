// The Turek & Hron (2006) FSI scenes on coarse grids (configs/turek_hron/test_*.toml: D/h = 10,
// the published set-up otherwise), through fsi-launch with real processes, both structure solvers:
//  - FSI1 to t = 4 s: stable, the tip and the composite drag within a loose band of the published
//    values (coarse: the band is wide), and the composite drag/lift exactly the sum of its parts;
//  - FSI2 and FSI3 for the first 0.3 s (inside the inflow ramp): stable at the solvers' defaults,
//    no window-by-window sign flip of the tip's motion (the beam's old failure at ρ_s/ρ_f = 1);
//  - the beam on FSI3 to t = 1 s, long enough for that odd-even mode to grow at the old default.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "common/process.hpp"
#include "csv_table.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using fsi::testing::Table;
using fsi::testing::read_csv;

namespace {
const std::string src = FSI_SOURCE_DIR;

struct CoupledRun {
  int code = -1;
  std::string log;
  json summary;
  fs::path out;
};

// `edits`: (text, replacement) pairs applied to the scene, run from a copy (one source of the set-up)
CoupledRun launch(const std::string& scene, const std::vector<std::pair<std::string, std::string>>& edits = {}) {
  CoupledRun r;
  r.out = fs::temp_directory_path() / ("fsi-th-" + scene + "-" + std::to_string(::getpid()));
  fs::remove_all(r.out);
  fs::path path = src + "/configs/turek_hron/" + scene + ".toml";
  if (!edits.empty()) {
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const auto& [from, to] : edits) {
      const auto at = text.find(from);
      if (at == std::string::npos) throw std::runtime_error(path.string() + " has no '" + from + "' to edit");
      text.replace(at, from.size(), to);
    }
    path = r.out.string() + ".toml";
    std::ofstream(path) << text;
  }
  const auto done = fsi::testing::Launch(path, r.out, r.out.string() + ".log", {"--timeout", "300"}).finish(600);
  r.code = done.code, r.log = done.output, r.summary = done.summary;
  return r;
}

// The tip's vertical motion alternating direction window after window: the fraction of windows
// where the increment of u_y changes sign (a smooth motion sampled per window changes it rarely).
double sign_flip_fraction(const std::vector<double>& uy) {
  int flips = 0, n = 0;
  for (std::size_t k = 2; k < uy.size(); ++k) {
    const double a = uy[k - 1] - uy[k - 2], b = uy[k] - uy[k - 1];
    if (a == 0 || b == 0) continue;
    ++n;
    if ((a > 0) != (b > 0)) ++flips;
  }
  return n > 0 ? double(flips) / n : 0.0;
}

std::vector<double> beam_tip_column(const CoupledRun& r, const std::string& column) {
  std::vector<double> v;
  const Table t = read_csv(r.out / "structure_tip.csv");
  for (auto& row : t.rows) v.push_back(row[t.col(column)]);
  return v;
}

std::vector<double> tip_uy(const CoupledRun& r, bool beam) {
  std::vector<double> v;
  if (beam) {
    const Table t = read_csv(r.out / "structure_tip.csv");
    for (auto& row : t.rows) v.push_back(row[t.col("tip_uy_m")]);
  } else {
    const Table t = read_csv(r.out / "structure_watch.csv");
    for (auto& row : t.rows) v.push_back(row[t.col("A_uy_m")]);
  }
  return v;
}

// The composite body's drag and lift in fluid_interface.csv, every accepted window, against the
// parts: the cylinder's load in fluid_bodies.csv (its last row at that time: the accepted iterate)
// and the flag's, the load on the structure (the reaction to its force on the fluid, net of the
// enclosed fluid's momentum change where the scene measures it); both files in SI (N/m, s).
void expect_composite_is_the_sum(const CoupledRun& r) {
  const Table fi = read_csv(r.out / "fluid_interface.csv"), fb = read_csv(r.out / "fluid_bodies.csv");
  ASSERT_GT(fi.rows.size(), 10u);
  std::map<double, std::size_t> last_row;  // time -> the last bodies row at it
  for (std::size_t k = 0; k < fb.rows.size(); ++k) last_row[fb.rows[k][fb.col("t_s")]] = k;
  std::size_t checked = 0;
  for (auto& row : fi.rows) {
    const auto it = last_row.find(row[fi.col("t_s")]);
    if (it == last_row.end()) continue;
    const auto& b = fb.rows[it->second];
    const double fx = b[fb.col("cylinder_fx_N_m")] + row[fi.col("force_on_structure_x_N_m")];
    const double fy = b[fb.col("cylinder_fy_N_m")] + row[fi.col("force_on_structure_y_N_m")];
    // 10 significant digits in the CSV files
    EXPECT_NEAR(row[fi.col("drag_N_m")], fx, 1e-8 * std::max(1.0, std::abs(fx)));
    EXPECT_NEAR(row[fi.col("lift_N_m")], fy, 1e-8 * std::max(1.0, std::abs(fy)) + 1e-8 * std::abs(fx));
    // the bodies CSV holds the same composite in its own columns
    EXPECT_NEAR(b[fb.col("drag_N_m")], row[fi.col("drag_N_m")], 1e-8 * std::max(1.0, std::abs(fx)));
    ++checked;
  }
  EXPECT_GT(checked, fi.rows.size() / 2);
}

void expect_stable(const CoupledRun& r, int windows, bool beam) {
  ASSERT_EQ(r.code, 0) << r.log;
  ASSERT_EQ(r.summary.value("status", ""), "ok") << r.summary.dump(2);
  EXPECT_EQ(r.summary["windows_done"], windows);
  EXPECT_EQ(r.summary["unconverged_windows"], 0);
  const auto uy = tip_uy(r, beam);
  ASSERT_GE(uy.size(), std::size_t(windows));
  for (double v : uy) ASSERT_LT(std::abs(v), 0.05);  // within the channel's reach: no blow-up
  EXPECT_LT(sign_flip_fraction(uy), 0.5);  // an odd-even (window-by-window) mode flips nearly every window
}
}  // namespace

// FSI1 (steady): published u_x 0.0227 mm, u_y 0.8209 mm, drag 14.295 N/m, lift 0.7638 N/m.
// Bands: D/h = 10 is a coarse IBM grid (the flag 2 cells thick) and the PD flag is PMB (ν = 1/4).
TEST(TurekHron, Fsi1CoarsePeridynamicsIsSteadyInABandAndItsDragIsTheSumOfItsParts) {
  const CoupledRun r = launch("test_fsi1");
  expect_stable(r, 500, false);
  expect_composite_is_the_sum(r);
  const double uy = r.summary["u_y"]["mean"], drag = r.summary["drag"]["mean"], lift = r.summary["lift"]["mean"];
  std::printf("FSI1 D/h 10 (PD): u_y %.4f mm, drag %.3f N/m, lift %.3f N/m, %.2f iterations/window\n", 1e3 * uy, drag, lift,
              r.summary["coupling_iterations_mean"].get<double>());
  EXPECT_NEAR(uy, 0.8209e-3, 0.5 * 0.8209e-3);
  EXPECT_NEAR(drag, 14.295, 0.2 * 14.295);
  EXPECT_NEAR(lift, 0.7638, 0.5 * 0.7638);
  EXPECT_TRUE(r.summary["drag"]["frequency_hz"].is_null());  // steady
  fs::remove_all(r.out);
}

TEST(TurekHron, Fsi1CoarseBeamIsSteadyInABandAndItsDragIsTheSumOfItsParts) {
  const CoupledRun r = launch("test_fsi1_beam");
  expect_stable(r, 500, true);
  expect_composite_is_the_sum(r);
  const double uy = r.summary["u_y"]["mean"], drag = r.summary["drag"]["mean"], lift = r.summary["lift"]["mean"];
  std::printf("FSI1 D/h 10 (beam): u_y %.4f mm, drag %.3f N/m, lift %.3f N/m, %.2f iterations/window\n", 1e3 * uy, drag, lift,
              r.summary["coupling_iterations_mean"].get<double>());
  EXPECT_NEAR(uy, 0.8209e-3, 0.5 * 0.8209e-3);
  EXPECT_NEAR(drag, 14.295, 0.2 * 14.295);
  // the odd-even tip mode of too short elements (70 at D/h 10) drove the lift to 1.5 N/m by t = 3.6 s
  EXPECT_NEAR(lift, 0.7638, 0.5 * 0.7638);
  fs::remove_all(r.out);
}

// ρ_s/ρ_f = 1 (FSI3) and 10 (FSI2) at the solvers' defaults: stable through the start of the ramp.
TEST(TurekHron, Fsi3CoarseBeamAtDensityRatioOneStartsStably) {
  const CoupledRun r = launch("test_fsi3_beam");
  expect_stable(r, 300, true);
  fs::remove_all(r.out);
}
// ρ_s/ρ_f = 1 (FSI3, D/h 10) to t = 1 s at the beam's coupled defaults (docs/beam.md "Stability at
// ρ_s/ρ_f = 1"). With Newmark (ρ∞ = 1, the old default) the odd-even mode grows about ×6 per 0.1 s
// from t ≈ 0.4 s, the tip rotation reverses every window over 0.8–1 s and the fluid's CFL check
// stops the run at t = 1.08 s; generalised-α with ρ∞ = 0 (the default now) runs it smoothly.
TEST(TurekHron, Fsi3CoarseBeamAtDensityRatioOneHasNoOddEvenModeToOneSecond) {
  const CoupledRun r = launch("test_fsi3_beam", {{"windows = 300", "windows = 1000"}, {"end_time = 0.3", "end_time = 1.0"}});
  expect_stable(r, 1000, true);
  // the tip rotation over the last 0.2 s: a smooth motion sampled per window (1 ms) hardly ever
  // reverses; the odd-even mode reverses it every window (measured: 1.00 with Newmark, 0.04 after)
  const auto rot = beam_tip_column(r, "tip_rotation_rad");
  ASSERT_GE(rot.size(), 1000u);
  EXPECT_LT(sign_flip_fraction({rot.end() - 200, rot.end()}), 0.25);
  fs::remove_all(r.out);
  fs::remove(r.out.string() + ".toml");
}
TEST(TurekHron, Fsi3CoarsePeridynamicsIsStable) {
  const CoupledRun r = launch("test_fsi3");
  expect_stable(r, 300, false);
  expect_composite_is_the_sum(r);
  fs::remove_all(r.out);
}
TEST(TurekHron, Fsi2CoarseBeamIsStable) {
  const CoupledRun r = launch("test_fsi2_beam");
  expect_stable(r, 150, true);
  fs::remove_all(r.out);
}
TEST(TurekHron, Fsi2CoarsePeridynamicsIsStable) {
  const CoupledRun r = launch("test_fsi2");
  expect_stable(r, 150, false);
  fs::remove_all(r.out);
}
