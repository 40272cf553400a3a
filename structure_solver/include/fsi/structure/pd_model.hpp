// Bond-based peridynamics (PMB) on a regular lattice, 1D chain or 2D (plane stress / plane strain).
// No messaging: the structure participant's adapter, the coupled adapter and the tests drive it.
//
// Equations (seed-summary §1, the document's numbering):
//   stretch          s = (|ξ+η| − |ξ|)/|ξ|                                  (2.5)
//   PMB bond force   f = c s μ (ξ+η)/|ξ+η|, μ ∈ {0, 1} irreversible       (2.7–2.8)
//   discrete motion  ρ ü_i = Σ_j f(η, ξ) β_ij ΔV_j + b_i − c_d u̇_i         (2.10), (5.1)
//   partial volume   β(|ξ|) = 1, (δ + Δx/2 − |ξ|)/Δx, 0                    (2.19)
//   micromodulus     plane strain 48E/(5π δ³ t), plane stress 9E/(π δ³ t), 1D 2E/(A δ²)   (2.9)
//
// Storage. The nodes live on an nx × ny lattice (x fastest; absent sites carry no intact bond).
// A bond joins site g and site g + offset_k for one of the K half-family offsets (a, b) with b > 0,
// or b = 0 and a > 0, so each bond is stored exactly once: one byte μ per (offset, site) in a
// contiguous array per offset. Geometry (|ξ|, β, c) is per offset. The force kernel streams over
// sites for each offset, which vectorises and touches memory in order.
//
// Node ids in this public API are compact (0 … num_nodes()−1, present sites only, ordered by site).
// Units: SI throughout; force densities in N/m³, displacements in m, velocities in m/s.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "fsi/structure/geometry.hpp"
#include "fsi/structure/pd_lps.hpp"

namespace fsi::structure {

enum class Dimension { chain_1d, plane_stress, plane_strain };
enum class Integrator { velocity_verlet, rk3_low_storage };
// energy: Madenci & Oterkus 2014 (two uniform extensions, bulk calibrated for the lattice's Cauchy
// ratio); tensor: every node's full discrete elasticity tensor equals the continuum's (2D; 1D uses
// energy). See pd_surface_tensor.cpp.
enum class SurfaceCorrectionMethod { energy, tensor };
// The constitutive model on the lattice: bond-based PMB (pd_model.cpp) or the ordinary state-based
// linear peridynamic solid (pd_lps.hpp), which takes any Poisson ratio.
enum class MaterialModel { pmb, lps };
MaterialModel material_model_from_name(const std::string& name);  // "pmb", "lps"
std::string name_of(MaterialModel m);
SurfaceCorrectionMethod surface_correction_method_from_name(const std::string& name);  // "energy", "tensor"
std::string name_of(SurfaceCorrectionMethod m);

Dimension dimension_from_name(const std::string& name);   // "1d", "plane_stress", "plane_strain"
Integrator integrator_from_name(const std::string& name); // "verlet", "rk3"
std::string name_of(Dimension d);
std::string name_of(Integrator i);
std::vector<std::string> integrator_names();

struct PdConfig {
  MaterialModel model = MaterialModel::pmb;
  Dimension dimension = Dimension::plane_stress;
  Lattice lattice;                 // from lattice_from_shape / lattice_from_points
  double horizon_factor = 3.0;     // m: δ = m Δx
  double youngs_modulus_Pa = 0;
  double poisson_ratio = 0.25;     // LPS only (PMB's follows from the lattice: PdModel::poisson_ratio())
  double density_kg_m3 = 0;
  double thickness_m = 1.0;        // 2D: node volume ΔV = Δx² t
  double area_m2 = 1.0;            // 1D: node volume ΔV = A Δx
  bool fracture = false;           // false: the stretch check is skipped entirely
  double critical_stretch = 0;     // s0; if 0 and fracture, from fracture_energy_J_m2
  double fracture_energy_J_m2 = 0; // G0
  double damping_kg_m3_s = 0;      // c_d of seed eq. 5.1: the term −c_d u̇ in N/m³
  Integrator integrator = Integrator::velocity_verlet;
  // Surface correction (energy method, Madenci & Oterkus 2014, §4.3): each bond's micromodulus is
  // scaled so every node's strain energy under uniform extension in x and in y equals the
  // continuum value. Cures the softening of nodes within δ of a free surface and the discrete
  // family's bulk error. Costs one float per bond.
  bool surface_correction = true;
  SurfaceCorrectionMethod surface_correction_method = SurfaceCorrectionMethod::energy;
  int threads = 0;                 // OpenMP threads for the force loop; 0: the OpenMP default
};

// Surface (boundary) nodes: present nodes missing at least one of their 8 lattice neighbours
// (2 in 1D), with unit outward normals. For a rectangular body `outline` lists the boundary nodes
// once each, counter-clockwise from the lower-left corner, so markers can be placed along it.
struct SurfaceNodes {
  std::vector<int> nodes;
  std::vector<double> normal_x, normal_y;
  std::vector<int> outline;  // empty unless the body is a full rectangle
};

// Everything a rollback needs (implicit coupling restores the state at the start of a window).
struct PdState {
  double time_s = 0;
  long steps = 0;
  std::vector<double> ux, uy, vx, vy, ax, ay, rhs_prev_u_x, rhs_prev_u_y, rhs_prev_v_x, rhs_prev_v_y;
  std::vector<std::vector<std::uint8_t>> intact;
  bool accel_valid = false;
};

class PdModel {
 public:
  explicit PdModel(const PdConfig& config);

