// Validation studies of issue 9 (scripts/study_fracture.sh runs them and plots):
//   fracture_study griffith --cells 8 16 32 --csv docs/fracture-griffith.csv
//   fracture_study sneddon  --cells 10 20  --csv docs/fracture-sneddon.csv --profile docs/fracture-sneddon-profile.csv
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "fsi/fracture/validation.hpp"

using namespace fsi::fracture;

int main(int argc, char** argv) {
  CLI::App app{"fracture validation studies (mode-I Griffith plate, Sneddon pressurised crack)"};
  app.require_subcommand(1);
  std::vector<int> cells{8, 16, 32};
  std::string csv, profile;
  CentreCrackPlate plate, splate;  // Griffith: b/a = 3, h/b = 2; Sneddon: b/a = 7, h/b = 1
  splate.b_over_a = 7.0;
  splate.h_over_b = 1.0;
  GriffithOptions gopt;
  double pressure = 1e6, tol = 1e-7;
  auto* gr = app.add_subcommand("griffith", "pre-cracked plate under remote tension: failure stress vs LEFM");
  auto* sn = app.add_subcommand("sneddon", "static crack under internal pressure: opening vs Sneddon");
  for (auto [s, p] : {std::pair{gr, &plate}, std::pair{sn, &splate}}) {
    s->add_option("--cells", cells, "crack half-length in cells n_a (a = (n_a + 1/2) dx), one run each");
    s->add_option("--csv", csv, "append one row per run to this CSV");
    s->add_option("--m", p->horizon_factor, "horizon factor m = delta/dx");
    s->add_option("--threads", p->threads, "OpenMP threads of the force loop (0: model default)");
    s->add_flag("!--uncorrected-faces", p->crack_faces_corrected, "leave the pre-crack faces out of the surface correction");
    s->add_option("--b-over-a", p->b_over_a, "plate half-width / crack half-length");
    s->add_option("--h-over-b", p->h_over_b, "plate half-height / half-width");
  }
  gr->add_option("--step", gopt.step_ratio, "load ratio between levels");
  gr->add_option("--bisections", gopt.bisections, "bisections of the failure bracket");
  gr->add_option("--tol", gopt.tolerance, "ADR relative residual per level");
  sn->add_option("--pressure", pressure, "crack-face pressure p (Pa)");
  sn->add_option("--tol", tol, "ADR relative residual");
  sn->add_option("--profile", profile, "write the opening profile of the finest run to this CSV");
  CLI11_PARSE(app, argc, argv);

  auto open_csv = [&](const std::string& header) {
    const bool fresh = !std::filesystem::exists(csv);
    auto* f = new std::ofstream(csv, std::ios::app);
    if (fresh) *f << header << "\n";
    return std::unique_ptr<std::ofstream>(f);
  };
  gopt.log = [](const std::string& s) { std::cerr << s << std::endl; };
  if (*gr) {
    std::unique_ptr<std::ofstream> out;
    if (!csv.empty())
      out = open_csv("n_a,m,dx_m,delta_m,a_m,b_m,h_m,nodes,bonds,s0,first_break_Pa,failure_Pa,bracket_lo_Pa,bracket_hi_Pa,"
                     "lefm_feddersen_Pa,lefm_tada_Pa,failure_over_tada,failure_over_feddersen,iterations,wall_s");
    for (int na : cells) {
      plate.crack_cells = na;
      std::cerr << "griffith n_a = " << na << std::endl;
      const auto r = run_griffith(plate, gopt);
      std::printf("n_a %3d  dx %.4g m  delta/a %.4f  nodes %d  sigma_f %.5g Pa [%.5g, %.5g]  LEFM(Tada) %.5g  ratio %.4f  "
                  "(Feddersen %.4f)  first break %.4f LEFM  %ld it  %.1f s\n",
                  na, r.dx_m, r.horizon_m / r.a_m, r.nodes, r.failure_Pa, r.bracket_lo_Pa, r.bracket_hi_Pa, r.lefm_tada_Pa,
                  r.failure_Pa / r.lefm_tada_Pa, r.failure_Pa / r.lefm_feddersen_Pa, r.first_break_Pa / r.lefm_tada_Pa,
                  r.total_iterations, r.wall_s);
      std::fflush(stdout);
      if (out) {
        *out << na << "," << plate.horizon_factor << "," << r.dx_m << "," << r.horizon_m << "," << r.a_m << "," << r.b_m << ","
             << r.h_m << "," << r.nodes << "," << r.bonds << "," << r.critical_stretch << "," << r.first_break_Pa << ","
             << r.failure_Pa << "," << r.bracket_lo_Pa << "," << r.bracket_hi_Pa << "," << r.lefm_feddersen_Pa << ","
             << r.lefm_tada_Pa << "," << r.failure_Pa / r.lefm_tada_Pa << "," << r.failure_Pa / r.lefm_feddersen_Pa << ","
             << r.total_iterations << "," << r.wall_s << "\n";
        out->flush();
      }
    }
  }
  if (*sn) {
    std::unique_ptr<std::ofstream> out;
    if (!csv.empty())
      out = open_csv("n_a,m,dx_m,a_m,b_m,h_m,nodes,pressure_Pa,opening_mid_m,sneddon_mid_m,tada_mid_m,ratio_sneddon,"
                     "ratio_tada,iterations,residual,wall_s");
    SneddonResult last;
    for (int na : cells) {
      splate.crack_cells = na;
      const auto r = run_sneddon(splate, pressure, tol);
      std::printf("n_a %3d  dx %.4g m  nodes %d  w(0) %.6g m  Sneddon %.6g (ratio %.4f)  Tada finite width %.6g (ratio %.4f)  "
                  "%ld it, residual %.2g  %.1f s\n",
                  na, r.dx_m, r.nodes, r.opening_mid_m, r.sneddon_mid_m, r.opening_mid_m / r.sneddon_mid_m, r.tada_mid_m,
                  r.opening_mid_m / r.tada_mid_m, r.iterations, r.residual, r.wall_s);
      std::fflush(stdout);
      if (out) {
        *out << na << "," << splate.horizon_factor << "," << r.dx_m << "," << r.a_m << "," << r.b_m << "," << r.h_m << ","
             << r.nodes << "," << r.pressure_Pa << "," << r.opening_mid_m << "," << r.sneddon_mid_m << "," << r.tada_mid_m << ","
             << r.opening_mid_m / r.sneddon_mid_m << "," << r.opening_mid_m / r.tada_mid_m << "," << r.iterations << ","
             << r.residual << "," << r.wall_s << "\n";
        out->flush();
      }
      last = r;
    }
    if (!profile.empty()) {
      std::ofstream f(profile);
      f << "x_m,opening_m,sneddon_m\n";
      for (std::size_t k = 0; k < last.x_m.size(); ++k)
        f << last.x_m[k] << "," << last.opening_m[k] << ","
          << sneddon_opening_m(last.pressure_Pa, last.plate.youngs_modulus_Pa, last.a_m, last.x_m[k]) << "\n";
    }
  }
  return 0;
}
