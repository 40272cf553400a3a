#include "ibm/immersed_boundary.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ibm/series.hpp"
#include <io/periodic.hpp>

namespace fsi::fluid::ibm {

// ---------------------------------------------------------------- deformable surface
DeformableSurface::DeformableSurface(std::string name, std::span<const double> xy, std::span<const double> volume,
                                     bool closed, int iterations)
    : name_(std::move(name)) {
  if (xy.size() != 2 * volume.size() || volume.empty())
    throw std::invalid_argument("deformable surface '" + name_ + "': need one volume per marker and 2 coordinates each (got " +
                                std::to_string(xy.size()) + " coordinates, " + std::to_string(volume.size()) + " volumes)");
  if (iterations < 1) throw std::invalid_argument("deformable surface '" + name_ + "': forcing iterations N_s must be ≥ 1");
  group_.m.x.resize(volume.size());
  group_.m.y.resize(volume.size());
  group_.m.dv.assign(volume.begin(), volume.end());
  group_.m.closed = closed;
  group_.iterations = iterations;
  group_.allocate();
  force_acc_.assign(xy.size(), 0.0);
  force_step_.assign(xy.size(), 0.0);
  std::vector<double> zero(xy.size(), 0.0);
  set_markers(xy, zero);
}

void DeformableSurface::set_markers(std::span<const double> xy, std::span<const double> vel) {
  const std::size_t n = size();
  if (xy.size() != 2 * n || vel.size() != 2 * n)
    throw std::invalid_argument("deformable surface '" + name_ + "': set_markers expects " + std::to_string(2 * n) +
                                " numbers for positions and for velocities, got " + std::to_string(xy.size()) + " and " +
                                std::to_string(vel.size()));
  for (std::size_t l = 0; l < n; ++l) {
    if (!std::isfinite(xy[2 * l]) || !std::isfinite(xy[2 * l + 1]) || !std::isfinite(vel[2 * l]) || !std::isfinite(vel[2 * l + 1]))
      throw NumericalError("deformable surface '" + name_ + "': marker " + std::to_string(l) + " received a non-finite position or velocity");
    group_.m.x[l] = xy[2 * l];
    group_.m.y[l] = xy[2 * l + 1];
    group_.m.u[l] = vel[2 * l];
    group_.m.v[l] = vel[2 * l + 1];
  }
}

namespace {
// Σ_l of an interleaved (x, y) per-marker vector
std::array<double, 2> sum_xy(std::span<const double> f) {
  std::array<double, 2> t{0, 0};
  for (std::size_t l = 0; 2 * l + 1 < f.size(); ++l) { t[0] += f[2 * l]; t[1] += f[2 * l + 1]; }
  return t;
}
}  // namespace

std::array<double, 2> DeformableSurface::total_force_on_fluid_nd() const { return sum_xy(force_step_); }

std::array<double, 2> DeformableSurface::total_interface_force_nd() const { return sum_xy(interface_force_nd()); }

void DeformableSurface::measure_enclosed_fluid(double outline_offset) {
  if (size() < 3)
    throw std::invalid_argument("deformable surface '" + name_ + "': " + std::to_string(size()) +
                                " markers enclose no fluid; set [fluid.coupling] enclosed_fluid = \"ignored\"");
  enclosed_on_ = true;
  outline_offset_ = outline_offset;
  momentum_rate_.assign(2 * size(), 0.0);
  interface_step_.assign(2 * size(), 0.0);
}

// ---------------------------------------------------------------- immersed boundary
ImmersedBoundary::ImmersedBoundary(const Grid& grid, Options options) : grid_(grid), opt_(std::move(options)) {
  if (!opt_.dp_probes.empty() && opt_.dp_probes.size() != 4)
    throw std::invalid_argument("IBM: dp_probes needs x1, y1, x2, y2 (4 numbers)");
  t_series_.reserve(1 << 16);
}

RigidBody& ImmersedBoundary::add_body(RigidBody body) {
  if (body.group.m.size() == 0) throw std::invalid_argument("IBM: body '" + body.name + "' has no markers (call build_geometry)");
  bodies_.push_back(std::make_unique<RigidBody>(std::move(body)));
  RigidBody& b = *bodies_.back();
  b.xc = b.x0;
  b.theta = b.theta0;
  if (b.motion == MotionKind::prescribed) b.set_prescribed_state(0.0);
  b.place_markers();
  b.group.reference_velocity = b.reference_velocity;
  groups_.push_back(&b.group);
  acc_.push_back({0, 0, 0});
  loads_.emplace_back();
  cd_series_.emplace_back().reserve(1 << 16);
  cl_series_.emplace_back().reserve(1 << 16);
  return b;
}

DeformableSurface& ImmersedBoundary::add_surface(std::unique_ptr<DeformableSurface> s) {
  surfaces_.push_back(std::move(s));
  groups_.push_back(&surfaces_.back()->group_);
  return *surfaces_.back();
}

void ImmersedBoundary::remove_surfaces() {
  for (auto& s : surfaces_) groups_.erase(std::remove(groups_.begin(), groups_.end(), &s->group_), groups_.end());
  surfaces_.clear();
}

double ImmersedBoundary::slip_error() const {
  double e = 0;
  for (const MarkerGroup* g : groups_) e = std::max(e, g->slip_error);
  return e;
}

double ImmersedBoundary::slip_error_relative() const {
  double e = 0;
  for (const MarkerGroup* g : groups_) e = std::max(e, g->slip_error / g->reference_velocity);
  return e;
}

double ImmersedBoundary::slip_rms_relative() const {
  double sum = 0;
  std::size_t n = 0;
  for (const MarkerGroup* g : groups_) {
    const double r = g->slip_rms / g->reference_velocity;
    sum += r * r * double(g->m.size());
    n += g->m.size();
  }
  return n > 0 ? std::sqrt(sum / double(n)) : 0.0;
}

// Uhlmann / Breugem multi-direct forcing on all marker groups together (seed eq. 3.18).
// Fixed counts (each group its forcing_iterations N_s), or with a slip tolerance ε: iterate
// while max_l |U_p − I u**|/U_ref > ε, at most max_forcing_iterations spreadings.
void ImmersedBoundary::force_groups(Field& u, Field& v, double dt_k, int substep, double t_k) {
  int n_iter = 0;
  for (MarkerGroup* g : groups_) {
    const MarkerSet& m = g->m;
    for (std::size_t l = 0; l < m.size(); ++l)
      if (!(m.x[l] >= 0 && m.x[l] <= grid_.lx && m.y[l] >= 0 && m.y[l] <= grid_.ly))
        throw NumericalError("IBM: marker " + std::to_string(l) + " at (" + std::to_string(m.x[l]) + ", " + std::to_string(m.y[l]) +
                             ") left the domain [0, " + std::to_string(grid_.lx) + "] × [0, " + std::to_string(grid_.ly) +
                             "] at t = " + std::to_string(t_k) + "; enlarge the domain or stop the run earlier");
    make_stencils(grid_, Stagger::u_face, m.x, m.y, g->su);
    make_stencils(grid_, Stagger::v_face, m.x, m.y, g->sv);
    std::fill(g->m.fx.begin(), g->m.fx.end(), 0.0);
    std::fill(g->m.fy.begin(), g->m.fy.end(), 0.0);
    n_iter = std::max(n_iter, g->iterations);
  }
  const bool adaptive = opt_.slip_tolerance > 0;
  if (adaptive) n_iter = opt_.max_forcing_iterations;
  const double inv_area = 1.0 / (grid_.dx * grid_.dy);
  int used = 0;
  for (int s = 1; s <= n_iter + (adaptive ? 1 : 0); ++s) {
    // All interpolations from the same u** first, then all spreading (Breugem 2012, eq. 9–11).
    double worst = 0;  // max_l |U_p − I u**|/U_ref before this iteration's spreading
    for (MarkerGroup* g : groups_) {
      if (!adaptive && g->iterations < s) continue;
      interpolate_all(u, g->su, g->iu);
      interpolate_all(v, g->sv, g->iv);
      MarkerSet& m = g->m;
      double e_max = 0, e_sq = 0;
      for (std::size_t l = 0; l < m.size(); ++l) {
        g->dfx[l] = (m.u[l] - g->iu[l]) / dt_k;  // ΔF_l = (U_p − U**_l)/dt_k  (seed eq. 3.5)
        g->dfy[l] = (m.v[l] - g->iv[l]) / dt_k;
        if (!std::isfinite(g->dfx[l]) || !std::isfinite(g->dfy[l]))
          throw NumericalError("IBM: non-finite velocity at marker " + std::to_string(l) + " (" + std::to_string(m.x[l]) + ", " +
                               std::to_string(m.y[l]) + "), substep " + std::to_string(substep) + ", t = " + std::to_string(t_k) +
                               ": the flow diverged; reduce the time step (CFL) or check the scene");
        if (adaptive) {
          const double e2 = (m.u[l] - g->iu[l]) * (m.u[l] - g->iu[l]) + (m.v[l] - g->iv[l]) * (m.v[l] - g->iv[l]);
          e_max = std::max(e_max, e2);
          e_sq += e2;
        }
      }
      if (adaptive) {
        g->slip_error = std::sqrt(e_max);
        g->slip_rms = m.size() > 0 ? std::sqrt(e_sq / double(m.size())) : 0.0;
        worst = std::max(worst, g->slip_error / g->reference_velocity);
      }
    }
    if (adaptive && (worst <= opt_.slip_tolerance || s > n_iter)) break;  // the slip just measured is the one left
    ++used;
    for (MarkerGroup* g : groups_) {
      if (!adaptive && g->iterations < s) continue;
      MarkerSet& m = g->m;
      for (std::size_t l = 0; l < m.size(); ++l) {
        m.fx[l] += g->dfx[l];
        m.fy[l] += g->dfy[l];
        // u** += dt_k S ΔF  (seed eq. 3.10): spread ΔF·dt_k.
        spread(u, g->su[l], g->dfx[l] * dt_k * m.dv[l], inv_area);
        spread(v, g->sv[l], g->dfy[l] * dt_k * m.dv[l], inv_area);
      }
    }
  }
  forcing_iterations_sum_ += used;
  ++forcing_calls_;
  forcing_iterations_max_ = std::max(forcing_iterations_max_, used);
  if (adaptive) return;
  // No-slip error left after the last iteration (reported; falls with N_s).
  for (MarkerGroup* g : groups_) {
    double e = 0, e_sq = 0;
    for (std::size_t l = 0; l < g->m.size(); ++l) {
      const double d = std::hypot(g->m.u[l] - interpolate(u, g->su[l]), g->m.v[l] - interpolate(v, g->sv[l]));
      e = std::max(e, d);
      e_sq += d * d;
    }
    g->slip_error = e;
    g->slip_rms = g->m.size() > 0 ? std::sqrt(e_sq / double(g->m.size())) : 0.0;
  }
}

void ImmersedBoundary::update_body(RigidBody& b, std::size_t index, const Field& u, const Field& v, double dt_k) {
  const MarkerSet& m = b.group.m;
  // Σ F_l ΔV_l and Σ (X_l − x_c) × F_l ΔV_l: the IBM force on the fluid.
  double fx = 0, fy = 0, tz = 0;
  for (std::size_t l = 0; l < m.size(); ++l) {
    const double gx = m.fx[l] * m.dv[l], gy = m.fy[l] * m.dv[l];
    fx += gx;
    fy += gy;
    tz += (m.x[l] - b.xc[0]) * gy - (m.y[l] - b.xc[1]) * gx;
  }
  // Internal-fluid momentum: measured for free bodies (Kempe & Fröhlich 2012), rigid otherwise.
  const std::array<double, 3> internal =
      b.motion == MotionKind::free ? b.internal_momentum(u, v) : b.rigid_internal_momentum();
  if (!b.internal_ready) { b.internal_prev = internal; b.internal_ready = true; }
  // Hydrodynamic load on the body over this substep (seed eq. 3.16–3.17).
  const double Fx = -fx + (internal[0] - b.internal_prev[0]) / dt_k;
  const double Fy = -fy + (internal[1] - b.internal_prev[1]) / dt_k;
  const double Tz = -tz + (internal[2] - b.internal_prev[2]) / dt_k;
  b.internal_prev = internal;
  acc_[index][0] += dt_k * Fx;
  acc_[index][1] += dt_k * Fy;
  acc_[index][2] += dt_k * Tz;
  if (b.motion != MotionKind::free) return;
  // Newton–Euler for the free body over dt_k (Breugem 2012, eq. 14–15; Uhlmann 2005, eq. 17–18).
  const FreeMotion& fm = b.free;
  const double mass = fm.density_ratio * b.area, inertia = fm.density_ratio * b.polar;
  const double F[2] = {Fx, Fy};
  for (int d = 0; d < 2; ++d) {
    if (!fm.translation[d]) continue;
    const double u_old = b.uc[d];
    b.uc[d] += dt_k * (F[d] + (fm.density_ratio - 1.0) * b.area * fm.gravity[d]) / mass;
    b.xc[d] += 0.5 * dt_k * (u_old + b.uc[d]);  // trapezoidal, 2nd order in dt_k
  }
  if (fm.rotation) {
    const double w_old = b.omega;
    b.omega += dt_k * Tz / inertia;
    b.theta += 0.5 * dt_k * (w_old + b.omega);
  }
}

void ImmersedBoundary::begin_step(const Field& u, const Field& v) {
  for (auto& s : surfaces_) {
    if (!s->enclosed_on_) continue;
    s->enclosed_.build(grid_, s->group_.m, s->outline_offset_);
    s->enclosed_.momentum(u, v, s->momentum_start_);
    s->enclosed_ready_ = true;
  }
}

void ImmersedBoundary::apply(Field& u, Field& v, double dt_k, double t_k, int substep) {
  if (!(dt_k > 0)) throw std::invalid_argument("IBM: substep length dt_k must be positive");
  for (auto& b : bodies_) {
    if (b->motion == MotionKind::prescribed) b->set_prescribed_state(t_k);  // target at the substep's end
    b->place_markers();  // free bodies: at the previous substep level (explicit)
  }
  force_groups(u, v, dt_k, substep, t_k);
  for (std::size_t i = 0; i < bodies_.size(); ++i) update_body(*bodies_[i], i, u, v, dt_k);
  for (auto& s : surfaces_) {
    const MarkerSet& m = s->group_.m;
    for (std::size_t l = 0; l < m.size(); ++l) {
      s->force_acc_[2 * l] += dt_k * m.fx[l] * m.dv[l];
      s->force_acc_[2 * l + 1] += dt_k * m.fy[l] * m.dv[l];
    }
    s->acc_dt_ += dt_k;
  }
  acc_dt_ += dt_k;
}

double ImmersedBoundary::sample_pressure(const Field& p, double x, double y) const {
  // Bilinear interpolation of the cell-centred pressure.
  const double r = x / grid_.dx - 0.5, q = y / grid_.dy - 0.5;
  const int i = std::clamp(int(std::floor(r)), -1, grid_.nx - 1);
  int j = std::clamp(int(std::floor(q)), -1, grid_.ny - 1);
  const double a = r - i;
  double b = q - j;
  if (grid_.stretched) grid_.locate_y(false, y, -1, grid_.ny, j, b);  // rows at yc(j) (grid.hpp)
  return (1 - a) * (1 - b) * p(i, j) + a * (1 - b) * p(i + 1, j) + (1 - a) * b * p(i, j + 1) + a * b * p(i + 1, j + 1);
}

double ImmersedBoundary::surface_pressure(const Field& p, double x, double y) const {
  // A probe on (or within 2h of) a closed body's surface: the regularised forcing smears the
  // pressure jump over the kernel width, so extrapolate linearly along the outward normal from
  // 3h and 4h outside the surface, where the field is undisturbed by the kernel. (From 2h and 3h
  // the 2D-1 Δp drifted with resolution, −0.24 % at D/h 20 to +0.60 % at D/h 40: the 2h sample
  // still feels the smeared jump; from 3h and 4h it is +0.06 % / +0.07 %, docs/ibm-study.md.)
  const double h = std::max(grid_.dx, grid_.dy);
  if (opt_.dp_extrapolation)
    for (const auto& b : bodies_) {
      if (!b->encloses_volume()) continue;
      const double d = b->signed_distance(x, y);
      if (std::fabs(d) > 2.0 * h) continue;
      const double e = 1e-3 * h;
      double nx = (b->signed_distance(x + e, y) - b->signed_distance(x - e, y)) / (2 * e);
      double ny = (b->signed_distance(x, y + e) - b->signed_distance(x, y - e)) / (2 * e);
      const double len = std::hypot(nx, ny);
      if (!(len > 0)) continue;
      nx /= len, ny /= len;
      const double xs = x - d * nx, ys = y - d * ny;  // the surface point
      const double p3 = sample_pressure(p, xs + 3 * h * nx, ys + 3 * h * ny);
      const double p4 = sample_pressure(p, xs + 4 * h * nx, ys + 4 * h * ny);
      return 4.0 * p3 - 3.0 * p4;  // linear through (3h, p3), (4h, p4), at distance 0
    }
  return sample_pressure(p, x, y);
}

double ImmersedBoundary::probe_dp(const Field& p) const {
  if (opt_.dp_probes.size() != 4) return 0;
  return surface_pressure(p, opt_.dp_probes[0], opt_.dp_probes[1]) - surface_pressure(p, opt_.dp_probes[2], opt_.dp_probes[3]);
}

void ImmersedBoundary::end_step(const FlowView& flow) {
  ++steps_;
  const double w = acc_dt_ > 0 ? 1.0 / acc_dt_ : 0.0;
  row_.clear();
  // The CSV row in SI (OutputUnits, docs/conventions.md "Units in output files"); the series kept
  // for the summary stay in the fluid's units.
  const double L = units_.length_m, U = units_.velocity_m_s, T = units_.time_s(), F = units_.force_N_m();
  row_.insert(row_.end(), {T * flow.t, double(flow.step), T * flow.dt});
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const RigidBody& b = *bodies_[i];
    BodyLoad& ld = loads_[i];
    ld.fx = acc_[i][0] * w;
    ld.fy = acc_[i][1] * w;
    ld.torque = acc_[i][2] * w;
    const double q = 0.5 * b.reference_velocity * b.reference_velocity * b.reference_length;  // ½ρU²L, ρ_f = 1
    ld.cd = ld.fx / q;
    ld.cl = ld.fy / q;
    acc_[i] = {0, 0, 0};
    if (!std::isfinite(ld.fx) || !std::isfinite(ld.fy))
      throw NumericalError("IBM: non-finite force on body '" + b.name + "' at step " + std::to_string(flow.step) + ", t = " + std::to_string(flow.t));
    cd_series_[i].push_back(ld.cd);
    cl_series_[i].push_back(ld.cl);
    row_.insert(row_.end(), {L * b.xc[0], L * b.xc[1], b.theta, U * b.uc[0], U * b.uc[1], b.omega / T, F * ld.fx, F * ld.fy,
                             F * L * ld.torque, ld.cd, ld.cl});
  }
  for (auto& s : surfaces_) {
    const double ws = s->acc_dt_ > 0 ? 1.0 / s->acc_dt_ : 0.0;
    for (std::size_t k = 0; k < s->force_acc_.size(); ++k) s->force_step_[k] = s->force_acc_[k] * ws;
    std::fill(s->force_acc_.begin(), s->force_acc_.end(), 0.0);
    s->acc_dt_ = 0;
    if (s->enclosed_on_) {  // F_l ΔV_l − dp_l/dt (Uhlmann 2005, eq. 24); no begin_step: no rate
      if (s->enclosed_ready_) {
        s->enclosed_.momentum(flow.u, flow.v, s->momentum_end_);
        for (std::size_t k = 0; k < s->momentum_rate_.size(); ++k)
          s->momentum_rate_[k] = (s->momentum_end_[k] - s->momentum_start_[k]) / flow.dt;
      } else {
        std::fill(s->momentum_rate_.begin(), s->momentum_rate_.end(), 0.0);
      }
      s->enclosed_ready_ = false;
      for (std::size_t k = 0; k < s->force_step_.size(); ++k) s->interface_step_[k] = s->force_step_[k] - s->momentum_rate_[k];
    }
  }
  acc_dt_ = 0;
  t_series_.push_back(flow.t);
  const auto composite = composite_load_nd();
  drag_series_.push_back(composite[0]);
  lift_series_.push_back(composite[1]);
  row_.insert(row_.end(), {F * composite[0], F * composite[1]});
  const double slip = slip_error();
  slip_max_run_ = std::max(slip_max_run_, slip);
  const double slip_rel = slip_error_relative();
  slip_rel_max_run_ = std::max(slip_rel_max_run_, slip_rel);
  slip_rel_sum_ += slip_rel;
  slip_rms_sum_ += slip_rms_relative();
  row_.push_back(U * slip);
  if (opt_.dp_probes.size() == 4) {
    dp_last_ = probe_dp(flow.p);
    dp_series_.push_back(dp_last_);
    row_.push_back(units_.pressure_Pa() * dp_last_);
  }
  if (csv_.is_open()) csv_.row(row_);
  else if (pending_rows_.size() < 100000) pending_rows_.push_back(row_);
}

