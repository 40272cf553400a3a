#include "fsi/fluid/bc.hpp"

#include <algorithm>
#include <stdexcept>

namespace fsi::fluid {

const char* side_name(Side s) {
  switch (s) {
    case Side::west: return "west";
    case Side::east: return "east";
    case Side::south: return "south";
    case Side::north: return "north";
  }
  return "?";
}

const char* bc_kind_name(BcKind k) {
  switch (k) {
    case BcKind::wall: return "wall";
    case BcKind::free_slip: return "free_slip";
    case BcKind::inflow: return "inflow";
    case BcKind::outflow: return "outflow";
    case BcKind::periodic: return "periodic";
  }
  return "?";
}

double BoundaryCondition::inflow_speed(double s) const {
  if (kind != BcKind::inflow) return 0.0;
  switch (profile) {
    case InflowProfile::uniform: return speed;
    case InflowProfile::parabolic: {
      // u_max at the midpoint of the zero points, 0 at s0 and s1; negative outside is clipped to 0.
      const double w = s1 - s0;
      const double q = 4.0 * (s - s0) * (s1 - s) / (w * w);
      return speed * std::max(0.0, q);
    }
    case InflowProfile::table: {
      if (table_s.empty()) return 0.0;
      if (s <= table_s.front()) return table_speed.front();
      if (s >= table_s.back()) return table_speed.back();
      const auto it = std::upper_bound(table_s.begin(), table_s.end(), s);
      const std::size_t k = std::size_t(it - table_s.begin());
      const double w = (s - table_s[k - 1]) / (table_s[k] - table_s[k - 1]);
      return (1 - w) * table_speed[k - 1] + w * table_speed[k];
    }
  }
  return 0.0;
}

void BoundaryConditions::validate() const {
  for (int pair = 0; pair < 2; ++pair) {
    const auto& a = side[2 * pair];
    const auto& b = side[2 * pair + 1];
    if ((a.kind == BcKind::periodic) != (b.kind == BcKind::periodic))
      throw std::invalid_argument(std::string("boundary '") + side_name(Side(2 * pair)) + "' and '" +
                                  side_name(Side(2 * pair + 1)) +
                                  "' must both be periodic or neither; set both to \"periodic\"");
  }
  for (Side s : all_sides) {
    const auto& bc = (*this)[s];
    if (bc.kind == BcKind::inflow && bc.profile == InflowProfile::parabolic && !(bc.s1 > bc.s0))
      throw std::invalid_argument(std::string("boundary '") + side_name(s) +
                                  "': parabolic inflow needs zero points s0 < s1");
    if (bc.kind == BcKind::inflow && bc.profile == InflowProfile::table) {
      if (bc.table_s.size() < 2 || bc.table_s.size() != bc.table_speed.size())
        throw std::invalid_argument(std::string("boundary '") + side_name(s) +
                                    "': a tabulated inflow needs at least two (s, speed) rows");
      for (std::size_t k = 1; k < bc.table_s.size(); ++k)
        if (!(bc.table_s[k] > bc.table_s[k - 1]))
          throw std::invalid_argument(std::string("boundary '") + side_name(s) +
                                      "': tabulated inflow coordinates must increase strictly");
    }
  }
}

}  // namespace fsi::fluid
