#include "fsi/structure/pd_model.hpp"
#include "pd_bond.hpp"

#include <io/io.hpp>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <type_traits>

namespace fsi::structure {

namespace {
constexpr double pi = std::numbers::pi;

// Partial-volume factor, seed eq. 2.19.
double partial_volume(double xi, double delta, double dx) {
  if (xi <= delta - 0.5 * dx) return 1.0;
  if (xi <= delta + 0.5 * dx) return (delta + 0.5 * dx - xi) / dx;
  return 0.0;
}

using io::fmt;  // 6 significant digits, for messages
}  // namespace

// The scene's names of the model's choices, one table each: *_from_name and name_of read it.
namespace {
template <class E>
struct Named {
  const char* name;
  E value;
};
constexpr Named<Dimension> dimension_names[] = {
    {"1d", Dimension::chain_1d}, {"plane_stress", Dimension::plane_stress}, {"plane_strain", Dimension::plane_strain}};
constexpr Named<Integrator> integrator_table[] = {{"verlet", Integrator::velocity_verlet}, {"rk3", Integrator::rk3_low_storage}};
constexpr Named<SurfaceCorrectionMethod> correction_names[] = {{"energy", SurfaceCorrectionMethod::energy},
                                                               {"tensor", SurfaceCorrectionMethod::tensor}};
constexpr Named<MaterialModel> model_names[] = {{"pmb", MaterialModel::pmb}, {"lps", MaterialModel::lps}};

// throws "unknown WHAT 'n' (accepted: "a", "b")"
template <class E, std::size_t N>
E from_name(const std::string& n, const Named<E> (&names)[N], const char* what) {
  std::string accepted;
  for (const auto& e : names) {
    if (n == e.name) return e.value;
    accepted += std::string(accepted.empty() ? "" : ", ") + "\"" + e.name + "\"";
  }
  throw std::invalid_argument("unknown " + std::string(what) + " '" + n + "' (accepted: " + accepted + ")");
}
template <class E, std::size_t N>
std::string name_in(E v, const Named<E> (&names)[N]) {
  for (const auto& e : names)
    if (e.value == v) return e.name;
  return "?";
}
}  // namespace

Dimension dimension_from_name(const std::string& n) { return from_name(n, dimension_names, "dimension"); }
Integrator integrator_from_name(const std::string& n) { return from_name(n, integrator_table, "integrator"); }
SurfaceCorrectionMethod surface_correction_method_from_name(const std::string& n) {
  return from_name(n, correction_names, "surface correction method");
}
MaterialModel material_model_from_name(const std::string& n) { return from_name(n, model_names, "model"); }
std::string name_of(Dimension d) { return name_in(d, dimension_names); }
std::string name_of(MaterialModel m) { return name_in(m, model_names); }
std::string name_of(SurfaceCorrectionMethod m) { return name_in(m, correction_names); }
std::string name_of(Integrator i) { return name_in(i, integrator_table); }
std::vector<std::string> integrator_names() {
  std::vector<std::string> names;
  for (const auto& e : integrator_table) names.push_back(e.name);
  return names;
}

PdModel::PdModel(const PdConfig& config) : cfg_(config), lat_(config.lattice) {
  if (!(cfg_.youngs_modulus_Pa > 0)) throw std::invalid_argument("Young's modulus must be > 0 Pa");
  if (!(cfg_.density_kg_m3 > 0)) throw std::invalid_argument("density must be > 0 kg/m3");
  if (!(cfg_.horizon_factor >= 1)) throw std::invalid_argument("horizon factor m must be >= 1 (δ = m Δx)");
  const bool one_d = cfg_.dimension == Dimension::chain_1d;
  if (one_d && lat_.ny != 1) throw std::invalid_argument("a 1D chain needs a single row of nodes");
  const double dx = lat_.dx_m, E = cfg_.youngs_modulus_Pa;
  ns_ = lat_.nx * lat_.ny;
  // Site order: the lattice's longer axis is the fast index, so that an offset's sweep over the
  // flattened lattice wraps around a row end (a masked pair) as rarely as possible (the flap: 20
  // nodes across, 203 along). Node ids and every array the API exposes keep the x-fastest order.
  if (lat_.nx >= lat_.ny) { sx_ = 1; sy_ = lat_.nx; } else { sx_ = lat_.ny; sy_ = 1; }
  if (sx_ != 1) {  // site → its x-fastest index (PdState's order)
    public_site_.resize(ns_);
    for (int g = 0; g < ns_; ++g) public_site_[g] = site_iy(g) * lat_.nx + site_ix(g);
  }
  delta_ = cfg_.horizon_factor * dx;

  // Micromodulus, seed eq. 2.9 and the issue: per unit thickness in 2D (so divided by t here,
  // since ΔV = Δx² t), per unit cross-section in 1D.
  const double t = cfg_.thickness_m, A = cfg_.area_m2;
  switch (cfg_.dimension) {
    case Dimension::plane_strain: c_ = 48.0 * E / (5.0 * pi * std::pow(delta_, 3) * t); dV_ = dx * dx * t; break;
    case Dimension::plane_stress: c_ = 9.0 * E / (pi * std::pow(delta_, 3) * t); dV_ = dx * dx * t; break;
    case Dimension::chain_1d: c_ = 2.0 * E / (A * delta_ * delta_); dV_ = A * dx; break;
  }
  // Critical stretch: given, or from the fracture energy G0 (issue 4).
  if (cfg_.fracture) {
    s0_ = cfg_.critical_stretch;
    if (s0_ <= 0) {
      const double G0 = cfg_.fracture_energy_J_m2;
      if (!(G0 > 0)) throw std::invalid_argument("fracture needs critical_stretch > 0 or fracture_energy_J_m2 > 0");
      if (cfg_.dimension == Dimension::plane_stress) s0_ = std::sqrt(4.0 * pi * G0 / (9.0 * E * delta_));
      else if (cfg_.dimension == Dimension::plane_strain) s0_ = std::sqrt(5.0 * pi * G0 / (12.0 * E * delta_));
      else s0_ = std::sqrt(3.0 * G0 / (E * delta_));  // 1D: G0 = ∫∫ w0 over bonds crossing a point
    }
  }

  // Reference positions, node ids.
  x0_.resize(ns_); y0_.resize(ns_); node_of_.assign(ns_, -1); present_.assign(ns_, 0);
  for (int iy = 0; iy < lat_.ny; ++iy)
    for (int ix = 0; ix < lat_.nx; ++ix) {
      const int g = site(ix, iy);
      x0_[g] = lat_.site_x(ix); y0_[g] = lat_.site_y(iy);
      present_[g] = lat_.present[std::size_t(iy) * lat_.nx + ix];
      if (present_[g]) { node_of_[g] = int(site_of_.size()); site_of_.push_back(g); }
    }

  // Half family of lattice offsets with β > 0 (each bond once): b > 0, or b = 0 and a > 0.
  const int reach = int(std::ceil(delta_ / dx + 0.5));
  for (int b = 0; b <= (one_d ? 0 : reach); ++b)
    for (int a = (b == 0 ? 1 : -reach); a <= reach; ++a) {
      // |ξ| exactly as the kernel computes |ξ + η| at η = 0, so a body at rest feels no force.
      const double xi = std::sqrt((a * dx) * (a * dx) + (b * dx) * (b * dx));
      const double beta = partial_volume(xi, delta_, dx);
      if (beta <= 0) continue;
      Offset o{};
      o.a = a; o.b = b; o.shift = long(a) * sx_ + long(b) * sy_;
      o.xi_x = a * dx; o.xi_y = b * dx;
      o.length = xi; o.beta = beta;
      o.coef_B = c_ * beta * dV_;
      o.coef_A = o.coef_B / xi;
      o.crit_r2 = std::pow(xi * (1.0 + s0_), 2);
      off_.push_back(o);
    }

  // Bonds present at start: both ends inside the lattice and in the body.
  intact_.assign(off_.size(), std::vector<std::uint8_t>(ns_, 0));
  bonds0_.assign(ns_, 0);
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    for (int iy = 0; iy + o.b < lat_.ny; ++iy)
      for (int ix = std::max(0, -o.a); ix < std::min(lat_.nx, lat_.nx - o.a); ++ix) {
        const int g = site(ix, iy), h = int(g + o.shift);
        if (present_[g] && present_[h]) {
          intact_[k][g] = 1; ++bonds0_[g]; ++bonds0_[h]; ++bonds_initial_;
        }
      }
  }