  // ---- geometry ------------------------------------------------------------------------------
  int num_nodes() const { return int(site_of_.size()); }
  long long num_bonds() const { return bonds_initial_; }   // bonds at start (each counted once)
  long long num_broken_bonds() const;
  double dx_m() const { return lat_.dx_m; }
  double horizon_m() const { return delta_; }
  double micromodulus() const { return c_; }               // N/m⁶ (2D, per the node volume convention)
  double critical_stretch() const { return s0_; }
  double node_volume_m3(int node) const { return dV_; }    // Δx² t (2D) or A Δx (1D)
  double ref_x(int node) const { return x0_[site_of_[node]]; }
  double ref_y(int node) const { return y0_[site_of_[node]]; }
  // The model's Poisson ratio: 1/3 plane stress, 1/4 plane strain (0 in 1D); with the surface
  // correction, the discrete family's own (0.317 plane stress at m = 3).
  double poisson_ratio() const;
  double lattice_cauchy_ratio() const;                      // C12/C11 of the discrete family
  // Tensor surface correction: nodes that could not match all five moments (corners: even moments or a scalar).
  long surface_scalar_nodes() const { return surface_scalar_nodes_; }
  const PdConfig& config() const { return cfg_; }
  const LpsKernel* lps() const { return lps_.get(); }  // null for PMB
  double body_force_x(int node) const { return bx_[site_of_[node]]; }  // N/m³
  double body_force_y(int node) const { return by_[site_of_[node]]; }
  // Nodes whose reference position lies in the box [lo, hi] (inclusive), or in a disk.
  std::vector<int> nodes_in_box(const double lo[2], const double hi[2]) const;
  std::vector<int> nodes_in_disk(const double c[2], double r) const;
  int nearest_node(double x, double y) const;
  SurfaceNodes surface_nodes() const;
  std::size_t bytes_held() const;  // memory of the model's arrays

