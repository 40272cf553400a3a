// Restart without loss (issue 8): a coupled run is killed mid-run (SIGKILL of one participant,
// or SIGTERM of the launcher, which asks for a checkpoint stop), resumed with
// `fsi-launch --restart`, and compared with an uninterrupted run of the same scene.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../reliability/util.hpp"
#include "checkpoint/checkpoint.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

using fsi::reliability::bin;
using fsi::reliability::source;

using fsi::reliability::slurp;
using Dir = fsi::reliability::TempDir;  // a private directory per test, kept if the test fails

using Result = fsi::testing::Result;  // code, output (the launch log), summary

// fsi-launch SCENE --out OUT [extra], in the background (tests/common/process.hpp), its log next to
// OUT (OUT.launchN.log, one per launch: a restart keeps the killed run's log); runs are long here.
struct Launch : fsi::testing::Launch {
  Launch(const fs::path& scene, const fs::path& out_dir, const std::vector<std::string>& extra = {})
      : fsi::testing::Launch(scene, out_dir, log_next_to(out_dir), extra) {}
  Result finish(double timeout_s = 300) { return fsi::testing::Launch::finish(timeout_s); }

 private:
  static fs::path log_next_to(const fs::path& out) {
    static int n = 0;
    fs::create_directories(out.parent_path());
    return out.parent_path() / (out.filename().string() + ".launch" + std::to_string(n++) + ".log");
  }
};

// pid of the participant process `--name NAME` writing to OUT whose command line contains
// `program` (e.g. "/fsi-fluid ", "plate_participant.py "), not its --check run; -1 if none.
pid_t find_participant(const fs::path& out, const std::string& program, const std::string& name) {
  for (auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = slurp(e.path() / "cmdline");
    for (auto& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.find(program) == std::string::npos || cmd.find("--out " + out.string() + " ") == std::string::npos ||
        cmd.find(" --check") != std::string::npos || cmd.find("--name " + name + " ") == std::string::npos)
      continue;
    return pid_t(std::stol(pid));
  }
  return -1;
}

bool wait_for(const std::function<bool()>& f, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// coupling.csv without the wall-time columns (wait_s, exchange_s)
std::string coupling_columns(const fs::path& csv) {
  std::istringstream in(slurp(csv));
  std::string out;
  for (std::string line; std::getline(in, line);) {
    std::size_t pos = 0;
    for (int c = 0; c < 5; ++c) pos = line.find(',', pos) + 1;
    out += line.substr(0, pos) + "\n";
  }
  return out;
}

std::string dummies_scene(int windows, int every, double delay_s, const std::string& scheme = "explicit-serial") {
  std::ostringstream s;
  s << "[scene]\nname = \"restart\"\n\n[coupling]\nscheme = \"" << scheme << "\"\nwindows = " << windows
    << "\ncheckpoint_every = " << every << "\nwindow_timeout_s = 20\nhandshake_timeout_s = 20\n\n"
    << "[dummies]\npoints = 16\nwindow_delay_s = " << delay_s << "\n";
  return s.str();
}

}  // namespace

