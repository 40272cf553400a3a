// The built-in accelerations: each a Style defined in its own source (acceleration.cpp: constant,
// aitken; iqn_ils.cpp), listed by the registry (acceleration.cpp).
#pragma once
#include "fsi/acceleration/acceleration.hpp"
#include "fsi/styles.hpp"

namespace fsi::acceleration::detail {
using BuiltinAcceleration = Style<Acceleration, Options>;
extern const BuiltinAcceleration constant, aitken, iqn_ils;
}  // namespace fsi::acceleration::detail
