// Pre-cracks: straight segments across which every bond is cut before the run starts.
//
// A bond (i, j) is cut when its reference segment X_i–X_j crosses the crack segment A–B. The test
// is half-open so that a node lying exactly on the crack line counts as on its left (positive)
// side: a crack along a lattice row is then still cut consistently. SI units (metres).
#pragma once
#include <span>

#include "fsi/structure/pd_model.hpp"

namespace fsi::fracture {

struct CrackSegment {
  double from_m[2]{0, 0};
  double to_m[2]{0, 0};
};

// True when the segment P–Q crosses the crack segment A–B: P and Q on different sides of the
// line AB (side(P) ≥ 0 > side(Q) or the reverse) and the crossing point within A–B (inclusive).
bool bond_crosses(const CrackSegment& crack, double px, double py, double qx, double qy);

// Cuts every intact bond of `model` that crosses one of `cracks`; returns the number cut. With
// `free_surfaces`, the crack faces are then treated as free surfaces by the model's surface
// correction (PdModel::rebuild_surface_correction), like the body's outline: the nodes along the
// faces keep their bulk stiffness instead of the softening of missing bonds.
long long cut_bonds_crossing(structure::PdModel& model, std::span<const CrackSegment> cracks, bool free_surfaces = true);

}  // namespace fsi::fracture