void ImmersedBoundary::open_csv(const std::string& dir) {
  if (csv_.is_open()) return;
  // SI, the unit in each name (end_step converts); torque per metre of depth in N m/m, c_d and c_l
  // are coefficients
  std::vector<std::string> cols{"t_s", "step", "dt_s"};
  for (const auto& b : bodies_)
    for (const char* c : {"x_m", "y_m", "theta_rad", "u_m_s", "v_m_s", "omega_rad_s", "fx_N_m", "fy_N_m", "torque_Nm_m", "cd", "cl"})
      cols.push_back(b->name + "_" + c);
  cols.insert(cols.end(), {"drag_N_m", "lift_N_m"});  // the composite body (composite_load_nd)
  cols.push_back("slip_error_m_s");
  if (opt_.dp_probes.size() == 4) cols.push_back("dp_Pa");
  std::filesystem::create_directories(dir);
  csv_ = io::CsvWriter(std::filesystem::path(dir) / (opt_.csv_name + ".csv"), cols);
  for (const auto& r : pending_rows_) csv_.row(r);
  pending_rows_.clear();
}

void ImmersedBoundary::set_output_dir(const std::string& dir) {
  open_csv(dir);
  if (!vtp_.enabled()) vtp_ = io::PvdSeries(dir, opt_.vtp_name);
}

