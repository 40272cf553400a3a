// The immersed-boundary forcing the flow solver calls inside every RK3 substep (forcing.hpp):
// Uhlmann (2005) direct forcing with Breugem (2012) multi-direct forcing, for rigid bodies
// (fixed, prescribed, free) and for deformable marker sets whose positions and velocities are
// set from outside (the structure's surface in a coupled run).
//
// Per substep k, with dt_k = (α_k + β_k)Δt and u* the predicted velocity (seed eq. 3.18):
//   place markers (prescribed: at t_k; free: at the previous substep level)
//   F_l = 0;  repeat s = 1..N_s:   U_l = I u**,  ΔF_l = (U_p(X_l) − U_l)/dt_k,
//                                  F_l += ΔF_l,  u** += dt_k S ΔF_l
//   body load (seed eq. 3.16–3.17): F_h = −Σ F_l ΔV_l + d/dt ∫_Vp u dV,
//                                   T_h = −Σ (X_l − x_c) × F_l ΔV_l + d/dt ∫_Vp r × u dV
//   free bodies: ρ_r V_p (u_c^k − u_c^{k−1}) = dt_k F_h + dt_k (ρ_r − 1) V_p g   (Breugem 2012, eq. 14–15)
// Everything is per unit ρ_f and nondimensional.
#pragma once
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <io/io.hpp>
#include "fsi/fluid/forcing.hpp"
#include "ibm/body.hpp"
#include "ibm/enclosed_fluid.hpp"

namespace fsi::checkpoint {
class Writer;
class Reader;
}  // namespace fsi::checkpoint

namespace fsi::fluid::ibm {

// A numerical failure inside the IBM (non-finite velocity or force, body leaving the domain);
// the participant maps it to exit code 3.
class NumericalError : public ForcingFailure {
 public:
  using ForcingFailure::ForcingFailure;
};

struct Options {
  std::vector<double> dp_probes;            // x1, y1, x2, y2: reports Δp = p(x1,y1) − p(x2,y2)
  std::string csv_name = "fluid_bodies";    // DIR/<csv_name>.csv
  std::string vtp_name = "fluid_markers";   // DIR/<vtp_name>.pvd, frames in DIR/<vtp_name>/
  bool dp_extrapolation = true;             // probes on a body surface: extrapolate from outside
  double stats_window = 0.5;                // unsteady statistics over the last fraction of the run
  // Units of the composite body's `drag` and `lift` (every rigid body plus the coupled surfaces'
  // reaction): N/m and s when the scene gives [fluid.reference] (force ρ_f U0² L0 per metre of
  // depth, time L0/U0), else nondimensional (1).
  double force_unit_N_m = 1.0, time_unit_s = 1.0;
  bool si_units = false;
  // Multi-direct forcing to a slip tolerance instead of a fixed count (0 = each group's own
  // forcing_iterations): iterate until max_l |U_p − I u**|/U_ref ≤ slip_tolerance over every
  // group, at most max_forcing_iterations spreadings.
  double slip_tolerance = 0;
  int max_forcing_iterations = 20;
};

// A deformable marker set driven from outside (the structure's surface, FSI issue).
// API (docs/ibm.md): set_markers() before each fluid step (window) with positions X_l and
// velocities U_l (nondimensional, interleaved x,y); after the step force_on_fluid_nd() holds the
// per-marker force F_l ΔV_l exerted on the fluid, time-averaged over the step's RK3 substeps
// (nondimensional, per unit depth, units ρ_f U0² L0). The load on the structure is its reaction.
class DeformableSurface {
 public:
  DeformableSurface(std::string name, std::span<const double> xy_nd, std::span<const double> volume_nd,
                    bool closed, int forcing_iterations);
  const std::string& name() const { return name_; }
  std::size_t size() const { return group_.m.size(); }
  void set_markers(std::span<const double> xy_nd, std::span<const double> velocity_nd);
  std::span<const double> force_on_fluid_nd() const { return force_step_; }
  std::array<double, 2> total_force_on_fluid_nd() const;
  // Count the fluid the chain encloses in the load (enclosed_fluid.hpp): from then on each step
  // measures dp_l/dt, the rate of change of the enclosed momentum marker l owns. `outline_offset`
  // (nondimensional) is how far the markers sit inside the body's outline (r_d h). An open chain
  // is closed through its ends (a solid on a wall or another body); a membrane must not call this.
  void measure_enclosed_fluid(double outline_offset);
  bool measures_enclosed_fluid() const { return enclosed_on_; }
  // The force whose reaction is the structure's load: F_l ΔV_l − dp_l/dt (Uhlmann 2005, eq. 24),
  // step average; the IBM force itself when the enclosed fluid is not measured.
  std::span<const double> interface_force_nd() const { return enclosed_on_ ? interface_step_ : force_step_; }
  std::array<double, 2> total_interface_force_nd() const;
  std::span<const double> enclosed_momentum_rate_nd() const { return momentum_rate_; }
  double slip_error() const { return group_.slip_error; }
  const MarkerSet& markers() const { return group_.m; }

