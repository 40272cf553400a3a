// FluidRun: the scene-driven time loop of the fluid participant (run.hpp).
#include "fsi/fluid/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "fsi/fluid/analytic.hpp"
#include "fsi/fluid/operators.hpp"

namespace fsi::fluid {

namespace fs = std::filesystem;
using io::fmt;

// ---- the run ------------------------------------------------------------------------------------

FluidRun::FluidRun(FluidSetup setup, std::string name) : setup_(std::move(setup)), name_(std::move(name)) {
  solver_ = std::make_unique<FlowSolver>(setup_.flow);
  FlowSolver& S = *solver_;
  const Grid& g = S.grid();
  const auto& ic = setup_.initial;
  const double re = setup_.flow.re;
  bool project = true;
  for (int j = -1; j <= g.ny; ++j)
    for (int i = -1; i <= g.nx; ++i) {
      double u = 0, v = 0, p = 0;
      const double xu = g.xf(i), yu = g.yc(j), xv = g.xc(i), yv = g.yf(j), xp = g.xc(i), yp = g.yc(j);
      if (ic.kind == "uniform") {
        u = ic.u0, v = ic.v0;
      } else if (ic.kind == "taylor_green") {
        u = analytic::tg_u(xu, yu, 0, re), v = analytic::tg_v(xv, yv, 0, re), p = analytic::tg_p(xp, yp, 0, re);
      } else if (ic.kind == "manufactured") {
        const analytic::Manufactured m{re};
        u = m.u(xu, yu, 0), v = m.v(xv, yv, 0), p = m.p(xp, yp, 0);
      }
      S.u()(i, j) = u, S.v()(i, j) = v, S.p()(i, j) = p;
    }
  if (ic.kind == "manufactured") {
    // The manufactured solution's body force (analytic.hpp), sampled at the faces.
    S.set_body_force([re, &g](double t, Field& fu, Field& fv) {
      const analytic::Manufactured m{re};
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          fu(i, j) += m.force(g.xf(i), g.yc(j), t)[0];
          fv(i, j) += m.force(g.xc(i), g.yf(j), t)[1];
        }
    });
  }
  S.initialize(project);
  const auto& T = setup_.time;
  if (T.dt > 0 && !T.force_dt) {
    const double lim = S.stable_dt();
    if (T.dt > lim)
      throw InputError((T.dt_where.empty() ? "" : T.dt_where + ": ") + "fluid.time.dt = " + fmt(T.dt) + " exceeds the stability limit " + fmt(lim) +
                       " of the explicit RK3 step (convective " + fmt(S.convective_dt_limit()) + ", viscous " +
                       fmt(S.viscous_dt_limit()) + "); lower dt to at most " + fmt(lim) +
                       ", use cfl = 0.5 for an adaptive step, or set force_dt = true");
  }
}

FluidRun::~FluidRun() = default;

void FluidRun::set_forcing(std::unique_ptr<ImmersedForcing> forcing) {
  forcing_ = std::move(forcing);
  solver_->set_forcing(forcing_.get());
  if (forcing_) forcing_->set_output_units(output_units());
}

double FluidRun::next_dt() const {
  const auto& T = setup_.time;
  const double dt = T.dt > 0 ? T.dt : T.cfl * solver_->stable_dt();
  return dt;
}

// DIR/<name>_monitors.csv's columns: SI, the unit in each name (docs/conventions.md)
static std::vector<std::string> monitor_columns(const std::vector<Monitor>& monitors) {
  std::vector<std::string> cols{"t_s", "step"};
  for (const auto& m : monitors)
    cols.push_back(m.name + (m.field == "u" || m.field == "v" ? "_m_s" : m.field == "p" ? "_Pa" : "_1_s"));
  return cols;
}

void FluidRun::begin(const fs::path& out_dir) {
  out_ = out_dir;
  fs::create_directories(out_);
  if (setup_.output.vtk) pvd_ = io::PvdSeries(out_, name_);
  if (!setup_.monitors.empty()) {
    const std::vector<std::string> cols = monitor_columns(setup_.monitors);
    csv_ = io::CsvWriter(out_ / (name_ + "_monitors.csv"), cols);
  }
  progress_ = std::make_unique<io::Progress>(name_ + ": ", progress_end_time_ >= 0 ? progress_end_time_ : setup_.time.end_time, 2.0,
                                            output_units().time_s());
  write_frame();
  write_monitors();
  next_output_t_ = solver_->time() + setup_.output.interval;
  begun_ = true;
}

