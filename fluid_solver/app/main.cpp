// fsi-fluid: the fluid participant. Standalone when the scene has no [coupling] (docs/conventions.md).
#include <io/process_args.hpp>

#include <cstdio>
#include <filesystem>

#include "ibm/factory.hpp"
#include "fsi/fluid/coupled.hpp"
#include "fsi/fluid/run.hpp"

int main(int argc, char** argv) {
  const auto args = fsi::io::parse_process_args(
      argc, argv, "fsi-fluid: incompressible Navier–Stokes (staggered grid, RK3, FFTW projection) with immersed bodies",
      {.out_dir = "out", .name = "fluid"}, {.check = "validate the [fluid] section and exit"});
  const auto& [scene_path, out_dir, endpoint, name, check, restart] = args;

  namespace fl = fsi::fluid;
  std::unique_ptr<fl::FluidRun> run;
  try {
    const auto scene = fsi::scene::Scene::load(scene_path);
    const auto root = scene.root();
    // Coupled runs (and their --check) are served by the FSI adapter (fluid_solver/adapter/).
    if (!endpoint.empty() || root.has("coupling"))
      return fsi::fluid::adapter::main_coupled(scene_path, out_dir, endpoint, name, check, restart);
    const auto fluid = root.sub("fluid");
    auto setup = fl::read_fluid_scene(fluid);
    try {
      run = std::make_unique<fl::FluidRun>(std::move(setup), name);
    } catch (const std::exception& e) {
      // the time step refused against the stability limit: name the scene line
      const auto time = fluid.sub_opt("time");
      if (time && time->has("dt") && std::string(e.what()).rfind("fluid.time.dt", 0) == 0) time->fail("dt", e.what());
      throw;
    }
    run->set_forcing(fl::ibm::make_from_scene(fluid, run->solver().grid()));
    if (check) return 0;  // [fluid] is valid
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    if (!check) {
      fsi::io::PartSummary s;
      std::filesystem::create_directories(out_dir);
      s.write(out_dir, name, "failed", e.what(), 0.0);
    }
    return fsi::scene::exit_code_bad_scene;
  }
  return run->run(out_dir);
}