// kill -9 the structure dummy after window 60's checkpoints, restart, compare with a run that
// was never interrupted: every coupler figure equal, every dummy input exact (the dummies check
// it against the analytic value to 1e-12 every window), the window count right.
void kill_and_restart_dummies(const std::string& scheme) {
  Dir d;
  const fs::path scene = d.path / "scene.toml";
  std::ofstream(scene) << dummies_scene(200, 20, 0.002, scheme);
  auto ref = Launch(scene, d.path / "ref").finish();
  ASSERT_EQ(ref.code, 0) << ref.output;

  Launch a(scene, d.path / "run");
  const auto ck60 = fsi::checkpoint::file_name(d.path / "run", "structure", 60);
  ASSERT_TRUE(wait_for([&] { return fs::exists(ck60); }, 60)) << slurp(a.log);
  const pid_t victim = find_participant(d.path / "run", "/fsi-dummy ", "structure");
  ASSERT_GT(victim, 0);
  ::kill(victim, SIGKILL);
  auto killed = a.finish();
  ASSERT_NE(killed.code, 0) << "the run finished before the kill: " << killed.output;
  ASSERT_EQ(killed.summary["culprit"], "structure") << killed.summary.dump(1);
  const unsigned done = killed.summary.value("windows_done", 0u);
  EXPECT_LT(done, 200u);

  auto r = Launch(scene, d.path / "run", {"--restart"}).finish();
  ASSERT_EQ(r.code, 0) << r.output;
  const unsigned from = r.summary["restarted_from_window"];
  EXPECT_GE(from, 60u);
  EXPECT_EQ(from % 20, 0u);
  EXPECT_LE(from, done);
  EXPECT_EQ(r.summary["windows_done"], 200);
  EXPECT_EQ(r.summary["fluid_windows"], 200);
  EXPECT_EQ(r.summary["structure_windows"], 200);
  EXPECT_LE(r.summary["fluid_max_rel_error"].get<double>(), 1e-12);
  EXPECT_LE(r.summary["structure_max_rel_error"].get<double>(), 1e-12);
  EXPECT_EQ(r.summary["participants"]["structure"]["steps"], ref.summary["participants"]["structure"]["steps"]);
  // coupling.csv: the rows of the killed run up to the checkpoint, then the resumed ones
  EXPECT_EQ(coupling_columns(d.path / "run/coupling.csv"), coupling_columns(d.path / "ref/coupling.csv"));
  std::cout << scheme << ": killed after window " << done << ", resumed from window " << from << std::endl;
}

// The default suite's tests; test_restart_slow (label slow) builds the same file with only the
// long IQN variant at the end.
#ifndef FSI_RESTART_SLOW
TEST(Restart, DummiesKill9ExplicitSerial) { kill_and_restart_dummies("explicit-serial"); }
TEST(Restart, DummiesKill9ExplicitParallel) { kill_and_restart_dummies("explicit-parallel"); }

// SIGTERM to the launcher: the coupler stops at the next window boundary, everybody writes the
// same checkpoint and ends cleanly; --restart continues from exactly there.
TEST(Restart, LauncherSigtermWritesACommonCheckpoint) {
  Dir d;
  const fs::path scene = d.path / "scene.toml";
  std::ofstream(scene) << dummies_scene(200, 50, 0.002);
  Launch a(scene, d.path / "run");
  ASSERT_TRUE(wait_for([&] { return fs::exists(fsi::checkpoint::file_name(d.path / "run", "fluid", 50)); }, 60)) << slurp(a.log);
  ::kill(a.pid, SIGTERM);
  auto s = a.finish();
  EXPECT_NE(s.code, 0);
  ASSERT_EQ(s.summary["status"], "interrupted") << s.summary.dump(1);
  const unsigned w = s.summary["checkpoint_window"];
  EXPECT_GE(w, 50u);
  EXPECT_LT(w, 200u);
  EXPECT_EQ(s.summary["windows_done"], w);
  for (const char* p : {"coupler", "fluid", "structure"}) {
    EXPECT_EQ(s.summary["processes"][p]["exit_code"], 0) << p;
    EXPECT_EQ(fsi::checkpoint::windows_on_disk(d.path / "run", p).back(), w) << p;  // the stop's checkpoint is the newest
  }
  auto r = Launch(scene, d.path / "run", {"--restart"}).finish();
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.summary["restarted_from_window"], w);
  EXPECT_EQ(r.summary["windows_done"], 200);
  EXPECT_LE(r.summary["fluid_max_rel_error"].get<double>(), 1e-12);
  EXPECT_LE(r.summary["structure_max_rel_error"].get<double>(), 1e-12);
  auto ref = Launch(scene, d.path / "ref").finish();
  ASSERT_EQ(ref.code, 0) << ref.output;
  EXPECT_EQ(coupling_columns(d.path / "run/coupling.csv"), coupling_columns(d.path / "ref/coupling.csv"));
}

