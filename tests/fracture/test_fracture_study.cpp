// Study-size checks (label `study`, about a minute): δ-convergence of the Griffith failure stress
// at m = 4 over n_a = 8, 16, 32 (δ/a = 0.47, 0.24, 0.12), each within 10% of LEFM with Tada's
// finite-width factor (plane stress, E′ = E), and the changes shrinking with δ.
#include <gtest/gtest.h>

#include <cmath>

#include "fsi/fracture/validation.hpp"

using namespace fsi::fracture;

TEST(Griffith, FailureStressConvergesInDeltaWithinTenPercentOfLefm) {
  double ratio[3];
  const int cells[3] = {8, 16, 32};
  for (int k = 0; k < 3; ++k) {
    CentreCrackPlate p;
    p.horizon_factor = 4;
    p.crack_cells = cells[k];
    const auto r = run_griffith(p);
    ratio[k] = r.failure_Pa / r.lefm_tada_Pa;
    EXPECT_NEAR(ratio[k], 1.0, 0.10) << "n_a = " << cells[k];
    EXPECT_GE(r.failure_Pa, r.first_break_Pa * 0.999);
  }
  EXPECT_LT(std::abs(ratio[2] - ratio[1]), std::abs(ratio[1] - ratio[0]));
}