  set_stretch_limit(stretch_limit_);
  for (auto* v : {&ux_, &uy_, &vx_, &vy_, &ax_, &ay_, &fx_, &fy_, &bx_, &by_}) v->assign(ns_, 0.0);
  if (cfg_.model == MaterialModel::lps) lps_ = std::make_shared<LpsKernel>(*this);  // pd_lps.cpp
  if (cfg_.surface_correction && !lps_) build_surface_correction();
  if (lps_) max_row_stiffness_ = lps_->max_row_stiffness(*this);
  else {  // largest row sum of the linearised stiffness, for the Silling–Askari bound
    std::vector<double> row(ns_, 0.0);
    for (std::size_t k = 0; k < off_.size(); ++k)
      for (int g = 0; g < ns_; ++g)
        if (intact_[k][g]) {
          const double w = off_[k].coef_A * (corr_.empty() ? 1.0 : corr_[k][g]);
          row[g] += w; row[g + off_[k].shift] += w;
        }
    max_row_stiffness_ = *std::max_element(row.begin(), row.end());
  }
  // Threads: the configured number; by default one below 2·10⁵ bonds (threading does not pay there).
  const int nthreads = cfg_.threads > 0 ? cfg_.threads : (bonds_initial_ < 200000 ? 1 : omp_get_max_threads());
  thread_fx_.assign(std::max(0, nthreads - 1), std::vector<double>(ns_, 0.0));
  thread_fy_ = thread_fx_;
  if (!cfg_.fracture) {
    jside_x_.assign(nthreads, std::vector<double>(ns_, 0.0));
    jside_y_ = jside_x_;
  }
  refresh_bond_weights();
  // ADR fictitious density λ ≥ ¼ Δt² Σ_j |K_ij| with Δt = 1 (Kilic & Madenci 2010, eq. 21). The
  // Gershgorin row sum of the linearised PMB stiffness is below 2 Σ_j c β ΔV_j/|ξ| (both the
  // diagonal and the off-diagonal blocks), so λ = ½ max_i Σ_j c β G ΔV_j/|ξ| suffices.
  lambda_ = 0.5 * max_row_stiffness_;
}

// The discrete family's Cauchy ratio r = C12/C11 = Σ β|ξ| n_x² n_y² / Σ β|ξ| n_x⁴ (1/3 for the
// continuum horizon; 0.317 on the m = 3 lattice with β).
double PdModel::lattice_cauchy_ratio() const {
  double s4 = 0, s22 = 0;
  for (const auto& o : off_) {
    const double nx = o.xi_x / o.length, ny = o.xi_y / o.length;
    s4 += o.beta * o.length * (std::pow(nx, 4) + std::pow(ny, 4));  // ±ξ and the rotated copy
    s22 += 2 * o.beta * o.length * nx * nx * ny * ny;
  }
  return s4 > 0 ? s22 / s4 : 0.0;
}

// The model's Poisson ratio: nominally 1/3 (plane stress) and 1/4 (plane strain); with the
// surface correction on, the one the discrete family actually has (r, or r/(1+r) in plane strain).
double PdModel::poisson_ratio() const {
  if (lps_) return cfg_.poisson_ratio;
  const bool discrete = cfg_.surface_correction && cfg_.surface_correction_method == SurfaceCorrectionMethod::energy;
  const double r = lattice_cauchy_ratio();
  switch (cfg_.dimension) {
    case Dimension::plane_stress: return discrete ? r : 1.0 / 3.0;
    case Dimension::plane_strain: return discrete ? r / (1 + r) : 0.25;
    default: return 0.0;
  }
}

long long PdModel::num_broken_bonds() const {
  long long intact = 0;
  for (const auto& m : intact_)
    for (auto v : m) intact += v;
  return bonds_initial_ - intact;
}

std::size_t PdModel::bytes_held() const {
  std::size_t b = 0;
  for (const auto* v : {&x0_, &y0_, &ux_, &uy_, &vx_, &vy_, &ax_, &ay_, &fx_, &fy_, &bx_, &by_, &ru_x_, &ru_y_, &rv_x_, &rv_y_})
    b += v->capacity() * sizeof(double);
  for (const auto& m : intact_) b += m.capacity();
  for (const auto& m : corr_) b += m.capacity() * sizeof(float);
  for (const auto& m : weight_) b += m.capacity() * sizeof(float);
  for (const auto& t : thread_fx_) b += 2 * t.capacity() * sizeof(double);
  for (const auto& t : jside_x_) b += 2 * t.capacity() * sizeof(double);
  b += (site_of_.capacity() + node_of_.capacity() + bonds0_.capacity() + public_site_.capacity()) * sizeof(int);
  b += lat_.present.capacity() + present_.capacity();
  return b;
}

std::vector<int> PdModel::nodes_in_box(const double lo[2], const double hi[2]) const {
  std::vector<int> out;
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n];
    if (x0_[g] >= lo[0] && x0_[g] <= hi[0] && y0_[g] >= lo[1] && y0_[g] <= hi[1]) out.push_back(n);
  }
  return out;
}

std::vector<int> PdModel::nodes_in_disk(const double c[2], double r) const {
  std::vector<int> out;
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n];
    if (std::hypot(x0_[g] - c[0], y0_[g] - c[1]) <= r) out.push_back(n);
  }
  return out;
}