// Damaged or foreign checkpoints are refused before anything starts, naming file and reason.
TEST(Restart, BadCheckpointsAreRefusedWithAReason) {
  Dir d;
  const fs::path scene = d.path / "scene.toml";
  std::ofstream(scene) << dummies_scene(40, 10, 0);
  ASSERT_EQ(Launch(scene, d.path / "run").finish().code, 0);
  const fs::path run = d.path / "run";
  // a finished run keeps its last checkpoints (windows 10, 20, 30)
  ASSERT_EQ(fsi::checkpoint::windows_on_disk(run, "coupler"), (std::vector<std::uint64_t>{10, 20, 30}));
  auto expect_refusal = [&](const fs::path& sc, const std::string& what) {
    auto r = Launch(sc, run, {"--restart"}).finish();
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_EQ(r.summary["status"], "invalid") << r.summary.dump(1);
    EXPECT_NE(r.summary["error"].get<std::string>().find(what), std::string::npos) << r.summary["error"];
    EXPECT_EQ(r.output.find("listening"), std::string::npos) << "a process started: " << r.output;
  };
  // one flipped byte in the fluid's newest checkpoint
  const auto f30 = fsi::checkpoint::file_name(run, "fluid", 30);
  std::string good = slurp(f30), bad = good;
  bad[bad.size() - 3] ^= 0x01;  // in the payload
  std::ofstream(f30, std::ios::binary | std::ios::trunc) << bad;
  expect_refusal(scene, "corrupt payload");
  expect_refusal(scene, "resume from window 20");  // the hint names the previous complete set
  // truncated
  std::ofstream(f30, std::ios::binary | std::ios::trunc) << good.substr(0, good.size() - 8);
  expect_refusal(scene, "truncated");
  std::ofstream(f30, std::ios::binary | std::ios::trunc) << good;
  // the scene was edited since
  const fs::path other = d.path / "other.toml";
  std::ofstream(other) << dummies_scene(40, 10, 0) << "# edited\n";
  expect_refusal(other, "belongs to another scene");
  // one process lacks the newest window: the newest complete set is used
  fs::remove(fsi::checkpoint::file_name(run, "structure", 30));
  auto r = Launch(scene, run, {"--restart"}).finish();
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.summary["restarted_from_window"], 20);
  EXPECT_EQ(r.summary["windows_done"], 40);
  // nothing to restart from
  fs::remove_all(fsi::checkpoint::directory(run));
  expect_refusal(scene, "no window has a checkpoint of every process");
}

#endif  // FSI_RESTART_SLOW

// ---- the real solvers: the coarse coupled flap ---------------------------------------------

namespace {

// configs/flap_coarse_test*.toml, shortened: a short start-up, `windows` windows, checkpoints
// every `every`, frames every 3 windows so that the .pvd series cross the restart, and the
// acceleration `acceleration` (the shipped IQN-ILS, Aitken or constant under-relaxation).
std::string flap_scene(const std::string& file, int windows, int every, const std::string& acceleration,
                       const std::string& fluid_coupling = "") {
  std::string s = slurp(fs::path(source) / "configs" / file);
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = s.find(from);
    if (at == std::string::npos) throw std::runtime_error(file + " no longer contains '" + from + "'");
    s.replace(at, from.size(), to);
  };
  replace("windows = 200", "windows = " + std::to_string(windows) + "\ncheckpoint_every = " + std::to_string(every));
  replace("startup_time = 3.0", "startup_time = 0.3");
  if (!fluid_coupling.empty()) replace("[fluid.coupling]", "[fluid.coupling]\n" + fluid_coupling);
  replace("interval = 0.0 ", "interval = 0.009 ");      // fluid frames every 3 windows (window 3e-3 T0)
  replace("frame_interval_s = 0.3", "frame_interval_s = 0.0045");  // structure frames every 3 windows
  if (acceleration == "constant") {  // under-relaxation without memory across windows
    replace("type = \"iqn-ils\"", "type = \"constant\"");
    replace("relaxation = 0.1 ", "relaxation = 0.5 ");
  } else if (acceleration == "aitken") {  // Aitken's ω carries over from window to window
    replace("type = \"iqn-ils\"", "type = \"aitken\"");
    replace("relaxation = 0.1 ", "relaxation = 0.5 ");
  }
  return s;
}

