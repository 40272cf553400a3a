#include "fsi/structure/coupled_fracture.hpp"

#include <participant/participant.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <iostream>
#include <optional>
#include <sstream>
#include <unordered_set>

#include "checkpoint/checkpoint.hpp"

#include <fsi/fracture/contact.hpp>
#include <fsi/fracture/crack_surface.hpp>
#include <fsi/fracture/fragment_output.hpp>
#include <fsi/fracture/fragments.hpp>
#include <fsi/fracture/scene_setup.hpp>

#include "fsi/structure/interface.hpp"
#include "fsi/structure/structure_run.hpp"
#include "setup.hpp"

namespace fsi::structure::adapter {

namespace {

using setup::Clock;
using setup::since;
using setup::fmt;

// [structure.coupling] of a breaking body (docs/fracture.md "Coupled fracture").
struct FractureCouplingOptions {
  double frame_interval_s = 0;       // 0: about 20 frames over the run
  std::string tip_watch;             // the watch point reported first (default: the first)
  double max_displacement_m = 0;     // divergence guard on intact pieces; 0: 10 x the body's extent
  long check_every = 1;              // windows between the finiteness / stretch checks
  bool window_mean_velocity = true;  // write (u_{k+1} - u_k)/dt_window
  bool remesh = true;                // re-announce the interface when cracks change it
  bool damp_detached = false;        // c_d (seed eq. 5.1) on detached pieces too
  double crack_opening_m = 0;        // crack faces are wetted once open wider than this (~ the fluid's h/2)
};

FractureCouplingOptions read_options(const scene::Table& s) {
  FractureCouplingOptions o;
  if (auto c = s.sub_opt("coupling")) {
    c->string_or("load_hold", "constant", {"constant"});  // the window's load is held over its sub-steps
    o.frame_interval_s = c->number_or("frame_interval_s", 0.0, scene::Range::non_negative());
    o.tip_watch = c->string_or("tip_watch", "");
    o.max_displacement_m = c->number_or("max_displacement_m", 0.0, scene::Range::non_negative());
    o.check_every = c->integer_or("check_every", 1, scene::Range::at_least(1));
    o.window_mean_velocity =
        c->string_or("velocity", "window_mean", {"window_mean", "instantaneous"}) == "window_mean";
    o.remesh = c->boolean_or("remesh", true);
    o.damp_detached = c->boolean_or("damp_detached", false);
    o.crack_opening_m = c->number_or("crack_opening_m", 0.0, scene::Range::non_negative());
    c->finish();  // fictitious mass/damping and the surface filter are not available with fracture
  }
  return o;
}

// ---- checkpoint/restart (docs/reliability.md "Checkpoint/restart") ----------------------------
// Besides the model's state (setup.hpp save_pd_state: displacements, velocities, accelerations,
// the bond flags that hold the cracks), what the coupled loop of a breaking body carries from one
// window to the next. A checkpoint is written after a window was accepted and before the
// interface is re-announced for the next one (the coupler's checkpoint of that window has the
// old interface too): the restarted run sends the interface of the checkpoint in its Hello and
// then re-announces it exactly where the uninterrupted run did.
struct FractureLoopState {
  fracture::FragmentTracker::Saved tracker;   // ids, unwrapped rotations, per-node ids
  fracture::InterfaceWatch::Saved watch;      // the crack surface the next comparison is against
  fracture::ShortRangeContact::Saved contact; // b_n carried into the next step (empty: no contact)
  std::vector<int> iface;                     // the interface nodes the coupler has now
  double next_frame_t = 0, separation_time_s = -1;
  std::int64_t windows_done = 0, iterations_total = 0, iterations_max = 0, interface_updates = 0, fragments_detached = 0;
  std::int64_t damage_csv_bytes = 0, fragments_csv_bytes = 0, loads_csv_bytes = 0;
  std::string frames;  // the .pvd series
};

std::vector<std::int64_t> as_int64(const std::vector<int>& v) { return {v.begin(), v.end()}; }

std::vector<int> node_ids(checkpoint::Reader& r, std::string_view key, int num_nodes, std::optional<std::size_t> count = {}) {
  const auto v = r.integers(key, count);
  std::vector<int> ids(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (v[k] < 0 || v[k] >= num_nodes)
      r.fail("field '" + std::string(key) + "' holds node " + std::to_string(v[k]) + ", the model has " +
             std::to_string(num_nodes) + " nodes");
    ids[k] = int(v[k]);
  }
  return ids;
}

void save_fracture_loop(checkpoint::Writer& w, const FractureLoopState& s) {
  w.integers("tracker.ids", as_int64(s.tracker.ids));
  w.numbers("tracker.rotations", s.tracker.rotations);
  w.integers("tracker.label_id", as_int64(s.tracker.label_id));
  w.integers("watch.last", as_int64(s.watch.last));
  w.integer("watch.first", s.watch.first);
  w.integer("watch.updates", s.watch.updates);
  w.numbers("contact.bx", s.contact.bx_N_m3), w.numbers("contact.by", s.contact.by_N_m3);
  w.integer("contact.primed", s.contact.primed);
  w.integers("iface", as_int64(s.iface));
  w.number("next_frame_t", s.next_frame_t), w.number("separation_time_s", s.separation_time_s);
  w.integer("windows_done", s.windows_done), w.integer("iterations_total", s.iterations_total);
  w.integer("iterations_max", s.iterations_max), w.integer("interface_updates", s.interface_updates);
  w.integer("fragments_detached", s.fragments_detached);
  w.integer("damage_csv_bytes", s.damage_csv_bytes), w.integer("fragments_csv_bytes", s.fragments_csv_bytes);
  w.integer("loads_csv_bytes", s.loads_csv_bytes);
  w.text("frames", s.frames);
}

FractureLoopState load_fracture_loop(checkpoint::Reader& r, int num_nodes, bool contact) {
  FractureLoopState s;
  s.tracker.ids = node_ids(r, "tracker.ids", num_nodes);  // a fragment's id is its smallest node
  s.tracker.rotations = r.numbers("tracker.rotations", s.tracker.ids.size());
  s.tracker.label_id = node_ids(r, "tracker.label_id", num_nodes, std::size_t(num_nodes));
  s.watch.last = node_ids(r, "watch.last", num_nodes);
  s.watch.first = r.integer("watch.first") != 0;
  s.watch.updates = int(r.integer("watch.updates"));
  const std::size_t nc = contact ? std::size_t(num_nodes) : 0;
  s.contact.bx_N_m3 = r.numbers("contact.bx"), s.contact.by_N_m3 = r.numbers("contact.by");
  s.contact.primed = r.integer("contact.primed") != 0;
  if (s.contact.primed && (s.contact.bx_N_m3.size() != nc || s.contact.by_N_m3.size() != nc))
    r.fail("written for a run " + std::string(contact ? "without" : "with") + " [structure.contact]");
  s.iface = node_ids(r, "iface", num_nodes);
  if (s.iface.size() < 2) r.fail("field 'iface' holds fewer than 2 interface nodes");
  s.next_frame_t = r.number("next_frame_t"), s.separation_time_s = r.number("separation_time_s");
  s.windows_done = r.integer("windows_done"), s.iterations_total = r.integer("iterations_total");
  s.iterations_max = r.integer("iterations_max"), s.interface_updates = r.integer("interface_updates");
  s.fragments_detached = r.integer("fragments_detached");
  s.damage_csv_bytes = r.integer("damage_csv_bytes"), s.fragments_csv_bytes = r.integer("fragments_csv_bytes");
  s.loads_csv_bytes = r.integer("loads_csv_bytes");
  s.frames = r.text("frames");
  r.finish();
  return s;
}

}  // namespace

// Lattice-neighbour bonds that are broken, as keys i * n + j (i < j): the walk along the surface
// must not step across them.
static std::unordered_set<long long> broken_neighbour_bonds(const PdModel& m) {
  std::unordered_set<long long> broken;
  const double lim2 = 2.0 * m.dx_m() * m.dx_m() * (1.0 + 1e-9);
  const long long n = m.num_nodes();
  m.for_each_bond([&](int i, int j, bool intact) {
    if (intact) return;
    const double ex = m.ref_x(j) - m.ref_x(i), ey = m.ref_y(j) - m.ref_y(i);
    if (ex * ex + ey * ey > lim2) return;
    broken.insert(std::min(i, j) * n + std::max(i, j));
  });
  return broken;
}

std::vector<int> crack_interface(const PdModel& m, const fracture::FragmentMap& map, std::span<const int> constrained,
                                    int min_nodes, double crack_opening_m) {
  const auto surface = fracture::crack_surface_nodes(m, crack_opening_m);
  std::vector<int> excluded(constrained.begin(), constrained.end());
  for (int i = 0; i < m.num_nodes(); ++i)
    if (map.fragments[map.label[i]].nodes < min_nodes) excluded.push_back(i);
  const auto broken = broken_neighbour_bonds(m);
  const long long n = m.num_nodes();
  return ordered_interface(m, surface.nodes, excluded, [&](int i, int j) {
    return !broken.count(std::min(i, j) * n + std::max(i, j));
  });
}

bool is_coupled_fracture_scene(const std::string& scene_path) {
  const auto sc = scene::Scene::load(scene_path);
  const auto* raw = sc.raw()["structure"].as_table();
  if (!raw) return false;
  for (const auto& k : fracture::scene_keys())
    if (raw->contains(k)) return true;
  if (const auto* f = (*raw)["fracture"].as_table()) return (*f)["enabled"].value_or(true);
  return false;
}

int main_coupled_fracture(const std::string& scene_path, const std::string& out_dir, const std::string& endpoint,
                          const std::string& name, bool check, long restart_window) {
  io::PartSummary summary;
  const setup::Failure fail(summary, out_dir, name, check);

  // ---- scene -> model ---------------------------------------------------------------------
  RunConfig cfg;
  FractureCouplingOptions opt;
  fracture::FractureScene fs;
  std::unique_ptr<PdModel> model;
  std::optional<fracture::ShortRangeContact> contact;
  std::vector<int> constrained;
  double dt_s = 0, damping = 0, gravity_x = 0, gravity_y = 0;  // gravity: ρ_s g (N/m^3)
  long long bonds_cut = 0;
  try {
    auto scene = scene::Scene::load(scene_path);
    const auto st = setup::coupled_structure_table(scene.root());
    opt = read_options(st);          // read first: read_run_config's finish() then accepts them
    fs = fracture::read_scene(st);   // precrack, contact, fragments
    cfg = read_run_config(st, std::filesystem::path(scene_path).parent_path());
    read_coupling_window(scene.root(), cfg);  // dt_s omitted: derived from the window (setup::structure_dt)
    setup::require_coupled_structure(st, cfg);
    if (fs.contact && cfg.pd.integrator != Integrator::velocity_verlet)
      st.fail("integrator", "contact needs the velocity-Verlet step: set integrator = \"verlet\"");
    // The damping of seed eq. 5.1 is applied here, per piece: detached pieces move freely.
    damping = cfg.pd.damping_kg_m3_s;
    cfg.pd.damping_kg_m3_s = 0;
    gravity_x = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[0], gravity_y = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[1];
    model = std::make_unique<PdModel>(cfg.pd);
    apply_setup(*model, cfg, false);  // gravity joins the coupler's load below
    bonds_cut = fracture::apply_scene(st, *model).bonds_cut;
    constrained = setup::constrained_nodes(*model, cfg);
    if (fs.contact) contact.emplace(*model, *fs.contact);
    dt_s = setup::structure_dt(cfg, contact ? contact->stable_dt(*model) : model->stable_dt(), "bonds and contact springs");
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
  std::optional<FractureLoopState> resumed;
  try {
    resumed = setup::open_restart<FractureLoopState>(scene_path, out_dir, name, restart_window, *model, policy, scene_hash,
                                                     [&](checkpoint::Reader& r) {
                                                       auto state = load_fracture_loop(r, model->num_nodes(), contact.has_value());
                                                       // after the model: b_n goes back into it
                                                       if (contact) contact->restore(*model, state.contact);
                                                       return state;
                                                     });
  } catch (const checkpoint::CheckpointError& e) {
    return fail(2, std::string("cannot restart: ") + e.what());
  } catch (const std::invalid_argument& e) {
    return fail(2, std::string("cannot restart: ") + e.what());
  }

  setup::install_stop_signals();
  PdModel& m = *model;
  const std::filesystem::path out(out_dir);
  std::filesystem::create_directories(out);
  const int nn = m.num_nodes();
  const int min_nodes = fs.min_nodes;
  std::vector<int> all_nodes(nn);
  for (int k = 0; k < nn; ++k) all_nodes[k] = k;

  std::vector<std::string> cols{"t_s", "window", "iterations", "bonds_broken", "max_damage", "mean_damage", "fragments",
                                "detached", "interface_nodes", "interface_updates", "contact_pairs", "load_x_N", "load_y_N"};
  const std::vector<int> watch_nodes = setup::watch_points(m, cfg, opt.tip_watch, cols).nodes;

  std::unique_ptr<fsi::Participant> participant;
  auto& sd = summary.data;
  double compute_s = 0, output_s = 0, coupled_wall_s = 0;
  long windows_done = 0, iterations_total = 0;
  unsigned iterations_max = 0;
  int interface_updates = 0, fragments_detached = 0;
  double separation_time_s = -1;
  fracture::FragmentMap map;
  try {
    fracture::FragmentTracker tracker;
    std::vector<int> iface;
    if (resumed) {  // the map of the checkpoint's window and the interface the coupler has
      tracker.restore(resumed->tracker);
      map = tracker.last_map(m, constrained);
      iface = resumed->iface;
    } else {
      map = tracker.update(m, constrained);
      iface = crack_interface(m, map, constrained, min_nodes, opt.crack_opening_m);
    }
    if (iface.size() < 2) throw std::invalid_argument("the body has fewer than 2 unconstrained surface nodes to couple");
    auto mesh_of = [&](const std::vector<int>& nodes, std::vector<fsi::Vec2>& pts, std::vector<double>& vol) {
      pts.resize(nodes.size()), vol.resize(nodes.size());
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        pts[k] = {m.ref_x(nodes[k]), m.ref_y(nodes[k])};  // reference positions: the motion is u
        vol[k] = m.node_volume_m3(nodes[k]);
      }
    };
    participant = setup::make_participant(name, endpoint, dt_s, cfg);
    fsi::Participant& p = *participant;
    std::vector<fsi::Vec2> points;
    std::vector<double> volumes;
    mesh_of(iface, points, volumes);
    p.set_mesh(points, volumes);
    p.initialize();
    if (resumed) p.resume_at(unsigned(restart_window));
    setup::require_window(p, dt_s);
    const unsigned N = p.substeps();
    const double window_s = p.window_length();
    const double t_end = window_s * p.windows();
    const double max_disp = opt.max_displacement_m > 0 ? opt.max_displacement_m : 10.0 * setup::body_extent(m);
    const double frame_dt = opt.frame_interval_s > 0 ? opt.frame_interval_s : t_end / 20.0;

    const auto damage_path = out / (name + "_damage.csv"), fragments_path = out / (name + "_fragments.csv");
    io::CsvWriter csv = resumed ? io::CsvWriter::resume(damage_path, cols, std::uint64_t(resumed->damage_csv_bytes))
                                : io::CsvWriter(damage_path, cols);
    std::vector<double> row(cols.size());
    fracture::FragmentCsv fcsv = resumed ? fracture::FragmentCsv::resume(fragments_path, min_nodes, std::uint64_t(resumed->fragments_csv_bytes))
                                         : fracture::FragmentCsv(fragments_path, min_nodes);
    // The fluid's force on every detached piece over each window (sum of b_i dV_i of its nodes)
    // and its momentum at the window's end: integrated force against momentum change.
    const auto loads_path = out / (name + "_fragment_loads.csv");
    const std::vector<std::string> load_cols{"t_s",        "window",     "fragment_id", "nodes", "mass_kg",     "px_kg_m_s",
                                             "py_kg_m_s",  "fluid_fx_N", "fluid_fy_N",  "x_m",   "y_m",         "rotation_rad"};
    io::CsvWriter lcsv = resumed ? io::CsvWriter::resume(loads_path, load_cols, std::uint64_t(resumed->loads_csv_bytes))
                                 : io::CsvWriter(loads_path, load_cols);
    io::PvdSeries pvd(out, name);
    if (resumed) pvd.resume(resumed->frames);
    auto write_frame = [&] {
      const auto t0 = Clock::now();
      std::vector<double> xy(2 * nn), u(2 * nn), v(2 * nn), frag(nn);
      for (int i = 0; i < nn; ++i) {
        u[2 * i] = m.ux(i), u[2 * i + 1] = m.uy(i);
        v[2 * i] = m.vx(i), v[2 * i + 1] = m.vy(i);
        xy[2 * i] = m.ref_x(i) + u[2 * i], xy[2 * i + 1] = m.ref_y(i) + u[2 * i + 1];
        frag[i] = map.fragments[map.label[i]].id;
      }
      const auto d = m.damage();
      auto path = pvd.next_frame(".vtp");
      io::write_vtp(path, xy, {{"displacement_m", 2, u}, {"velocity_m_s", 2, v}, {"damage", 1, d}, {"fragment", 1, frag}}, m.time_s());
      pvd.add(path, m.time_s());
      output_s += since(t0);
    };

    std::size_t n = iface.size();
    std::vector<double> ux(n), uy(n), vx(n), vy(n), ux0(n), uy0(n);
    std::vector<fsi::Vec2> wu(n), wv(n);
    std::vector<double> load_x(nn, 0.0), load_y(nn, 0.0);  // the window's interface load per node (N/m^3)
    std::vector<double> bx(nn, 0.0), by(nn, 0.0);          // + damping, per step
    std::vector<char> damped(nn, 0);
    auto update_damped = [&] {
      for (int i = 0; i < nn; ++i) damped[i] = damping > 0 && (opt.damp_detached || map.fragments[map.label[i]].anchored);
    };
    update_damped();
    fracture::InterfaceWatch watch;
    PdState checkpoint;
    double next_frame_t = frame_dt;
    if (resumed) {
      watch.restore(resumed->watch);
      next_frame_t = resumed->next_frame_t;
      separation_time_s = resumed->separation_time_s;
      windows_done = long(resumed->windows_done), iterations_total = long(resumed->iterations_total);
      iterations_max = unsigned(resumed->iterations_max);
      interface_updates = int(resumed->interface_updates), fragments_detached = int(resumed->fragments_detached);
      sd["restarted_from_window"] = restart_window;
      std::cerr << name << ": resuming at window " << restart_window << " (t = " << m.time_s() << " s, " << n
                << " interface nodes)\n";
    } else {
      watch.changed(fracture::crack_surface_nodes(m, opt.crack_opening_m));
      write_frame();
    }
    auto save_checkpoint = [&](unsigned window) {
      const auto t0 = Clock::now();
      checkpoint::Writer w;
      setup::save_pd_state(w, m.save_state());
      save_fracture_loop(w, {tracker.saved(), watch.saved(), contact ? contact->saved() : fracture::ShortRangeContact::Saved{},
                             iface, next_frame_t, separation_time_s, windows_done, iterations_total, iterations_max,
                             interface_updates, fragments_detached, std::int64_t(csv.bytes()), std::int64_t(fcsv.bytes()),
                             std::int64_t(lcsv.bytes()), pvd.entries_text()});
      checkpoint::Header h;
      h.scene_hash = scene_hash, h.window = window, h.time = m.time_s(), h.name = name;
      checkpoint::write(checkpoint::file_name(out, name, window), h, w);
      checkpoint::prune(out, name);
      output_s += since(t0);
    };
    // ---- re-announce the interface when cracks changed it (the next window's input is in hand) ----
    auto remesh_if_cracked = [&] {
      if (!(opt.remesh && p.coupling_ongoing() && watch.changed(fracture::crack_surface_nodes(m, opt.crack_opening_m)))) return;
      std::vector<int> next = crack_interface(m, map, constrained, min_nodes, opt.crack_opening_m);
      if (next.size() < 2 || next == iface) return;
      iface = std::move(next);
      n = iface.size();
      mesh_of(iface, points, volumes);
      p.set_mesh(points, volumes);  // MeshUpdate; the coupler re-sends this window's input on it
      ++interface_updates;
      ux.resize(n), uy.resize(n), vx.resize(n), vy.resize(n), ux0.resize(n), uy0.resize(n), wu.resize(n), wv.resize(n);
      std::cerr << name << ": interface re-announced at t = " << fmt(m.time_s()) << " s: " << n << " nodes, "
                << map.detached(min_nodes) << " detached piece(s), " << (m.num_broken_bonds() - bonds_cut) << " bonds broken\n";
    };
    if (resumed) remesh_if_cracked();  // where the uninterrupted run re-announced after its checkpoint
    unsigned step_in_window = 0;
    io::Progress progress(name + ": ", t_end);
    const auto t_coupled = Clock::now();
    while (p.coupling_ongoing()) {
      if (p.requires_writing_checkpoint()) checkpoint = m.save_state();
      if (step_in_window == 0) {
        const auto b = p.read(fsi::fields::body_force_density);  // N/m^3, converted and mapped by the coupler
        if (b.size() != n)
          throw CouplingError("read " + std::to_string(b.size()) + " body forces for " + std::to_string(n) + " interface nodes");
        std::fill(load_x.begin(), load_x.end(), 0.0), std::fill(load_y.begin(), load_y.end(), 0.0);
        for (std::size_t k = 0; k < n; ++k) load_x[iface[k]] = b[k].x, load_y[iface[k]] = b[k].y;
        m.displacement(iface, ux0, uy0);
      }
      const double dt = std::min(dt_s, p.max_time_step());
      const auto t0 = Clock::now();
      // b_i = fluid load + ρ_s g - c_d v_i on the pieces still held (seed eq. 5.1 as a body force)
      for (int i = 0; i < nn; ++i) {
        bx[i] = load_x[i] + gravity_x - (damped[i] ? damping * m.vx(i) : 0.0);
        by[i] = load_y[i] + gravity_y - (damped[i] ? damping * m.vy(i) : 0.0);
      }
      if (contact) {
        contact->step(m, map.label, bx, by, dt);  // Verlet with the contact force at the right positions
      } else {
        m.set_body_force(all_nodes, bx, by);
        m.step(dt);  // seed eq. 2.10, bonds break at s0 (2.8)
      }
      compute_s += since(t0);
      ++step_in_window;
      const bool window_end = step_in_window == N;
      if (window_end) {
        m.displacement(iface, ux, uy);
        if (opt.window_mean_velocity)
          for (std::size_t k = 0; k < n; ++k) vx[k] = (ux[k] - ux0[k]) / window_s, vy[k] = (uy[k] - uy0[k]) / window_s;
        else
          m.velocity(iface, vx, vy);
        for (std::size_t k = 0; k < n; ++k) wu[k] = {ux[k], uy[k]}, wv[k] = {vx[k], vy[k]};
        p.write(fsi::fields::displacements, wu);
        p.write(fsi::fields::velocities, wv);
      }
      const unsigned window = p.window(), iteration = p.iteration();
      p.advance(dt);
      if (!window_end) continue;
      step_in_window = 0;
      if (p.requires_reading_checkpoint()) {  // implicit: the window is repeated
        m.restore_state(checkpoint);
        if (contact) contact->invalidate();
        continue;
      }
      // ---- the window is accepted ----
      const auto t1 = Clock::now();
      ++windows_done;
      iterations_total += iteration + 1;
      iterations_max = std::max(iterations_max, iteration + 1);
      if (windows_done % opt.check_every == 0) m.check_finite(cfg.max_stretch);
      map = tracker.update(m, constrained);
      update_damped();
      const int detached = map.detached(min_nodes);
      if (detached > 0 && fragments_detached == 0) separation_time_s = m.time_s();
      fragments_detached = detached;
      // guard: an intact piece running away means the coupled solution diverged
      double umax = 0;
      for (int i = 0; i < nn; ++i)
        if (map.fragments[map.label[i]].anchored) umax = std::max(umax, std::hypot(m.ux(i), m.uy(i)));
      if (umax > max_disp)
        throw NumericalFailure("the coupled solution diverged in window " + std::to_string(window) + " (t = " + fmt(m.time_s()) +
                               " s): a supported piece moved " + fmt(umax) + " m, more than " + fmt(max_disp) +
                               " m ([structure.coupling] max_displacement_m)");
      fcsv.write(m.time_s(), map);
      double Fx = 0, Fy = 0;
      for (int i = 0; i < nn; ++i) Fx += load_x[i] * m.node_volume_m3(i), Fy += load_y[i] * m.node_volume_m3(i);
      {
        const bool any_anchor = std::any_of(map.fragments.begin(), map.fragments.end(), [](const auto& f) { return f.anchored; });
        std::vector<double> fx(map.fragments.size(), 0.0), fy(map.fragments.size(), 0.0);
        for (int i = 0; i < nn; ++i) fx[map.label[i]] += load_x[i] * m.node_volume_m3(i), fy[map.label[i]] += load_y[i] * m.node_volume_m3(i);
        for (std::size_t k = 0; k < map.fragments.size(); ++k) {
          const auto& f = map.fragments[k];
          if (f.nodes < min_nodes || f.anchored || !any_anchor) continue;
          lcsv.row({m.time_s(), double(window), double(f.id), double(f.nodes), f.mass_kg, f.mass_kg * f.velocity_m_s[0],
                    f.mass_kg * f.velocity_m_s[1], fx[k], fy[k], f.centroid_m[0], f.centroid_m[1], f.rotation_rad});
        }
      }
      const auto dmg = m.damage();
      double dmax = 0, dsum = 0;
      for (double d : dmg) dmax = std::max(dmax, d), dsum += d;
      std::size_t c = 0;
      row[c++] = m.time_s();
      row[c++] = window;
      row[c++] = iteration + 1;
      row[c++] = double(m.num_broken_bonds() - bonds_cut);
      row[c++] = dmax;
      row[c++] = nn > 0 ? dsum / nn : 0.0;
      row[c++] = double(map.fragments.size());
      row[c++] = detached;
      row[c++] = double(n);
      row[c++] = interface_updates;
      row[c++] = contact ? contact->pairs_in_contact() + contact->nodes_on_walls() : 0;
      row[c++] = Fx;
      row[c++] = Fy;
      for (int wn : watch_nodes) row[c++] = m.ux(wn), row[c++] = m.uy(wn);
      csv.row(row);
      if (m.time_s() >= next_frame_t - 1e-9 * window_s) {
        write_frame();
        while (next_frame_t <= m.time_s() + 1e-9 * window_s) next_frame_t += frame_dt;
      }
      output_s += since(t1);
      if (policy.due(p.window(), p.windows()) && p.coupling_ongoing()) save_checkpoint(p.window());
      remesh_if_cracked();
      progress.update(m.time_s(), windows_done);
    }
    coupled_wall_s = since(t_coupled);
    progress.finish(m.time_s(), windows_done);
    if (policy.enabled() && p.window() < p.windows()) save_checkpoint(p.window());  // the coupler's checkpoint stop
    p.finalize();
    write_frame();
  } catch (...) {
    return setup::loop_failure(participant.get(), sd, windows_done, fail);
  }

  // ---- summary ------------------------------------------------------------------------------
  sd["solver"] = "peridynamics";
  sd["coupled"] = true;
  sd["fracture"] = true;
  sd["nodes"] = nn;
  sd["bonds"] = m.num_bonds();
  sd["spacing_m"] = m.dx_m();
  sd["dt_s"] = dt_s;
  sd["critical_stretch"] = m.critical_stretch();
  sd["damping_kg_m3_s"] = damping;
  sd["damp_detached"] = opt.damp_detached;
  sd["precrack_bonds_cut"] = bonds_cut;
  sd["steps"] = m.steps();
  sd["time_s"] = m.time_s();
  sd["windows"] = windows_done;
  sd["interface_updates"] = interface_updates;
  sd["separation_time_s"] = separation_time_s;
  sd["coupling_iterations_mean"] = windows_done > 0 ? double(iterations_total) / double(windows_done) : 0.0;
  sd["coupling_iterations_max"] = iterations_max;
  sd["timing"] = {{"compute_s", compute_s},
                  {"output_s", output_s},
                  {"wait_s", participant->wait_time_s()},
                  {"exchange_s", participant->exchange_time_s()},
                  {"coupled_wall_s", coupled_wall_s}};
  nlohmann::json pieces = nlohmann::json::array();
  for (const auto& f : map.fragments)
    if (f.nodes >= min_nodes && !f.anchored)
      pieces.push_back({{"id", f.id}, {"nodes", f.nodes}, {"mass_kg", f.mass_kg}, {"centroid_m", {f.centroid_m[0], f.centroid_m[1]}},
                        {"velocity_m_s", {f.velocity_m_s[0], f.velocity_m_s[1]}}, {"rotation_rad", f.rotation_rad}});
  sd["detached_pieces"] = pieces;
  auto& h = summary.headline();
  h = nlohmann::json::object();
  h["fragments"] = fragments_detached;
  h["bonds_broken"] = m.num_broken_bonds() - bonds_cut;
  h["interface_updates"] = interface_updates;
  h["max_damage"] = [&] {
    const auto d = m.damage();
    return d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
  }();
  summary.write(out_dir, name, "ok", "", fail.elapsed_s());
  return 0;
}

}  // namespace fsi::structure::adapter
