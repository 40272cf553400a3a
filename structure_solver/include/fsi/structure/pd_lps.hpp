// The linear peridynamic solid (LPS), an ordinary state-based model, on PdModel's lattice and bond
// storage (PdConfig::model = MaterialModel::lps). Unlike bond-based PMB it takes any Poisson ratio.
//
// Equations (Silling, Epton, Weckner, Xu & Askari 2007, §15; the 2D forms of Le, Silling & Bobaru
// 2014, eqs. 11–20; docs/structure.md "Linear peridynamic solid"):
//   extension        e = |ξ+η| − |ξ|                                   (objective: rotations give e = 0)
//   weighted volume  m_i = Σ_j ω |ξ|² β ΔV_j                            (on the family actually present)
//   deviatoric ext.  e^d = e − θ_i |ξ|/2
//   energy density   W_i = (κ'/2) θ_i² + (α_i/2) Σ_j ω (e^d)² β ΔV_j,   α_i = 8μ/m_i
// κ' is the 2D bulk modulus: plane strain κ' = λ + μ = E/(2(1+ν)(1−2ν)), plane stress
// κ' = E/(2(1−ν)); μ = E/(2(1+ν)). The weighted volume computed on each node's actual family
// (intact bonds, partial volumes β) is the model's surface correction; broken bonds leave it.
//
// Dilatation. The LPS's θ_i = (2/m_i) Σ_j ω |ξ| e β ΔV_j is exact only on a family symmetric about
// the node: within δ of a free surface it overestimates θ under uniaxial stress by up to a factor
// 2 at ν = 0.4 (κ' = 5μ), which stiffens a thin plate in bending, and the error does not fall with
// Δx at fixed δ/Δx faster than the surface layer's share (measured: CSM1 tip 15 % stiff at h/Δx = 10).
// Here θ_i = det F_i − 1 with the family's deformation gradient F_i = (Σ_j ω (ξ+η)⊗ξ β ΔV_j) K_i⁻¹,
// K_i = Σ_j ω ξ⊗ξ β ΔV_j (the shape tensor of correspondence models, Silling et al. 2007 §18), which is
// exact for every linear displacement field at every node, surfaces included, and objective
// (det R = 1). The energy W_i keeps the LPS form, so its force is
//   L_i = Σ_j ω β ΔV_j [ (t_ij + t_ji) (ξ+η)/|ξ+η| + (G_i + G_j) ξ ],
//   t_ij = α_i e^d_ij,  G_i = C_i cof(F_i) K_i⁻¹,  C_i = ∂W_i/∂θ_i = κ'θ_i − (α_i/2) Σ_j ω e^d |ξ| β ΔV_j,
// pairwise (Newton's third law), with no net moment (Σ_j G_i ξ ⊗ (ξ+η) ω β ΔV = C_i det F_i I is
// symmetric). In the bulk of a symmetric family the two dilatations agree to first order in strain.
// The deviatoric bond term penalises every non-affine mode, so no stabilisation is needed.
//
// Lattice quadrature. The family of a square lattice has square, not circular, symmetry: its second
// moments are isotropic but Σ ω|ξ|²β cos 4φ ≠ 0, so the two shear moduli of the deviatoric energy
// would differ. The influence function ω(ξ) = 1 + γ cos 4φ with γ = −Σ|ξ|²β cos 4φ / Σ|ξ|²β cos² 4φ
// (sums over the bulk family) restores Σ ω|ξ|²β cos 4φ = 0, and with it the exact isotropic elastic
// tensor at interior nodes (tests/structure/test_lps.cpp).
#pragma once
#include <vector>

namespace fsi::structure {

class PdModel;

class LpsKernel {
 public:
  explicit LpsKernel(const PdModel& model);
  // Internal force density (N/m³) into the model's force arrays; breaks bonds beyond the critical
  // stretch (PdConfig::fracture). Returns the blow-up flags (bonds over the stretch limit).
  long forces(PdModel& model);
  // Per node (compact ids): strain energy density W_i (J/m³) at the current displacement.
  std::vector<double> strain_energy_density_J_m3(const PdModel& model) const;
  double strain_energy_J(const PdModel& model) const;
  // Half the Gershgorin row sum of the linearised stiffness (N/m⁴ per unit mass: the PMB analogue
  // is Σ_j c β ΔV/|ξ|), max over the nodes: sets the stable step and the ADR fictitious density.
  double max_row_stiffness(const PdModel& model) const;
  double bulk_modulus_2d_Pa() const { return kappa_; }
  double shear_modulus_Pa() const { return mu_; }
  double influence_gamma() const { return gamma_; }

 private:
  template <bool Fracture> long forces_impl(PdModel& model);
  template <bool Fracture> long family_sums(PdModel& model);
  void weighted_volume(const PdModel& model, std::vector<double>& m) const;  // per site, intact bonds
  // f(offset, b_ij = ω β ΔV, g, h) for every intact bond (sites g, h = g + shift), in storage order
  template <class F>
  void for_each_intact_bond(const PdModel& model, F&& f) const;
  double kappa_ = 0, mu_ = 0, gamma_ = 0;
  std::vector<double> omega_;                // per offset: ω (1 + γ cos 4φ)
  std::vector<double> m_bulk_;               // per site, reference (surface_correction = false: bulk value)
  bool actual_family_ = true;                // m_i from the intact bonds (the surface correction)
  // per site scratch: m, θ, P = −αθ/2, Q = α; S = Σ ω|ξ|e βΔV, K, A (F = A K⁻¹), G = C cof(F) K⁻¹
  std::vector<double> m_, theta_, P_, Q_, S_, k11_, k12_, k22_, a11_, a12_, a21_, a22_, g11_, g12_, g21_, g22_;
};

}  // namespace fsi::structure