// Every frame both runs list, byte for byte (the VTK arrays are raw Float64: equal bytes are
// bitwise-equal fields), and the same frame lists.
void expect_same_series(const fs::path& a, const fs::path& b, const std::string& series) {
  const std::string pa = slurp(a / (series + ".pvd")), pb = slurp(b / (series + ".pvd"));
  ASSERT_FALSE(pa.empty()) << series;
  EXPECT_EQ(pa, pb) << series << ".pvd differs";
  int frames = 0;
  for (auto& e : fs::directory_iterator(a / series)) {
    const fs::path other = b / series / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_TRUE(slurp(e.path()) == slurp(other)) << e.path().filename() << " differs: the restarted fields are not bitwise equal";
    ++frames;
  }
  int frames_b = 0;
  for (auto& e : fs::directory_iterator(b / series)) frames_b += e.is_regular_file();
  EXPECT_EQ(frames, frames_b) << series;
  EXPECT_GE(frames, 3) << series;
}

// The structure participant's `tip` headline (the PD and the beam put it in the part summary,
// the Python plate in its headline).
json tip_of(const json& summary) {
  const json& s = summary["participants"]["structure"];
  return s.contains("tip") ? s["tip"] : s["headline"]["tip"];
}

struct FlapCase {
  std::string file = "flap_coarse_test.toml";  // configs/
  std::string acceleration = "iqn-ils";
  std::string victim = "fluid";                // the participant killed with SIGKILL
  std::string program = "/fsi-fluid ";         // its command line contains this
  std::vector<std::string> series{"fluid", "fluid_markers", "structure"};
  std::vector<std::string> csvs{"fluid_interface.csv", "fluid_bodies.csv", "structure_watch.csv"};
  int windows = 30, every = 5, kill_after = 10;
  std::string fluid_coupling;                  // extra [fluid.coupling] keys
};

