// Reading an acceleration's settings from a scene table (the coupler decides where it lives,
// e.g. [coupling.acceleration]). Keys, all optional:
//   type           = "iqn-ils" | "aitken" | "constant" | any registered name   ("iqn-ils")
//   relaxation     = 0.5    # constant: ω; aitken: initial ω; iqn-ils: first-iteration ω
//   reused_windows = 8      # iqn-ils
//   max_columns    = 100    # iqn-ils
//   filter         = "QR2"  # iqn-ils: "none" | "QR1" | "QR2"
//   filter_limit   = 1e-2   # iqn-ils
// Calls table.finish() (unknown keys are refused).
#pragma once
#include <scene/scene.hpp>
#include <string>

#include "fsi/acceleration/acceleration.hpp"

namespace fsi::acceleration {

struct SceneSettings {
  std::string type = "iqn-ils";
  Options options;
};

SceneSettings read_scene(const scene::Table& table);

}  // namespace fsi::acceleration
