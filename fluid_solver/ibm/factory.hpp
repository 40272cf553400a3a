// Builds the immersed-boundary forcing a scene asks for ([[fluid.body]] tables and the optional
// [fluid.ibm] table), or nullptr when the scene has no bodies. Owned by the IBM library (issue 5).
// Keys are documented in docs/ibm.md.
#pragma once
#include <memory>
#include <scene/scene.hpp>

#include "fsi/fluid/forcing.hpp"

namespace fsi::fluid::ibm {
class ImmersedBoundary;

std::unique_ptr<ImmersedForcing> make_from_scene(const scene::Table& fluid, const Grid& grid);
// Always returns an ImmersedBoundary (possibly with no bodies), so a coupled run can add
// deformable surfaces to it.
std::unique_ptr<ImmersedBoundary> make_immersed_boundary(const scene::Table& fluid, const Grid& grid);
}  // namespace fsi::fluid::ibm
