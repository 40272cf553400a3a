#include <gtest/gtest.h>

#include <scene/scene.hpp>

#include "fsi/acceleration/acceleration.hpp"

namespace fa = fsi::acceleration;
using fsi::scene::Scene;

TEST(AccelerationScene, ReadsSettingsAndRefusesTypos) {
  const Scene s = Scene::parse(
      "[a]\ntype = \"aitken\"\nrelaxation = 0.3\nreused_windows = 4\nmax_columns = 30\n"
      "filter = \"QR1\"\nfilter_limit = 1e-3\n");
  const auto set = fa::read_scene(s.root().sub("a"));
  EXPECT_EQ(set.type, "aitken");
  EXPECT_EQ(set.options.relaxation, 0.3);
  EXPECT_EQ(set.options.reused_windows, 4);
  EXPECT_EQ(set.options.max_columns, 30);
  EXPECT_EQ(set.options.filter, fa::Filter::qr1);
  EXPECT_EQ(set.options.filter_limit, 1e-3);
  const auto def = fa::read_scene(Scene::parse("[a]\n").root().sub("a"));
  EXPECT_EQ(def.type, "iqn-ils");
  EXPECT_EQ(def.options.filter, fa::Filter::qr2);
  for (const char* bad : {"type = \"iqn\"\n", "relaxation = 0.0\n", "filter = \"QR3\"\n", "reuse = 2\n"})
    EXPECT_THROW(fa::read_scene(Scene::parse(std::string("[a]\n") + bad).root().sub("a")), fsi::scene::SceneError) << bad;
}
