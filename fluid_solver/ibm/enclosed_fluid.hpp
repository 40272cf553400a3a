// The fluid a closed deformable marker chain encloses, shared out marker by marker.
//
// The direct forcing holds the enclosed fluid to the body's motion, so the markers' force on the
// fluid also accelerates that fluid, and the load on the body is (Uhlmann 2005, eq. 24; Kempe &
// Fröhlich 2012, eq. 29)
//   F_h = −Σ_l F_l ΔV_l + d/dt ∫_V u dV        (per unit ρ_f, nondimensional)
// For a rigid body the integral is one vector (body.cpp, internal_momentum). For a deformable one
// each part of the body carries its own enclosed fluid, so the integral is split by ownership:
// every u and v face point inside the body's outline is given to its nearest marker l (an open
// chain, a solid that ends on a wall or on another body, is closed through its two ends, as
// retract_chain does; a membrane has no inside and must not measure its enclosed fluid),
//   p_l = Σ_{faces owned by l} u_face dx dy_face,
// and marker l's load gains dp_l/dt over the fluid step. The outline is the marker chain pushed
// `outline_offset` outward along its normals (undoing Breugem's retraction of r_d h).
//
// build() is called once per fluid step with that step's markers; momentum() then measures p_l at
// the step's start and end over the same faces, so no state outlives the step (an implicit
// iteration that restores the flow restores everything this needs).
#pragma once
#include <cstddef>
#include <vector>

#include "fsi/fluid/grid.hpp"
#include "ibm/markers.hpp"

namespace fsi::fluid::ibm {

class EnclosedFluid {
 public:
  // The faces inside the outline of the chain `m`, each with its owner marker. Throws
  // std::invalid_argument for fewer than 3 markers (nothing is enclosed).
  void build(const Grid& g, const MarkerSet& m, double outline_offset);
  // p_l (x, y interleaved, 2 per marker), overwritten.
  void momentum(const Field& u, const Field& v, std::vector<double>& p) const;
  // The enclosed area Σ dx dy over the owned faces, per stagger (u faces, v faces): both
  // approximate the outline's area (tests).
  double area_u() const { return area_[0]; }
  double area_v() const { return area_[1]; }
  std::size_t faces() const { return face_.size(); }

 private:
  std::size_t markers_ = 0;
  std::vector<std::size_t> face_;    // index into Field::data
  std::vector<int> owner_;           // marker l
  std::vector<unsigned char> is_v_;  // 0: u face (x momentum), 1: v face (y momentum)
  std::vector<double> volume_;       // dx × dy of the face's control volume
  double area_[2] = {0, 0};
  std::vector<double> px_, py_, cross_;  // outline vertices, one row's crossings (reused)
};

}  // namespace fsi::fluid::ibm