  // ---- boundary conditions and loads ---------------------------------------------------------
  // Constrain components (x, y) of `nodes`: u(t) = u_start + v (t − t_apply). Clamp: u = 0, v = 0.
  void clamp(std::span<const int> nodes);
  // Clamp by an antisymmetric extension across the plane x = plane_x_m: each node of `nodes` (in
  // the constraint layer behind the face) takes u(x, y) = −u(2 plane_x − x, y) and the same for
  // u̇, so the displacement passes through zero at the face with a continuous slope instead of
  // staying zero over the whole layer (the zero layer makes the clamp soft at first order in δ/L:
  // docs/structure.md, Study). The mirror site must be a free node of the body.
  void clamp_antisymmetric(std::span<const int> nodes, double plane_x_m);
  void prescribe_displacement(std::span<const int> nodes, bool fix_x, bool fix_y, double ux_m, double uy_m);
  void prescribe_velocity(std::span<const int> nodes, bool fix_x, bool fix_y, double vx_m_s, double vy_m_s);
  // External body-force density b_i (N/m³). The coupler sets these on the interface nodes.
  void set_body_force(int node, double bx_N_m3, double by_N_m3);
  void set_body_force(std::span<const int> nodes, std::span<const double> bx_N_m3, std::span<const double> by_N_m3);
  void add_body_force(std::span<const int> nodes, double bx_N_m3, double by_N_m3);
  void clear_body_force();
  // Initial fields (call before stepping): a function of the reference position.
  void set_displacement(const std::function<void(double x, double y, double& ux, double& uy)>& u);
  void set_velocity(const std::function<void(double x, double y, double& vx, double& vy)>& v);

  // ---- time stepping -------------------------------------------------------------------------
  double stable_dt_silling_askari() const;  // sqrt(2ρ / Σ_j c β ΔV_j/|ξ|), bulk node (Silling & Askari 2005)
  double stable_dt_simple() const;          // |ξ|_min / sqrt(E/ρ) (the document, §2)
  double stable_dt() const;                 // the smaller of the two
  // The integrator's own limit, 2/ω_max (Verlet) or √3/ω_max (RK3), ω_max² the largest eigenvalue
  // of the linearised K/ρ with the constraints, by power iteration (pd_stability.cpp; computed once,
  // then cached). 1.7–2.8× stable_dt() on δ = 3Δx lattices: what a scene's dt_s is checked against.
  double stable_dt_spectral() const;
  void step(double dt_s);                   // one step of the configured integrator
  double time_s() const { return time_; }
  long steps() const { return steps_; }

  // Adaptive dynamic relaxation (Kilic & Madenci 2010) towards the static solution with the current
  // loads. One call = one iteration with unit fictitious step; returns the relative residual
  // |F_int + b| / |b| (or |F_int + b| if b = 0) at the start of the iteration.
  double relax_step();
  void reset_relaxation() { adr_started_ = false; }
  // Linear static solution K u = b (small displacements) with the PMB tangent stiffness at the
  // reference configuration and the current constraints and loads, by sparse LDLᵀ. 2D, no
  // fracture. The geometric nonlinearity of eq. 2.5 is dropped (bond rotations), so it agrees with
  // relax_step's solution only while the rotations are small (the cantilever: to 1e-4).
  void solve_linear_static();

  // ---- state queries -------------------------------------------------------------------------
  double ux(int n) const { return ux_[site_of_[n]]; }
  double uy(int n) const { return uy_[site_of_[n]]; }
  double vx(int n) const { return vx_[site_of_[n]]; }
  double vy(int n) const { return vy_[site_of_[n]]; }
  void displacement(std::span<const int> nodes, std::span<double> ux_m, std::span<double> uy_m) const;
  void velocity(std::span<const int> nodes, std::span<double> vx_m_s, std::span<double> vy_m_s) const;
  std::vector<double> damage() const;      // per node: broken fraction of its initial bonds
  double kinetic_energy_J() const;
  double strain_energy_J() const;          // Σ_bonds ½ c s² |ξ| β ΔV_i ΔV_j (bonds intact)
  // Internal force density (N/m³) at the current displacement, per node; for tests and output.
  void internal_force(std::vector<double>& fx, std::vector<double>& fy);

  PdState save_state() const;
  void restore_state(const PdState& s);

  // The numerical-failure check: throws NumericalFailure naming step, node and field.
  void check_finite(double max_stretch_allowed = 1.0) const;
  // The per-step blow-up check fused into the force kernel and the integrators: every force
  // evaluation counts the intact bonds with |s| > max_stretch (or a non-finite length), every step
  // probes u and v for NaN/Inf; step() then throws through check_finite() at the first bad step.
  // 0 switches it off. Default 1.0 (RunConfig::max_stretch).
  void set_stretch_limit(double max_stretch);
  double stretch_limit() const { return stretch_limit_; }

