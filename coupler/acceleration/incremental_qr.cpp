#include "fsi/acceleration/incremental_qr.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fsi::acceleration {

namespace {
// Givens rotation [c s; −s c] with [c s; −s c]·[a; b] = [ρ; 0] (GvL Alg. 5.1.3, ρ ≥ 0).
inline void givens(double a, double b, double& c, double& s, double& rho) {
  rho = std::hypot(a, b);
  if (rho == 0.0) {
    c = 1.0, s = 0.0;
  } else {
    c = a / rho, s = b / rho;
  }
}
}  // namespace

void IncrementalQR::resize(Eigen::Index rows, Eigen::Index capacity) {
  if (rows < 0 || capacity < 0) throw std::invalid_argument("IncrementalQR: negative size");
  capacity_ = capacity;
  const Eigen::Index alloc = std::min<Eigen::Index>(capacity, 16);
  q_.setZero(rows, alloc);
  r_.setZero(alloc, alloc);
  s_.setZero(alloc), s2_.setZero(alloc), gc_.setZero(alloc), gs_.setZero(alloc), z_.setZero(alloc);
  sz_.setZero(alloc, 2);
  u_.setZero(rows);
  vy_.setZero(rows, 2);
  cols_ = 0;
  tracking_ = false;
}

void IncrementalQR::grow() {
  const Eigen::Index old = q_.cols();
  const Eigen::Index alloc = std::min<Eigen::Index>(capacity_, std::max<Eigen::Index>(1, 2 * old));
  // conservativeResize leaves the new storage uninitialised: zero it, so that a checkpoint of
  // the whole buffers is deterministic (two runs write the same bytes).
  q_.conservativeResize(Eigen::NoChange, alloc);
  q_.rightCols(alloc - old).setZero();
  r_.conservativeResize(alloc, alloc);
  for (auto* v : {&s_, &s2_, &gc_, &gs_, &z_}) {
    v->conservativeResize(alloc);
    v->tail(alloc - old).setZero();
  }
  sz_.conservativeResize(alloc, 2);
  sz_.bottomRows(alloc - old).setZero();
  r_.rightCols(alloc - cols_).setZero();
  r_.bottomRows(alloc - cols_).setZero();
}

// One pass over the rows of Q: optionally write the new column (new_col/rho) at index `last`,
// then apply the rotations stored in gc_/gs_ to column pairs (i−1, i) for i = last..first+1
// (descending, insert) or (j, j+1) for j = first..last−1 (ascending, remove).
void IncrementalQR::rotate_q(Eigen::Index first, Eigen::Index last, bool descending, const double* new_col) {
  const Eigen::Index n = q_.rows();
  const double* c = gc_.data();
  const double* s = gs_.data();
  for (Eigen::Index p = 0; p < n; ++p) {
    double* row = q_.row(p).data();
    if (new_col) row[last] = new_col[p];
    if (descending) {
      for (Eigen::Index i = last; i > first; --i) {
        const double x = row[i - 1], y = row[i];
        row[i - 1] = c[i] * x + s[i] * y;
        row[i] = -s[i] * x + c[i] * y;
      }
    } else {
      for (Eigen::Index j = first; j < last; ++j) {
        const double x = row[j], y = row[j + 1];
        row[j] = c[j] * x + s[j] * y;
        row[j + 1] = -s[j] * x + c[j] * y;
      }
    }
  }
}

// The fused pass of insert() for R rows at once: per row p, q_p = (v_p − Q_p · s) / ρ appended as
// column m, then the rotations for i = m..first+1. Each row's rotations form a chain (rotation i
// reads the element rotation i+1 wrote): the running element stays in a register, and R = 4
// independent rows are interleaved to hide the chain's latency (bench_acceleration: 20-30 % less
// time per IQN-ILS iteration at 10^2-10^4 points, docs/coupling-math.md §3.1). The arithmetic of
// each element, and the order in which qᵀ y is summed over the rows, are those of one row at a time.
template <int R>
static inline void gram_schmidt_rows(double* const* rows, Eigen::Index first, Eigen::Index m, const double* v,
                                     const double* s, const double* c, const double* sn, double inv_rho,
                                     const double* y, double& qty) {
  double dot[R];
  for (int r = 0; r < R; ++r) dot[r] = 0.0;
  for (Eigen::Index j = 0; j < m; ++j)
    for (int r = 0; r < R; ++r) dot[r] += rows[r][j] * s[j];
  for (int r = 0; r < R; ++r) {
    const double q = (v[r] - dot[r]) * inv_rho;
    if (y) qty += q * y[r];
    rows[r][m] = q;
  }
  // keep each row's running element b in a register: a = row[i-1] is untouched until now
  double b[R];
  for (int r = 0; r < R; ++r) b[r] = rows[r][m];
  for (Eigen::Index i = m; i > first; --i) {
    const double ci = c[i], si = sn[i];
    for (int r = 0; r < R; ++r) {
      const double a = rows[r][i - 1];
      rows[r][i] = -si * a + ci * b[r];
      b[r] = ci * a + si * b[r];
    }
  }
  for (int r = 0; r < R; ++r) rows[r][first] = b[r];
}