int PdModel::nearest_node(double x, double y) const {
  int best = 0;
  double d2 = 1e300;
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n];
    const double d = (x0_[g] - x) * (x0_[g] - x) + (y0_[g] - y) * (y0_[g] - y);
    if (d < d2) { d2 = d; best = n; }
  }
  return best;
}

SurfaceNodes PdModel::surface_nodes() const {
  SurfaceNodes s;
  const bool one_d = cfg_.dimension == Dimension::chain_1d;
  auto present = [&](int ix, int iy) {
    return ix >= 0 && iy >= 0 && ix < lat_.nx && iy < lat_.ny && lat_.present[iy * lat_.nx + ix];
  };
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n], ix = site_ix(g), iy = site_iy(g);
    double nx = 0, ny = 0;
    bool boundary = false;
    for (int b = (one_d ? 0 : -1); b <= (one_d ? 0 : 1); ++b)
      for (int a = -1; a <= 1; ++a) {
        if (a == 0 && b == 0) continue;
        if (!present(ix + a, iy + b)) { boundary = true; nx += a / std::hypot(a, b); ny += b / std::hypot(a, b); }
      }
    if (!boundary) continue;
    const double len = std::hypot(nx, ny);
    s.nodes.push_back(n);
    s.normal_x.push_back(len > 0 ? nx / len : 0.0);
    s.normal_y.push_back(len > 0 ? ny / len : 0.0);
  }
  // Rectangular body: walk the outline counter-clockwise from the lower-left corner.
  if (!one_d && std::all_of(lat_.present.begin(), lat_.present.end(), [](auto p) { return p != 0; })) {
    const int nx = lat_.nx, ny = lat_.ny;
    auto id = [&](int ix, int iy) { return node_of_[site(ix, iy)]; };
    for (int ix = 0; ix < nx; ++ix) s.outline.push_back(id(ix, 0));
    for (int iy = 1; iy < ny; ++iy) s.outline.push_back(id(nx - 1, iy));
    if (ny > 1) for (int ix = nx - 2; ix >= 0; --ix) s.outline.push_back(id(ix, ny - 1));
    if (nx > 1) for (int iy = ny - 2; iy >= 1; --iy) s.outline.push_back(id(0, iy));
  }
  return s;
}

// ---- boundary conditions -------------------------------------------------------------------
void PdModel::constrain(std::span<const int> nodes, bool fx, bool fy, double u0x, double u0y, double vx, double vy,
                        bool keep_current) {
  for (int n : nodes) {
    const int g = site_of_.at(n);
    c_site_.push_back(g);
    c_fix_x_.push_back(fx); c_fix_y_.push_back(fy);
    c_u0x_.push_back(keep_current ? ux_[g] : u0x); c_u0y_.push_back(keep_current ? uy_[g] : u0y);
    c_vx_.push_back(vx); c_vy_.push_back(vy);
    c_t0_.push_back(time_);
  }
  apply_constraints(time_);
  accel_valid_ = false;
  adr_fprev_x_.clear();  // rebuild the relaxation's constraint masks
}

void PdModel::clamp(std::span<const int> nodes) { constrain(nodes, true, true, 0, 0, 0, 0, false); }
void PdModel::clamp_antisymmetric(std::span<const int> nodes, double plane_x) {
  for (int n : nodes) {
    const int g = site_of_.at(n), ix = site_ix(g), iy = site_iy(g);
    const double xm = 2 * plane_x - x0_[g];
    const long ixm = std::lround((xm - lat_.origin_m[0]) / lat_.dx_m - 0.5);
    const long gm = ixm >= 0 && ixm < lat_.nx ? site(int(ixm), iy) : -1;
    if (ixm < 0 || ixm >= lat_.nx || ixm == ix || !present_[gm] ||
        std::abs(lat_.site_x(int(ixm)) - xm) > 1e-6 * lat_.dx_m ||
        std::find(mirror_site_.begin(), mirror_site_.end(), int(gm)) != mirror_site_.end() ||
        std::find(c_site_.begin(), c_site_.end(), int(gm)) != c_site_.end())
      throw std::invalid_argument("antisymmetric clamp: node " + std::to_string(n) + " at (" + fmt(x0_[g]) + ", " +
                                  fmt(y0_[g]) + ") m has no free lattice node at its mirror x = " + fmt(xm) +
                                  " m; the plane must lie on a cell face between the clamp layer and the body");
    mirror_site_.push_back(g);
    mirror_of_.push_back(int(gm));
  }
  apply_constraints(time_);
  accel_valid_ = false;
  adr_fprev_x_.clear();
}
void PdModel::prescribe_displacement(std::span<const int> nodes, bool fx, bool fy, double ux, double uy) {
  constrain(nodes, fx, fy, ux, uy, 0, 0, false);
}
void PdModel::prescribe_velocity(std::span<const int> nodes, bool fx, bool fy, double vx, double vy) {
  constrain(nodes, fx, fy, 0, 0, vx, vy, true);
}

// u = u_start + v (t − t_apply), u̇ = v on the constrained components.
void PdModel::apply_constraints(double t) {
  for (std::size_t c = 0; c < c_site_.size(); ++c) {
    const int g = c_site_[c];
    if (c_fix_x_[c]) { ux_[g] = c_u0x_[c] + c_vx_[c] * (t - c_t0_[c]); vx_[g] = c_vx_[c]; ax_[g] = 0; }
    if (c_fix_y_[c]) { uy_[g] = c_u0y_[c] + c_vy_[c] * (t - c_t0_[c]); vy_[g] = c_vy_[c]; ay_[g] = 0; }
  }
  for (std::size_t c = 0; c < mirror_site_.size(); ++c) {  // antisymmetric clamp
    const int g = mirror_site_[c], m = mirror_of_[c];
    ux_[g] = -ux_[m]; uy_[g] = -uy_[m];
    vx_[g] = -vx_[m]; vy_[g] = -vy_[m];
    ax_[g] = -ax_[m]; ay_[g] = -ay_[m];
  }
}

void PdModel::set_body_force(int node, double bx, double by) {
  const int g = site_of_.at(node);
  bx_[g] = bx; by_[g] = by;
}
void PdModel::set_body_force(std::span<const int> nodes, std::span<const double> bx, std::span<const double> by) {
  if (bx.size() != nodes.size() || by.size() != nodes.size())
    throw std::invalid_argument("set_body_force: " + std::to_string(nodes.size()) + " nodes but " +
                                std::to_string(bx.size()) + "/" + std::to_string(by.size()) + " force values");
  for (std::size_t i = 0; i < nodes.size(); ++i) set_body_force(nodes[i], bx[i], by[i]);
}
void PdModel::add_body_force(std::span<const int> nodes, double bx, double by) {
  for (int n : nodes) { bx_[site_of_.at(n)] += bx; by_[site_of_.at(n)] += by; }
}
void PdModel::clear_body_force() {
  std::fill(bx_.begin(), bx_.end(), 0.0);
  std::fill(by_.begin(), by_.end(), 0.0);
}

