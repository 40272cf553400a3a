// Direct FFT/tridiagonal Poisson solver; see poisson.hpp for the method and the eigenvalues.
#include "fsi/fluid/poisson.hpp"

#include "fsi/fluid/operators.hpp"  // omp_worth

#include <fftw3.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <stdexcept>
#include <string>

namespace fsi::fluid {

namespace {

struct PairKinds {
  fftw_r2r_kind forward, backward;
  double norm;  // the forward+backward transform multiplies by this
};

// The transform that diagonalises the cell-centred second difference for a boundary pair.
PairKinds kinds_for(PoissonBc lo, PoissonBc hi, int n) {
  using B = PoissonBc;
  if (lo == B::periodic) return {FFTW_R2HC, FFTW_HC2R, double(n)};
  if (lo == B::neumann && hi == B::neumann) return {FFTW_REDFT10, FFTW_REDFT01, 2.0 * n};
  if (lo == B::dirichlet && hi == B::dirichlet) return {FFTW_RODFT10, FFTW_RODFT01, 2.0 * n};
  if (lo == B::neumann) return {FFTW_REDFT11, FFTW_REDFT11, 2.0 * n};  // N at start, D at end
  return {FFTW_RODFT11, FFTW_RODFT11, 2.0 * n};                         // D at start, N at end
}

// Eigenvalues of the 1D second difference (spacing h) in the basis of kinds_for(lo, hi, n).
std::vector<double> eigenvalues(PoissonBc lo, PoissonBc hi, int n, double h) {
  using B = PoissonBc;
  const double pi = std::numbers::pi;
  std::vector<double> lam(n);
  for (int m = 0; m < n; ++m) {
    double theta;  // λ = −(2/h)² sin²θ
    if (lo == B::periodic) {
      const int k = m <= n / 2 ? m : n - m;  // halfcomplex: r_k at m = k, i_k at m = n − k
      theta = pi * k / n;
    } else if (lo == B::neumann && hi == B::neumann) {
      theta = pi * m / (2.0 * n);
    } else if (lo == B::dirichlet && hi == B::dirichlet) {
      theta = pi * (m + 1) / (2.0 * n);
    } else {
      theta = pi * (2 * m + 1) / (4.0 * n);
    }
    const double s = std::sin(theta);
    lam[m] = -4.0 * s * s / (h * h);
  }
  return lam;
}

double ghost_sign(PoissonBc b) { return b == PoissonBc::dirichlet ? -1.0 : 1.0; }

}  // namespace

struct PoissonSolver::Plans {
  std::vector<fftw_plan> x_fwd, x_bwd, y_fwd, y_bwd;  // y_* stay empty: see xy_*
  fftw_plan xy_fwd = nullptr, xy_bwd = nullptr;      // y periodic: one 2D r2r plan each way
  std::vector<std::pair<int, int>> rows, cols;  // per thread block
  ~Plans() {
    for (auto* v : {&x_fwd, &x_bwd, &y_fwd, &y_bwd})
      for (auto p : *v) fftw_destroy_plan(p);
    if (xy_fwd) fftw_destroy_plan(xy_fwd);
    if (xy_bwd) fftw_destroy_plan(xy_bwd);
  }
};

static std::vector<std::pair<int, int>> blocks(int n, int parts) {
  std::vector<std::pair<int, int>> b;
  for (int t = 0; t < parts; ++t) b.emplace_back(int(long(n) * t / parts), int(long(n) * (t + 1) / parts));
  return b;
}

PoissonSolver::PoissonSolver(const Grid& grid, PoissonBcs bcs, bool measure, int threads)
    : g_(grid), bcs_(bcs), threads_(threads > 0 ? threads : (omp_worth(grid) ? omp_get_max_threads() : 1)) {
  if (g_.nx < 2 || g_.ny < 2) throw std::invalid_argument("Poisson solver needs at least 2×2 cells");
  if (g_.stretched && bcs.south == PoissonBc::periodic)
    throw std::invalid_argument("Poisson solver: a grid stretched in y needs non-periodic y sides (y is the tridiagonal direction)");
  if ((bcs_.west == PoissonBc::periodic) != (bcs_.east == PoissonBc::periodic) ||
      (bcs_.south == PoissonBc::periodic) != (bcs_.north == PoissonBc::periodic))
    throw std::invalid_argument("Poisson solver: a periodic side needs a periodic opposite side");
  threads_ = std::max(1, std::min({threads_, g_.nx, g_.ny}));
  transform_y_ = bcs_.south == PoissonBc::periodic;
  const bool any_dirichlet = bcs_.west == PoissonBc::dirichlet || bcs_.east == PoissonBc::dirichlet ||
                             bcs_.south == PoissonBc::dirichlet || bcs_.north == PoissonBc::dirichlet;
  singular_ = !any_dirichlet;
  work_.assign(std::size_t(g_.nx) * g_.ny, 0.0);
  build_eigenvalues();
  if (!transform_y_) factorise_tridiagonal();

  // FFTW_ESTIMATE picks a poor 2D r2r plan for periodic y (15.8 vs 4.6 ms at 512², bench_fluid
  // BM_PoissonSolvePeriodic): measure that case by default up to 1024² cells (planning < seconds).
  if (transform_y_ && long(g_.nx) * g_.ny <= (1L << 20)) measure = true;
  const unsigned flags = (measure ? FFTW_MEASURE : FFTW_ESTIMATE) | FFTW_DESTROY_INPUT;
  // FFTW_MEASURE planning is slow; FSI_FFTW_WISDOM=FILE keeps its result between runs.
  const char* wisdom = measure ? std::getenv("FSI_FFTW_WISDOM") : nullptr;
  if (wisdom) fftw_import_wisdom_from_filename(wisdom);  // a missing file is fine
  plans_ = std::make_unique<Plans>();
  const PairKinds kx = kinds_for(bcs_.west, bcs_.east, g_.nx);
  const PairKinds ky = kinds_for(bcs_.south, bcs_.north, g_.ny);
  scale_ = 1.0 / (kx.norm * (transform_y_ ? ky.norm : 1.0));
  plans_->rows = blocks(g_.ny, threads_);
  plans_->cols = blocks(g_.nx, threads_);
  const int nx = g_.nx, ny = g_.ny;
  for (int t = 0; t < threads_; ++t) {
    auto [r0, r1] = plans_->rows[t];
    double* a = work_.data() + std::size_t(r0) * nx;
    plans_->x_fwd.push_back(fftw_plan_many_r2r(1, &nx, r1 - r0, a, nullptr, 1, nx, a, nullptr, 1, nx, &kx.forward, flags));
    plans_->x_bwd.push_back(fftw_plan_many_r2r(1, &nx, r1 - r0, a, nullptr, 1, nx, a, nullptr, 1, nx, &kx.backward, flags));
  }
  if (transform_y_) {
    // Periodic y: FFTW's own 2D plan (it buffers the strided y transforms; batched strided 1D plans
    // per thread block measured 6× slower here). Runs on one thread.
    plans_->xy_fwd = fftw_plan_r2r_2d(ny, nx, work_.data(), work_.data(), ky.forward, kx.forward, flags);
    plans_->xy_bwd = fftw_plan_r2r_2d(ny, nx, work_.data(), work_.data(), ky.backward, kx.backward, flags);
    if (!plans_->xy_fwd || !plans_->xy_bwd) throw std::runtime_error("FFTW could not create a 2D plan for the Poisson solver");
  }
  for (auto* v : {&plans_->x_fwd, &plans_->x_bwd, &plans_->y_fwd, &plans_->y_bwd})
    for (auto p : *v)
      if (!p) throw std::runtime_error("FFTW could not create a plan for the Poisson solver");
  if (wisdom) fftw_export_wisdom_to_filename(wisdom);
  std::fill(work_.begin(), work_.end(), 0.0);
}

PoissonSolver::~PoissonSolver() = default;

void PoissonSolver::build_eigenvalues() {
  lam_x_ = eigenvalues(bcs_.west, bcs_.east, g_.nx, g_.dx);
  lam_y_ = eigenvalues(bcs_.south, bcs_.north, g_.ny, g_.dy);
}

// Thomas factors of  φ_{j−1}/Δy² + (λ_k − 2/Δy²) φ_j + φ_{j+1}/Δy² = f̂_{kj}  per x mode k, with the
// boundary rows from the ghost rule φ_ghost = ±φ_inner; the singular mode's first row pins φ = 0.
// On a grid stretched in y (CaNS's z) row j reads
//   lo_j φ_{j−1} + (λ_k − lo_j − up_j) φ_j + up_j φ_{j+1} = f̂_{kj},  lo_j = 1/(dyc_j dyf_{j−1}), up_j = 1/(dyc_j dyf_j),
// the flux form (1/dyc_j)[(φ_{j+1} − φ_j)/dyf_j − (φ_j − φ_{j−1})/dyf_{j−1}] of ∇·∇ on the MAC grid.
void PoissonSolver::factorise_tridiagonal() {
  const int nx = g_.nx, ny = g_.ny;
  const double a = 1.0 / (g_.dy * g_.dy);
  lo_.assign(ny, a), up_.assign(ny, a);
  if (g_.stretched)
    for (int j = 0; j < ny; ++j) lo_[j] = 1.0 / (g_.dyc(j) * g_.dyf(j - 1)), up_[j] = 1.0 / (g_.dyc(j) * g_.dyf(j));
  inv_den_.assign(std::size_t(nx) * ny, 0.0);
  for (int k = 0; k < nx; ++k) {
    const bool pin = singular_ && lam_x_[k] == 0.0;
    double cp_prev = 0;
    for (int j = 0; j < ny; ++j) {
      const double al = lo_[j], au = up_[j];
      double b = g_.stretched ? lam_x_[k] - al - au : lam_x_[k] - 2 * a;
      if (j == 0) b += ghost_sign(bcs_.south) * al;
      if (j == ny - 1) b += ghost_sign(bcs_.north) * au;
      double lower = j > 0 ? al : 0.0, upper = j < ny - 1 ? au : 0.0;
      if (pin && j == 0) b = 1.0, upper = 0.0;
      if (pin && j == 1) lower = 0.0;  // φ_0 = 0 is known: drop it from row 1
      const double den = b - lower * cp_prev;
      inv_den_[std::size_t(j) * nx + k] = 1.0 / den;
      cp_prev = upper / den;
    }
  }
}

void PoissonSolver::forward_transforms() {
  auto& P = *plans_;
  if (transform_y_) return fftw_execute(P.xy_fwd);
#pragma omp parallel num_threads(threads_) if (threads_ > 1)
  fftw_execute(P.x_fwd[omp_get_thread_num()]);
}

void PoissonSolver::backward_transforms() {
  auto& P = *plans_;
  if (transform_y_) return fftw_execute(P.xy_bwd);
#pragma omp parallel num_threads(threads_) if (threads_ > 1)
  fftw_execute(P.x_bwd[omp_get_thread_num()]);
}

// The y coefficients of the Thomas sweeps: a uniform grid's 1/Δy² on every row (its arithmetic on
// one constant), or a stretched grid's own lo_j, up_j per row (factorise_tridiagonal).
namespace {
struct ConstantRows {
  double a;
  double lower(int) const { return a; }
  double upper(int) const { return a; }
};
struct RowCoefficients {
  const double* lo;
  const double* up;
  double lower(int j) const { return lo[j]; }
  double upper(int j) const { return up[j]; }
};
}  // namespace

// The Thomas sweeps over the x modes, each thread on its block of columns: forward elimination
// with the factors 1/den_j, then back substitution with c'_j = up_j / den_j = up_j · inv_j (one
// coefficient array fewer to stream).
template <class Rows>
void PoissonSolver::thomas_sweeps(Rows rows) {
  const int nx = g_.nx, ny = g_.ny;
  double* w = work_.data();
  const double* inv = inv_den_.data();
#pragma omp parallel num_threads(threads_) if (threads_ > 1)
  {
    const auto [k0, k1] = plans_->cols[omp_get_thread_num()];
    for (int k = k0; k < k1; ++k) w[k] *= inv[k];
    for (int j = 1; j < ny; ++j) {
      double* row = w + std::size_t(j) * nx;
      const double* prev = row - nx;
      const double* iv = inv + std::size_t(j) * nx;
      const double lo = rows.lower(j);
#pragma omp simd
      for (int k = k0; k < k1; ++k) row[k] = (row[k] - lo * prev[k]) * iv[k];
    }
    for (int j = ny - 2; j >= 0; --j) {
      double* row = w + std::size_t(j) * nx;
      const double* next = row + nx;
      const double* iv = inv + std::size_t(j) * nx;
      const double up = rows.upper(j);
#pragma omp simd
      for (int k = k0; k < k1; ++k) row[k] -= up * iv[k] * next[k];
    }
  }
}

void PoissonSolver::solve_modes() {
  const int nx = g_.nx, ny = g_.ny;
  double* w = work_.data();
  if (transform_y_) {
#pragma omp parallel for num_threads(threads_) if (threads_ > 1)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nx; ++k) {
        const double lam = lam_x_[k] + lam_y_[j];
        w[std::size_t(j) * nx + k] = lam == 0.0 ? 0.0 : w[std::size_t(j) * nx + k] / lam;  // pin the mean
      }
    return;
  }
  const double a = 1.0 / (g_.dy * g_.dy);
  // Pinned singular mode: its row 0 has right-hand side 0.
  if (singular_)
    for (int k = 0; k < nx; ++k)
      if (lam_x_[k] == 0.0) w[k] = 0.0;
  if (g_.stretched)
    thomas_sweeps(RowCoefficients{lo_.data(), up_.data()});
  else
    thomas_sweeps(ConstantRows{a});
  // The pinned singular mode (k = 0) has upper coefficient 0 in its row 0: φ_0 = 0 exactly.
  // The lower coefficient of row 1 was dropped in the factorisation, so the forward sweep must
  // not use row 0 there: row 0 is 0, so it did not.
  if (singular_ && lam_x_[0] == 0.0) w[0] = 0.0;
}

