// Helpers for the reliability tests: run fsi-launch on a scene text in a private directory,
// watch the process table, sample resident memory.
#pragma once
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fsi::reliability {

namespace fs = std::filesystem;
using json = nlohmann::json;

inline const std::string bin = FSI_BIN_DIR;
inline const std::string source = FSI_SOURCE_DIR;

struct TempDir {
  fs::path path;
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = fs::temp_directory_path() / ("fsi-rel-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    if (!::testing::Test::HasFailure()) fs::remove_all(path);
  }
};

inline std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), {}};
}

// Every process whose command line mentions `needle` (an output directory): orphans.
inline std::vector<std::string> processes_mentioning(const std::string& needle) {
  std::vector<std::string> found;
  for (auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename();
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid == std::to_string(::getpid())) continue;
    std::ifstream f(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(f)), {});
    for (auto& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.find(needle) != std::string::npos && cmd.find("fsi-") != std::string::npos && cmd.find("sh -c") == std::string::npos)
      found.push_back(pid + ": " + cmd);
  }
  return found;
}

// pid of the process whose argv has `--name NAME` and mentions `needle`, or -1.
inline pid_t find_process(const std::string& needle, const std::string& exe, const std::string& name = "") {
  for (auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream f(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(f)), {});
    for (auto& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.rfind(bin + "/" + exe + " ", 0) != 0 || cmd.find(needle) == std::string::npos || cmd.find(" --check") != std::string::npos)
      continue;
    if (!name.empty() && cmd.find("--name " + name + " ") == std::string::npos) continue;
    return pid_t(std::stol(pid));
  }
  return -1;
}

inline long rss_kib(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string l; std::getline(f, l);)
    if (l.rfind("VmRSS:", 0) == 0) return std::stol(l.substr(6));
  return -1;
}

struct Result {
  int code = -1;
  std::string output;
  json summary;
  double seconds = 0;
};

// Start fsi-launch in the background; `finish()` waits for it.
struct Launch {
  pid_t pid = -1;
  fs::path dir, scene, out, log;
  std::chrono::steady_clock::time_point t0;
  Launch(const TempDir& d, const std::string& scene_text, const std::vector<std::string>& extra = {}, const std::string& scene_name = "scene.toml")
      : dir(d.path), scene(d.path / scene_name), out(d.path / "out"), log(d.path / "launch.log") {
    std::ofstream(scene) << scene_text;
    start(extra);
  }
  // a scene file that already exists (or deliberately does not)
  Launch(const TempDir& d, const fs::path& scene_file, const std::vector<std::string>& extra)
      : dir(d.path), scene(scene_file), out(d.path / "out"), log(d.path / "launch.log") {
    start(extra);
  }
  void start(const std::vector<std::string>& extra) {
    std::vector<std::string> args{bin + "/fsi-launch", scene.string(), "--out", out.string(), "--bin-dir", bin, "--root", source};
    args.insert(args.end(), extra.begin(), extra.end());
    t0 = std::chrono::steady_clock::now();
    pid = ::fork();
    if (pid == 0) {
      FILE* f = std::fopen(log.c_str(), "w");
      ::dup2(fileno(f), 1);
      ::dup2(fileno(f), 2);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  bool running() {
    int st;
    return ::waitpid(pid, &st, WNOHANG) == 0 ? true : (last_status = st, false);
  }
  Result finish(double timeout_s = 120) {
    Result r;
    int st = 0;
    for (;;) {
      pid_t w = ::waitpid(pid, &st, WNOHANG);
      if (w == pid) break;
      if (w < 0) {
        st = last_status;
        break;
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
        ::kill(pid, SIGTERM);
        ::waitpid(pid, &st, 0);
        r.output = "(timed out)\n";
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.output += slurp(log);
    std::ifstream s(out / "summary.json");
    if (s) {
      try {
        r.summary = json::parse(s);
      } catch (...) {
      }
    }
    return r;
  }
  int last_status = 0;
};

inline std::string dummies_scene(int windows, int points = 8, double window_timeout_s = 5, const std::string& scheme = "explicit-serial") {
  std::ostringstream s;
  s << "[scene]\nname = \"reliability\"\n\n[coupling]\nscheme = \"" << scheme << "\"\nwindows = " << windows
    << "\nwindow_timeout_s = " << window_timeout_s << "\nhandshake_timeout_s = 20\n\n"
    << "[dummies]\npoints = " << points
    << "\nspacing_m = 1.0e-3\nnode_volume_m3 = 5.0e-10\ndepth_m = 1.0e-3\nfluid_dt = 3.0e-3\n"
    << "structure_dt_s = 1.5e-4\nlength_m = 1.0e-2\nvelocity_m_s = 2.0e-2\ndensity_kg_m3 = 1000.0\n";
  return s.str();
}

inline std::string with_fault(const std::string& scene, const std::string& who, const std::string& mode, int window) {
  return scene + "\n[dummies.fault]\nparticipant = \"" + who + "\"\nmode = \"" + mode + "\"\nwindow = " + std::to_string(window) + "\n";
}

}  // namespace fsi::reliability
