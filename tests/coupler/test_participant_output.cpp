// The participant's output path (values written straight into the pooled WindowDone): the last
// write of a window wins, a field written in an earlier window only is sent again unchanged,
// refused (non-finite) values are never sent, and the coupler's fused conversion gives what the
// unit routines give, window after window.
#include <gtest/gtest.h>

#include <functional>
#include <thread>

#include "core/coupler.hpp"
#include "core/pass_pool.hpp"
#include "core/units.hpp"
#include "participant/participant.hpp"

using namespace fsi;

namespace {

constexpr std::size_t kN = 5;
constexpr double L0 = 0.01, U0 = 0.02, rho = 1000, dt_nd = 3.0;
const UnitSystem fluid_units = UnitSystem::nondimensional(L0, U0, rho);

std::vector<Vec2> line(std::size_t n, double scale) {
  std::vector<Vec2> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = {double(i) * 1e-3 / scale, 0.0};
  return p;
}

// One coupled run of `windows` windows: `structure_window(p, k)` writes the structure's output of
// window k, `fluid_window(p, k)` reads the fluid's input of window k and writes its forces.
// With `coupler_error`, a failing run is expected: the coupler's error lands there.
void run(unsigned windows, const std::function<void(Participant&, unsigned)>& structure_window,
         const std::function<void(Participant&, unsigned)>& fluid_window, std::string* coupler_error = nullptr,
         std::size_t n = kN) {
  coupler::CouplerConfig cfg;
  cfg.endpoint = "tcp://127.0.0.1:*";
  cfg.windows = windows;
  cfg.window_timeout_s = 10;
  coupler::Coupler c(cfg);
  const std::string ep = c.endpoint();
  std::thread ct([&] {
    try {
      c.run();
    } catch (const std::exception& e) {
      if (coupler_error) *coupler_error = e.what();
      else ADD_FAILURE() << "coupler: " << e.what();
    }
  });
  std::thread st([&] {
    try {
      Participant s("structure", ep);
      s.set_role(Role::Structure);
      s.set_units(UnitSystem::si());
      s.set_time_step(dt_nd * L0 / U0);
      s.set_mesh(line(n, 1.0), std::vector<double>(n, 2e-6));
      s.initialize();
      for (unsigned k = 0; s.coupling_ongoing(); ++k) {
        structure_window(s, k);
        s.advance(s.max_time_step());
      }
      s.finalize();
    } catch (const std::exception& e) {
      if (!coupler_error) ADD_FAILURE() << "structure: " << e.what();
    }
  });
  try {
    Participant f("fluid", ep);
    f.set_role(Role::Fluid);
    f.set_units(fluid_units);
    f.set_time_step(dt_nd);
    f.set_mesh(line(n, L0), std::vector<double>(n, 1.0));
    f.initialize();
    for (unsigned k = 0; f.coupling_ongoing(); ++k) {
      fluid_window(f, k);
      f.advance(dt_nd);
    }
    f.finalize();
  } catch (const std::exception& e) {
    if (!coupler_error) ADD_FAILURE() << "fluid: " << e.what();
  }
  st.join();
  ct.join();
}

std::vector<Vec2> filled(double a, double b, std::size_t n = kN) {
  std::vector<Vec2> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = {a * double(i + 1), b};
  return v;
}

}  // namespace

TEST(ParticipantOutput, AFieldWrittenOnceIsSentAgainInLaterWindows) {
  const auto u = filled(1e-4, -2e-5), v = filled(3e-3, 1e-3);
  std::vector<std::vector<Vec2>> seen;  // the fluid's displacements, windows 1..
  run(
      4,
      [&](Participant& s, unsigned k) {
        if (k == 0) s.write(fields::displacements, u);  // never written again
        s.write(fields::velocities, k == 0 ? v : filled(double(k), 0));
      },
      [&](Participant& f, unsigned k) {
        auto d = f.read(fields::displacements);
        if (k >= 1) seen.emplace_back(d.begin(), d.end());
        f.write(fields::marker_forces, filled(1, 1));
      });
  ASSERT_EQ(seen.size(), 3u);
  std::vector<Vec2> expected(kN);
  coupler::units::displacements_from_si(fluid_units, u, expected);  // dX_l = u_i / L0
  for (const auto& d : seen)
    for (std::size_t i = 0; i < kN; ++i) {
      EXPECT_EQ(d[i].x, expected[i].x) << i;
      EXPECT_EQ(d[i].y, expected[i].y) << i;
    }
}

TEST(ParticipantOutput, TheLastWriteOfAWindowWinsAndMatchesTheUnitRoutines) {
  std::vector<std::vector<Vec2>> bfd;  // what the structure read, windows 1..
  run(
      3,
      [&](Participant& s, unsigned k) {
        auto b = s.read(fields::body_force_density);
        if (k >= 1) bfd.emplace_back(b.begin(), b.end());
        s.write(fields::displacements, filled(0, 0));
        s.write(fields::velocities, filled(0, 0));
      },
      [&](Participant& f, unsigned k) {
        f.write(fields::marker_forces, filled(99, 99));  // overwritten below
        f.write(fields::marker_forces, filled(double(k + 1), -1));
      });
  ASSERT_EQ(bfd.size(), 2u);
  for (unsigned k = 0; k < 2; ++k) {
    std::vector<Vec2> F(kN), b(kN);
    coupler::units::reaction_forces_N(fluid_units, 1.0, filled(double(k + 2), -1), F);  // window k+1 runs on the fluid's window k+1
    coupler::units::body_force_density(UnitSystem::si(), 1.0, F, std::vector<double>(kN, 2e-6), b);
    for (std::size_t i = 0; i < kN; ++i) {
      EXPECT_EQ(bfd[k][i].x, b[i].x) << k << " " << i;
      EXPECT_EQ(bfd[k][i].y, b[i].y) << k << " " << i;
    }
  }
}