void PoissonSolver::solve(const Field& f, Field& phi) {
  const int nx = g_.nx, ny = g_.ny;
  double* w = work_.data();
  double sum = 0;
#pragma omp parallel for reduction(+ : sum) num_threads(threads_) if (threads_ > 1)
  for (int j = 0; j < ny; ++j) {
    const double* src = &f.data[g_.idx(0, j)];
    double* dst = w + std::size_t(j) * nx;
    for (int i = 0; i < nx; ++i) {
      dst[i] = src[i];
      sum += src[i];
    }
  }
  removed_mean_ = singular_ ? sum / (double(nx) * ny) : 0.0;
  if (singular_ && g_.stretched) {
    // Σ_ij f_ij dyc_j = 0 is the compatibility condition on a stretched grid: remove the area-weighted mean.
    double weighted = 0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) weighted += w[std::size_t(j) * nx + i] * g_.dyc(j);
    removed_mean_ = weighted / (double(nx) * g_.ly);
  }
  forward_transforms();
  // The compatibility condition Σf = 0 (Neumann/periodic everywhere): remove the mean, which lives
  // only in the x mode k = 0 (a constant row transforms to norm_x/… × mean there: n for R2HC, 2n for
  // REDFT10). With a y transform too, the (0, 0) mode is zeroed in solve_modes() instead.
  if (singular_ && !transform_y_) {
    const double shift = removed_mean_ * (bcs_.west == PoissonBc::periodic ? nx : 2.0 * nx);
    for (int j = 0; j < ny; ++j) w[std::size_t(j) * nx] -= shift;
  }
  solve_modes();
  backward_transforms();
  const double s = scale_;
