// Second-order central finite differences on the MAC grid (grid.hpp). Nondimensional.
// Every routine reads ghosts but writes only interior entries; velocity routines write
// u(i,j) for i = 0..nx−1, j = 0..ny−1 and v likewise (boundary-normal faces included: the solver
// overwrites those with the boundary conditions).
#pragma once
#include "grid.hpp"

namespace fsi::fluid {

// OpenMP only pays on grids with enough work per thread (fork/join costs ~µs, far more on a loaded
// machine); below this many cells the loops run serially.
inline constexpr long omp_min_cells = 1L << 15;
inline bool omp_worth(const Grid& g) { return long(g.nx) * g.ny >= omp_min_cells; }

// RHS of the momentum equation without the pressure gradient (seed eq. 3.1):
//   ru = −∂(uu)/∂x − ∂(vu)/∂y + (1/Re)∇²u,   rv = −∂(uv)/∂x − ∂(vv)/∂y + (1/Re)∇²v,
// convection in divergence form with the fluxes averaged to cell centres / cell corners.
void momentum_rhs(const Field& u, const Field& v, double inv_re, Field& ru, Field& rv);

// (∇·u)_{ij} = (u_{i,j} − u_{i−1,j})/Δx + (v_{i,j} − v_{i,j−1})/Δy, times `scale`, at cell centres.
void divergence(const Field& u, const Field& v, double scale, Field& div);

// u −= c ∂φ/∂x, v −= c ∂φ/∂y at every face i = 0..nx−1 (resp. j = 0..ny−1); φ's ghosts must be filled.
void subtract_gradient(const Field& phi, double c, Field& u, Field& v);

// max |∇·u| over the cells.
double max_abs_divergence(const Field& u, const Field& v);

// ω = ∂v/∂x − ∂u/∂y at the grid nodes (x = I Δx, y = J Δy, I = 0..nx, J = 0..ny), x fastest.
void vorticity_nodes(const Field& u, const Field& v, double* out);

}  // namespace fsi::fluid
