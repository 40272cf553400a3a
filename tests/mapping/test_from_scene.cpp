#include <gtest/gtest.h>

#include <scene/scene.hpp>

#include "fsi/mapping/mapping.hpp"

namespace fm = fsi::mapping;
using fsi::scene::Scene;

TEST(MappingScene, ReadsSettingsAndRefusesTypos) {
  const Scene s = Scene::parse("[m]\ntype = \"nearest-projection\"\nsupport_factor = 5.0\npolynomial = false\n");
  const auto set = fm::read_scene(s.root().sub("m"));
  EXPECT_EQ(set.type, "nearest-projection");
  EXPECT_EQ(set.options.support_factor, 5.0);
  EXPECT_FALSE(set.options.polynomial);
  EXPECT_EQ(fm::read_scene(Scene::parse("[m]\n").root().sub("m")).type, "rbf");
  EXPECT_THROW(fm::read_scene(Scene::parse("[m]\ntype = \"rbff\"\n").root().sub("m")), fsi::scene::SceneError);
  EXPECT_THROW(fm::read_scene(Scene::parse("[m]\nsupport_radiuss = 1.0\n").root().sub("m")), fsi::scene::SceneError);
  EXPECT_THROW(fm::read_scene(Scene::parse("[m]\nsupport_factor = -1.0\n").root().sub("m")), fsi::scene::SceneError);
}
