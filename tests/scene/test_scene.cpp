#include <gtest/gtest.h>
#include <scene/scene.hpp>

using fsi::scene::Range;
using fsi::scene::Scene;
using fsi::scene::SceneError;

namespace {
std::string error_of(const std::function<void()>& f) {
  try { f(); } catch (const SceneError& e) { return e.what(); }
  return "";
}
}  // namespace

TEST(Scene, ReadsValuesWithDefaults) {
  auto s = Scene::parse("[fluid]\nRe = 100\nname = 'a'\nlx = [1, 2.5]\n", "t.toml");
  auto f = s.root().sub("fluid");
  EXPECT_DOUBLE_EQ(f.number("Re", Range::positive()), 100.0);
  EXPECT_EQ(f.string("name"), "a");
  EXPECT_EQ(f.numbers("lx", 2)[1], 2.5);
  EXPECT_EQ(f.integer_or("nx", 7), 7);
  EXPECT_NO_THROW(f.finish());
}

TEST(Scene, OutOfRangeNamesFileLineKeyAndRange) {
  auto s = Scene::parse("[fluid]\n\nRe = -1\n", "scene.toml");
  auto f = s.root().sub("fluid");
  const std::string m = error_of([&] { f.number("Re", Range::positive()); });
  EXPECT_NE(m.find("scene.toml:3:"), std::string::npos) << m;
  EXPECT_NE(m.find("fluid.Re"), std::string::npos) << m;
  EXPECT_NE(m.find("> 0"), std::string::npos) << m;
}

TEST(Scene, MissingWrongTypeUnknownKeyAndBadChoice) {
  auto s = Scene::parse("[a]\nx = 'str'\ntypo = 1\nk = 'zz'\n", "f.toml");
  auto a = s.root().sub("a");
  EXPECT_NE(error_of([&] { a.number("missing"); }).find("missing"), std::string::npos);
  EXPECT_NE(error_of([&] { a.number("x"); }).find("expected a number"), std::string::npos);
  EXPECT_NE(error_of([&] { a.string("k", {"aa", "bb"}); }).find("accepted: \"aa\", \"bb\""), std::string::npos);
  const std::string m = error_of([&] { a.finish(); });
  EXPECT_NE(m.find("a.typo"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown key"), std::string::npos) << m;
}

TEST(Scene, SyntaxErrorAndMissingFile) {
  EXPECT_NE(error_of([] { Scene::parse("[a\nx=1", "bad.toml"); }).find("bad.toml:1:"), std::string::npos);
  EXPECT_NE(error_of([] { Scene::load("/nonexistent/x.toml"); }).find("cannot open"), std::string::npos);
}

TEST(Scene, ArrayOfTables) {
  auto s = Scene::parse("[[body]]\nr = 1\n[[body]]\nr = 2\n", "f.toml");
  auto b = s.root().tables("body");
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[1].number("r"), 2.0);
  EXPECT_EQ(b[1].key_path("r"), "body[1].r");
}
