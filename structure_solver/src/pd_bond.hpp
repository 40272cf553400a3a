// One bond's step in a force sweep, shared by the PMB kernel (pd_model.cpp) and the LPS family
// sums (pd_lps.cpp). Private to the library: called inside their `#pragma omp simd` loops, so it
// must inline (the loops vectorise with it, bench/structure checks the cost per bond).
#pragma once
#include <algorithm>
#include <cstdint>

namespace fsi::structure {

// Bond breaking (seed §2, critical stretch): with Fracture a bond breaks for good once
// |ξ+η|² > crit_r2 = (|ξ|(1 + s0))², i.e. s > s0 (never in compression, s0 > 0); `intact` is
// updated. Returns μ: 1 for an intact bond, 0 for a broken one.
// Blow-up check (PdModel::set_stretch_limit): r2_max, r2_min track the extreme |ξ+η|² of the
// intact bonds; a broken one counts as at rest, |ξ|² = rest_r2.
template <bool Fracture>
[[gnu::always_inline]] inline double bond_survives_and_track(std::uint8_t& intact, double r2, double crit_r2, double rest_r2,
                                                             double& r2_max, double& r2_min) {
  double mu;
  if constexpr (Fracture) {
    const std::uint8_t keep = intact & std::uint8_t(r2 <= crit_r2);
    intact = keep;
    mu = keep;
  } else {
    mu = intact;
  }
  const double q = mu != 0 ? r2 : rest_r2;
  r2_max = std::max(r2_max, q);
  r2_min = std::min(r2_min, q);
  return mu;
}

}  // namespace fsi::structure