// Returns qᵀ y when y is given.
double IncrementalQR::rotate_q_gram_schmidt(Eigen::Index first, Eigen::Index m, const double* v,
                                             double inv_rho, const double* y) {
  const Eigen::Index n = q_.rows();
  const double* c = gc_.data();
  const double* sn = gs_.data();
  const double* s = s_.data();
  double qty = 0.0;
  constexpr int R = 4;
  Eigen::Index p = 0;
  for (; p + R <= n; p += R) {
    double* rows[R];
    for (int r = 0; r < R; ++r) rows[r] = q_.row(p + r).data();
    gram_schmidt_rows<R>(rows, first, m, v + p, s, c, sn, inv_rho, y ? y + p : nullptr, qty);
  }
  for (; p < n; ++p) {
    double* row = q_.row(p).data();
    gram_schmidt_rows<1>(&row, first, m, v + p, s, c, sn, inv_rho, y ? y + p : nullptr, qty);
  }
  return qty;
}

void IncrementalQR::insert(Eigen::Index k, Eigen::Ref<const Eigen::VectorXd> v) {
  insert_impl(k, v, nullptr);
  tracking_ = false;
}

void IncrementalQR::insert_tracking(Eigen::Index k, Eigen::Ref<const Eigen::VectorXd> v,
                                    Eigen::Ref<const Eigen::VectorXd> y) {
  if (y.size() != q_.rows())
    throw std::invalid_argument("IncrementalQR::insert_tracking: y has " + std::to_string(y.size()) + " rows");
  insert_impl(k, v, &y);
  tracking_ = true;
}