 private:
  friend class ImmersedBoundary;
  std::string name_;
  MarkerGroup group_;
  std::vector<double> force_acc_, force_step_;  // Σ_k dt_k F_l ΔV_l, and its step average
  double acc_dt_ = 0;
  // The enclosed fluid (off unless measure_enclosed_fluid()): its faces for this step, p_l at the
  // step's start, dp_l/dt over the step, and F_l ΔV_l − dp_l/dt.
  bool enclosed_on_ = false, enclosed_ready_ = false;
  double outline_offset_ = 0;
  EnclosedFluid enclosed_;
  std::vector<double> momentum_start_, momentum_end_, momentum_rate_, interface_step_;
};

struct BodyLoad {
  double fx = 0, fy = 0, torque = 0;  // hydrodynamic load on the body, step average
  double cd = 0, cl = 0;              // 2F/(ρ U² L)
};

class ImmersedBoundary final : public ImmersedForcing {
 public:
  ImmersedBoundary(const Grid& grid, Options options = {});

  RigidBody& add_body(RigidBody body);  // geometry must already be built (build_geometry)
  DeformableSurface& add_surface(std::unique_ptr<DeformableSurface> surface);
  void remove_surfaces();  // every deformable surface (the structure re-meshed: they are rebuilt)
  std::size_t body_count() const { return bodies_.size(); }
  const RigidBody& body(std::size_t i) const { return *bodies_[i]; }
  RigidBody& body(std::size_t i) { return *bodies_[i]; }
  const BodyLoad& load(std::size_t i) const { return loads_[i]; }
  const Options& options() const { return opt_; }
  double slip_error() const;  // max over all markers of |U_p − I u**| after the last forcing
  // The hydrodynamic load on the composite body, step average, nondimensional: Σ over the rigid
  // bodies of their load plus Σ over the deformable surfaces of the reaction −Σ_l (F_l ΔV_l −
  // dp_l/dt) (the enclosed fluid's term only where measured).
  std::array<double, 2> composite_load_nd() const;
  // max and rms of |U_p − I u**|/U_ref over all markers after the last forcing
  double slip_error_relative() const;
  double slip_rms_relative() const;
  void set_output_dir(const std::string& dir);

  // Before a fluid step whose markers are set: the deformable surfaces that measure their
  // enclosed fluid take its faces and its momentum at the step's start from (u, v).
  void begin_step(const Field& u, const Field& v);
  void apply(Field& u_star, Field& v_star, double dt_k, double t_k, int substep) override;
  void end_step(const FlowView& flow) override;
  void write_output(const std::string& out_dir, int frame, const FlowView& flow) override;
  void set_output_units(const OutputUnits& units) override { units_ = units; }
  void add_summary(nlohmann::json& summary) const override;
  double max_body_speed() const override;

  // Checkpoint/restart at a step boundary (docs/reliability.md): the bodies' motion, the
  // summary's time series and the output bookkeeping; restore_state() continues the CSV and the
  // marker series in `out_dir`. Deformable surfaces get their markers from the coupler anew.
  // Defined with the coupled adapter (fluid_solver/adapter/ibm_checkpoint.cpp).
  void save_state(checkpoint::Writer& w) const;
  void restore_state(checkpoint::Reader& r, const std::string& out_dir);

 private:
  void force_groups(Field& u, Field& v, double dt_k, int substep, double t_k);
  void update_body(RigidBody& b, std::size_t index, const Field& u, const Field& v, double dt_k);
  double probe_dp(const Field& p) const;
  double sample_pressure(const Field& p, double x, double y) const;
  double surface_pressure(const Field& p, double x, double y) const;
  void open_csv(const std::string& dir);

  const Grid& grid_;
  Options opt_;
  std::vector<std::unique_ptr<RigidBody>> bodies_;
  std::vector<std::unique_ptr<DeformableSurface>> surfaces_;
  std::vector<MarkerGroup*> groups_;
  std::vector<std::array<double, 3>> acc_;  // Σ_k dt_k (F_h, T_h) per body
  double acc_dt_ = 0;
  std::vector<BodyLoad> loads_;
  // Time series for the summary.
  std::vector<double> t_series_, dp_series_;
  std::vector<std::vector<double>> cd_series_, cl_series_;
  std::vector<double> drag_series_, lift_series_;  // composite_load_nd() per step
  double dp_last_ = 0;
  long steps_ = 0;
  double slip_max_run_ = 0;
  // Time averages over the run of the per-step max and rms relative slip, and the forcing
  // iterations used per substep (fixed, or set by the slip tolerance).
  double slip_rel_sum_ = 0, slip_rms_sum_ = 0, slip_rel_max_run_ = 0;
  long forcing_iterations_sum_ = 0, forcing_calls_ = 0;
  int forcing_iterations_max_ = 0;
  io::CsvWriter csv_;
  std::vector<std::vector<double>> pending_rows_;
  std::vector<double> row_;
  io::PvdSeries vtp_;
  OutputUnits units_;
};

}  // namespace fsi::fluid::ibm
