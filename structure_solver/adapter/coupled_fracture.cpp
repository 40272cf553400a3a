// The hooks of a body that breaks in the coupled peridynamics loop (body_hooks.hpp,
// docs/fracture.md "Coupled fracture"), chosen when the scene asks for fracture:
//   - bond breaking (critical stretch s0 from G0 or given), pre-cracks, contact, fragments;
//   - the interface is the surface including crack faces (fracture::crack_surface_nodes) of every
//     piece of at least [structure.fragments] min_nodes nodes, minus the constrained nodes, ordered
//     along the surface without stepping across a crack; when it changes, it is announced at the
//     start of the next window (after the window was accepted) with a MeshUpdate;
//   - a detached piece is a free body: no support, loaded only by the fluid (and contact); the
//     damping c_d of seed eq. 5.1 acts on the pieces still held by a support (option);
//   - per accepted window: damage and fragment rows in CSV, the fluid force on each detached piece.
#include "fsi/structure/coupled_fracture.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <unordered_set>

#include <fsi/fracture/contact.hpp>
#include <fsi/fracture/crack_surface.hpp>
#include <fsi/fracture/fragment_output.hpp>
#include <fsi/fracture/fragments.hpp>
#include <fsi/fracture/scene_setup.hpp>

#include "body_hooks.hpp"
#include "fsi/structure/interface.hpp"
#include "setup.hpp"