 private:
  friend class LpsKernel;
  std::shared_ptr<LpsKernel> lps_;  // the LPS force kernel (MaterialModel::lps), else null
  struct Offset {
    int a, b;         // lattice offset
    long shift;       // a + b nx
    double length;    // |ξ|
    double beta;      // eq. 2.19
    double xi_x, xi_y; // reference bond vector ξ (m)
    double coef_A;    // c β ΔV / |ξ|    (force density per unit (ξ+η), bond at rest)
    double coef_B;    // c β ΔV
    double crit_r2;   // (|ξ| (1 + s0))²
    double over_r2, under_r2;  // |ξ+η|² beyond (|ξ|(1 ± s_max))²: an exploding stretch
  };
  template <bool Fracture, bool Corrected> void force_kernel_impl();
  void force_kernel();
  void build_surface_correction();
  void build_surface_correction_tensor();   // pd_surface_tensor.cpp
  void compute_accel();                 // a = (f_int + b − c_d v)/ρ, constrained rows per BCs
  void apply_constraints(double t);
  void verlet_step(double dt);
  void rk3_step(double dt);
  void constrain(std::span<const int> nodes, bool fx, bool fy, double u0x, double u0y, double vx, double vy, bool keep_current);

  PdConfig cfg_;
  Lattice lat_;
  int ns_ = 0;                        // number of lattice sites
  std::vector<int> site_of_;          // node id → site
  std::vector<int> node_of_;          // site → node id or −1
  std::vector<double> x0_, y0_;       // reference positions per site
  std::vector<double> ux_, uy_, vx_, vy_, ax_, ay_, fx_, fy_, bx_, by_;
  std::vector<Offset> off_;
  std::vector<std::vector<std::uint8_t>> intact_;  // [offset][site]
  std::vector<std::vector<float>> corr_;           // [offset][site] surface correction, empty if off
  double max_row_stiffness_ = 0;                  // max over sites of Σ_j G c β ΔV_j/|ξ|
  std::vector<int> bonds0_;           // initial bonds per site (both directions)
  long long bonds_initial_ = 0;
  // constraints
  std::vector<int> c_site_;
  std::vector<std::uint8_t> c_fix_x_, c_fix_y_;
  std::vector<double> c_u0x_, c_u0y_, c_vx_, c_vy_, c_t0_;
  std::vector<int> mirror_site_, mirror_of_;  // antisymmetric clamp: u[site] = −u[of]
  // RK3 previous-stage right-hand sides
  std::vector<double> ru_x_, ru_y_, rv_x_, rv_y_;
  // ADR state
  bool adr_started_ = false;
  std::vector<double> adr_fprev_x_, adr_fprev_y_;
  std::vector<std::uint8_t> adr_fixed_x_, adr_fixed_y_;
  double lambda_ = 0;                 // fictitious density (Kilic & Madenci 2010, eq. 21)
  mutable double spectral_lambda_ = 0;  // cached ω_max² of K/ρ (pd_stability.cpp), 0: not yet
  double max_eigenvalue_per_density() const;
  std::vector<std::vector<double>> thread_fx_, thread_fy_;
  double c_ = 0, delta_ = 0, dV_ = 0, s0_ = 0;
  double time_ = 0;
  long steps_ = 0;
  bool accel_valid_ = false;
  double stretch_limit_ = 1.0;
  long surface_scalar_nodes_ = 0;
  long blowup_flags_ = 0;             // bonds over the stretch limit / non-finite values seen this step

 public:
  // ---- bond access (structure_solver/fracture: pre-cracks, fragments) ------------------------
  // Calls f(i, j, intact) once for every bond present at start (i, j node ids).
  void for_each_bond(const std::function<void(int i, int j, bool intact)>& f) const;
  // Breaks for good every intact bond (i, j) with cut(i, j) true; returns how many it broke.
  long long break_bonds(const std::function<bool(int i, int j)>& cut);
  // Recomputes the surface correction from the bonds intact now (pre-cracks cut at set-up are free
  // surfaces like the body's own), with the stable-step and relaxation bounds that depend on it.
  void rebuild_surface_correction();
};

class NumericalFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace fsi::structure
