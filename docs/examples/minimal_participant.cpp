// A complete structure participant (docs/writing-a-participant.md). Its "solver" moves the interface
// points with a prescribed velocity, u_i(t) = R t (i + 1, 1), which fsi-dummy's fluid role checks
// exactly, so CI runs it against the dummies.
//   minimal_participant --scene S.toml --out DIR --endpoint E [--name structure] [--check]
#include <CLI/CLI.hpp>
#include <participant/participant.hpp>
#include <scene/scene.hpp>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <vector>

int main(int argc, char** argv) {
  CLI::App app{"minimal structure participant"};
  std::string scene_path, out = ".", endpoint, name = "structure";
  bool check = false;
  app.add_option("--scene", scene_path)->required();
  app.add_option("--out", out);
  app.add_option("--endpoint", endpoint);
  app.add_option("--name", name);
  app.add_flag("--check", check);
  CLI11_PARSE(app, argc, argv);
  // 1. Read the scene (here the [dummies] table the fluid dummy also reads; a real solver reads
  //    its own [structure] table and calls finish() on it, so that typos are refused).
  long n;
  double spacing_m, volume_m3, depth_m, dt_s, rate_m_s;  // SI
  try {
    const auto scene = fsi::scene::Scene::load(scene_path);  // owns the document the tables point into
    const auto d = scene.root().sub("dummies");
    n = d.integer_or("points", 8, fsi::scene::Range::at_least(1));
    spacing_m = d.number_or("spacing_m", 1e-3, fsi::scene::Range::positive());
    volume_m3 = d.number_or("node_volume_m3", 5e-10, fsi::scene::Range::positive());
    depth_m = d.number_or("depth_m", 1e-3, fsi::scene::Range::positive());
    dt_s = d.number_or("structure_dt_s", 1.5e-4, fsi::scene::Range::positive());
    rate_m_s = d.number_or("displacement_rate_m_s", 1e-3);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;  // bad scene (docs/conventions.md)
  }
  if (check) return 0;
  try {
    // 2. Declare who we are: role, units (SI), own time step, out-of-plane depth, interface mesh.
    fsi::Participant p(name, endpoint);
    p.set_role(fsi::Role::Structure);
    p.set_units(fsi::UnitSystem::si());
    p.set_time_step(dt_s);
    p.set_depth_m(depth_m);
    std::vector<fsi::Vec2> points(n), u(n), v(n);
    std::vector<double> volumes(n, volume_m3);
    for (long i = 0; i < n; ++i) points[i] = {double(i) * spacing_m, 0.0};
    p.set_mesh(points, volumes);
    p.initialize();  // handshake: the coupler answers with the window length and substeps

    // 3. The coupling loop: read the loads, step, write the interface motion, advance.
    double t_s = 0.0;
    while (p.coupling_ongoing()) {
      const auto b = p.read(fsi::fields::body_force_density);  // N/m^3 on each point
      (void)b;  // a real solver turns b_i dV_i into nodal forces and steps here
      const double dt = std::min(dt_s, p.max_time_step()), t_end = t_s + dt;
      for (long i = 0; i < n; ++i) {
        u[i] = {rate_m_s * t_end * double(i + 1), rate_m_s * t_end};
        v[i] = {rate_m_s * double(i + 1), rate_m_s};
      }
      p.write(fsi::fields::displacements, u);  // metres
      p.write(fsi::fields::velocities, v);     // m/s
      p.advance(dt);
      t_s = p.time();
    }
    p.finalize();

    // 4. The part summary the launcher merges into DIR/summary.json.
    std::filesystem::create_directories(out);
    std::ofstream(out + "/" + name + ".summary.json")
        << std::setprecision(17) << "{\"status\": \"ok\", \"headline\": {\"example_time_s\": " << t_s << "}}\n";
    return 0;
  } catch (const fsi::CouplingError& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return 4;  // coupling failure; fsi::Participant already told the coupler
  }
}