TEST(ParticipantOutput, RefusedValuesAreNeverSent) {
  std::vector<Vec2> window1;
  bool refused = false;
  run(
      2,
      [&](Participant& s, unsigned k) {
        auto b = s.read(fields::body_force_density);
        if (k == 1) window1.assign(b.begin(), b.end());
        s.write(fields::displacements, filled(0, 0));
        s.write(fields::velocities, filled(0, 0));
      },
      [&](Participant& f, unsigned k) {
        if (k == 0) {
          f.write(fields::marker_forces, filled(1, 1));
          return;
        }
        f.write(fields::marker_forces, filled(5, 5));
        auto bad = filled(2, 2);
        bad[3].y = std::nan("");
        try {
          f.write(fields::marker_forces, bad);
        } catch (const proto::ProtocolError& e) {
          refused = std::string(e.what()).find("marker_forces[3].y") != std::string::npos;
        }
      });
  EXPECT_TRUE(refused) << "write() names the non-finite value";
  ASSERT_EQ(window1.size(), kN);
  // the fluid's window 1 output after the refused write: its window 0 values, all finite
  std::vector<Vec2> F(kN), b(kN);
  coupler::units::reaction_forces_N(fluid_units, 1.0, filled(1, 1), F);
  coupler::units::body_force_density(UnitSystem::si(), 1.0, F, std::vector<double>(kN, 2e-6), b);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_EQ(window1[i].x, b[i].x) << i;
    EXPECT_EQ(window1[i].y, b[i].y) << i;
  }
}

TEST(ParticipantOutput, ARefusedFirstWriteLeavesTheFieldUnwritten) {
  std::string error;
  bool refused = false, local = false;
  run(
      2,
      [&](Participant& s, unsigned) {
        s.write(fields::displacements, filled(0, 0));
        s.write(fields::velocities, filled(0, 0));
      },
      [&](Participant& f, unsigned) {
        f.write(fields::marker_forces, filled(1, 1));
        auto bad = filled(2, 2);
        bad[0].x = INFINITY;
        try {
          f.write(fields::marker_forces, bad);
        } catch (const proto::ProtocolError&) {
          refused = true;
        }
        try {
          f.advance(dt_nd);  // ends window 0 with nothing valid to send
        } catch (const CouplingError& e) {
          local = std::string(e.what()).find("'marker_forces' was never written") != std::string::npos;
          throw;
        }
      },
      &error);
  EXPECT_TRUE(refused);
  EXPECT_TRUE(local) << "the participant stops itself before sending";
  EXPECT_NE(error.find("fluid"), std::string::npos) << error;
}

// From coupler::PassPool::kMinPoints points on the coupler converts on two threads (halves of the
// force pass, displacements and velocities side by side): the values are those of the unit
// routines, bit for bit, in both directions.
TEST(ParticipantOutput, LargeMeshesConvertedOnTwoThreadsMatchTheUnitRoutines) {
  const std::size_t n = coupler::PassPool::kMinPoints + 3;
  const auto u = filled(1e-7, -2e-5, n), v = filled(3e-6, 1e-3, n);
  std::vector<Vec2> disp, vel, bfd;
  run(
      2,
      [&](Participant& s, unsigned k) {
        if (k == 1) {
          auto b = s.read(fields::body_force_density);
          bfd.assign(b.begin(), b.end());
        }
        s.write(fields::displacements, u);
        s.write(fields::velocities, v);
      },
      [&](Participant& f, unsigned k) {
        if (k == 1) {
          auto d = f.read(fields::displacements), w = f.read(fields::velocities);
          disp.assign(d.begin(), d.end()), vel.assign(w.begin(), w.end());
        }
        f.write(fields::marker_forces, filled(0.5, -0.25, n));
      },
      nullptr, n);
  ASSERT_EQ(disp.size(), n);
  ASSERT_EQ(vel.size(), n);
  ASSERT_EQ(bfd.size(), n);
  std::vector<Vec2> ed(n), ev(n), F(n), eb(n);
  coupler::units::displacements_from_si(fluid_units, u, ed);
  coupler::units::velocities_from_si(fluid_units, v, ev);
  coupler::units::reaction_forces_N(fluid_units, 1.0, filled(0.5, -0.25, n), F);
  coupler::units::body_force_density(UnitSystem::si(), 1.0, F, std::vector<double>(n, 2e-6), eb);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(disp[i].x, ed[i].x) << i;
    ASSERT_EQ(disp[i].y, ed[i].y) << i;
    ASSERT_EQ(vel[i].x, ev[i].x) << i;
    ASSERT_EQ(vel[i].y, ev[i].y) << i;
    ASSERT_EQ(bfd[i].x, eb[i].x) << i;
    ASSERT_EQ(bfd[i].y, eb[i].y) << i;
  }
}