// kill -9 a participant mid-run, restart, and compare every output with an uninterrupted run.
// Every process saves what it carries across a window boundary — the coupler the implicit
// scheme's accepted interface values and its acceleration's history (IQN-ILS's secant columns
// of the reused windows and their QR factors, Aitken's ω and last residual) — and the runs on
// one OpenMP thread are deterministic, so the fields must be bitwise equal: every .vtr/.vtp
// frame byte for byte, every CSV row, the tip statistics. (Explicit coupling of this flap
// diverges within ~15 windows, too short to kill reliably mid-run.)
void kill_and_restart_flap(const FlapCase& c) {
  if (!fs::exists(bin + "/fsi-fluid") || !fs::exists(bin + "/fsi-structure")) GTEST_SKIP() << "solvers not built";
  ::setenv("OMP_NUM_THREADS", "1", 1);  // fixed thread count: bitwise-reproducible runs
  Dir d;
  const fs::path scene = d.path / "flap.toml";
  std::ofstream(scene) << flap_scene(c.file, c.windows, c.every, c.acceleration, c.fluid_coupling);
  auto ref = Launch(scene, d.path / "ref").finish();
  ASSERT_EQ(ref.code, 0) << ref.output;

  Launch a(scene, d.path / "run");
  const auto ck = fsi::checkpoint::file_name(d.path / "run", c.victim, std::uint64_t(c.kill_after));
  ASSERT_TRUE(wait_for([&] { return fs::exists(ck) || !a.running(); }, 300)) << slurp(a.log);
  const pid_t victim = find_participant(d.path / "run", c.program, c.victim);
  ASSERT_GT(victim, 0) << "the run ended before the kill: " << slurp(a.log);
  ::kill(victim, SIGKILL);
  auto killed = a.finish();
  ASSERT_NE(killed.code, 0) << "the run finished before the kill: " << killed.output;
  EXPECT_EQ(killed.summary["culprit"], c.victim) << killed.summary.dump(1);
  const unsigned done = killed.summary.value("windows_done", 0u);
  ASSERT_LT(done, unsigned(c.windows));

  auto r = Launch(scene, d.path / "run", {"--restart"}).finish();
  ASSERT_EQ(r.code, 0) << r.output;
  // the newest complete set: the victim's window-`kill_after` file may be the only one of its
  // window (the others had not reached it), then the set before it
  const unsigned from = r.summary["restarted_from_window"];
  EXPECT_GE(from, unsigned(c.kill_after - c.every));
  EXPECT_LE(from, done);
  EXPECT_EQ(from % unsigned(c.every), 0u);
  EXPECT_GT(from, 0u);
  EXPECT_EQ(r.summary["windows_done"], c.windows);
  EXPECT_EQ(r.summary["participants"]["fluid"]["restarted_from_window"], from);
  EXPECT_EQ(r.summary["participants"]["structure"]["restarted_from_window"], from);
  EXPECT_EQ(r.summary["participants"]["coupler"]["restarted_from_window"], from);

  const fs::path A = d.path / "ref", B = d.path / "run";
  const json tip_ref = tip_of(ref.summary), tip = tip_of(r.summary);
  const double x_ref = tip_ref["final"], x = tip["final"];
  std::cout << c.file << " " << c.acceleration << ": " << c.victim << " killed after window " << done
            << ", resumed from window " << from << "; final tip x displacement " << x << " m, uninterrupted " << x_ref
            << " m (relative difference " << std::abs(x - x_ref) / std::abs(x_ref) << ")" << std::endl;
  EXPECT_LE(std::abs(x - x_ref), 1e-12 * std::abs(x_ref));
  for (const auto& s : c.series) expect_same_series(A, B, s);
  for (const auto& csv : c.csvs) EXPECT_EQ(slurp(A / csv), slurp(B / csv)) << csv << " differs";
  // every window's iteration count and maxima: the same coupling iterations after the restart
  EXPECT_EQ(coupling_columns(A / "coupling.csv"), coupling_columns(B / "coupling.csv"));
  EXPECT_EQ(tip.dump(), tip_ref.dump());
  EXPECT_EQ(r.summary["participants"]["fluid"]["steps"], ref.summary["participants"]["fluid"]["steps"]);
  EXPECT_EQ(r.summary["coupling_iterations_mean"], ref.summary["coupling_iterations_mean"]);
}

[[maybe_unused]] FlapCase beam_case() {
  FlapCase c;
  c.file = "flap_coarse_test_beam.toml";
  c.victim = "structure", c.program = "/fsi-beam ";
  c.csvs = {"fluid_interface.csv", "fluid_bodies.csv", "structure_tip.csv"};
  return c;
}

[[maybe_unused]] FlapCase python_case() {
  FlapCase c;
  c.file = "flap_coarse_test_python.toml";
  c.victim = "structure", c.program = "plate_participant.py ";
  c.series = {"fluid", "fluid_markers"};  // the plate writes no frames
  c.csvs = {"fluid_interface.csv", "fluid_bodies.csv", "structure_tip.csv"};
  return c;
}

