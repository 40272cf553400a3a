// The wetted interface of a peridynamic body that breaks (docs/fracture.md "Coupled fracture"):
// what the coupled participant (coupled.cpp with the fracture hooks of coupled_fracture.cpp)
// declares to the coupler and re-announces when cracks change it.
#pragma once
#include <span>
#include <vector>

#include <fsi/fracture/fragments.hpp>

namespace fsi::structure::adapter {

// The wetted interface of a body with cracks: its surface including the crack faces opened by more
// than crack_opening_m (fracture::crack_surface_nodes), without `constrained` and without debris
// (pieces of `map` with fewer than min_nodes nodes), ordered along the surface (ordered_interface)
// with only intact nearest-neighbour bonds as steps: a chain never crosses a crack.
std::vector<int> crack_interface(const PdModel& model, const fracture::FragmentMap& map, std::span<const int> constrained,
                                 int min_nodes, double crack_opening_m = 0.0);

}  // namespace fsi::structure::adapter
