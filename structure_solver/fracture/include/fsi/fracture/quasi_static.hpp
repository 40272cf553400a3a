// Quasi-static loading with adaptive dynamic relaxation: relax to equilibrium at one load level
// (bonds may break while it relaxes), scale a converged state to the next level, and the load
// factor at which the first bond would break in a linear solution.
#pragma once
#include <span>
#include <vector>

#include "fsi/structure/pd_model.hpp"

namespace fsi::fracture {

struct RelaxResult {
  long iterations = 0;
  double residual = 0;          // relative residual |F_int + b| / |b| at the last iteration
  bool converged = false;
  long long bonds_broken = 0;   // during this relaxation
};

// ADR iterations (PdModel::relax_step, Kilic & Madenci 2010) until the residual is below
// `tolerance` or `max_iterations` are spent. Restarts the relaxation first (reset_relaxation), so
// a state set from outside starts from rest. The residual is PdModel's: relative to the body
// force |F_int + b|/|b|, or, with no body force (displacement loading), |F_int| in N/m³ divided by
// `force_scale_N_m3` (pass the size of the reaction force densities then).
RelaxResult relax_to_equilibrium(structure::PdModel& model, double tolerance, long max_iterations,
                                 double force_scale_N_m3 = 1.0);

// Per-node displacement (node ids as in PdModel) written into the model (velocities untouched).
void set_nodal_displacement(structure::PdModel& model, std::span<const double> ux_m, std::span<const double> uy_m);
void nodal_displacement(const structure::PdModel& model, std::vector<double>& ux_m, std::vector<double>& uy_m);
void set_nodal_velocity(structure::PdModel& model, std::span<const double> vx_m_s, std::span<const double> vy_m_s);

// The largest bond stretch over intact bonds at the current displacement, s = |ξ+η|/|ξ| − 1.
double max_bond_stretch(const structure::PdModel& model);

}  // namespace fsi::fracture