// A breaking body (structure_solver/adapter/coupled_fracture.cpp): configs/flap_fracture_restart_test.toml
// cracks from window ~16 and re-announces its interface 11 times in windows 21-36; checkpoints
// every 4 windows, the structure killed after its window-24 checkpoint, so the run resumes from
// window 24 (or 20, before the first interface update) and crosses interface updates, the
// crack's growth and the floor contact. Besides the model (bond flags included) the structure's
// checkpoint holds the fragment tracker, the crack-surface watch, the contact force carried into
// the next step and the interface the coupler has; the coupler's holds the re-meshing counters.
// Bitwise: every frame, every CSV row (damage, fragments, fragment loads, the fluid's), the
// coupling iterations, the summary's fracture headline. `sigterm`: the launcher gets SIGTERM
// instead (a checkpoint stop at the next window boundary, written by every process then).
void kill_and_restart_fracture(bool sigterm = false) {
  if (!fs::exists(bin + "/fsi-fluid") || !fs::exists(bin + "/fsi-structure")) GTEST_SKIP() << "solvers not built";
  ::setenv("OMP_NUM_THREADS", "1", 1);  // fixed thread count: bitwise-reproducible runs
  const int windows = 36, every = 4, kill_after = 24;
  Dir d;
  const fs::path scene = fs::path(source) / "configs" / "flap_fracture_restart_test.toml";
  auto ref = Launch(scene, d.path / "ref").finish();
  ASSERT_EQ(ref.code, 0) << ref.output;
  const json& sref = ref.summary["participants"]["structure"];
  ASSERT_GE(sref["headline"]["interface_updates"].get<int>(), 3) << "the scene no longer re-meshes: " << sref.dump(1);

  Launch a(scene, d.path / "run");
  const auto ck = fsi::checkpoint::file_name(d.path / "run", "structure", std::uint64_t(sigterm ? kill_after - every : kill_after));
  ASSERT_TRUE(wait_for([&] { return fs::exists(ck) || !a.running(); }, 300)) << slurp(a.log);
  unsigned done = 0;
  if (sigterm) {
    ASSERT_TRUE(a.running()) << "the run ended before the SIGTERM: " << slurp(a.log);
    ::kill(a.pid, SIGTERM);
    auto stopped = a.finish();
    ASSERT_EQ(stopped.summary["status"], "interrupted") << stopped.summary.dump(1);
    done = stopped.summary["checkpoint_window"];
    for (const char* p : {"coupler", "fluid", "structure"}) EXPECT_EQ(stopped.summary["processes"][p]["exit_code"], 0) << p;
  } else {
    const pid_t victim = find_participant(d.path / "run", "/fsi-structure ", "structure");
    ASSERT_GT(victim, 0) << "the run ended before the kill: " << slurp(a.log);
    ::kill(victim, SIGKILL);
    auto killed = a.finish();
    ASSERT_NE(killed.code, 0) << "the run finished before the kill: " << killed.output;
    EXPECT_EQ(killed.summary["culprit"], "structure") << killed.summary.dump(1);
    done = killed.summary.value("windows_done", 0u);
  }
  ASSERT_LT(done, unsigned(windows));

  auto r = Launch(scene, d.path / "run", {"--restart"}).finish();
  ASSERT_EQ(r.code, 0) << r.output;
  const unsigned from = r.summary["restarted_from_window"];
  if (sigterm) {
    EXPECT_EQ(from, done);  // the stop's common checkpoint
  } else {
    EXPECT_GE(from, unsigned(kill_after - every));
    EXPECT_LE(from, done);
    EXPECT_EQ(from % unsigned(every), 0u);
  }
  EXPECT_EQ(r.summary["windows_done"], windows);
  for (const char* p : {"fluid", "structure", "coupler"}) EXPECT_EQ(r.summary["participants"][p]["restarted_from_window"], from) << p;
  // the restart crosses interface updates: the restarted half of the run re-announced some
  const fs::path A = d.path / "ref", B = d.path / "run";
  auto updates_at = [&](const fs::path& dir, unsigned window) {  // interface_updates column after `window`
    std::istringstream in(slurp(dir / "structure_damage.csv"));
    std::string line;
    std::getline(in, line);
    int u = -1;
    for (unsigned k = 0; k <= window && std::getline(in, line); ++k) {
      std::vector<std::string> f;
      std::istringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
      u = std::stoi(f.at(9));
    }
    return u;
  };
  const int before = updates_at(A, from - 1), after = sref["headline"]["interface_updates"];
  std::cout << "fracture flap: " << (sigterm ? "launcher stopped by SIGTERM" : "structure killed") << " after window " << done << ", resumed from window " << from << "; "
            << before << " interface updates before the restart, " << after << " at the end" << std::endl;
  EXPECT_GT(after, before) << "the restarted part of the run has no interface update";
  const json& s = r.summary["participants"]["structure"];
  EXPECT_EQ(s["headline"].dump(), sref["headline"].dump());
  EXPECT_EQ(s["detached_pieces"].dump(), sref["detached_pieces"].dump());
  EXPECT_EQ(s["steps"], sref["steps"]);
  for (const auto& series : {"fluid", "fluid_markers", "structure"}) expect_same_series(A, B, series);
  for (const auto& csv : {"fluid_interface.csv", "fluid_bodies.csv", "structure_damage.csv", "structure_fragments.csv",
                          "structure_fragment_loads.csv"})
    EXPECT_EQ(slurp(A / csv), slurp(B / csv)) << csv << " differs";
  EXPECT_EQ(coupling_columns(A / "coupling.csv"), coupling_columns(B / "coupling.csv"));
  EXPECT_EQ(r.summary["participants"]["coupler"]["remeshing"].dump(), ref.summary["participants"]["coupler"]["remeshing"].dump());
  EXPECT_EQ(r.summary["coupling_iterations_mean"], ref.summary["coupling_iterations_mean"]);
}

}  // namespace

