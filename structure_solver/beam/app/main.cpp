// fsi-beam --scene FILE.toml --out DIR [--endpoint tcp://127.0.0.1:PORT] [--name NAME] [--check] [--restart WINDOW]
// The co-rotational beam as a structure participant (docs/beam.md, docs/conventions.md).
#include <io/process_args.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "fsi/beam/beam_app.hpp"
#include "checkpoint/checkpoint.hpp"
#include "fsi/beam/coupled.hpp"

namespace {
constexpr int exit_runtime = 1, exit_bad_scene = 2, exit_numerical = 3, exit_coupling = 4;

// A coupled beam whose elements are shorter than the fluid's cells is warned about: on Turek-Hron
// FSI1 (D/h 10) 70 elements (element = h/2) grew an odd-even tip rotation from t = 4 s (Newmark
// and generalised-alpha alike) while 20 elements (1.75 h) ran stably to 5 s (docs/benchmarks.md).
// The IBM cannot resolve a section rotation over less than a cell, so nothing damps that mode.
// Necessary, not sufficient: FSI3 (D/h 10) still grows the mode with 20 elements (1.75 h).
// Both were Newmark runs: at the coupled default (generalised-α, ρ∞ = 0) the same FSI1 with 70
// elements ran stably to 6 s (docs/beam.md "Stability at ρ_s/ρ_f = 1"), so it warns only at ρ∞ > 0.
// A warning, not a refusal: the document's coarse flap runs stably with elements of h/2
// (flap_coarse_test_beam, 200 windows, the restart and solver-swap tests).
void warn_elements_shorter_than_cells(const fsi::scene::Table& fluid, const fsi::beam_app::BeamScene& sc,
                                      const std::string& scene_path) {
  const auto d = fluid.sub("domain");
  const double L0 = fluid.has("reference") ? fluid.sub("reference").number("length_m") : 1.0;
  const double h_m = L0 * std::max(d.number("lx") / double(d.integer("nx")), d.number("ly") / double(d.integer("ny")));
  const double le_m = sc.geometry.length_m / double(sc.elements);
  if (le_m < h_m && sc.rho_inf > fsi::beam_app::kCoupledRhoInf)
    std::fprintf(stderr,
                 "fsi-beam: warning: %s: the beam's %d elements are %.3g m long, shorter than the fluid's cells "
                 "(h = %.3g m); on Turek-Hron FSI1 such a beam grew an odd-even tip rotation (docs/benchmarks.md): "
                 "set [structure] elements <= %d (length / h) if the tip rotation alternates window by window\n",
                 scene_path.c_str(), sc.elements, le_m, h_m, int(std::floor(sc.geometry.length_m / h_m)));
}

// A coupled beam integrated with ρ∞ > 0 (Newmark's is 1): on Turek–Hron FSI3 (ρ_s/ρ_f = 1, D/h 10)
// a window-by-window mode grew until the fluid's CFL check stopped the run at ρ∞ = 1 and 0.5, and
// was still growing at 1.5 s with 0.2 (docs/beam.md "Stability at ρ_s/ρ_f = 1").
void warn_rho_inf_above_coupled_default(const fsi::beam_app::BeamScene& sc, const std::string& scene_path) {
  if (sc.rho_inf > fsi::beam_app::kCoupledRhoInf)
    std::fprintf(stderr,
                 "fsi-beam: warning: %s: [structure.time] scheme = \"%s\" with rho_inf = %g: a coupled beam at "
                 "rho_s/rho_f ~ 1 grew an odd-even mode so (Turek-Hron FSI3, docs/beam.md); remove scheme and "
                 "rho_inf (the coupled default: generalized-alpha, rho_inf = 0) if the tip alternates window by window\n",
                 scene_path.c_str(), sc.scheme.c_str(), sc.rho_inf);
}
}  // namespace

int main(int argc, char** argv) {
  const auto args = fsi::io::parse_process_args(argc, argv, "fsi-beam: 2D co-rotational beam structure participant",
                                                {.name = "structure"},
                                                {.endpoint = "coupler endpoint; absent: standalone run",
                                                 .check = "validate the [structure] section and exit"});
  const auto& [scene_path, out_dir, endpoint, name, check, restart] = args;

  fsi::beam_app::BeamScene sc;
  bool coupled = false;
  try {
    const auto scene = fsi::scene::Scene::load(scene_path);
    const auto root = scene.root();
    coupled = root.has("coupling");
    if (!coupled && !endpoint.empty())
      throw fsi::scene::SceneError(scene_path + ": --endpoint given but the scene has no [coupling] table");
    if (coupled && endpoint.empty() && !check)
      throw fsi::scene::SceneError(scene_path + ": the scene has a [coupling] table; run it with ./fsi run (the "
                                   "launcher passes --endpoint) or remove [coupling] for a standalone run");
    sc = fsi::beam_app::read_beam_scene(root.sub("structure"), coupled);
    if (coupled && root.has("fluid")) warn_elements_shorter_than_cells(root.sub("fluid"), sc, scene_path);
    if (coupled) warn_rho_inf_above_coupled_default(sc, scene_path);
    if (restart >= 0 && !coupled)
      throw fsi::scene::SceneError(scene_path + ": --restart resumes a coupled run; this scene has no [coupling]");
    (void)fsi::beam_app::make_run(sc);  // the model's own checks (geometry, material)
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fsi-beam: %s\n", e.what());
    return exit_bad_scene;
  }
  if (check) return 0;
  if (out_dir.empty()) {
    std::fprintf(stderr, "fsi-beam: --out DIR is required for a run\n");
    return exit_bad_scene;
  }

  std::filesystem::create_directories(out_dir);
  fsi::io::PartSummary summary;
  fsi::io::Progress clock;
  int code = 0;
  std::string status = "ok", error;
  try {
    code = coupled ? fsi::beam_app::run_coupled(sc, out_dir, name, endpoint, summary, scene_path, restart)
                   : fsi::beam_app::run_standalone(sc, out_dir, name, summary);
  } catch (const fsi::checkpoint::CheckpointError& e) {
    code = fsi::checkpoint::exit_code_bad_checkpoint;
    error = std::string("cannot restart: ") + e.what();
  } catch (const fsi::beam::NumericalError& e) {
    code = exit_numerical;
    error = e.what();
  } catch (const fsi::beam_app::CouplingFailure& e) {
    code = exit_coupling;
    error = e.what();
  } catch (const std::exception& e) {
    code = exit_runtime;
    error = e.what();
  }
  if (code != 0) {
    status = "failed";
    std::fprintf(stderr, "fsi-beam: %s\n", error.c_str());
  }
  try {
    summary.write(out_dir, name, status, error, clock.elapsed_s());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fsi-beam: cannot write the summary: %s\n", e.what());
    if (code == 0) code = exit_runtime;
  }
  return code;
}