void PdModel::set_displacement(const std::function<void(double, double, double&, double&)>& u) {
  for (int g : site_of_) u(x0_[g], y0_[g], ux_[g], uy_[g]);
  apply_constraints(time_);
  accel_valid_ = false;
}
void PdModel::set_velocity(const std::function<void(double, double, double&, double&)>& v) {
  for (int g : site_of_) v(x0_[g], y0_[g], vx_[g], vy_[g]);
  apply_constraints(time_);
  accel_valid_ = false;
}

// The non-fracture kernel's per-bond weight w = μ G (μ ∈ {0, 1} intact, G the surface correction
// or 1), one float per (offset, site); redone whenever intact_ or corr_ change outside the kernel.
// A fracture model breaks bonds inside the kernel and reads μ and G itself (no weights).
void PdModel::refresh_bond_weights() {
  if (cfg_.fracture || lps_) { weight_.clear(); return; }
  weight_.assign(off_.size(), std::vector<float>(ns_, 0.0f));
  for (std::size_t k = 0; k < off_.size(); ++k)
    for (int g = 0; g < ns_; ++g)
      weight_[k][g] = intact_[k][g] ? (corr_.empty() ? 1.0f : corr_[k][g]) : 0.0f;
}

// ---- forces ---------------------------------------------------------------------------------
// PMB bond force density on site i from bond (i, j = i + shift), seed eq. 2.7–2.10:
//   f_i += c β ΔV s (ξ+η)/|ξ+η| = (A − B/|ξ+η|)(ξ+η),  A = cβΔV/|ξ|, B = cβΔV,
// and f_j −= the same (Newton's third law, each bond once). With fracture, μ drops to 0 for good
// once s > s0, i.e. |ξ+η|² > (|ξ|(1+s0))² — never in compression since s0 > 0.
void PdModel::force_kernel() {
  if (lps_) { blowup_flags_ += lps_->forces(*this); return; }  // the state-based model (pd_lps.cpp)
  const bool corr = !corr_.empty();
  if (cfg_.fracture) { if (corr) force_kernel_impl<true, true>(); else force_kernel_impl<true, false>(); }
  else force_kernel_impl<false, false>();  // G folded into weight_
}

template <bool Fracture, bool Corrected>
void PdModel::force_kernel_impl() {
  // (storage: site g = ix·sx + iy·sy, the longer axis fastest; an offset (a, b) pairs g with g + a·sx + b·sy)
  constexpr long tile = 512;  // sites per tile of the sweep (256–4096 measured: 512 best, docs/structure.md)
  const int nthreads = int(thread_fx_.size()) + 1;
  const double* ux = ux_.data();
  const double* uy = uy_.data();
  // The Verlet step adds the j side in its closing kick (one pass over the sites less).
  const bool defer_jside = !Fracture && nthreads == 1 && defer_jside_;
  jside_pending_ = defer_jside;
  // One thread's share of every offset's bonds; returns its blow-up flags.
  auto sweep = [&](const int tid, const int nt) {
    long flags = 0;
    double* fx = tid == 0 ? fx_.data() : thread_fx_[tid - 1].data();
    double* fy = tid == 0 ? fy_.data() : thread_fy_[tid - 1].data();
    double* jx = Fracture ? nullptr : jside_x_[tid].data();
    double* jy = Fracture ? nullptr : jside_y_[tid].data();
    // Without fracture f_i only gets the i side of its own tile's bonds: on one thread it is zeroed
    // tile by tile below, in cache (with threads, f_ also holds the other threads' sums: zeroed
    // here). The fracture kernel subtracts f_j into f itself: zeroed here.
    const bool zero_by_tile = !Fracture && nt == 1;
    for (double* v : {fx, fy, jx, jy})
      if (v && !(zero_by_tile && (v == fx || v == fy))) std::fill(v, v + ns_, 0.0);
    // Each offset's bonds are swept over the flattened lattice (not row by row), so a thin body
    // (the flap: 20 nodes across) still gets long vector loops. Pairs that wrap around a row end,
    // or touch an absent site, have intact_ = 0 and contribute nothing. The sweep goes tile by tile
    // of the i sites, every offset within a tile: the tile's u_i, f_i and the few rows of u_j, f_j
    // that its offsets reach stay in cache across the offsets, instead of the whole lattice's
    // streaming from the next cache level once per offset (the 40 000-site plate's arrays exceed L2).
    const long n_tiles = (long(ns_) + tile - 1) / tile;
    for (long t = n_tiles * tid / nt; t < n_tiles * (tid + 1) / nt; ++t)
    for (std::size_t k = 0; k < off_.size(); ++k) {
      if (zero_by_tile && k == 0) {
        const long t1 = std::min(long(ns_), (t + 1) * tile);
        std::fill(fx + t * tile, fx + t1, 0.0);
        std::fill(fy + t * tile, fy + t1, 0.0);
      }
      const Offset o = off_[k];
      std::uint8_t* m = intact_[k].data();
      const float* G = Corrected ? corr_[k].data() : nullptr;
      const float* W = Fracture ? nullptr : weight_[k].data();
      const double* uxj = ux + o.shift;
      const double* uyj = uy + o.shift;
      double* fxj = fx + o.shift;
      double* fyj = fy + o.shift;
      double* jxj = Fracture ? nullptr : jx + o.shift;  // (no arithmetic on the fracture path's null)
      double* jyj = Fracture ? nullptr : jy + o.shift;
      {
        // this tile's sites g whose partner g + shift is a lattice site
        const long s0 = std::max(t * tile, -o.shift), s1 = std::min(std::min(long(ns_), (t + 1) * tile), long(ns_) - o.shift);
        if (s1 <= s0) continue;
        double r2_max = 0, r2_min = o.length * o.length;  // over the intact bonds of this tile
        if constexpr (!Fracture) {
          // One pass: f_i += f (ξ+η) into fx, f_j −= f (ξ+η) into the j-side arrays jx (added to fx
          // after the sweep, so that no load reads a value stored a few iterations before, which a
          // short shift would stall on). The bond's weight w = μ G is one float per bond, so the
          // loop has no byte-wide mask to vectorise (which tripled its width and spilled).
#pragma omp simd reduction(max : r2_max) reduction(min : r2_min)
          for (long g = s0; g < s1; ++g) {
            const double ex = o.xi_x + uxj[g] - ux[g];  // ξ + η
            const double ey = o.xi_y + uyj[g] - uy[g];
            const double r2 = ex * ex + ey * ey;
            const double w = W[g];
            // blow-up check (set_stretch_limit): extreme bond lengths of the intact bonds
            const double q = w != 0 ? r2 : o.length * o.length;
            r2_max = std::max(r2_max, q);
            r2_min = std::min(r2_min, q);
            // r2 > 0 for every pair, masked ones included (|ξ_o + η| = 0 would need η = −ξ_o exactly).
            const double f = w * (o.coef_A - o.coef_B / std::sqrt(r2));
            fx[g] += f * ex;
            fy[g] += f * ey;
            jxj[g] -= f * ex;
            jyj[g] -= f * ey;
          }
        } else {
          // Pass 1 (vectorised): bond forces, accumulated on i; pass 2 subtracts them on j.
          double tx[tile], ty[tile];
#pragma omp simd reduction(max : r2_max) reduction(min : r2_min)
          for (long g = s0; g < s1; ++g) {
            const double ex = o.xi_x + uxj[g] - ux[g];  // ξ + η
            const double ey = o.xi_y + uyj[g] - uy[g];
            const double r2 = ex * ex + ey * ey;
            // bond breaking, and the blow-up check's extreme bond lengths of the intact bonds
            double mu_b = bond_survives_and_track<true>(m[g], r2, o.crit_r2, o.length * o.length, r2_max, r2_min);
            if constexpr (Corrected) mu_b *= double(G[g]);
            const double f = mu_b * (o.coef_A - o.coef_B / std::sqrt(r2));
            tx[g - s0] = f * ex;
            ty[g - s0] = f * ey;
            fx[g] += f * ex;
            fy[g] += f * ey;
          }
#pragma omp simd
          for (long g = s0; g < s1; ++g) {
            fxj[g] -= tx[g - s0];
            fyj[g] -= ty[g - s0];
          }
        }
        flags += long(!(r2_max <= o.over_r2) | (r2_min < o.under_r2));  // |s| > s_max (NaN: see the integrators' probe)
      }
    }
    if constexpr (!Fracture) {
      if (!defer_jside) {
#pragma omp simd
        for (int g = 0; g < ns_; ++g) { fx[g] += jx[g]; fy[g] += jy[g]; }
      }
    }
    return flags;
  };
  long flags = 0;
  if (nthreads == 1) {
    flags = sweep(0, 1);  // no parallel region: libgomp's even with if(false) costs a futex call per step
  } else {
#pragma omp parallel num_threads(nthreads) reduction(+ : flags)
    flags += sweep(omp_get_thread_num(), omp_get_num_threads());
  }
  blowup_flags_ += flags;
  for (const auto& t : thread_fx_) for (int g = 0; g < ns_; ++g) fx_[g] += t[g];
  for (const auto& t : thread_fy_) for (int g = 0; g < ns_; ++g) fy_[g] += t[g];
}

