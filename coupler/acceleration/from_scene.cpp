#include <scene/scene.hpp>

#include "fsi/acceleration/acceleration.hpp"

namespace fsi::acceleration {

SceneSettings read_scene(const scene::Table& t) {
  SceneSettings s;
  Options& o = s.options;
  s.type = t.string_or("type", s.type, names());
  o.relaxation = t.number_or("relaxation", o.relaxation, {0.0, 1.0, true, false});  // (0, 1]
  o.reused_windows = static_cast<int>(t.integer_or("reused_windows", o.reused_windows, scene::Range::between(0, 1000)));
  o.max_columns = static_cast<int>(t.integer_or("max_columns", o.max_columns, scene::Range::between(1, 10000)));
  o.filter = filter_from_string(t.string_or("filter", std::string(to_string(o.filter)), {"none", "QR1", "QR2"}));
  o.filter_limit = t.number_or("filter_limit", o.filter_limit, {0.0, 1.0, false, true});  // [0, 1)
  t.finish();
  return s;
}

}  // namespace fsi::acceleration
