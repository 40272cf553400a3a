// Builds the immersed-boundary forcing a scene asks for ([[fluid.body]] tables), or nullptr
// when the scene has no bodies. Owned by the IBM library (issue 5).
#pragma once
#include <memory>
#include <scene/scene.hpp>

#include "fsi/fluid/forcing.hpp"

namespace fsi::fluid::ibm {
std::unique_ptr<ImmersedForcing> make_from_scene(const scene::Table& fluid, const Grid& grid);
}