void PdModel::internal_force(std::vector<double>& fx, std::vector<double>& fy) {
  force_kernel();
  fx.resize(num_nodes()); fy.resize(num_nodes());
  for (int n = 0; n < num_nodes(); ++n) { fx[n] = fx_[site_of_[n]]; fy[n] = fy_[site_of_[n]]; }
}

// ρ ü = f_int + b − c_d u̇ (seed eq. 2.10 with the damping term of eq. 5.1, opposing the velocity).
void PdModel::compute_accel() {
  force_kernel();
  const double inv_rho = 1.0 / cfg_.density_kg_m3, cd = cfg_.damping_kg_m3_s;
#pragma omp simd
  for (int g = 0; g < ns_; ++g) {
    ax_[g] = (fx_[g] + bx_[g] - cd * vx_[g]) * inv_rho;
    ay_[g] = (fy_[g] + by_[g] - cd * vy_[g]) * inv_rho;
  }
  for (std::size_t c = 0; c < c_site_.size(); ++c) {
    if (c_fix_x_[c]) ax_[c_site_[c]] = 0;
    if (c_fix_y_[c]) ay_[c_site_[c]] = 0;
  }
  for (std::size_t c = 0; c < mirror_site_.size(); ++c) {  // antisymmetric clamp follows its mirror
    ax_[mirror_site_[c]] = -ax_[mirror_of_[c]];
    ay_[mirror_site_[c]] = -ay_[mirror_of_[c]];
  }
  accel_valid_ = true;
}

// ---- stability --------------------------------------------------------------------------------
double PdModel::stable_dt_silling_askari() const {
  // Silling & Askari (2005), eq. 8: Δt < sqrt(2ρ / Σ_j ΔV_j C_ij), C_ij = c β/|ξ| for PMB,
  // with the largest row sum over the nodes (surface correction included).
  return std::sqrt(2.0 * cfg_.density_kg_m3 / max_row_stiffness_);
}

// Energy-method surface correction (Madenci & Oterkus 2014): under u = ε x the continuum strain
// energy density is W∞ = c t π δ³ ε²/16 in 2D (both plane cases) and ¼ c A δ² ε² in 1D; the node's
// discrete one is W_i = ¼ Σ_j c β s² |ξ| ΔV_j with s = ε n_x². Factors g_x = W∞/W_x (and g_y),
// bond factor G = [(n_x/ḡ_x)² + (n_y/ḡ_y)²]^(−1/2) with ḡ the mean of the two end nodes.
void PdModel::build_surface_correction() {
  const bool one_d = cfg_.dimension == Dimension::chain_1d;
  if (!one_d && cfg_.surface_correction_method == SurfaceCorrectionMethod::tensor) return build_surface_correction_tensor();
  std::vector<double> wx(ns_, 0.0), wy(ns_, 0.0);
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    const double nx = o.xi_x / o.length, ny = o.xi_y / o.length;
    const double ex = 0.25 * o.coef_B * o.length * std::pow(nx, 4), ey = 0.25 * o.coef_B * o.length * std::pow(ny, 4);
    for (int g = 0; g < ns_; ++g)
      if (intact_[k][g]) { wx[g] += ex; wx[g + o.shift] += ex; wy[g] += ey; wy[g + o.shift] += ey; }
  }
  const double t = cfg_.thickness_m, A = cfg_.area_m2;
  double w_inf = one_d ? 0.25 * c_ * A * delta_ * delta_ : c_ * t * std::numbers::pi * std::pow(delta_, 3) / 16.0;
  // In 2D the lattice's Cauchy ratio r differs from the continuum's 1/3, so matching C11 alone
  // would leave the in-plane Young's modulus C11 (1 − r²) off by (1 − r²)/(8/9). Calibrate the
  // target so that this modulus is exactly the scene's (plane stress E, plane strain E/(1−ν²)).
  if (!one_d) {
    const double r = lattice_cauchy_ratio();
    w_inf *= (8.0 / 9.0) / (1.0 - r * r);
  }
  corr_.assign(off_.size(), std::vector<float>(ns_, 0.0f));
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    const double nx = o.xi_x / o.length, ny = o.xi_y / o.length;
    for (int g = 0; g < ns_; ++g) {
      if (!intact_[k][g]) continue;
      const long h = g + o.shift;
      const double gx = 0.5 * (w_inf / wx[g] + w_inf / wx[h]);
      double G = gx;
      if (!one_d) {
        const double gy = 0.5 * (w_inf / wy[g] + w_inf / wy[h]);
        G = 1.0 / std::sqrt(std::pow(nx / gx, 2) + std::pow(ny / gy, 2));
      }
      corr_[k][g] = float(G);
    }
  }
}
double PdModel::stable_dt_simple() const {
  return lat_.dx_m / std::sqrt(cfg_.youngs_modulus_Pa / cfg_.density_kg_m3);  // seed §1: |ξ|_min / c_k
}
double PdModel::stable_dt() const { return std::min(stable_dt_silling_askari(), stable_dt_simple()); }

