#include "fsi/fracture/quasi_static.hpp"

#include <cmath>
#include <stdexcept>

namespace fsi::fracture {

RelaxResult relax_to_equilibrium(structure::PdModel& model, double tolerance, long max_iterations, double scale) {
  RelaxResult r;
  const long long broken0 = model.num_broken_bonds();
  model.reset_relaxation();
  for (r.iterations = 0; r.iterations < max_iterations;) {
    r.residual = model.relax_step() / scale;
    ++r.iterations;
    if (!std::isfinite(r.residual))
      throw structure::NumericalFailure("relaxation: non-finite residual at iteration " + std::to_string(r.iterations) +
                                        " (the loads or the state diverged)");
    if (r.iterations > 1 && r.residual < tolerance) { r.converged = true; break; }
  }
  r.bonds_broken = model.num_broken_bonds() - broken0;
  return r;
}

namespace {
// PdModel sets nodal fields by reference position; node ids are the present lattice sites in
// order, so the site index of (x, y) gives the node.
void set_by_node(structure::PdModel& model, std::span<const double> fx, std::span<const double> fy, bool velocity) {
  const int n = model.num_nodes();
  if (fx.size() != std::size_t(n) || fy.size() != std::size_t(n))
    throw std::invalid_argument("set_nodal_displacement/velocity: needs one value per node (" + std::to_string(n) + ")");
  const auto& lat = model.config().lattice;
  std::vector<int> node_of(std::size_t(lat.nx) * lat.ny, -1);
  for (int i = 0, k = 0; i < int(node_of.size()); ++i)
    if (lat.present[i]) node_of[i] = k++;
  auto field = [&](double x, double y, double& vx, double& vy) {
    const int ix = int(std::lround((x - lat.origin_m[0]) / lat.dx_m - 0.5));
    const int iy = int(std::lround((y - lat.origin_m[1]) / lat.dx_m - 0.5));
    const int node = node_of[std::size_t(iy) * lat.nx + ix];
    vx = fx[node];
    vy = fy[node];
  };
  if (velocity) model.set_velocity(field);
  else model.set_displacement(field);
}
}  // namespace

void set_nodal_displacement(structure::PdModel& model, std::span<const double> ux, std::span<const double> uy) {
  set_by_node(model, ux, uy, false);
}
void set_nodal_velocity(structure::PdModel& model, std::span<const double> vx, std::span<const double> vy) {
  set_by_node(model, vx, vy, true);
}

void nodal_displacement(const structure::PdModel& model, std::vector<double>& ux, std::vector<double>& uy) {
  const int n = model.num_nodes();
  ux.resize(n); uy.resize(n);
  for (int i = 0; i < n; ++i) { ux[i] = model.ux(i); uy[i] = model.uy(i); }
}

double max_bond_stretch(const structure::PdModel& model) {
  double smax = -1e300;
  model.for_each_bond([&](int i, int j, bool intact) {
    if (!intact) return;
    const double X = model.ref_x(j) - model.ref_x(i), Y = model.ref_y(j) - model.ref_y(i);
    const double ex = X + model.ux(j) - model.ux(i), ey = Y + model.uy(j) - model.uy(i);
    smax = std::max(smax, std::sqrt((ex * ex + ey * ey) / (X * X + Y * Y)) - 1.0);
  });
  return smax;
}

}  // namespace fsi::fracture
