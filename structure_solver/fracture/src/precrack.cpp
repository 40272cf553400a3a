#include "fsi/fracture/precrack.hpp"

#include <algorithm>
#include <cmath>

namespace fsi::fracture {

bool bond_crosses(const CrackSegment& c, double px, double py, double qx, double qy) {
  const double ax = c.from_m[0], ay = c.from_m[1], bx = c.to_m[0], by = c.to_m[1];
  const double dx = bx - ax, dy = by - ay;
  // Signed side of the crack line (cross product (B − A) × (P − A)).
  const double sp = dx * (py - ay) - dy * (px - ax);
  const double sq = dx * (qy - ay) - dy * (qx - ax);
  if ((sp >= 0) == (sq >= 0)) return false;
  // Crossing point of the line PQ with AB, as the parameter t ∈ [0, 1] along A → B.
  const double ex = qx - px, ey = qy - py;
  const double den = ex * dy - ey * dx;  // ≠ 0 since P and Q lie on different sides
  const double t = (ex * (py - ay) - ey * (px - ax)) / den;
  return t >= 0.0 && t <= 1.0;
}

long long cut_bonds_crossing(structure::PdModel& model, std::span<const CrackSegment> cracks, bool free_surfaces) {
  if (cracks.empty()) return 0;
  const long long cut = model.break_bonds([&](int i, int j) {
    const double px = model.ref_x(i), py = model.ref_y(i), qx = model.ref_x(j), qy = model.ref_y(j);
    return std::any_of(cracks.begin(), cracks.end(), [&](const CrackSegment& c) { return bond_crosses(c, px, py, qx, qy); });
  });
  if (cut > 0 && free_surfaces) model.rebuild_surface_correction();
  return cut;
}

}  // namespace fsi::fracture
