// Built-in mappings; registered explicitly by the registry (no static-initialiser tricks, which
// a static library's linker would drop).
#pragma once
#include <memory>

#include "fsi/mapping/mapping.hpp"

namespace fsi::mapping::detail {
std::unique_ptr<Mapping> make_nearest_neighbor(const Options& options);
std::unique_ptr<Mapping> make_rbf(const Options& options);
std::unique_ptr<Mapping> make_nearest_projection(const Options& options);
}  // namespace fsi::mapping::detail
