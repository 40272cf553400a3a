#include "fsi/structure/coupled.hpp"

#include <io/periodic.hpp>
#include <participant/participant.hpp>

#include <algorithm>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <iostream>
#include <optional>
#include <sstream>

#include "checkpoint/checkpoint.hpp"
#include "fsi/structure/coupled_fracture.hpp"
#include "fsi/structure/interface.hpp"
#include "fsi/structure/structure_run.hpp"
#include "setup.hpp"

namespace fsi::structure::adapter {

namespace {

using setup::Clock;
using setup::since;
using setup::fmt;
// CPU seconds of this process (all threads, the transport's I/O thread included)
using io::process_cpu_time_s;

// [structure.coupling]: what only a coupled run needs (docs/fsi.md §2).
struct CouplingOptions {
  LoadHold hold = LoadHold::constant;
  double frame_interval_s = 0;    // 0: about 20 frames over the run
  std::string tip_watch;          // the watch point reported as `tip` (default: the first)
  double stats_from_fraction = 0.5;  // tip statistics over the last fraction of the run
  double max_displacement_m = 0;  // divergence guard: 0 = the body's largest extent
  long check_every = 1;           // windows between the finiteness / stretch checks
  double fictitious_mass_kg_m3 = 0;  // rho_a of the fictitious-mass stabilisation (Baek & Karniadakis 2012)
  double fictitious_damping_kg_m3_s = 0;  // c_a: damps velocity changes, -c_a (v - v_k) (Baek & Karniadakis 2012)
  double filter_length_m = 0;    // SurfaceFilter length (the fluid's h); 0: none
  bool window_mean_velocity = true;  // write (u_{k+1} - u_k)/dt_window: filters sub-window vibrations
  // "nodes": the interface mesh is the surface nodes (dx/2 inside the body's faces); "body_surface":
  // each node pushed out by dx/2 along its face normal(s), onto the body's outline (a corner node
  // onto the corner), so the fluid sees the body's true size at every lattice spacing.
  bool body_surface = false;
};

CouplingOptions read_options(const scene::Table& s) {
  CouplingOptions o;
  if (auto c = s.sub_opt("coupling")) {
    o.hold = load_hold_from_name(c->string_or("load_hold", "constant", {"constant", "linear"}));
    o.frame_interval_s = c->number_or("frame_interval_s", 0.0, scene::Range::non_negative());
    o.tip_watch = c->string_or("tip_watch", "");
    o.stats_from_fraction = c->number_or("stats_fraction", 0.5, scene::Range{0.0, 1.0, true, false});
    o.max_displacement_m = c->number_or("max_displacement_m", 0.0, scene::Range::non_negative());
    o.check_every = c->integer_or("check_every", 1, scene::Range::at_least(1));
    o.fictitious_mass_kg_m3 = c->number_or("fictitious_mass_kg_m3", 0.0, scene::Range::non_negative());
    o.fictitious_damping_kg_m3_s = c->number_or("fictitious_damping_kg_m3_s", 0.0, scene::Range::non_negative());
    o.filter_length_m = c->number_or("filter_length_m", 0.0, scene::Range::non_negative());
    o.window_mean_velocity =
        c->string_or("velocity", "window_mean", {"window_mean", "instantaneous"}) == "window_mean";
    o.body_surface = c->string_or("interface", "nodes", {"nodes", "body_surface"}) == "body_surface";
    c->finish();
  }
  return o;
}

// ---- checkpoint/restart (docs/reliability.md "Checkpoint/restart"): the model's state as in
// setup.hpp, and what the coupled loop carries from one window to the next.
using setup::load_pd_state;
using setup::save_pd_state;

struct LoopState {
  InterfaceLoad::Saved load;
  std::vector<double> v_prev_x, v_prev_y, bg_x, bg_y;
  double next_frame_t = 0;
  std::int64_t windows_done = 0, iterations_total = 0, iterations_max = 0;
  std::vector<double> tip_t, tip_ux, tip_uy;
  std::int64_t csv_bytes = 0;
  std::string frames;  // the .pvd series
};

void save_loop(checkpoint::Writer& w, const LoopState& s) {
  w.numbers("load.prev", s.load.prev), w.numbers("load.next", s.load.next);
  w.numbers("load.bg_x", s.load.bg_x), w.numbers("load.bg_y", s.load.bg_y);
  w.integer("load.have_prev", s.load.have_prev);
  w.numbers("v_prev_x", s.v_prev_x), w.numbers("v_prev_y", s.v_prev_y), w.numbers("bg_x", s.bg_x), w.numbers("bg_y", s.bg_y);
  w.number("next_frame_t", s.next_frame_t);
  w.integer("windows_done", s.windows_done), w.integer("iterations_total", s.iterations_total);
  w.integer("iterations_max", s.iterations_max);
  w.numbers("tip_t", s.tip_t), w.numbers("tip_ux", s.tip_ux), w.numbers("tip_uy", s.tip_uy);
  w.integer("csv_bytes", s.csv_bytes);
  w.text("frames", s.frames);
}

LoopState load_loop(checkpoint::Reader& r, std::size_t n_iface, std::size_t n_nodes) {
  LoopState s;
  s.load.prev = r.numbers("load.prev", 2 * n_iface), s.load.next = r.numbers("load.next", 2 * n_iface);
  s.load.bg_x = r.numbers("load.bg_x"), s.load.bg_y = r.numbers("load.bg_y");
  s.load.have_prev = r.integer("load.have_prev") != 0;
  s.v_prev_x = r.numbers("v_prev_x", n_nodes), s.v_prev_y = r.numbers("v_prev_y", n_nodes);
  s.bg_x = r.numbers("bg_x", n_nodes), s.bg_y = r.numbers("bg_y", n_nodes);
  s.next_frame_t = r.number("next_frame_t");
  s.windows_done = r.integer("windows_done"), s.iterations_total = r.integer("iterations_total");
  s.iterations_max = r.integer("iterations_max");
  s.tip_t = r.numbers("tip_t");
  s.tip_ux = r.numbers("tip_ux", s.tip_t.size()), s.tip_uy = r.numbers("tip_uy", s.tip_t.size());
  s.csv_bytes = r.integer("csv_bytes");
  s.frames = r.text("frames");
  r.finish();
  return s;
}

}  // namespace

int main_coupled(const std::string& scene_path, const std::string& out_dir, const std::string& endpoint,
                 const std::string& name, bool check, long restart_window) {
  // A body that breaks has its own loop: its interface changes with the cracks.
  bool fracture = false;
  try {
    fracture = is_coupled_fracture_scene(scene_path);
  } catch (const std::exception&) {  // an unreadable scene is reported below
  }
  if (fracture) return main_coupled_fracture(scene_path, out_dir, endpoint, name, check, restart_window);
  io::PartSummary summary;
  const setup::Failure fail(summary, out_dir, name, check);

  // ---- scene -> model ---------------------------------------------------------------------
  RunConfig cfg;
  CouplingOptions opt;
  std::unique_ptr<PdModel> model;
  std::vector<int> constrained, iface;
  double dt_s = 0;
  double gravity_N_m3[2] = {0, 0};
  try {
    auto scene = scene::Scene::load(scene_path);
    const auto st = setup::coupled_structure_table(scene.root());
    opt = read_options(st);  // read first: read_run_config's finish() then accepts [structure.coupling]
    cfg = read_run_config(st, std::filesystem::path(scene_path).parent_path());
    read_coupling_window(scene.root(), cfg);  // dt_s omitted: derived from the window (setup::structure_dt)
    setup::require_coupled_structure(st, cfg);
    // Fictitious mass (Baek & Karniadakis 2012, eq. 9 in explicit form): the inertia carries
    // rho_s + rho_a, and rho_a times the previous window's acceleration is added back as a load,
    //   (rho_s + rho_a) u_tt = f_int + b - c_d u_t + rho_a (v_k - v_{k-1}) / dt_window,
    // which leaves every equilibrium and slow motion unchanged and damps the window-to-window
    // added-mass oscillation of explicit coupling.
    // Fictitious damping likewise: the damping carries c_d + c_a and c_a v_k (the velocity at the
    // window's start) is added back, so the term is -c_d u_t - c_a (u_t - v_k): changes of the
    // velocity within a window are damped, a steady motion is not.
    // Gravity b = ρ_s g with the body's own density (not the fictitious mass), added to the
    // coupler's load on every node (InterfaceLoad::set_uniform_load).
    gravity_N_m3[0] = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[0];
    gravity_N_m3[1] = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[1];
    cfg.pd.density_kg_m3 += opt.fictitious_mass_kg_m3;
    cfg.pd.damping_kg_m3_s += opt.fictitious_damping_kg_m3_s;
    model = std::make_unique<PdModel>(cfg.pd);
    apply_setup(*model, cfg, false);
    constrained = setup::constrained_nodes(*model, cfg);
    iface = ordered_interface(*model, constrained);
    if (iface.empty()) st.fail("geometry", "the body has no unconstrained surface node to couple");
    dt_s = setup::structure_dt(cfg, model->stable_dt());
    setup::require_tip_watch(st, opt.tip_watch, cfg);
  } catch (...) {
    return fail.set_up_failed(scene_path);
  }
  if (check) return 0;
  if (endpoint.empty()) return fail(2, setup::missing_endpoint_message(scene_path));
  // checkpoints: the policy is the coupler's [coupling] checkpoint_every; a restart loads the
  // model's state now (a checkpoint of another model is refused before the coupling starts)
  checkpoint::Policy policy;
  std::uint64_t scene_hash = 0;
  std::optional<LoopState> resumed;
  try {
    resumed = setup::open_restart<LoopState>(scene_path, out_dir, name, restart_window, *model, policy, scene_hash,
                                             [&](checkpoint::Reader& r) { return load_loop(r, iface.size(), std::size_t(model->num_nodes())); });
  } catch (const checkpoint::CheckpointError& e) {
    return fail(2, std::string("cannot restart: ") + e.what());
  }

  setup::install_stop_signals();
  PdModel& m = *model;
  const std::filesystem::path out(out_dir);
  std::filesystem::create_directories(out);
  const std::size_t n = iface.size();

  // watch points: the tip (point A) first
  std::vector<std::string> cols{"t_s", "window", "iterations"};
  const auto watch = setup::watch_points(m, cfg, opt.tip_watch, cols);
  const auto& watches = watch.specs;
  const auto& watch_nodes = watch.nodes;
  for (const char* c : {"load_x_N", "load_y_N", "kinetic_energy_J", "max_displacement_m", "max_displacement_at_x_m",
                        "max_displacement_at_y_m"})
    cols.push_back(c);

  std::unique_ptr<fsi::Participant> participant;
  auto& sd = summary.data;
  double compute_s = 0, output_s = 0, coupled_wall_s = 0, adapter_s = 0, coupling_cpu_s = 0;
  long windows_done = 0, iterations_total = 0;
  unsigned iterations_max = 0;
  std::vector<double> tip_t, tip_ux, tip_uy;
  try {
    participant = setup::make_participant(name, endpoint, dt_s, cfg);
    fsi::Participant& p = *participant;
    std::vector<fsi::Vec2> points(n);
    std::vector<double> volumes(n);
    const auto xy = interface_points(m, iface, opt.body_surface);  // [structure.coupling] interface
    for (std::size_t k = 0; k < n; ++k) {
      points[k] = {xy[2 * k], xy[2 * k + 1]};
      volumes[k] = m.node_volume_m3(iface[k]);
    }
    p.set_mesh(points, volumes);
    p.initialize();
    if (resumed) p.resume_at(unsigned(restart_window));
    setup::require_window(p, dt_s);
    const unsigned N = p.substeps();
    const double window_s = p.window_length();
    const double t_end = window_s * p.windows();
    // the body's extent: the divergence guard's default
    const double max_disp = opt.max_displacement_m > 0 ? opt.max_displacement_m : setup::body_extent(m);
    const double frame_dt = opt.frame_interval_s > 0 ? opt.frame_interval_s : t_end / 20.0;

    io::CsvWriter csv = resumed ? io::CsvWriter::resume(out / (name + "_watch.csv"), cols, std::uint64_t(resumed->csv_bytes))
                                : io::CsvWriter(out / (name + "_watch.csv"), cols);
    std::vector<double> row(cols.size());
    io::PvdSeries pvd(out, name);
    if (resumed) pvd.resume(resumed->frames);
    auto write_frame = [&] {
      const auto t0 = Clock::now();
      const int nn = m.num_nodes();
      std::vector<double> xy(2 * nn), u(2 * nn), v(2 * nn);
      for (int i = 0; i < nn; ++i) {  // deformed configuration, displacement and velocity as arrays
        u[2 * i] = m.ux(i), u[2 * i + 1] = m.uy(i);
        v[2 * i] = m.vx(i), v[2 * i + 1] = m.vy(i);
        xy[2 * i] = m.ref_x(i) + u[2 * i], xy[2 * i + 1] = m.ref_y(i) + u[2 * i + 1];
      }
      const auto d = m.damage();
      auto path = pvd.next_frame(".vtp");
      io::write_vtp(path, xy, {{"displacement_m", 2, u}, {"velocity_m_s", 2, v}, {"damage", 1, d}}, m.time_s());
      pvd.add(path, m.time_s());
      output_s += since(t0);
    };
    std::vector<double> ux(n), uy(n), vx(n), vy(n), ux_start(n, 0.0), uy_start(n, 0.0);
    m.displacement(iface, ux_start, uy_start);
    std::vector<fsi::Vec2> wu(n), wv(n), b_in(n);
    InterfaceLoad load(iface, opt.hold);
    load.set_uniform_load(gravity_N_m3[0], gravity_N_m3[1]);  // gravity: applied = fluid load + ρ_s g
    const SurfaceFilter filter(m, iface, opt.filter_length_m);
    std::vector<double> b_raw(2 * n), b_f(2 * n), uv_raw(2 * n), uv_f(2 * n);
    const int nn = m.num_nodes();
    std::vector<int> all_nodes(nn);
    for (int k = 0; k < nn; ++k) all_nodes[k] = k;
    std::vector<double> v_prev_x(nn, 0.0), v_prev_y(nn, 0.0), v_now_x(nn), v_now_y(nn), bg_x(nn, 0.0), bg_y(nn, 0.0);
    const double rho_a = opt.fictitious_mass_kg_m3, c_a = opt.fictitious_damping_kg_m3_s;
    if (rho_a > 0 || c_a > 0) load.set_background(bg_x, bg_y);
    PdState checkpoint;
    std::vector<double> load_checkpoint;
    double next_frame_t = frame_dt;
    if (resumed) {
      load.restore(resumed->load);
      v_prev_x = resumed->v_prev_x, v_prev_y = resumed->v_prev_y, bg_x = resumed->bg_x, bg_y = resumed->bg_y;
      if (rho_a > 0 || c_a > 0) load.set_background(bg_x, bg_y);
      next_frame_t = resumed->next_frame_t;
      windows_done = resumed->windows_done, iterations_total = resumed->iterations_total;
      iterations_max = unsigned(resumed->iterations_max);
      tip_t = resumed->tip_t, tip_ux = resumed->tip_ux, tip_uy = resumed->tip_uy;
      sd["restarted_from_window"] = restart_window;
      std::cerr << name << ": resuming at window " << restart_window << " (t = " << m.time_s() << " s)\n";
    } else {
      write_frame();
    }
    auto save_checkpoint = [&](unsigned window) {
      const auto t0 = Clock::now();
      checkpoint::Writer w;
      save_pd_state(w, m.save_state());
      save_loop(w, {load.saved(), v_prev_x, v_prev_y, bg_x, bg_y, next_frame_t, windows_done, iterations_total, iterations_max,
                    tip_t, tip_ux, tip_uy, std::int64_t(csv.bytes()), pvd.entries_text()});
      checkpoint::Header h;
      h.scene_hash = scene_hash, h.window = window, h.time = m.time_s(), h.name = name;
      checkpoint::write(checkpoint::file_name(out, name, window), h, w);
      checkpoint::prune(out, name);
      output_s += since(t0);
    };
    unsigned step_in_window = 0;
    io::Progress progress(name + ": ", t_end);
    const auto t_coupled = Clock::now();
    // time inside the coupling calls that wait for and exchange messages; the rest of the loop
    // that is neither compute nor output is adapter work (checkpoints, loads, interface motion)
    double coupling_calls_s = 0;
    auto ongoing = [&] {
      // mid-window the call only checks the state (the input is there): timing it would cost
      // more than the call (getrusage is a system call, ~4 µs, twice per sub-step)
      // and would put that cost into the communication share (docs/fsi.md §5)
      if (step_in_window != 0) return p.coupling_ongoing();
      const auto t = Clock::now();
      const double c = process_cpu_time_s();
      const bool on = p.coupling_ongoing();
      coupling_calls_s += since(t);
      coupling_cpu_s += process_cpu_time_s() - c;
      return on;
    };
    while (ongoing()) {
      if (p.requires_writing_checkpoint()) checkpoint = m.save_state();
      if (step_in_window == 0) {
        const auto b = p.read(fsi::fields::body_force_density);  // N/m^3, converted and mapped by the coupler
        if (b.size() != n)
          throw CouplingError("read " + std::to_string(b.size()) + " body forces for " + std::to_string(n) + " interface nodes");
        std::copy_n(reinterpret_cast<const double*>(b.data()), 2 * n, b_raw.begin());
        filter.spread_loads(m, iface, b_raw, b_f);
        load.set_window_load(b_f);
      }
      const double dt = std::min(dt_s, p.max_time_step());
      const auto t0 = Clock::now();
      load.apply(m, double(step_in_window + 1) / double(N));
      m.step(dt);  // seed eq. 2.10 with the damping of eq. 5.1
      compute_s += since(t0);
      ++step_in_window;
      const bool window_end = step_in_window == N;
      if (window_end) {
        m.displacement(iface, ux, uy);
        if (opt.window_mean_velocity) {
          // the velocity the markers move with over the window, (u_{k+1} - u_k) / dt_window: the fluid
          // cannot resolve the structure's vibrations within a window (seed §4), so they are filtered
          for (std::size_t k = 0; k < n; ++k) vx[k] = (ux[k] - ux_start[k]) / window_s, vy[k] = (uy[k] - uy_start[k]) / window_s;
        } else {
          m.velocity(iface, vx, vy);
        }
        for (std::size_t k = 0; k < n; ++k) uv_raw[2 * k] = ux[k], uv_raw[2 * k + 1] = uy[k];
        filter.smooth(uv_raw, uv_f);
        for (std::size_t k = 0; k < n; ++k) wu[k] = {uv_f[2 * k], uv_f[2 * k + 1]};
        for (std::size_t k = 0; k < n; ++k) uv_raw[2 * k] = vx[k], uv_raw[2 * k + 1] = vy[k];
        filter.smooth(uv_raw, uv_f);
        for (std::size_t k = 0; k < n; ++k) wv[k] = {uv_f[2 * k], uv_f[2 * k + 1]};
        p.write(fsi::fields::displacements, wu);
        p.write(fsi::fields::velocities, wv);
      }
      const unsigned window = p.window(), iteration = p.iteration();
      if (window_end) {
        const auto t_adv = Clock::now();
        const double c_adv = process_cpu_time_s();
        p.advance(dt);  // sends the window's output, waits for the next input
        coupling_calls_s += since(t_adv);
        coupling_cpu_s += process_cpu_time_s() - c_adv;
      } else {
        p.advance(dt);
      }
      if (!window_end) continue;
      step_in_window = 0;
      if (p.requires_reading_checkpoint()) {  // implicit: the window is repeated
        m.restore_state(checkpoint);
        continue;
      }
      ux_start = ux, uy_start = uy;
      // ---- the window is accepted ----
      const auto t1 = Clock::now();
      const auto F = load.total_force_N(m);
      load.accept_window();
      if (rho_a > 0 || c_a > 0) {  // the next window's fictitious loads: rho_a (v_k - v_{k-1}) / dt_window + c_a v_k
        m.velocity(all_nodes, v_now_x, v_now_y);
        for (int k = 0; k < nn; ++k) {
          bg_x[k] = rho_a * (v_now_x[k] - v_prev_x[k]) / window_s + c_a * v_now_x[k];
          bg_y[k] = rho_a * (v_now_y[k] - v_prev_y[k]) / window_s + c_a * v_now_y[k];
        }
        std::swap(v_prev_x, v_now_x), std::swap(v_prev_y, v_now_y);
        load.set_background(bg_x, bg_y);
      }
      ++windows_done;
      iterations_total += iteration + 1;
      iterations_max = std::max(iterations_max, iteration + 1);
      double umax = 0;
      std::size_t kmax = 0;
      for (std::size_t k = 0; k < n; ++k)
        if (const double u = std::hypot(ux[k], uy[k]); u > umax) umax = u, kmax = k;
      if (windows_done % opt.check_every == 0 || !std::isfinite(umax)) m.check_finite(cfg.max_stretch);
      if (umax > max_disp)
        throw NumericalFailure("the coupled solution diverged in window " + std::to_string(window) + " (t = " +
                               fmt(m.time_s()) + " s): interface displacement " + fmt(umax) + " m exceeds " +
                               fmt(max_disp) + " m ([structure.coupling] max_displacement_m). Explicit coupling is "
                               "unstable when the structure is light against the fluid it moves (added-mass effect): "
                               "use an implicit scheme, more damping, or a denser structure");
      std::size_t c = 0;
      row[c++] = m.time_s();
      row[c++] = window;
      row[c++] = iteration + 1;
      for (int wn : watch_nodes) row[c++] = m.ux(wn), row[c++] = m.uy(wn);
      row[c++] = F[0];
      row[c++] = F[1];
      row[c++] = m.kinetic_energy_J();
      row[c++] = umax;
      row[c++] = m.ref_x(iface[kmax]);
      row[c++] = m.ref_y(iface[kmax]);
      csv.row(row);
      if (!watch_nodes.empty()) {
        tip_t.push_back(m.time_s());
        tip_ux.push_back(m.ux(watch_nodes[0]));
        tip_uy.push_back(m.uy(watch_nodes[0]));
      }
      output_s += since(t1);
      if (m.time_s() >= next_frame_t - 1e-9 * window_s) {
        write_frame();
        while (next_frame_t <= m.time_s() + 1e-9 * window_s) next_frame_t += frame_dt;
      }
      progress.update(m.time_s(), windows_done);
      if (policy.due(p.window(), p.windows()) && p.coupling_ongoing()) save_checkpoint(p.window());
    }
    coupled_wall_s = since(t_coupled);
    adapter_s = std::max(0.0, coupled_wall_s - compute_s - output_s - coupling_calls_s);
    progress.finish(m.time_s(), windows_done);
    if (policy.enabled() && p.window() < p.windows()) save_checkpoint(p.window());  // the coupler's checkpoint stop
    p.finalize();
    if (pvd.frames() == 0 || tip_t.empty() || tip_t.back() != m.time_s()) write_frame();
  } catch (...) {
    return setup::loop_failure(participant.get(), sd, windows_done, fail);
  }

  // ---- summary ------------------------------------------------------------------------------
  sd["solver"] = "peridynamics";
  sd["coupled"] = true;
  sd["nodes"] = m.num_nodes();
  sd["bonds"] = m.num_bonds();
  sd["interface_nodes"] = n;
  sd["spacing_m"] = m.dx_m();
  sd["dt_s"] = dt_s;
  sd["dt_stable_s"] = m.stable_dt();
  sd["damping_kg_m3_s"] = cfg.pd.damping_kg_m3_s - opt.fictitious_damping_kg_m3_s;
  sd["fictitious_damping_kg_m3_s"] = opt.fictitious_damping_kg_m3_s;
  sd["fictitious_mass_kg_m3"] = opt.fictitious_mass_kg_m3;
  sd["density_kg_m3"] = cfg.pd.density_kg_m3 - opt.fictitious_mass_kg_m3;
  sd["load_hold"] = opt.hold == LoadHold::linear ? "linear" : "constant";
  sd["velocity"] = opt.window_mean_velocity ? "window_mean" : "instantaneous";
  sd["steps"] = m.steps();
  sd["time_s"] = m.time_s();
  sd["windows"] = windows_done;
  sd["timing"] = {{"compute_s", compute_s},
                  {"output_s", output_s},
                  {"adapter_s", adapter_s},
                  {"coupling_cpu_s", coupling_cpu_s},  // CPU inside the coupling calls (waits, messages)
                  {"wait_s", participant->wait_time_s()},
                  {"exchange_s", participant->exchange_time_s()},
                  {"coupled_wall_s", coupled_wall_s},
                  {"ns_per_bond_step", m.steps() > 0 ? 1e9 * compute_s / (double(m.steps()) * double(m.num_bonds())) : 0.0}};
  auto& h = summary.headline();
  h = nlohmann::json::object();
  // iterations per window as this participant saw them (the coupler's headline has the same figures)
  sd["coupling_iterations_mean"] = windows_done > 0 ? double(iterations_total) / double(windows_done) : 0.0;
  sd["coupling_iterations_max"] = iterations_max;
  h["max_damage"] = [&] {
    const auto d = m.damage();
    return d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
  }();
  if (!tip_t.empty()) {
    const double t_from = tip_t.back() * (1.0 - opt.stats_from_fraction);
    const SeriesStats sx = series_stats(tip_t, tip_ux, t_from), sy = series_stats(tip_t, tip_uy, t_from);
    nlohmann::json tip = {{"watch", watches[0].name},
                          {"point_m", {m.ref_x(watch_nodes[0]), m.ref_y(watch_nodes[0])}},
                          {"final", sx.final},
                          {"mean", sx.mean},
                          {"amplitude", sx.amplitude},
                          {"frequency_hz", sx.frequency_hz > 0 ? nlohmann::json(sx.frequency_hz) : nlohmann::json()},  // null: no oscillation, or a ripple below the threshold
                          {"ripple_threshold", ripple_threshold}, {"frequency_threshold", "null (none) when the amplitude is below 0.5 % of |mean|"},
                          {"max", *std::max_element(tip_ux.begin(), tip_ux.end())},
                          {"min", *std::min_element(tip_ux.begin(), tip_ux.end())},
                          {"uy_final", sy.final},
                          {"uy_mean", sy.mean},
                          {"stats_from_s", t_from},
                          {"units", "m (x displacement of the watch point), Hz"}};
    h["tip"] = tip;
    sd["tip"] = tip;
    // the watch point's benchmark figures (Turek & Hron 2006 §4): mean ± amplitude, frequency
    h["u_x"] = io::periodic_json(io::periodic_stats(tip_t, tip_ux, t_from), "m");
    h["u_y"] = io::periodic_json(io::periodic_stats(tip_t, tip_uy, t_from), "m");
    h["u_x"]["watch"] = h["u_y"]["watch"] = watches[0].name;
  }
  summary.write(out_dir, name, "ok", "", fail.elapsed_s());
  return 0;
}

}  // namespace fsi::structure::adapter
