// Integration seam only: the IBM library (issue 5) replaces this with the real factory.
#include "factory.hpp"

namespace fsi::fluid::ibm {
std::unique_ptr<ImmersedForcing> make_from_scene(const scene::Table& fluid, const Grid&) {
  if (fluid.has("body"))
    fluid.fail("body", "immersed bodies are not available in this build (IBM library not built)");
  return nullptr;
}
}  // namespace fsi::fluid::ibm