FluidRun::Progressed FluidRun::progressed() const {
  return {next_output_t_, last_frame_t_, last_dt_, max_div_, max_div_rel_, step_wall_s_, frame_, csv_.bytes(),
          pvd_.enabled() ? pvd_.entries_text() : std::string()};
}

void FluidRun::resume(const fs::path& out_dir, const Progressed& s) {
  out_ = out_dir;
  fs::create_directories(out_);
  if (setup_.output.vtk) {
    pvd_ = io::PvdSeries(out_, name_);
    pvd_.resume(s.frames);
  }
  if (!setup_.monitors.empty()) {
    const std::vector<std::string> cols = monitor_columns(setup_.monitors);
    csv_ = io::CsvWriter::resume(out_ / (name_ + "_monitors.csv"), cols, s.csv_bytes);
  }
  progress_ = std::make_unique<io::Progress>(name_ + ": ", progress_end_time_ >= 0 ? progress_end_time_ : setup_.time.end_time, 2.0,
                                            output_units().time_s());
  next_output_t_ = s.next_output_t, last_frame_t_ = s.last_frame_t, last_dt_ = s.last_dt;
  max_div_ = s.max_div, max_div_rel_ = s.max_div_rel, step_wall_s_ = s.step_wall_s;
  frame_ = s.frame;
  begun_ = true;
}

double FluidRun::sample(const std::string& field, double x, double y) const {
  const FlowSolver& S = *solver_;
  const Grid& g = S.grid();
  // Bilinear interpolation on the field's own staggered lattice (ghosts included).
  auto bilinear = [&](auto value, double ox, double oy, int imax, int jmax) {
    const double fx = x / g.dx - ox, fy = y / g.dy - oy;
    const int i = std::clamp(int(std::floor(fx)), -1, imax - 1);
    int j = std::clamp(int(std::floor(fy)), -1, jmax - 1);
    const double wx = fx - i;
    double wy = fy - j;
    if (g.stretched) {
      // rows at yc(j) (oy = ½), at yf(j) (oy = 1) or at the nodes J = yf(J − 1) (oy = 0)
      g.locate_y(oy != 0.5, y, -1, oy == 0.0 ? jmax - 1 : jmax, j, wy);
      if (oy == 0.0) ++j;
    }
    return (1 - wx) * (1 - wy) * value(i, j) + wx * (1 - wy) * value(i + 1, j) + (1 - wx) * wy * value(i, j + 1) +
           wx * wy * value(i + 1, j + 1);
  };
  if (field == "u") return bilinear([&](int i, int j) { return S.u()(i, j); }, 1.0, 0.5, g.nx, g.ny);
  if (field == "v") return bilinear([&](int i, int j) { return S.v()(i, j); }, 0.5, 1.0, g.nx, g.ny);
  if (field == "p") return bilinear([&](int i, int j) { return S.p()(i, j); }, 0.5, 0.5, g.nx, g.ny);
  // vorticity at node (I, J) = (IΔx, yf(J − 1)), I = 0..nx
  auto omega = [&](int I, int J) {
    I = std::clamp(I, 0, g.nx), J = std::clamp(J, 0, g.ny);
    return (S.v()(I, J - 1) - S.v()(I - 1, J - 1)) / g.dx - (S.u()(I - 1, J) - S.u()(I - 1, J - 1)) / g.dyf(J - 1);
  };
  return bilinear(omega, 0.0, 0.0, g.nx, g.ny);
}

// A monitor's value in SI: the unit of its field (OutputUnits)
static double monitor_unit(const std::string& field, const OutputUnits& un) {
  if (field == "u" || field == "v") return un.velocity_m_s;
  if (field == "p") return un.pressure_Pa();
  return un.rate_1_s();  // vorticity
}

