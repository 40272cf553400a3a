// The built-in mappings: each a Style defined in its own source (nearest_neighbor.cpp,
// nearest_projection.cpp, rbf.cpp), listed by the registry (mapping.cpp). Registered explicitly,
// not by static-initialiser tricks, which a static library's linker would drop.
#pragma once
#include "fsi/mapping/mapping.hpp"
#include "fsi/styles.hpp"

namespace fsi::mapping::detail {
using BuiltinMapping = Style<Mapping, Options>;
extern const BuiltinMapping nearest_neighbor, nearest_projection, rbf;
}  // namespace fsi::mapping::detail
