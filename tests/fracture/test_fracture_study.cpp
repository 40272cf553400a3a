// Study-size check (label `study`, minutes): the pre-cracked plate under remote tension fails
// within 10% of the Griffith/LEFM stress with Tada's finite-width factor (plane stress, E′ = E).
#include <gtest/gtest.h>

#include "fsi/fracture/validation.hpp"

using namespace fsi::fracture;

TEST(Griffith, CentreCrackFailsNearLefmStress) {
  CentreCrackPlate p;
  p.crack_cells = 16;
  const auto r = run_griffith(p);
  EXPECT_GT(r.failure_Pa, r.first_break_Pa * 0.999);  // fails at or after the first bond breaks
  EXPECT_NEAR(r.failure_Pa / r.lefm_tada_Pa, 1.0, 0.10);
}