void FluidRun::write_monitors() {
  if (!csv_.is_open()) return;
  const OutputUnits un = output_units();
  monitor_row_.clear();
  monitor_row_.insert(monitor_row_.end(), {solver_->time() * un.time_s(), double(solver_->steps())});
  for (const auto& m : setup_.monitors) monitor_row_.push_back(monitor_unit(m.field, un) * sample(m.field, m.x, m.y));
  csv_.row(monitor_row_);
}

void FluidRun::write_frame() {
  const FlowSolver& S = *solver_;
  if (forcing_) forcing_->write_output(out_.string(), frame_, S.view(last_dt_));
  ++frame_;
  last_frame_t_ = S.time();
  if (!pvd_.enabled()) return;
  const Grid& g = S.grid();
  std::vector<double> xn(g.nx + 1), yn(g.ny + 1);
  for (int i = 0; i <= g.nx; ++i) xn[i] = i * g.dx;
  for (int j = 0; j <= g.ny; ++j) yn[j] = g.stretched ? g.yf(j - 1) : j * g.dy;
  const std::size_t cells = std::size_t(g.nx) * g.ny;
  std::vector<double> vel(3 * cells), p(cells), div(cells), om(std::size_t(g.nx + 1) * (g.ny + 1));
  Field d(g);
  divergence(S.u(), S.v(), 1.0, d);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t c = std::size_t(j) * g.nx + i;
      vel[3 * c] = 0.5 * (S.u()(i - 1, j) + S.u()(i, j));
      vel[3 * c + 1] = 0.5 * (S.v()(i, j - 1) + S.v()(i, j));
      vel[3 * c + 2] = 0;
      p[c] = S.p()(i, j);
      div[c] = d(i, j);
    }
  vorticity_nodes(S.u(), S.v(), om.data());
  // SI in the file (OutputUnits, docs/conventions.md): the series overlays the structure's
  const OutputUnits un = output_units();
  for (double& x : xn) x *= un.length_m;
  for (double& y : yn) y *= un.length_m;
  for (double& c : vel) c *= un.velocity_m_s;
  for (double& c : p) c *= un.pressure_Pa();
  for (double& c : div) c *= un.rate_1_s();
  for (double& c : om) c *= un.rate_1_s();
  const double t_s = S.time() * un.time_s();
  const auto path = pvd_.next_frame(".vtr");
  io::write_vtr(path, xn, yn, {{"vorticity_1_s", 1, om}},
                {{"velocity_m_s", 3, vel}, {"pressure_Pa", 1, p}, {"divergence_1_s", 1, div}}, t_s);
  pvd_.add(path, t_s);
}

// Where the CFL number is largest (for the blow-up message).
static std::string fastest_cell(const FlowSolver& S, int& bi, int& bj) {
  const Grid& g = S.grid();
  double best = -1;
  bi = 0, bj = 0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const double r = std::abs(S.u()(i, j)) / g.dx + std::abs(S.v()(i, j)) / g.dyf(j);
      if (r > best) best = r, bi = i, bj = j;
    }
  return "cell (i, j) = (" + std::to_string(bi) + ", " + std::to_string(bj) + "), x = " + fmt(g.xc(bi)) +
         ", y = " + fmt(g.yc(bj)) + ", |u| = " + fmt(std::abs(S.u()(bi, bj))) + ", |v| = " + fmt(std::abs(S.v()(bi, bj)));
}

void FluidRun::advance(double dt) {
  FlowSolver& S = *solver_;
  const auto t0 = std::chrono::steady_clock::now();
  S.step(dt);
  step_wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  last_dt_ = dt;
  // Blow-up check every step, in one fused pass (FlowSolver::health): any NaN/Inf, or a step more
  // than 1.5x over the RK3 stability limit for the velocity it produced (a CFL blow-up). force_dt
  // only skips the refusal before the run; an unstable run is still stopped at its first step.
  const FlowSolver::Health h = S.health();
  if (!h.finite) S.check_finite();  // throws, naming field and cell
  const double lim = S.stable_dt(h);
  if (dt > 1.5 * lim) {
    int i = 0, j = 0;
    const std::string where = fastest_cell(S, i, j);
    throw NumericalFailure("CFL blow-up at step " + std::to_string(S.steps()) + ", t = " + fmt(S.time()) + ": dt = " +
                               fmt(dt) + " is " + fmt(dt / lim) + " times the stability limit " + fmt(lim) +
                               " (convective " + fmt(S.convective_dt_limit()) +
                               ", viscous " + fmt(S.viscous_dt_limit()) + "); fastest velocity (field u, v) at " + where +
                               "; the explicit step is unstable (its values would turn non-finite within a few steps): " +
                               "lower dt or use cfl",
                           S.steps(), "velocity", i, j);
  }
  max_div_ = std::max(max_div_, S.max_divergence());
  max_div_rel_ = std::max(max_div_rel_, S.max_divergence_relative());
  if (forcing_) forcing_->end_step(S.view(dt));
  if (!defer_output_) write_step_output();
  if (progress_) progress_->update(S.time(), S.steps());
}