namespace fsi::structure::adapter {

namespace {

using setup::fmt;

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

// Lattice-neighbour bonds that are broken, as keys i * n + j (i < j): the walk along the surface
// must not step across them.
std::unordered_set<long long> broken_neighbour_bonds(const PdModel& m) {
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


class FractureHooks final : public BodyHooks {
 public:
  void read_options(const scene::Table& c) override {
    c.string_or("load_hold", "constant", {"constant"});  // the window's load is held over its sub-steps
    remesh_ = c.boolean_or("remesh", true);                // re-announce the interface when cracks change it
    damp_detached_ = c.boolean_or("damp_detached", false);  // c_d (seed eq. 5.1) on detached pieces too
    // crack faces are wetted once open wider than this (~ the fluid's h/2)
    crack_opening_m_ = c.number_or("crack_opening_m", 0.0, scene::Range::non_negative());
    // fictitious mass/damping and the surface filter are not available with fracture
  }
  void read_scene(const scene::Table& st) override { fs_ = fracture::read_scene(st); }  // precrack, contact, fragments

  // The damping of seed eq. 5.1 is applied here, per piece: detached pieces move freely.
  void adjust(const scene::Table& st, RunConfig& cfg) override {
    if (fs_.contact && cfg.pd.integrator != Integrator::velocity_verlet)
      st.fail("integrator", "contact needs the velocity-Verlet step: set integrator = \"verlet\"");
    damping_ = cfg.pd.damping_kg_m3_s;
    cfg.pd.damping_kg_m3_s = 0;
    gravity_x_ = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[0], gravity_y_ = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[1];
  }
  void set_up(const scene::Table& st, PdModel& m, std::span<const int> constrained) override {
    bonds_cut_ = fracture::apply_scene(st, m).bonds_cut;  // gravity joins the coupler's load in step()
    constrained_.assign(constrained.begin(), constrained.end());
    if (fs_.contact) contact_.emplace(m, *fs_.contact);
  }
  double stable_dt_s(const PdModel& m) const override { return contact_ ? contact_->stable_dt(m) : m.stable_dt(); }
  double stability_limit_dt_s(const PdModel& m) const override { return contact_ ? contact_->stable_dt(m) : m.stable_dt_spectral(); }
  std::string stable_dt_limit() const override { return contact_ ? "bonds and contact springs" : "2/ω_max of the lattice"; }

  // ---- checkpoint/restart (docs/reliability.md "Checkpoint/restart") ----
  // Besides the model's state (setup.hpp save_pd_state: displacements, velocities, accelerations,
  // the bond flags that hold the cracks): the fragment tracker (ids, unwrapped rotations, per-node
  // ids), the crack surface the next comparison is against, the contact's b_n carried into the
  // next step (empty: no contact), the interface the coupler has, the counters, the CSVs' lengths.
  // A checkpoint is written after a window was accepted and before the interface is re-announced
  // for the next one (the coupler's checkpoint of that window has the old interface too): the
  // restarted run sends the interface of the checkpoint in its Hello and then re-announces it
  // exactly where the uninterrupted run did.
  LoopRecord restore(checkpoint::Reader& r, PdModel& m) override {
    const int num_nodes = m.num_nodes();
    LoopRecord loop;
    fracture::FragmentTracker::Saved tracker;
    tracker.ids = node_ids(r, "tracker.ids", num_nodes);  // a fragment's id is its smallest node
    tracker.rotations = r.numbers("tracker.rotations", tracker.ids.size());
    tracker.label_id = node_ids(r, "tracker.label_id", num_nodes, std::size_t(num_nodes));
    tracker_.restore(tracker);
    fracture::InterfaceWatch::Saved watch;
    watch.last = node_ids(r, "watch.last", num_nodes);
    watch.first = r.integer("watch.first") != 0;
    watch.updates = int(r.integer("watch.updates"));
    watch_.restore(watch);
    const std::size_t nc = contact_ ? std::size_t(num_nodes) : 0;
    fracture::ShortRangeContact::Saved contact;
    contact.bx_N_m3 = r.numbers("contact.bx"), contact.by_N_m3 = r.numbers("contact.by");
    contact.primed = r.integer("contact.primed") != 0;
    if (contact.primed && (contact.bx_N_m3.size() != nc || contact.by_N_m3.size() != nc))
      r.fail("written for a run " + std::string(contact_ ? "without" : "with") + " [structure.contact]");
    iface_ = node_ids(r, "iface", num_nodes);
    if (iface_.size() < 2) r.fail("field 'iface' holds fewer than 2 interface nodes");
    loop.next_frame_t = r.number("next_frame_t"), separation_time_s_ = r.number("separation_time_s");
    loop.windows_done = r.integer("windows_done"), loop.iterations_total = r.integer("iterations_total");
    loop.iterations_max = r.integer("iterations_max"), interface_updates_ = int(r.integer("interface_updates"));
    fragments_detached_ = int(r.integer("fragments_detached"));
    csv_bytes_[0] = r.integer("damage_csv_bytes"), csv_bytes_[1] = r.integer("fragments_csv_bytes");
    csv_bytes_[2] = r.integer("loads_csv_bytes");
    loop.frames = r.text("frames");
    r.finish();
    if (contact_) contact_->restore(m, contact);  // after the model: b_n goes back into it
    return loop;
  }

  void save(checkpoint::Writer& w, const PdModel&, const LoopRecord& loop) const override {
    const auto tracker = tracker_.saved();
    w.integers("tracker.ids", as_int64(tracker.ids));
    w.numbers("tracker.rotations", tracker.rotations);
    w.integers("tracker.label_id", as_int64(tracker.label_id));
    const auto watch = watch_.saved();
    w.integers("watch.last", as_int64(watch.last));
    w.integer("watch.first", watch.first);
    w.integer("watch.updates", watch.updates);
    const auto contact = contact_ ? contact_->saved() : fracture::ShortRangeContact::Saved{};
    w.numbers("contact.bx", contact.bx_N_m3), w.numbers("contact.by", contact.by_N_m3);
    w.integer("contact.primed", contact.primed);
    w.integers("iface", as_int64(iface_));
    w.number("next_frame_t", loop.next_frame_t), w.number("separation_time_s", separation_time_s_);
    w.integer("windows_done", loop.windows_done), w.integer("iterations_total", loop.iterations_total);
    w.integer("iterations_max", loop.iterations_max), w.integer("interface_updates", interface_updates_);
    w.integer("fragments_detached", fragments_detached_);
    w.integer("damage_csv_bytes", std::int64_t(csv_->bytes())), w.integer("fragments_csv_bytes", std::int64_t(fcsv_->bytes()));
    w.integer("loads_csv_bytes", std::int64_t(lcsv_->bytes()));
    w.text("frames", loop.frames);
  }

  // the map of the checkpoint's window and the interface the coupler has, or the first ones
  void initialize(const PdModel& m, std::span<const int>, bool resumed) override {
    if (resumed) {
      map_ = tracker_.last_map(m, constrained_);
    } else {
      map_ = tracker_.update(m, constrained_);
      iface_ = crack_interface(m, map_, constrained_, fs_.min_nodes, crack_opening_m_);
    }
    if (iface_.size() < 2) throw std::invalid_argument("the body has fewer than 2 unconstrained surface nodes to couple");
  }
  const std::vector<int>& interface() const override { return iface_; }

  void start(const PdModel& m, const LoopContext& lc) override {
    name_ = lc.name;
    check_every_ = lc.opt.check_every;
    max_stretch_ = lc.cfg.max_stretch;
    // the divergence guard on intact pieces; by default 10 x the body's extent
    max_disp_m_ = lc.opt.max_displacement_m > 0 ? lc.opt.max_displacement_m : 10.0 * setup::body_extent(m);
    const int nn = m.num_nodes();
    std::vector<std::string> cols{"t_s", "window", "iterations", "bonds_broken", "max_damage", "mean_damage", "fragments",
                                  "detached", "interface_nodes", "interface_updates", "contact_pairs", "load_x_N", "load_y_N"};
    probes_ = setup::watch_points(m, lc.cfg, lc.opt.tip_watch, cols).probes;
    const auto damage_path = lc.out / (lc.name + "_damage.csv"), fragments_path = lc.out / (lc.name + "_fragments.csv");
    csv_.emplace(lc.resumed ? io::CsvWriter::resume(damage_path, cols, std::uint64_t(csv_bytes_[0])) : io::CsvWriter(damage_path, cols));
    row_.resize(cols.size());
    fcsv_.emplace(lc.resumed ? fracture::FragmentCsv::resume(fragments_path, fs_.min_nodes, std::uint64_t(csv_bytes_[1]))
                             : fracture::FragmentCsv(fragments_path, fs_.min_nodes));
    // The fluid's force on every detached piece over each window (sum of b_i dV_i of its nodes)
    // and its momentum at the window's end: integrated force against momentum change.
    const auto loads_path = lc.out / (lc.name + "_fragment_loads.csv");
    const std::vector<std::string> load_cols{"t_s",        "window",     "fragment_id", "nodes", "mass_kg",     "px_kg_m_s",
                                             "py_kg_m_s",  "fluid_fx_N", "fluid_fy_N",  "x_m",   "y_m",         "rotation_rad"};
    lcsv_.emplace(lc.resumed ? io::CsvWriter::resume(loads_path, load_cols, std::uint64_t(csv_bytes_[2]))
                             : io::CsvWriter(loads_path, load_cols));
    load_x_.assign(nn, 0.0), load_y_.assign(nn, 0.0), bx_.assign(nn, 0.0), by_.assign(nn, 0.0);
    damped_.assign(nn, 0);
    all_nodes_.resize(nn);
    for (int k = 0; k < nn; ++k) all_nodes_[k] = k;
    update_damped();
    if (!lc.resumed) watch_.changed(fracture::crack_surface_nodes(m, crack_opening_m_));
  }
  std::string resume_note() const override { return ", " + std::to_string(iface_.size()) + " interface nodes"; }

  void read_load(const PdModel&, std::span<const fsi::Vec2> b) override {
    std::fill(load_x_.begin(), load_x_.end(), 0.0), std::fill(load_y_.begin(), load_y_.end(), 0.0);
    for (std::size_t k = 0; k < iface_.size(); ++k) load_x_[iface_[k]] = b[k].x, load_y_[iface_[k]] = b[k].y;
  }

  // b_i = fluid load + ρ_s g - c_d v_i on the pieces still held (seed eq. 5.1 as a body force)
  void step(PdModel& m, double dt_s, double) override {
    for (int i = 0; i < m.num_nodes(); ++i) {
      bx_[i] = load_x_[i] + gravity_x_ - (damped_[i] ? damping_ * m.vx(i) : 0.0);
      by_[i] = load_y_[i] + gravity_y_ - (damped_[i] ? damping_ * m.vy(i) : 0.0);
    }
    if (contact_) {
      contact_->step(m, map_.label, bx_, by_, dt_s);  // Verlet with the contact force at the right positions
    } else {
      m.set_body_force(all_nodes_, bx_, by_);
      m.step(dt_s);  // seed eq. 2.10, bonds break at s0 (2.8)
    }
  }
  void on_window_repeated() override {
    if (contact_) contact_->invalidate();
  }

  void after_window(PdModel& m, const AcceptedWindow& w) override {
    const int nn = m.num_nodes(), min_nodes = fs_.min_nodes;
    if (w.windows_done % check_every_ == 0) m.check_finite(max_stretch_);
    map_ = tracker_.update(m, constrained_);
    update_damped();
    const int detached = map_.detached(min_nodes);
    if (detached > 0 && fragments_detached_ == 0) separation_time_s_ = m.time_s();
    fragments_detached_ = detached;
    // guard: an intact piece running away means the coupled solution diverged
    double umax = 0;
    for (int i = 0; i < nn; ++i)
      if (map_.fragments[map_.label[i]].anchored) umax = std::max(umax, std::hypot(m.ux(i), m.uy(i)));
    if (umax > max_disp_m_)
      throw NumericalFailure("the coupled solution diverged in window " + std::to_string(w.window) + " (t = " + fmt(m.time_s()) +
                             " s): a supported piece moved " + fmt(umax) + " m, more than " + fmt(max_disp_m_) +
                             " m ([structure.coupling] max_displacement_m)");
    fcsv_->write(m.time_s(), map_);
    double Fx = 0, Fy = 0;
    for (int i = 0; i < nn; ++i) Fx += load_x_[i] * m.node_volume_m3(i), Fy += load_y_[i] * m.node_volume_m3(i);
    write_fragment_loads(m, w.window);
    const auto dmg = m.damage();
    double dmax = 0, dsum = 0;
    for (double d : dmg) dmax = std::max(dmax, d), dsum += d;
    std::size_t c = 0;
    row_[c++] = m.time_s();
    row_[c++] = w.window;
    row_[c++] = w.iterations;
    row_[c++] = double(m.num_broken_bonds() - bonds_cut_);
    row_[c++] = dmax;
    row_[c++] = nn > 0 ? dsum / nn : 0.0;
    row_[c++] = double(map_.fragments.size());
    row_[c++] = detached;
    row_[c++] = double(iface_.size());
    row_[c++] = interface_updates_;
    row_[c++] = contact_ ? contact_->pairs_in_contact() + contact_->nodes_on_walls() : 0;
    row_[c++] = Fx;
    row_[c++] = Fy;
    // u at the requested point (WatchProbe); the fit weights are over the reference lattice, so a
    // crack within 2Δx of the point mixes both sides' displacements
    for (const auto& p : probes_) {
      const auto u = p.displacement_m(m);
      row_[c++] = u[0], row_[c++] = u[1];
    }
    csv_->row(row_);
  }

  // ---- re-announce the interface when cracks changed it (the next window's input is in hand) ----
  bool remesh(const PdModel& m, fsi::Participant& p) override {
    if (!(remesh_ && p.coupling_ongoing() && watch_.changed(fracture::crack_surface_nodes(m, crack_opening_m_)))) return false;
    std::vector<int> next = crack_interface(m, map_, constrained_, fs_.min_nodes, crack_opening_m_);
    if (next.size() < 2 || next == iface_) return false;
    iface_ = std::move(next);
    ++interface_updates_;
    std::cerr << name_ << ": interface re-announced at t = " << fmt(m.time_s()) << " s: " << iface_.size() << " nodes, "
              << map_.detached(fs_.min_nodes) << " detached piece(s), " << (m.num_broken_bonds() - bonds_cut_)
              << " bonds broken\n";
    return true;
  }

  void frame_fields(const PdModel& m, std::vector<double>& frag, std::vector<io::VtkArray>& fields) const override {
    frag.resize(m.num_nodes());
    for (int i = 0; i < m.num_nodes(); ++i) frag[i] = map_.fragments[map_.label[i]].id;
    fields.push_back({"fragment", 1, frag});
  }

  void summarize(const PdModel& m, const RunConfig&, nlohmann::json& sd, nlohmann::json& h) const override {
    sd["fracture"] = true;
    sd["critical_stretch"] = m.critical_stretch();
    sd["damping_kg_m3_s"] = damping_;
    sd["damp_detached"] = damp_detached_;
    sd["precrack_bonds_cut"] = bonds_cut_;
    sd["interface_updates"] = interface_updates_;
    sd["separation_time_s"] = separation_time_s_;
    nlohmann::json pieces = nlohmann::json::array();
    for (const auto& f : map_.fragments)
      if (f.nodes >= fs_.min_nodes && !f.anchored)
        pieces.push_back({{"id", f.id}, {"nodes", f.nodes}, {"mass_kg", f.mass_kg}, {"centroid_m", {f.centroid_m[0], f.centroid_m[1]}},
                          {"velocity_m_s", {f.velocity_m_s[0], f.velocity_m_s[1]}}, {"rotation_rad", f.rotation_rad}});
    sd["detached_pieces"] = pieces;
    h["fragments"] = fragments_detached_;
    h["bonds_broken"] = m.num_broken_bonds() - bonds_cut_;
    h["interface_updates"] = interface_updates_;
  }

 private:
  void update_damped() {
    for (std::size_t i = 0; i < damped_.size(); ++i)
      damped_[i] = damping_ > 0 && (damp_detached_ || map_.fragments[map_.label[i]].anchored);
  }
  // the fluid's force on each detached piece and its momentum, a row per piece
  void write_fragment_loads(const PdModel& m, unsigned window) {
    const bool any_anchor = std::any_of(map_.fragments.begin(), map_.fragments.end(), [](const auto& f) { return f.anchored; });
    std::vector<double> fx(map_.fragments.size(), 0.0), fy(map_.fragments.size(), 0.0);
    for (int i = 0; i < m.num_nodes(); ++i)
      fx[map_.label[i]] += load_x_[i] * m.node_volume_m3(i), fy[map_.label[i]] += load_y_[i] * m.node_volume_m3(i);
    for (std::size_t k = 0; k < map_.fragments.size(); ++k) {
      const auto& f = map_.fragments[k];
      if (f.nodes < fs_.min_nodes || f.anchored || !any_anchor) continue;
      lcsv_->row({m.time_s(), double(window), double(f.id), double(f.nodes), f.mass_kg, f.mass_kg * f.velocity_m_s[0],
                  f.mass_kg * f.velocity_m_s[1], fx[k], fy[k], f.centroid_m[0], f.centroid_m[1], f.rotation_rad});
    }
  }

  bool remesh_ = true, damp_detached_ = false;
  double crack_opening_m_ = 0;
  fracture::FractureScene fs_;
  double damping_ = 0, gravity_x_ = 0, gravity_y_ = 0;  // c_d (N s/m^4) and ρ_s g (N/m^3)
  long long bonds_cut_ = 0;
  std::vector<int> constrained_, iface_;
  std::optional<fracture::ShortRangeContact> contact_;
  fracture::FragmentTracker tracker_;
  fracture::FragmentMap map_;
  fracture::InterfaceWatch watch_;
  std::int64_t csv_bytes_[3] = {0, 0, 0};  // damage, fragments, fragment loads (restart)
  std::optional<io::CsvWriter> csv_, lcsv_;
  std::optional<fracture::FragmentCsv> fcsv_;
  std::vector<double> row_, load_x_, load_y_, bx_, by_;  // the window's interface load per node (N/m^3); + damping
  std::vector<char> damped_;
  std::vector<WatchProbe> probes_;
  std::vector<int> all_nodes_;
  int interface_updates_ = 0, fragments_detached_ = 0;
  double separation_time_s_ = -1;
  double max_disp_m_ = 0, max_stretch_ = 0;
  long check_every_ = 1;
  std::string name_;
};

}  // namespace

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

bool scene_asks_for_fracture(const scene::Scene& sc) {
  const auto* raw = sc.raw()["structure"].as_table();
  if (!raw) return false;
  for (const auto& k : fracture::scene_keys())
    if (raw->contains(k)) return true;
  if (const auto* f = (*raw)["fracture"].as_table()) return (*f)["enabled"].value_or(true);
  return false;
}

std::unique_ptr<BodyHooks> make_fracture_hooks() { return std::make_unique<FractureHooks>(); }

}  // namespace fsi::structure::adapter
