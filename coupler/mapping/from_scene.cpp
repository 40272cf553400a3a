#include <scene/scene.hpp>

#include "fsi/mapping/mapping.hpp"

namespace fsi::mapping {

SceneSettings read_scene(const scene::Table& t) {
  SceneSettings s;
  s.type = t.string_or("type", s.type, names());
  s.options.support_radius = t.number_or("support_radius", s.options.support_radius, scene::Range::non_negative());
  s.options.support_factor = t.number_or("support_factor", s.options.support_factor, scene::Range::positive());
  s.options.polynomial = t.boolean_or("polynomial", s.options.polynomial);
  t.finish();
  return s;
}

}  // namespace fsi::mapping