void FluidRun::write_step_output() {
  const FlowSolver& S = *solver_;
  if (S.steps() % setup_.output.monitor_every == 0) write_monitors();
  if (setup_.output.interval > 0 && S.time() >= next_output_t_ - 1e-12 * std::max(1.0, std::abs(S.time()))) {
    write_frame();
    while (next_output_t_ <= S.time() + 1e-12) next_output_t_ += setup_.output.interval;
  }
}

void FluidRun::run_until(double t_end) {
  FlowSolver& S = *solver_;
  const long max_steps = setup_.time.max_steps;
  const double tol = 1e-12 * std::max(1.0, std::abs(t_end));
  while (S.time() < t_end - tol && (max_steps < 0 || S.steps() < max_steps)) {
    double dt = next_dt();
    // land on t_end, unless exact_end = false: a shortened step biases forces that scale with 1/dt_k
    if (setup_.time.exact_end && S.time() + dt > t_end - tol) dt = t_end - S.time();
    advance(dt);
  }
}

nlohmann::json FluidRun::headline() const {
  nlohmann::json h = nlohmann::json::object();
  const FlowSolver& S = *solver_;
  const Grid& g = S.grid();
  const double re = setup_.flow.re, t = S.time();
  const auto& kind = setup_.check.kind;
  if (kind == "poiseuille") {
    // Profile at x against the inflow parabola; nondimensional with L0 = channel height, U0 = bulk
    // velocity (u_max = 1.5): dp/dx = −8 u_max / (Re w²) = −12/Re for w = 1.
    const auto& W = S.config().bc[Side::west];
    const double x = setup_.check.x;
    const int i = std::clamp(int(std::floor(x / g.dx - 1.0)), -1, g.nx - 2);
    const double w = x / g.dx - 1.0 - i;
    double err = 0, peak = 0;
    for (int j = 0; j < g.ny; ++j) {
      const double un = (1 - w) * S.u()(i, j) + w * S.u()(i + 1, j);
      const double ue = W.inflow_speed(g.yc(j));
      err = std::max(err, std::abs(un - ue));
      peak = std::max(peak, std::abs(ue));
    }
    const int ic = std::clamp(int(std::floor(x / g.dx - 0.5)), 0, g.nx - 2);
    double dpdx = 0;
    for (int j = 0; j < g.ny; ++j)  // the mean over the section (area-weighted on a stretched grid)
      dpdx += g.stretched ? (S.p()(ic + 1, j) - S.p()(ic, j)) / g.dx * g.dyc(j) / g.ly : (S.p()(ic + 1, j) - S.p()(ic, j)) / g.dx / g.ny;
    const double width = W.profile == InflowProfile::parabolic ? W.s1 - W.s0 : g.ly;
    const double expected = -8.0 * W.speed / (re * width * width);
    h["profile_error"] = err / peak;
    h["dpdx"] = dpdx;
    h["dpdx_expected"] = expected;
    h["dpdx_error"] = std::abs(dpdx - expected) / std::abs(expected);
  } else if (kind == "taylor_green" || kind == "manufactured") {
    double emax = 0, e2 = 0;
    const analytic::Manufactured m{re};
    const bool tg = kind == "taylor_green";
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double ue = tg ? analytic::tg_u(g.xf(i), g.yc(j), t, re) : m.u(g.xf(i), g.yc(j), t);
        const double ve = tg ? analytic::tg_v(g.xc(i), g.yf(j), t, re) : m.v(g.xc(i), g.yf(j), t);
        const double eu = S.u()(i, j) - ue, ev = S.v()(i, j) - ve;
        emax = std::max({emax, std::abs(eu), std::abs(ev)});
        e2 += eu * eu + ev * ev;
      }
    const double scale = tg ? std::exp(-2 * t / re) : std::numbers::pi * std::max(std::abs(std::cos(t)), 1e-300);
    h["velocity_error"] = emax / scale;
    h["velocity_error_l2"] = std::sqrt(e2 / (2.0 * g.nx * g.ny)) / scale;
  } else if (kind == "cavity_ghia") {
    double eu = 0, ev = 0;
    for (const auto& q : analytic::ghia_re100_u) eu = std::max(eu, std::abs(sample("u", 0.5 * g.lx, q.s * g.ly) - q.value));
    for (const auto& q : analytic::ghia_re100_v) ev = std::max(ev, std::abs(sample("v", q.s * g.lx, 0.5 * g.ly) - q.value));
    h["ghia_u_max_error"] = eu;
    h["ghia_v_max_error"] = ev;
  }
  return h;
}