#ifndef FSI_RESTART_SLOW
// The shipped acceleration (IQN-ILS, 8 reused windows): its secant history crosses the restart.
TEST(Restart, FlapIqnIlsKill9IsBitwise) { kill_and_restart_flap({}); }
// Markers at the window's midpoint (the fluid's checkpoint carries the window's start
// displacement) and the enclosed fluid in the load.
TEST(Restart, FlapMidpointMarkersEnclosedFluidKill9IsBitwise) {
  FlapCase c;
  c.fluid_coupling = "marker_position = \"midpoint\"\nenclosed_fluid = \"measured\"";
  kill_and_restart_flap(c);
}
TEST(Restart, FlapAitkenKill9IsBitwise) {
  FlapCase c;
  c.acceleration = "aitken";
  kill_and_restart_flap(c);
}
// The beam and the Python plate as the structure, killed themselves (their state vectors and
// output bookkeeping are in their checkpoints).
TEST(Restart, BeamFlapKill9IsBitwise) { kill_and_restart_flap(beam_case()); }
TEST(Restart, PythonPlateFlapKill9IsBitwise) { kill_and_restart_flap(python_case()); }
// Implicit parallel: IQN-ILS on the stacked forces and displacements with block weights.
TEST(Restart, FlapParallelIqnKill9IsBitwise) {
  FlapCase c;
  c.file = "flap_coarse_test_parallel.toml";
  kill_and_restart_flap(c);
}
// A body that breaks: its interface changes with the cracks across the restart.
TEST(Restart, FractureFlapKill9IsBitwise) { kill_and_restart_fracture(); }
#else
// Longer (label slow): constant under-relaxation, and 60 windows of IQN-ILS killed (the PD
// structure this time) after window 30, when the column history is full.
TEST(Restart, FlapConstantKill9IsBitwise) {
  FlapCase c;
  c.acceleration = "constant";
  kill_and_restart_flap(c);
}
// A breaking body stopped by SIGTERM to the launcher (the stop checkpoint of any window).
TEST(Restart, FractureFlapSigtermIsBitwise) { kill_and_restart_fracture(true); }
TEST(Restart, FlapIqnLongKill9IsBitwise) {
  FlapCase c;
  c.windows = 60, c.every = 10, c.kill_after = 30;
  c.victim = "structure", c.program = "/fsi-structure ";
  kill_and_restart_flap(c);
}
#endif
