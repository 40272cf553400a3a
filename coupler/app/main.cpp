// fsi-coupler --scene F --out DIR [--endpoint E] [--check]
// Binds the ROUTER on [coupling].endpoint (or --endpoint), writes DIR/coupler.endpoint, runs
// the coupling and writes DIR/coupling.csv and DIR/coupler.summary.json (also on failure).
#include <io/process_args.hpp>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "checkpoint/checkpoint.hpp"
#include "core/coupler.hpp"
#include "scene/scene.hpp"

namespace {
// SIGTERM with checkpointing on: the first asks for a checkpoint stop at the next window
// boundary, a second one stops at once (docs/reliability.md "Checkpoint/restart").
volatile std::sig_atomic_t g_checkpointing = 0, g_terms = 0;
extern "C" void on_term(int) {
  if (g_checkpointing && g_terms == 0) {
    g_terms = 1;
    fsi::coupler::Coupler::request_checkpoint_stop();
  } else {
    fsi::coupler::Coupler::request_stop();
  }
}
void write_summary(const std::string& out, const std::string& name, nlohmann::json j) {
  if (out.empty()) return;
  std::filesystem::create_directories(out);
  const std::string tmp = out + "/" + name + ".summary.json.tmp";
  std::ofstream(tmp) << j.dump(2) << "\n";
  std::filesystem::rename(tmp, out + "/" + name + ".summary.json");
}
}  // namespace

int main(int argc, char** argv) {
  const auto args = fsi::io::parse_process_args(
      argc, argv, "fsi-coupler: the coupling process (time windows, mapping, unit conversion, watchdog)", {.name = "coupler"},
      {.endpoint = "endpoint to bind (overrides [coupling].endpoint)",
       .name = "process name (for the summary file)",
       .check = "validate [coupling] and exit"});
  const auto& [scene_path, out, endpoint, name, check, restart] = args;
  fsi::transport::retain_freed_memory();  // no fresh pages for each window's messages (buffer_pool.hpp)
  fsi::coupler::CouplerConfig cfg;
  try {
    auto scene = fsi::scene::Scene::load(scene_path);
    auto root = scene.root();
    cfg = fsi::coupler::read_config(root.sub("coupling"));
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    if (!check) write_summary(out, name, {{"status", "failed"}, {"error", e.what()}});
    return fsi::scene::exit_code_bad_scene;
  }
  if (check) return 0;
  if (!endpoint.empty()) cfg.endpoint = endpoint;
  if (!cfg.security && !fsi::coupler::is_local_endpoint(cfg.endpoint)) {
    std::cerr << "fsi-coupler: --endpoint '" << cfg.endpoint << "' is not a loopback address and the scene has no "
              << "[coupling.security] (CURVE keys); use tcp://127.0.0.1:* or add the keys (docs/reliability.md)\n";
    return fsi::scene::exit_code_bad_scene;
  }
  cfg.restart_window = restart;
  cfg.scene_file = scene_path;
  g_checkpointing = cfg.checkpoint_every > 0;
  std::signal(SIGTERM, on_term);
  std::signal(SIGINT, [](int) { fsi::coupler::Coupler::request_stop(); });
  std::unique_ptr<fsi::coupler::Coupler> c;
  try {
    c = std::make_unique<fsi::coupler::Coupler>(cfg, out);
    c->publish_endpoint();
    std::cerr << "coupler: listening on " << c->endpoint() << "\n";
    c->run();
    std::cerr << "coupler: " << c->windows_done() << " windows done\n";
    write_summary(out, name, c->summary());
    return 0;
  } catch (const fsi::checkpoint::CheckpointError& e) {
    std::cerr << "coupler: cannot restart: " << e.what() << "\n";
    write_summary(out, name, {{"status", "failed"}, {"error", e.what()}, {"culprit", name}});
    return fsi::checkpoint::exit_code_bad_checkpoint;
  } catch (const fsi::coupler::CouplingFailure& f) {
    std::cerr << "coupler: error: " << f.what() << "\n";
    write_summary(out, name, c ? c->summary() : nlohmann::json{{"status", "failed"}, {"error", f.what()}, {"culprit", f.culprit()}});
    return f.exit_code;
  } catch (const std::exception& e) {
    std::cerr << "coupler: error: " << e.what() << "\n";
    auto j = c ? c->summary() : nlohmann::json{};
    j["status"] = "failed";
    j["error"] = e.what();
    write_summary(out, name, j);
    return 1;
  }
}