void FluidRun::finish(const std::string& status, const std::string& error) {
  const FlowSolver& S = *solver_;
  if (begun_ && status == "ok" && last_frame_t_ != S.time()) write_frame();  // failed: keep the last good frame
  if (progress_) progress_->finish(S.time(), S.steps());
  io::PartSummary sum;
  auto& d = sum.data;
  const Grid& g = S.grid();
  d["steps"] = S.steps();
  d["final_time"] = S.time();
  d["cells"] = long(g.nx) * g.ny;
  if (g.stretched) d["grid_y"] = {{"dy_min", g.dy}, {"dy_max", g.dy_max()}, {"max_growth", g.max_growth()}};
  d["re"] = setup_.flow.re;
  d["max_divergence"] = max_div_;
  d["max_divergence_relative"] = max_div_rel_;
  d["last_dt"] = last_dt_;
  d["step_wall_time_s"] = step_wall_s_;
  d["ns_per_cell_step"] = S.steps() > 0 ? 1e9 * step_wall_s_ / (double(S.steps()) * g.nx * g.ny) : 0.0;
  d["final_time_s"] = S.time() * output_units().time_s();
  d["units"] = "keys named with a unit (_s, _m, _N_m) and objects with a \"unit\" are SI; the others (final_time, last_dt, "
               "monitors, ibm) are nondimensional: lengths L0, velocities U0, time L0/U0, pressure rho_f U0^2 (reference)";
  if (setup_.reference.given)
    d["reference"] = {{"length_m", setup_.reference.length_m},
                      {"velocity_m_s", setup_.reference.velocity_m_s},
                      {"density_kg_m3", setup_.reference.density_kg_m3},
                      {"time_s", setup_.reference.time_s()}};
  nlohmann::json mon = nlohmann::json::object();
  if (status == "ok")
    for (const auto& m : setup_.monitors) mon[m.name] = sample(m.field, m.x, m.y);
  d["monitors"] = mon;
  auto h = status == "ok" ? headline() : nlohmann::json::object();
  for (auto& [k, v] : h.items()) d[k] = v;
  d["headline"] = h;
  if (forcing_) forcing_->add_summary(d);
  const double wall = progress_ ? progress_->elapsed_s() : 0.0;
  if (!out_.empty()) sum.write(out_, name_, status, error, wall);
}

int FluidRun::run(const fs::path& out_dir) {
  try {
    begin(out_dir);
    run_until(setup_.time.end_time);
    finish("ok");
    return 0;
  } catch (const NumericalFailure& e) {
    std::fprintf(stderr, "fsi-fluid: numerical failure: %s\n", e.what());
    finish("failed", e.what());
    return 3;
  } catch (const ForcingFailure& e) {
    std::fprintf(stderr, "fsi-fluid: numerical failure in the immersed boundary: %s\n", e.what());
    finish("failed", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fsi-fluid: error: %s\n", e.what());
    if (out_.empty()) out_ = out_dir;
    finish("failed", e.what());
    return 1;
  }
}

}  // namespace fsi::fluid