void IncrementalQR::insert_impl(Eigen::Index k, Eigen::Ref<const Eigen::VectorXd> v,
                                const Eigen::Ref<const Eigen::VectorXd>* y) {
  const Eigen::Index m = cols_, n = q_.rows();
  if (v.size() != n)
    throw std::invalid_argument("IncrementalQR::insert: column has " + std::to_string(v.size()) +
                                " rows, the factorisation " + std::to_string(n));
  if (k < 0 || k > m) throw std::out_of_range("IncrementalQR::insert: position " + std::to_string(k));
  if (m >= capacity() || m >= n)
    throw std::length_error("IncrementalQR::insert: full (" + std::to_string(m) +
                            " columns); remove one first");
  if (m >= q_.cols()) grow();
  auto Q = q_.leftCols(m);
  auto s = s_.head(m);

  // Gram–Schmidt: v = Q s + ρ q. With tracking, the same pass over Q gives z = Qᵀ y:
  // [s z] = Qᵀ [v y].
  const double v_norm2 = v.squaredNorm(), v_norm = std::sqrt(v_norm2);
  bool fused = false;  // q formed inside the rotation pass (one pass over Q less)
  double rho = 0.0;
  if (m > 0) {
    if (y) {
      vy_.col(0) = v, vy_.col(1) = *y;
      sz_.topRows(m).noalias() = Q.transpose() * vy_;
      s = sz_.col(0).head(m);
      z_.head(m) = sz_.col(1).head(m);
    } else {
      s.noalias() = Q.transpose() * v;
    }
    // ρ² = ‖v‖² − ‖s‖² is accurate while ρ ≥ ‖v‖/√2, which is also when one Gram–Schmidt pass
    // is enough (DGKS): then u = v − Q s is formed row by row inside the rotation pass.
    const double rho2 = v_norm2 - s.squaredNorm();
    if (rho2 > 0 && rho2 >= 0.5 * v_norm2) fused = true, rho = std::sqrt(rho2);
  }
  if (!fused) {
    u_ = v;
    if (m > 0) u_.noalias() -= Q * s;
    rho = u_.norm();
    if (m > 0 && rho < M_SQRT1_2 * v_norm) {  // cancellation: orthogonalise once more (DGKS)
      auto s2 = s2_.head(m);
      s2.noalias() = Q.transpose() * u_;
      u_.noalias() -= Q * s2;
      s += s2;
      rho = u_.norm();
    }
    double q_scale;  // q = u_ · q_scale
    if (!(rho > 1e-14 * v_norm)) {
      // v is in span(Q) to round-off: R gets ρ = 0, and Q is completed with the unit vector
      // closest to orthogonal to span(Q) (the coordinate direction with the smallest row of Q).
      Eigen::Index p = 0;
      Q.rowwise().squaredNorm().minCoeff(&p);
      u_.setZero();
      u_(p) = 1.0;
      for (int pass = 0; pass < 2 && m > 0; ++pass) {
        auto s2 = s2_.head(m);
        s2.noalias() = Q.transpose() * u_;
        u_.noalias() -= Q * s2;
      }
      rho = 0.0;
      q_scale = 1.0 / u_.norm();
    } else {
      q_scale = 1.0 / rho;
    }
    u_ *= q_scale;
    if (y) z_(m) = u_.dot(*y);  // qᵀ y, directly (no cancellation)
  }

  // R̂ = [R s; 0 ρ] with the new column moved to position k: columns k..m−1 shift right.
  for (Eigen::Index j = m - 1; j >= k; --j) {
    r_.col(j + 1).head(j + 1) = r_.col(j).head(j + 1);
    r_(j + 1, j + 1) = 0.0;
  }
  for (Eigen::Index j = 0; j < k; ++j) r_(m, j) = 0.0;
  r_.col(k).head(m) = s;
  r_(m, k) = rho;
  // Zero column k below its diagonal from the bottom: rotation on rows (i−1, i), i = m..k+1.
  for (Eigen::Index i = m; i > k; --i) {
    double c, sn, h;
    givens(r_(i - 1, k), r_(i, k), c, sn, h);
    gc_(i) = c, gs_(i) = sn;
    r_(i - 1, k) = h, r_(i, k) = 0.0;
    for (Eigen::Index j = i; j <= m; ++j) {  // columns left of i are zero in both rows
      const double a = r_(i - 1, j), b = r_(i, j);
      r_(i - 1, j) = c * a + sn * b;
      r_(i, j) = -sn * a + c * b;
    }
  }
  // Q̂ = [Q q] Gᵀ, in one pass over the rows.
  if (fused) {
    const double qty = rotate_q_gram_schmidt(k, m, v.data(), 1.0 / rho, y ? y->data() : nullptr);
    if (y) z_(m) = qty;
  } else {
    rotate_q(k, m, true, u_.data());
  }
  if (y)  // Q_newᵀ y = G Q̂ᵀ y
    for (Eigen::Index i = m; i > k; --i) {
      const double a = z_(i - 1), b = z_(i);
      z_(i - 1) = gc_(i) * a + gs_(i) * b;
      z_(i) = -gs_(i) * a + gc_(i) * b;
    }
  cols_ = m + 1;
}

void IncrementalQR::remove(Eigen::Index k) {
  const Eigen::Index m = cols_;
  if (k < 0 || k >= m) throw std::out_of_range("IncrementalQR::remove: column " + std::to_string(k) +
                                               " of " + std::to_string(m));
  // Drop column k of R: the columns right of it shift left and gain a subdiagonal entry.
  for (Eigen::Index j = k; j < m - 1; ++j) r_.col(j).head(j + 2) = r_.col(j + 1).head(j + 2);
  for (Eigen::Index j = k; j < m - 1; ++j) {
    double c, sn, h;
    givens(r_(j, j), r_(j + 1, j), c, sn, h);
    gc_(j) = c, gs_(j) = sn;
    r_(j, j) = h, r_(j + 1, j) = 0.0;
    for (Eigen::Index l = j + 1; l < m - 1; ++l) {
      const double x = r_(j, l), y = r_(j + 1, l);
      r_(j, l) = c * x + sn * y;
      r_(j + 1, l) = -sn * x + c * y;
    }
    if (tracking_) {
      const double a = z_(j), b = z_(j + 1);
      z_(j) = c * a + sn * b;
      z_(j + 1) = -sn * a + c * b;
    }
  }
  if (k < m - 1) rotate_q(k, m - 1, false, nullptr);
  for (Eigen::Index j = 0; j < m; ++j) r_(m - 1, j) = 0.0;  // keep the unused row clean
  cols_ = m - 1;
}

void IncrementalQR::apply_qt(Eigen::Ref<const Eigen::VectorXd> y, Eigen::Ref<Eigen::VectorXd> z) const {
  z.noalias() = q_.leftCols(cols_).transpose() * y;
}

void IncrementalQR::solve_r(Eigen::Ref<Eigen::VectorXd> z) const {
  r_.topLeftCorner(cols_, cols_).triangularView<Eigen::Upper>().solveInPlace(z);
}

}  // namespace fsi::acceleration
