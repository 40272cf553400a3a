// Reading a mapping's settings from a scene table (the coupler decides where the table lives,
// e.g. [coupling.mapping]). Keys, all optional:
//   type           = "rbf" | "nearest-neighbor" | "nearest-projection" | any registered name  ("rbf")
//   support_radius = 0.0   # rbf: Wendland C2 radius, in the unit the coupler gives the points; 0 = auto
//   support_factor = 8.0   # rbf: auto radius = factor x largest nearest-neighbour spacing
//   polynomial     = true  # rbf: linear polynomial (exact rigid motions, moment conservation)
// The constraint is not read: the coupler uses consistent for displacements/velocities and
// conservative for forces. Calls table.finish() (unknown keys are refused).
#pragma once
#include <scene/scene.hpp>
#include <string>

#include "fsi/mapping/mapping.hpp"

namespace fsi::mapping {

struct SceneSettings {
  std::string type = "rbf";
  Options options;
};

SceneSettings read_scene(const scene::Table& table);

}  // namespace fsi::mapping