void ImmersedBoundary::write_output(const std::string& out_dir, int frame, const FlowView& flow) {
  set_output_dir(out_dir);
  std::vector<double> xy, vel, force, id;
  std::vector<int> pairs;
  int gi = 0;
  // SI (OutputUnits): positions in m, velocities in m/s, F_l ΔV_l on the fluid (last substep) in N/m
  const double L = units_.length_m, U = units_.velocity_m_s, F = units_.force_N_m();
  for (const MarkerGroup* g : groups_) {
    const MarkerSet& m = g->m;
    const int base = int(xy.size() / 2);
    for (int pr : m.line_pairs()) pairs.push_back(base + pr);
    for (std::size_t l = 0; l < m.size(); ++l) {
      xy.insert(xy.end(), {L * m.x[l], L * m.y[l]});
      vel.insert(vel.end(), {U * m.u[l], U * m.v[l]});
      force.insert(force.end(), {F * m.fx[l] * m.dv[l], F * m.fy[l] * m.dv[l]});
      id.push_back(gi);
    }
    ++gi;
  }
  const auto path = vtp_.next_frame(".vtp");
  const double t_s = flow.t * units_.time_s();
  io::write_vtp(path, xy, {{"velocity_m_s", 2, vel}, {"force_on_fluid_N_m", 2, force}, {"body", 1, id}}, t_s, pairs);
  vtp_.add(path, t_s);
}