// ---- integrators ------------------------------------------------------------------------------
void PdModel::set_stretch_limit(double max_stretch) {
  stretch_limit_ = max_stretch > 0 ? max_stretch : 0;
  const double s = stretch_limit_ > 0 ? stretch_limit_ : std::numeric_limits<double>::infinity();
  for (auto& o : off_) {
    o.over_r2 = std::isfinite(s) ? std::pow(o.length * (1.0 + s), 2) : std::numeric_limits<double>::infinity();
    o.under_r2 = s < 1 ? std::pow(o.length * (1.0 - s), 2) : -1.0;
  }
}

void PdModel::step(double dt) {
  blowup_flags_ = 0;
  if (cfg_.integrator == Integrator::velocity_verlet) verlet_step(dt);
  else rk3_step(dt);
  ++steps_;
  // Within one step: the force kernel flagged an exploding bond, or the integrator a NaN/Inf.
  if (blowup_flags_ > 0) check_finite(stretch_limit_);  // throws NumericalFailure naming step, node, field
}

// Velocity Verlet, the damping term taken implicitly in the closing half kick:
//   v½ = v + ½Δt a(u, v);  u ← u + Δt v½;  v ← (v½ + ½Δt (f+b)/ρ) / (1 + ½Δt c_d/ρ).
void PdModel::verlet_step(double dt) {
  if (!accel_valid_) compute_accel();
  const double h = 0.5 * dt;
#pragma omp simd
  for (int g = 0; g < ns_; ++g) {
    vx_[g] += h * ax_[g]; vy_[g] += h * ay_[g];
    ux_[g] += dt * vx_[g]; uy_[g] += dt * vy_[g];
  }
  time_ += dt;
  apply_constraints(time_);
  defer_jside_ = true;  // the PMB kernel may leave its j-side sums to the kick below
  force_kernel();
  defer_jside_ = false;
  const double inv_rho = 1.0 / cfg_.density_kg_m3, cd = cfg_.damping_kg_m3_s;
  const double denom = 1.0 / (1.0 + h * cd * inv_rho);
  double probe = 0;  // Σ 0·(u, v): NaN as soon as one is NaN or ±Inf
  // (raw pointers: with the reduction GCC would otherwise reload the vectors' data pointers and
  // fall back to gathers/scatters)
  const double *BX = bx_.data(), *BY = by_.data(), *UX = ux_.data(), *UY = uy_.data();
  double *FX = fx_.data(), *FY = fy_.data(), *VX = vx_.data(), *VY = vy_.data(), *AX = ax_.data(), *AY = ay_.data();
  // f_int = f (i side) + the j side when the kernel left it; f keeps the whole force.
  auto kick = [&](auto jside_pending) {
    const double* JX = jside_pending ? jside_x_[0].data() : nullptr;
    const double* JY = jside_pending ? jside_y_[0].data() : nullptr;
#pragma omp simd reduction(+ : probe)
    for (int g = 0; g < ns_; ++g) {
      if constexpr (decltype(jside_pending)::value) { FX[g] += JX[g]; FY[g] += JY[g]; }
      const double fx = (FX[g] + BX[g]) * inv_rho, fy = (FY[g] + BY[g]) * inv_rho;
      const double vx = (VX[g] + h * fx) * denom, vy = (VY[g] + h * fy) * denom;
      VX[g] = vx;
      VY[g] = vy;
      AX[g] = fx - cd * inv_rho * vx;
      AY[g] = fy - cd * inv_rho * vy;
      probe += 0.0 * (UX[g] + UY[g] + vx + vy);
    }
  };
  if (jside_pending_) kick(std::true_type{});
  else kick(std::false_type{});
  jside_pending_ = false;
  if (!(probe == 0)) ++blowup_flags_;
  apply_constraints(time_);
  accel_valid_ = true;
}

// Low-storage RK3 (Wray; seed §2 and §1): q_k = q_{k−1} + Δt (γ_k R(q_{k−1}) + ζ_k R(q_{k−2})),
// q = (u, u̇), R = (u̇, ü); γ = 8/15, 5/12, 3/4; ζ = 0, −17/60, −5/12.
void PdModel::rk3_step(double dt) {
  static constexpr double gamma[3] = {8.0 / 15.0, 5.0 / 12.0, 3.0 / 4.0};
  static constexpr double zeta[3] = {0.0, -17.0 / 60.0, -5.0 / 12.0};
  static constexpr double stage_time[3] = {8.0 / 15.0, 2.0 / 3.0, 1.0};
  if (ru_x_.empty()) for (auto* v : {&ru_x_, &ru_y_, &rv_x_, &rv_y_}) v->assign(ns_, 0.0);
  const double t0 = time_;
  for (int k = 0; k < 3; ++k) {
    if (k > 0 || !accel_valid_) compute_accel();
    const double gk = gamma[k] * dt, zk = zeta[k] * dt;
    double probe = 0;  // Σ 0·(u, v): NaN as soon as one is NaN or ±Inf (raw pointers: see verlet_step)
    double *UX = ux_.data(), *UY = uy_.data(), *VX = vx_.data(), *VY = vy_.data();
    double *RUX = ru_x_.data(), *RUY = ru_y_.data(), *RVX = rv_x_.data(), *RVY = rv_y_.data();
    const double *AX = ax_.data(), *AY = ay_.data();
#pragma omp simd reduction(+ : probe)
    for (int g = 0; g < ns_; ++g) {
      const double rux = VX[g], ruy = VY[g], rvx = AX[g], rvy = AY[g];
      const double ux = UX[g] + gk * rux + zk * RUX[g], uy = UY[g] + gk * ruy + zk * RUY[g];
      const double vx = VX[g] + gk * rvx + zk * RVX[g], vy = VY[g] + gk * rvy + zk * RVY[g];
      UX[g] = ux; UY[g] = uy; VX[g] = vx; VY[g] = vy;
      RUX[g] = rux; RUY[g] = ruy; RVX[g] = rvx; RVY[g] = rvy;
      probe += 0.0 * (ux + uy + vx + vy);
    }
    if (!(probe == 0)) ++blowup_flags_;
    time_ = t0 + stage_time[k] * dt;
    apply_constraints(time_);
  }
  accel_valid_ = false;
}

