#include <cmath>
#include <stdexcept>
#include <string>

#include "builtin.hpp"
#include "fsi/mapping/kdtree.hpp"
#include "fsi/mapping/mapping.hpp"
#include "fsi/styles.hpp"

namespace fsi::mapping {

namespace {
std::string rows_text(Eigen::Index n) { return std::to_string(n) + (n == 1 ? " point" : " points"); }

void require_finite(ConstVec2Ref a, std::string_view what, std::string_view mapping) {
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    if (!std::isfinite(a(i, 0)) || !std::isfinite(a(i, 1)))
      throw std::domain_error("mapping '" + std::string(mapping) + "': " + std::string(what) +
                              " row " + std::to_string(i) + " is not finite (" +
                              std::to_string(a(i, 0)) + ", " + std::to_string(a(i, 1)) +
                              "); stop the participant that produced it");
}
}  // namespace

ConstVec2Map as_vec2(std::span<const double> xy, std::string_view what) {
  if (xy.size() % 2 != 0)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(xy.size()) +
                                " doubles is not a whole number of {x, y} pairs");
  return ConstVec2Map(xy.data(), static_cast<Eigen::Index>(xy.size() / 2), 2);
}

Vec2Map as_vec2(std::span<double> xy, std::string_view what) {
  if (xy.size() % 2 != 0)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(xy.size()) +
                                " doubles is not a whole number of {x, y} pairs");
  return Vec2Map(xy.data(), static_cast<Eigen::Index>(xy.size() / 2), 2);
}

Constraint constraint_from_string(std::string_view s) {
  if (s == "consistent") return Constraint::consistent;
  if (s == "conservative") return Constraint::conservative;
  throw std::invalid_argument("mapping constraint '" + std::string(s) +
                              "' is unknown; accepted: consistent, conservative");
}

std::string_view to_string(Constraint c) {
  return c == Constraint::consistent ? "consistent" : "conservative";
}

Mapping::Mapping(std::string_view name, Options options) : name_(name), options_(options) {}

void Mapping::compute(ConstVec2Ref from_points, ConstVec2Ref to_points) {
  const std::string who(name());
  if (from_points.rows() == 0 || to_points.rows() == 0)
    throw std::invalid_argument("mapping '" + who + "': compute() needs points on both meshes (from: " +
                                rows_text(from_points.rows()) + ", to: " + rows_text(to_points.rows()) + ")");
  require_finite(from_points, "from_points", who);
  require_finite(to_points, "to_points", who);
  op_.reset();
  // Consistent: interpolate from -> to. Conservative: transpose of the interpolation to -> from.
  const bool consistent = options_.constraint == Constraint::consistent;
  const ConstVec2Ref source = consistent ? from_points : to_points, target = consistent ? to_points : from_points;
  op_ = build(source, KdTree(source), target);
  n_from_ = from_points.rows();
  n_to_ = to_points.rows();
}

void Mapping::compute(std::span<const double> from_xy, std::span<const double> to_xy) {
  compute(as_vec2(from_xy, "from_points"), as_vec2(to_xy, "to_points"));
}

void Mapping::map(ConstVec2Ref from_values, Vec2Ref to_values) const {
  const std::string who(name());
  if (!op_) throw std::logic_error("mapping '" + who + "': map() before compute(); compute the meshes first");
  if (from_values.rows() != n_from_ || to_values.rows() != n_to_)
    throw std::invalid_argument("mapping '" + who + "': map() got " + rows_text(from_values.rows()) +
                                " -> " + rows_text(to_values.rows()) + " but compute() had " +
                                rows_text(n_from_) + " -> " + rows_text(n_to_));
  require_finite(from_values, "from_values", who);
  if (options_.constraint == Constraint::consistent)
    op_->apply(from_values, to_values);  // to = H from
  else
    op_->apply_transpose(from_values, to_values);  // to = Gᵀ from
}

void Mapping::map(std::span<const double> from_xy, std::span<double> to_xy) const {
  Vec2Map out = as_vec2(to_xy, "to_values");
  map(as_vec2(from_xy, "from_values"), out);
}

Vec2Array Mapping::map(ConstVec2Ref from_values) const {
  Vec2Array out(n_to_, 2);
  map(from_values, out);
  return out;
}

// ---- registry ----------------------------------------------------------------------------
namespace {
StyleRegistry<Factory>& registry() {
  static StyleRegistry<Factory> r("mapping", {detail::nearest_neighbor, detail::nearest_projection, detail::rbf});
  return r;
}
}  // namespace

void register_mapping(const std::string& name, Factory factory) { registry().add(name, std::move(factory)); }

std::unique_ptr<Mapping> make(std::string_view name, const Options& options) { return registry().find(name)(options); }

std::vector<std::string> names() { return registry().names(); }

}  // namespace fsi::mapping