#pragma omp parallel for num_threads(threads_) if (threads_ > 1)
  for (int j = 0; j < ny; ++j) {
    const double* src = w + std::size_t(j) * nx;
    double* dst = &phi.data[g_.idx(0, j)];
    for (int i = 0; i < nx; ++i) dst[i] = s * src[i];
  }
  fill_ghosts(phi);
}

void PoissonSolver::fill_ghosts(Field& phi) const {
  const int nx = g_.nx, ny = g_.ny;
  for (int i = 0; i < nx; ++i) {
    phi(i, -1) = bcs_.south == PoissonBc::periodic ? phi(i, ny - 1) : ghost_sign(bcs_.south) * phi(i, 0);
    phi(i, ny) = bcs_.north == PoissonBc::periodic ? phi(i, 0) : ghost_sign(bcs_.north) * phi(i, ny - 1);
  }
  for (int j = -1; j <= ny; ++j) {
    phi(-1, j) = bcs_.west == PoissonBc::periodic ? phi(nx - 1, j) : ghost_sign(bcs_.west) * phi(0, j);
    phi(nx, j) = bcs_.east == PoissonBc::periodic ? phi(0, j) : ghost_sign(bcs_.east) * phi(nx - 1, j);
  }
}

void PoissonSolver::apply(Field& phi, Field& out) const {
  fill_ghosts(phi);
  const double ax = 1.0 / (g_.dx * g_.dx), ay = 1.0 / (g_.dy * g_.dy);
  if (g_.stretched) {
    for (int j = 0; j < g_.ny; ++j)
      for (int i = 0; i < g_.nx; ++i)
        out(i, j) = ax * (phi(i + 1, j) - 2 * phi(i, j) + phi(i - 1, j)) +
                    ((phi(i, j + 1) - phi(i, j)) / g_.dyf(j) - (phi(i, j) - phi(i, j - 1)) / g_.dyf(j - 1)) / g_.dyc(j);
    return;
  }
  for (int j = 0; j < g_.ny; ++j)
    for (int i = 0; i < g_.nx; ++i)
      out(i, j) = ax * (phi(i + 1, j) - 2 * phi(i, j) + phi(i - 1, j)) + ay * (phi(i, j + 1) - 2 * phi(i, j) + phi(i, j - 1));
}

}  // namespace fsi::fluid
