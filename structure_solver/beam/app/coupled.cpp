#include "coupled.hpp"

#ifdef FSI_BEAM_HAVE_PARTICIPANT
#include <participant/participant.hpp>
#endif

namespace fsi::beam_app {

#ifdef FSI_BEAM_HAVE_PARTICIPANT

namespace {
std::vector<fsi::Vec2> to_wire(const std::vector<beam::Vec2>& v) {
  std::vector<fsi::Vec2> w(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) w[k] = {v[k].x(), v[k].y()};
  return w;
}
}  // namespace

int run_coupled(const BeamScene& sc, const std::filesystem::path& out_dir, const std::string& name,
                const std::string& endpoint, io::PartSummary& summary) {
  auto run = make_run(sc);
  auto& model = *run.model;
  auto& solver = *run.solver;
  BeamOutput out(sc, model, out_dir, name);
  try {
    fsi::Participant p(name, endpoint);
    p.set_role(fsi::Role::Structure);
    p.set_units(fsi::UnitSystem::si());
    p.set_time_step(sc.dt_s);
    p.set_depth_m(sc.geometry.depth_m);
    const std::size_t n = model.surface().size();
    std::vector<fsi::Vec2> points(n);
    std::vector<double> volumes(n);
    for (std::size_t k = 0; k < n; ++k) {
      const beam::Vec2 x = model.reference_surface_point(int(k));
      points[k] = {x.x(), x.y()};
      volumes[k] = model.surface()[k].volume_m3;
    }
    p.set_mesh(points, volumes);
    p.initialize();

    solver.initialize_acceleration();
    out.record(solver, 0, true);
    beam::State checkpoint = solver.save_state();
    std::vector<beam::Vec2> body(n), u, w;
    long newton_total = 0;
    io::Progress progress("beam: ");
    while (p.coupling_ongoing()) {
      if (p.requires_writing_checkpoint()) checkpoint = solver.save_state();
      // Body-force density on the surface points (N/m³), already mapped and converted by the coupler.
      const auto b = p.read(fsi::fields::body_force_density);
      if (b.size() != n)
        throw CouplingFailure("fsi-beam: read " + std::to_string(b.size()) + " body forces for " + std::to_string(n) +
                              " surface points");
      // the scene's own body force (if any) adds to the interface load, as in python-plate
      for (std::size_t k = 0; k < n; ++k) body[k] = beam::Vec2(b[k].x, b[k].y) + sc.body_force_N_m3;
      model.set_surface_body_force(body);
      const double dt = std::min(sc.dt_s, p.max_time_step());
      const auto rep = solver.step(dt);
      newton_total += rep.newton_iterations;
      model.surface_displacements(solver.state().d, u);
      model.surface_velocities(solver.state().d, solver.state().v, w);
      p.write(fsi::fields::displacements, to_wire(u));
      p.write(fsi::fields::velocities, to_wire(w));
      const unsigned window = p.window();
      p.advance(dt);
      if (p.requires_reading_checkpoint()) {
        solver.restore_state(checkpoint);
      } else if (p.window() != window) {
        out.record(solver, rep.newton_iterations, false);  // a finished (converged) window
      }
      progress.update(solver.state().time_s, solver.state().steps);
    }
    p.finalize();
    out.record(solver, 0, true);
    out.fill_summary(summary, solver);
    // Resultant of the last interface load, N (what the fluid exerted on the beam).
    beam::Vec2 total = beam::Vec2::Zero();
    for (std::size_t k = 0; k < n; ++k) total += (body[k] - sc.body_force_N_m3) * model.surface()[k].volume_m3;
    summary.headline()["interface_force_x_N"] = total.x();
    summary.headline()["interface_force_y_N"] = total.y();
    summary.data["newton_iterations"] = newton_total;
    summary.data["coupling_wait_s"] = p.wait_time_s();
    return 0;
  } catch (const fsi::CouplingError& e) {
    out.fill_summary(summary, solver);
    throw CouplingFailure(e.what());
  }
}

#else

int run_coupled(const BeamScene&, const std::filesystem::path&, const std::string&, const std::string&,
                io::PartSummary&) {
  throw CouplingFailure(
      "fsi-beam was built without protocol/participant (fsi::participant); rebuild the project with the backbone");
}

#endif

}  // namespace fsi::beam_app