// ---- adaptive dynamic relaxation (Kilic & Madenci 2010) ------------------------------------
//   v^{n+½} = ((2 − c^n) v^{n−½} + 2 F^n/λ) / (2 + c^n),  u^{n+1} = u^n + v^{n+½}   (Δt = 1)
//   c^n = 2 sqrt(uᵀ ¹K u / uᵀu),  ¹K_ii = −(F_i^n − F_i^{n−1}) / (λ v_i^{n−½})
// F = f_int + b (force density), λ the fictitious density. First iteration: v^{½} = F^0/(2λ).
double PdModel::relax_step() {
  force_kernel();
  // Constrained components carry reactions, which do not drive the relaxation.
  if (adr_fprev_x_.size() != std::size_t(ns_)) {
    adr_fprev_x_.assign(ns_, 0.0); adr_fprev_y_.assign(ns_, 0.0);
    adr_fixed_x_.assign(ns_, 0); adr_fixed_y_.assign(ns_, 0);
    for (std::size_t c = 0; c < c_site_.size(); ++c) { adr_fixed_x_[c_site_[c]] |= c_fix_x_[c]; adr_fixed_y_[c_site_[c]] |= c_fix_y_[c]; }
    for (int g : mirror_site_) { adr_fixed_x_[g] = 1; adr_fixed_y_[g] = 1; }
  }
  const auto& fixed_x = adr_fixed_x_;
  const auto& fixed_y = adr_fixed_y_;
  double res2 = 0, load2 = 0, num = 0, den = 0;
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n];
    const double Fx = fixed_x[g] ? 0.0 : fx_[g] + bx_[g], Fy = fixed_y[g] ? 0.0 : fy_[g] + by_[g];
    res2 += Fx * Fx + Fy * Fy;
    load2 += (fixed_x[g] ? 0 : bx_[g] * bx_[g]) + (fixed_y[g] ? 0 : by_[g] * by_[g]);
    if (adr_started_) {
      if (vx_[g] != 0) { const double K = -(Fx - adr_fprev_x_[g]) / (lambda_ * vx_[g]); num += ux_[g] * K * ux_[g]; }
      if (vy_[g] != 0) { const double K = -(Fy - adr_fprev_y_[g]) / (lambda_ * vy_[g]); num += uy_[g] * K * uy_[g]; }
      den += ux_[g] * ux_[g] + uy_[g] * uy_[g];
    }
    fx_[g] = Fx; fy_[g] = Fy;
  }
  double cdamp = 0;
  if (adr_started_ && den > 0 && num > 0) cdamp = std::min(2.0 * std::sqrt(num / den), 1.999);
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n];
    if (!adr_started_) {
      vx_[g] = 0.5 * fx_[g] / lambda_;
      vy_[g] = 0.5 * fy_[g] / lambda_;
    } else {
      vx_[g] = ((2.0 - cdamp) * vx_[g] + 2.0 * fx_[g] / lambda_) / (2.0 + cdamp);
      vy_[g] = ((2.0 - cdamp) * vy_[g] + 2.0 * fy_[g] / lambda_) / (2.0 + cdamp);
    }
    if (fixed_x[g]) vx_[g] = 0;
    if (fixed_y[g]) vy_[g] = 0;
    ux_[g] += vx_[g]; uy_[g] += vy_[g];
    adr_fprev_x_[g] = fx_[g]; adr_fprev_y_[g] = fy_[g];
  }
  adr_started_ = true;
  ++steps_;
  apply_constraints(time_);
  accel_valid_ = false;
  return load2 > 0 ? std::sqrt(res2 / load2) : std::sqrt(res2);
}

// ---- queries ----------------------------------------------------------------------------------
void PdModel::displacement(std::span<const int> nodes, std::span<double> ux, std::span<double> uy) const {
  for (std::size_t i = 0; i < nodes.size(); ++i) { ux[i] = ux_[site_of_.at(nodes[i])]; uy[i] = uy_[site_of_[nodes[i]]]; }
}
void PdModel::velocity(std::span<const int> nodes, std::span<double> vx, std::span<double> vy) const {
  for (std::size_t i = 0; i < nodes.size(); ++i) { vx[i] = vx_[site_of_.at(nodes[i])]; vy[i] = vy_[site_of_[nodes[i]]]; }
}

std::vector<double> PdModel::damage() const {
  std::vector<int> alive(ns_, 0);
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& m = intact_[k];
    for (int g = 0; g < ns_; ++g)
      if (m[g]) { ++alive[g]; ++alive[g + off_[k].shift]; }
  }
  std::vector<double> d(num_nodes(), 0.0);
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n];
    d[n] = bonds0_[g] > 0 ? 1.0 - double(alive[g]) / bonds0_[g] : 0.0;
  }
  return d;
}

double PdModel::kinetic_energy_J() const {
  double e = 0;
  for (int g : site_of_) e += vx_[g] * vx_[g] + vy_[g] * vy_[g];
  return 0.5 * cfg_.density_kg_m3 * dV_ * e;
}

double PdModel::strain_energy_J() const {
  if (lps_) return lps_->strain_energy_J(*this);
  // Pairwise bond energy ½ c s² |ξ| per unit volume², weighted β ΔV_i ΔV_j (its gradient is eq. 2.7).
  double e = 0;
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    const auto& m = intact_[k];
    double ek = 0;
    for (int g = 0; g < ns_; ++g) {
      if (!m[g]) continue;
      const long h = g + o.shift;
      const double ex = o.xi_x + ux_[h] - ux_[g], ey = o.xi_y + uy_[h] - uy_[g];
      const double s = std::sqrt(ex * ex + ey * ey) / o.length - 1.0;
      ek += s * s * (corr_.empty() ? 1.0 : double(corr_[k][g]));
    }
    e += 0.5 * o.coef_B * dV_ * o.length * ek;
  }
  return e;
}

// The state's per-site arrays are in the lattice's x-fastest order whatever the storage order
// (checkpoints written before the longer axis became the fast index read back unchanged). The
// permutations write into `out`, reusing its storage (an implicit window saves every window).
template <class T>
void PdModel::to_public_order(const std::vector<T>& v, std::vector<T>& out) const {
  if (public_site_.empty() || v.empty()) { out = v; return; }
  out.resize(v.size());
  for (int g = 0; g < ns_; ++g) out[public_site_[g]] = v[g];
}
template <class T>
void PdModel::from_public_order(const std::vector<T>& p, std::vector<T>& out) const {
  if (public_site_.empty() || p.empty()) { out = p; return; }
  out.resize(p.size());
  for (int g = 0; g < ns_; ++g) out[g] = p[public_site_[g]];
}

PdState PdModel::save_state() const {
  PdState s;
  save_state(s);
  return s;
}

