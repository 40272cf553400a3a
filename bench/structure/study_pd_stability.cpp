// The explicit step's stability limits of the demo flap and the Turek–Hron flag (docs/structure.md,
// "Stability"): the Silling–Askari bound, the wave-speed bound and the lattice's own 2/ω_max.
//   build/bin/study_pd_stability
#include <cstdio>
#include "fsi/structure/pd_model.hpp"
#include "fsi/structure/geometry.hpp"
using namespace fsi::structure;
int main() {
  auto flap = [](bool lps, bool sc, Integrator integ) {
    PdConfig c; c.dimension = Dimension::plane_strain;
    Primitive q; q.min_m[0]=0.015; q.min_m[1]=-1.5e-4; q.max_m[0]=0.016; q.max_m[1]=0.01;
    c.lattice = lattice_from_shape(Shape{{q}}, 5e-5, false);
    c.youngs_modulus_Pa = 7340; c.density_kg_m3 = 2440; c.thickness_m = 1; c.surface_correction = sc; c.integrator = integ;
    if (lps) c.model = MaterialModel::lps, c.poisson_ratio = 0.4;
    PdModel m(c);
    std::printf("| demo flap 20 x 200, %s%s, %s | %.4g | %.4g | %.4g | %.2f |\n", lps ? "LPS nu 0.4" : "PMB", sc ? " + surface correction" : "", integ == Integrator::rk3_low_storage ? "RK3" : "Verlet",
       m.stable_dt_silling_askari(), m.stable_dt_simple(), m.stable_dt_spectral(), m.stable_dt_spectral() / m.stable_dt());
  };
  flap(false, true, Integrator::velocity_verlet); flap(false, false, Integrator::velocity_verlet); flap(false, true, Integrator::rk3_low_storage);
  flap(true, true, Integrator::velocity_verlet);
  PdConfig c; c.dimension = Dimension::plane_strain; Primitive q; q.min_m[0]=0.2425; q.min_m[1]=0.19; q.max_m[0]=0.6; q.max_m[1]=0.21;
  c.lattice = lattice_from_shape(Shape{{q}}, 0.0025, false); c.youngs_modulus_Pa = 5.6e6; c.density_kg_m3 = 1000; c.thickness_m = 1;
  c.model = MaterialModel::lps; c.poisson_ratio = 0.4; PdModel m(c);
  std::printf("| Turek-Hron FSI3 flag, dx 2.5 mm, LPS nu 0.4, Verlet | %.4g | %.4g | %.4g | %.2f |\n", m.stable_dt_silling_askari(), m.stable_dt_simple(), m.stable_dt_spectral(), m.stable_dt_spectral()/m.stable_dt());
}
