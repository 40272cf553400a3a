// Direct solver for the discrete pressure Poisson equation on the cell-centred (MAC) grid,
//   (φ_{i+1,j} − 2φ_{i,j} + φ_{i−1,j})/Δx² + (φ_{i,j+1} − 2φ_{i,j} + φ_{i,j−1})/Δy² = f_{i,j},
// with per-side conditions imposed through the ghost layer: Neumann (φ_ghost = φ_inner, zero
// normal gradient at the face), Dirichlet (φ_ghost = −φ_inner, φ = 0 at the face) or periodic.
//
// Method (Schumann & Sweet 1988; CaNS, Costa 2018): an FFTW real-to-real transform in x that
// diagonalises the x second difference exactly (kind chosen per boundary pair)
//   periodic        R2HC / HC2R     λ_k = −(2/Δx)² sin²(π k / n)      (halfcomplex k ↔ n−k)
//   Neumann–Neumann REDFT10 / 01    λ_k = −(2/Δx)² sin²(π k / (2n))
//   Dirichlet–Dir.  RODFT10 / 01    λ_k = −(2/Δx)² sin²(π (k+1) / (2n))
//   Neumann–Dir.    REDFT11 / 11    λ_k = −(2/Δx)² sin²(π (2k+1) / (4n))
//   Dirichlet–Neu.  RODFT11 / 11    (same eigenvalues)
// then, for each x mode, either a second transform in y (y periodic) and a division by λ_k + λ_l,
// or a tridiagonal (Thomas) solve in y with the y boundary rows built in, factorised once.
// On a grid stretched in y (grid.hpp) the y second difference is the flux form
// (1/dyc_j)[(φ_{j+1} − φ_j)/dyf_j − (φ_j − φ_{j−1})/dyf_{j−1}]: the tridiagonal rows take their own
// coefficients, the x transforms are unchanged, and y must not be periodic.
// The singular constant mode (no Dirichlet side anywhere) is pinned: the mean of f is removed
// and φ has zero mean in that mode. Plans are made once, per OpenMP thread block.
#pragma once
#include <memory>
#include <vector>

#include "grid.hpp"

namespace fsi::fluid {

enum class PoissonBc { neumann, dirichlet, periodic };

struct PoissonBcs {
  PoissonBc west = PoissonBc::neumann, east = PoissonBc::neumann;
  PoissonBc south = PoissonBc::neumann, north = PoissonBc::neumann;
};

class PoissonSolver {
 public:
  // `measure`: FFTW_MEASURE planning (slow start, faster transforms) instead of FFTW_ESTIMATE.
  PoissonSolver(const Grid& grid, PoissonBcs bcs, bool measure = false, int threads = 0);
  ~PoissonSolver();
  PoissonSolver(const PoissonSolver&) = delete;
  PoissonSolver& operator=(const PoissonSolver&) = delete;

  // Solve L φ = f on the interior cells; φ's ghosts are filled for the BCs. `f` and `phi` may be
  // the same field. If the problem is singular, the part of f that is not in the range of L
  // (its mean) is removed first; removed_mean() reports it.
  void solve(const Field& f, Field& phi);
  // Apply the discrete operator L (with the same BCs) to the interior of φ (ghosts filled here).
  void apply(Field& phi, Field& out) const;
  void fill_ghosts(Field& phi) const;

  bool singular() const { return singular_; }
  double removed_mean() const { return removed_mean_; }
  const PoissonBcs& bcs() const { return bcs_; }

  // Pieces of solve(), exposed so the benchmark can time the bare transforms in the same run.
  void forward_transforms();   // on the internal work array
  void backward_transforms();
  std::vector<double>& work() { return work_; }

 private:
  struct Plans;
  void build_eigenvalues();
  void factorise_tridiagonal();
  void solve_modes();
  template <class Rows>
  void thomas_sweeps(Rows rows);  // ConstantRows (uniform) or RowCoefficients (stretched), poisson.cpp

  Grid g_;
  PoissonBcs bcs_;
  int threads_;
  bool transform_y_;  // y periodic: transform in y too; else Thomas in y
  bool singular_;
  double scale_;      // 1 / (normalisation of the forward+backward transforms)
  double removed_mean_ = 0.0;
  std::vector<double> work_;            // nx*ny, x fastest, no ghosts
  std::vector<double> lam_x_, lam_y_;   // eigenvalues
  std::vector<double> inv_den_;         // Thomas factors 1/den_{kj}, [j*nx + k]
  std::vector<double> lo_, up_;         // y coefficients of row j (1/Δy² each on a uniform grid)
  std::unique_ptr<Plans> plans_;
};

}  // namespace fsi::fluid