void PdModel::save_state(PdState& s) const {
  s.time_s = time_; s.steps = steps_;
  to_public_order(ux_, s.ux); to_public_order(uy_, s.uy); to_public_order(vx_, s.vx); to_public_order(vy_, s.vy);
  to_public_order(ax_, s.ax); to_public_order(ay_, s.ay);
  to_public_order(ru_x_, s.rhs_prev_u_x); to_public_order(ru_y_, s.rhs_prev_u_y);
  to_public_order(rv_x_, s.rhs_prev_v_x); to_public_order(rv_y_, s.rhs_prev_v_y);
  s.intact.resize(intact_.size());
  for (std::size_t k = 0; k < intact_.size(); ++k) to_public_order(intact_[k], s.intact[k]);
  s.accel_valid = accel_valid_;
}

void PdModel::restore_state(const PdState& s) {
  if (s.ux.size() != std::size_t(ns_)) throw std::invalid_argument("restore_state: the state belongs to another model");
  if (s.intact.size() != intact_.size()) throw std::invalid_argument("restore_state: the state belongs to another model (bond offsets)");
  time_ = s.time_s; steps_ = s.steps;
  from_public_order(s.ux, ux_); from_public_order(s.uy, uy_); from_public_order(s.vx, vx_); from_public_order(s.vy, vy_);
  from_public_order(s.ax, ax_); from_public_order(s.ay, ay_);
  from_public_order(s.rhs_prev_u_x, ru_x_); from_public_order(s.rhs_prev_u_y, ru_y_);
  from_public_order(s.rhs_prev_v_x, rv_x_); from_public_order(s.rhs_prev_v_y, rv_y_);
  bool bonds_changed = false;  // (an implicit window's rollback without fracture: never)
  for (std::size_t k = 0; k < intact_.size(); ++k) {
    const auto& p = s.intact[k];
    bool same = p.size() == intact_[k].size();
    for (int g = 0; same && g < ns_; ++g) same = intact_[k][g] == p[public_site_.empty() ? g : public_site_[g]];
    if (!same) { from_public_order(p, intact_[k]); bonds_changed = true; }
  }
  if (bonds_changed) refresh_bond_weights();
  accel_valid_ = s.accel_valid;
}

void PdModel::check_finite(double max_stretch_allowed) const {
  for (int n = 0; n < num_nodes(); ++n) {
    const int g = site_of_[n];
    const double vals[4] = {ux_[g], uy_[g], vx_[g], vy_[g]};
    static const char* names[4] = {"displacement x", "displacement y", "velocity x", "velocity y"};
    for (int f = 0; f < 4; ++f)
      if (!std::isfinite(vals[f]))
        throw NumericalFailure("non-finite " + std::string(names[f]) + " at step " + std::to_string(steps_) + ", t = " +
                               fmt(time_) + " s, node " + std::to_string(n) + " (x = " + fmt(x0_[g]) + ", y = " +
                               fmt(y0_[g]) + " m): reduce dt (stable dt " + fmt(stable_dt()) + " s) or check the loads");
  }
  if (max_stretch_allowed <= 0) return;
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const Offset o = off_[k];
    // A vectorised pass over the offset's pairs first (the coupled adapters call this every window,
    // where the scalar search cost several steps); the same stretches, so the same verdict.
    const std::uint8_t* m = intact_[k].data();
    const double *ux = ux_.data(), *uy = uy_.data();
    const long g_lo = std::max(0L, -o.shift), g_hi = std::min(long(ns_), long(ns_) - o.shift);
    int bad = 0;
#pragma omp simd reduction(| : bad)
    for (long g = g_lo; g < g_hi; ++g) {
      const double ex = o.xi_x + ux[g + o.shift] - ux[g], ey = o.xi_y + uy[g + o.shift] - uy[g];
      const double s = std::sqrt(ex * ex + ey * ey) / o.length - 1.0;
      bad |= int(m[g] != 0) & int(std::abs(s) > max_stretch_allowed);
    }
    if (!bad) continue;
    for (int g = 0; g < ns_; ++g) {
      if (!intact_[k][g]) continue;
      const long h = g + o.shift;
      const double ex = o.xi_x + ux_[h] - ux_[g], ey = o.xi_y + uy_[h] - uy_[g];
      const double s = std::sqrt(ex * ex + ey * ey) / o.length - 1.0;
      if (std::abs(s) > max_stretch_allowed)
        throw NumericalFailure("exploding bond stretch s = " + fmt(s) + " at step " + std::to_string(steps_) + ", t = " +
                               fmt(time_) + " s, node " + std::to_string(node_of_[g]) + " (x = " + fmt(x0_[g]) +
                               ", y = " + fmt(y0_[g]) + " m), field 'stretch': the solution diverged; reduce dt (stable dt " +
                               fmt(stable_dt()) + " s)");
    }
  }
}

// ---- bond access (structure_solver/fracture) -------------------------------------------------
void PdModel::for_each_bond(const std::function<void(int, int, bool)>& f) const {
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    for (int iy = 0; iy + o.b < lat_.ny; ++iy)
      for (int ix = std::max(0, -o.a); ix < std::min(lat_.nx, lat_.nx - o.a); ++ix) {
        const int g = site(ix, iy), h = int(g + o.shift);
        if (present_[g] && present_[h]) f(node_of_[g], node_of_[h], intact_[k][g] != 0);
      }
  }
}

long long PdModel::break_bonds(const std::function<bool(int, int)>& cut) {
  long long broken = 0;
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    for (int iy = 0; iy + o.b < lat_.ny; ++iy)
      for (int ix = std::max(0, -o.a); ix < std::min(lat_.nx, lat_.nx - o.a); ++ix) {
        const int g = site(ix, iy), h = int(g + o.shift);
        if (intact_[k][g] && cut(node_of_[g], node_of_[h])) { intact_[k][g] = 0; ++broken; }
      }
  }
  if (broken > 0) { refresh_bond_weights(); accel_valid_ = false; adr_started_ = false; }
  return broken;
}

void PdModel::rebuild_surface_correction() {
  if (lps_) {  // the LPS weighted volume follows the intact family by itself; the bounds are redone
    max_row_stiffness_ = lps_->max_row_stiffness(*this);
    lambda_ = 0.5 * max_row_stiffness_;
    accel_valid_ = false;
    adr_started_ = false;
    return;
  }
  if (!cfg_.surface_correction) return;
  build_surface_correction();
  refresh_bond_weights();
  std::vector<double> row(ns_, 0.0);  // as in the constructor: Silling–Askari row sums, ADR λ
  for (std::size_t k = 0; k < off_.size(); ++k)
    for (int g = 0; g < ns_; ++g)
      if (intact_[k][g]) {
        const double w = off_[k].coef_A * corr_[k][g];
        row[g] += w; row[g + off_[k].shift] += w;
      }
  max_row_stiffness_ = *std::max_element(row.begin(), row.end());
  lambda_ = 0.5 * max_row_stiffness_;
  accel_valid_ = false;
  adr_started_ = false;
}

}  // namespace fsi::structure