void ImmersedBoundary::add_summary(nlohmann::json& summary) const {
  nlohmann::json bodies = nlohmann::json::object();
  const double t_end = t_series_.empty() ? 0.0 : t_series_.back();
  const double t_from = t_end * (1.0 - opt_.stats_window);
  nlohmann::json& headline = summary["headline"];
  // A final step shortened to land on end_time carries a biased force: with a different dt_k the
  // residual slip left by the last projection enters as (U_p − u*)/dt_k. Leave it out of the
  // statistics.
  std::size_t n_use = t_series_.size();
  if (n_use >= 3 && (t_series_[n_use - 1] - t_series_[n_use - 2]) < 0.9 * (t_series_[n_use - 2] - t_series_[n_use - 3])) --n_use;
  const std::vector<double> t_used(t_series_.begin(), t_series_.begin() + long(n_use));
  auto used = [&](const std::vector<double>& y) { return std::vector<double>(y.begin(), y.begin() + long(std::min(n_use, y.size()))); };
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const RigidBody& b = *bodies_[i];
    const SeriesStats cd = series_stats(t_used, used(cd_series_[i]), t_from);
    const SeriesStats cl = series_stats(t_used, used(cl_series_[i]), t_from);
    // Steady when the time-weighted std of both coefficients over the last quarter of the run is
    // below 0.1% of Cd. Steady values are time-weighted means over the last 10% of the run: a
    // shortened final step (to land on end_time) carries a biased force, (U_p − u*)/dt_k amplifies
    // the residual slip, and gets its small weight dt_k there.
    const double t0 = t_series_.empty() ? 0.0 : t_series_.front();
    const SeriesStats cd_q = series_stats(t_used, used(cd_series_[i]), t_end - 0.25 * (t_end - t0));
    const SeriesStats cl_q = series_stats(t_used, used(cl_series_[i]), t_end - 0.25 * (t_end - t0));
    const SeriesStats cd_tail = series_stats(t_used, used(cd_series_[i]), t_end - 0.1 * (t_end - t0));
    const SeriesStats cl_tail = series_stats(t_used, used(cl_series_[i]), t_end - 0.1 * (t_end - t0));
    const double tol = 1e-3 * std::max(std::fabs(cd_q.mean), 1e-12);
    const bool steady = cd_q.std <= tol && cl_q.std <= tol;
    nlohmann::json j;
    j["markers"] = b.group.m.size();
    j["forcing_iterations"] = b.group.iterations;
    j["motion"] = b.motion == MotionKind::fixed ? "fixed" : b.motion == MotionKind::prescribed ? "prescribed" : "free";
    j["steady"] = steady;
    j["cd"] = steady ? cd_tail.mean : cd.mean;
    j["cl"] = steady ? cl_tail.mean : cl.mean;
    j["cd_final"] = cd.last;
    j["cl_final"] = cl.last;
    j["cd_mean"] = cd.mean;
    j["cd_std"] = cd.std;
    j["cd_amplitude"] = cd.amplitude;
    j["cl_mean"] = cl.mean;
    j["cl_amplitude"] = cl.amplitude;
    // no frequency (null) for a steady body or one without two up-crossings of c_l's mean
    const bool periodic = !steady && cl.frequency > 0;
    j["cl_frequency"] = periodic ? nlohmann::json(cl.frequency) : nlohmann::json();
    j["strouhal"] = periodic ? nlohmann::json(cl.frequency * b.reference_length / b.reference_velocity) : nlohmann::json();
    j["cd_std_over_mean"] = cd.mean != 0 ? cd.std / std::fabs(cd.mean) : 0.0;
    j["stats_from_t"] = t_from;
    j["position"] = {b.xc[0], b.xc[1]};
    j["velocity"] = {b.uc[0], b.uc[1]};
    j["angle"] = b.theta;
    j["angular_velocity"] = b.omega;
    j["speed"] = std::hypot(b.uc[0], b.uc[1]);
    bodies[b.name] = j;
    if (i == 0) {
      headline["cd"] = j["cd"];
      headline["cl"] = j["cl"];
      if (periodic) { headline["cl_amplitude"] = cl.amplitude; headline["strouhal"] = j["strouhal"]; }
      if (b.motion != MotionKind::fixed) headline["cd_std_over_mean"] = j["cd_std_over_mean"];
      if (b.motion == MotionKind::free) headline["body_speed"] = j["speed"];
    }
  }
  if (!bodies_.empty() || !surfaces_.empty()) {  // the composite body (Turek & Hron 2006 §4: mean ± amplitude, frequency)
    std::vector<double> ts(t_used), fx = used(drag_series_), fy = used(lift_series_);
    for (double& t : ts) t *= opt_.time_unit_s;
    for (double& f : fx) f *= opt_.force_unit_N_m;
    for (double& f : fy) f *= opt_.force_unit_N_m;
    const std::string unit = opt_.si_units ? "N/m" : "rho_f U0^2 L0";
    const double from = t_from * opt_.time_unit_s;
    headline["drag"] = io::periodic_json(io::periodic_stats(ts, fx, from), unit);
    headline["lift"] = io::periodic_json(io::periodic_stats(ts, fy, from), unit);
  }
  nlohmann::json ibm;
  ibm["bodies"] = bodies;
  ibm["slip_error_last"] = slip_error();
  ibm["slip_error_max"] = slip_max_run_;
  // |U_p − I u**|/U_ref at the markers after the forcing of the last substep (U_ref: a body's
  // reference_velocity, U0 for a coupled surface): max and rms over the markers, last step and
  // the mean over the steps of the run; and the forcing iterations per substep.
  nlohmann::json slip;
  slip["max_last"] = slip_error_relative();
  slip["rms_last"] = slip_rms_relative();
  slip["max_run"] = slip_rel_max_run_;
  slip["max_mean"] = steps_ > 0 ? slip_rel_sum_ / double(steps_) : 0.0;
  slip["rms_mean"] = steps_ > 0 ? slip_rms_sum_ / double(steps_) : 0.0;
  slip["tolerance"] = opt_.slip_tolerance;
  slip["forcing_iterations_mean"] = forcing_calls_ > 0 ? double(forcing_iterations_sum_) / double(forcing_calls_) : 0.0;
  slip["forcing_iterations_max"] = forcing_iterations_max_;
  ibm["slip"] = slip;
  headline["slip_error_max"] = slip["max_last"];
  headline["slip_error_rms"] = slip["rms_last"];
  ibm["surfaces"] = surfaces_.size();
  if (opt_.dp_probes.size() == 4) {
    const double t0 = t_series_.empty() ? 0.0 : t_series_.front();
    const SeriesStats dp = series_stats(t_used, used(dp_series_), t_from);
    const SeriesStats dp_tail = series_stats(t_used, used(dp_series_), t_end - 0.1 * (t_end - t0));
    const bool steady = !bodies_.empty() && bodies.begin()->at("steady").get<bool>();
    ibm["dp_final"] = dp_last_;
    ibm["dp_mean"] = dp.mean;
    ibm["dp"] = steady ? dp_tail.mean : dp.mean;
    headline["dp"] = ibm["dp"];
  }
  summary["ibm"] = ibm;
}

std::array<double, 2> ImmersedBoundary::composite_load_nd() const {
  std::array<double, 2> f{0, 0};
  for (const BodyLoad& L : loads_) f[0] += L.fx, f[1] += L.fy;
  for (const auto& s : surfaces_) {
    const auto t = s->total_interface_force_nd();
    f[0] -= t[0], f[1] -= t[1];  // the surface's load: the reaction, net of its enclosed fluid's momentum change
  }
  return f;
}

double ImmersedBoundary::max_body_speed() const {
  double s = 0;
  for (const auto& b : bodies_) s = std::max(s, b->max_speed());
  for (const auto& sf : surfaces_) {
    const MarkerSet& m = sf->group_.m;
    for (std::size_t l = 0; l < m.size(); ++l) s = std::max(s, std::hypot(m.u[l], m.v[l]));
  }
  return s;
}

}  // namespace fsi::fluid::ibm
