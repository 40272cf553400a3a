// Built-in accelerations; registered explicitly by the registry.
#pragma once
#include <memory>

#include "fsi/acceleration/acceleration.hpp"

namespace fsi::acceleration::detail {
std::unique_ptr<Acceleration> make_constant(const Options& options);
std::unique_ptr<Acceleration> make_aitken(const Options& options);
std::unique_ptr<Acceleration> make_iqn_ils(const Options& options);
}  // namespace fsi::acceleration::detail
