// Data mapping between two non-matching 2D point sets (preCICE's terminology).
//
// A `Mapping` moves Vec2 data (displacements, velocities, forces) from the points of one mesh
// (`from`) to the points of another (`to`):
//   compute(from_points, to_points)   once per mesh pair, and again whenever a mesh changes;
//   map(from_values, to_values)       as often as data is exchanged (no allocation, no search).
//
// Constraints (docs/coupling-math.md §1):
//   consistent    to = H from, where H interpolates from the `from` mesh to the `to` mesh.
//                 Used for displacements and velocities. Every implementation reproduces a
//                 constant field exactly; "rbf" (with its linear polynomial) also reproduces
//                 any linear field, hence a rigid translation and u = R X − X exactly.
//   conservative  to = Gᵀ from, where G is the consistent interpolation from the `to` mesh back
//                 to the `from` mesh (the transpose of the consistent operator from the other side,
//                 as preCICE does). Used for forces: Σ to = Σ from always (G reproduces constants),
//                 and Σ x × to = Σ x × from (moment about any point) when G reproduces linear
//                 fields ("rbf").
//
// Data layout: N points or N Vec2 values are an N×2 row-major contiguous array — x0 y0 x1 y1 … —
// which is byte for byte a FlatBuffers vector of `struct Vec2 { x: double; y: double; }` or a
// std::vector<double> of 2N numbers. The span overloads map such memory without copying:
//   mapping.map(std::span{reinterpret_cast<const double*>(fb_vec->data()), 2 * fb_vec->size()}, out);
// Units: the points of both meshes must be given in the same length unit (the coupler converts
// first); `Options::support_radius` is in that unit. Values are mapped unit-agnostically.
#pragma once
#include <Eigen/Core>

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fsi::scene {
class Table;
}

namespace fsi::mapping {

class KdTree;  // kdtree.hpp

// N rows of {x, y}; row-major so the memory is exactly N Vec2 structs.
using Vec2Array = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using ConstVec2Ref = Eigen::Ref<const Vec2Array>;
using Vec2Ref = Eigen::Ref<Vec2Array>;
using ConstVec2Map = Eigen::Map<const Vec2Array>;
using Vec2Map = Eigen::Map<Vec2Array>;

// Views of interleaved {x, y} doubles (length must be even; throws std::invalid_argument).
ConstVec2Map as_vec2(std::span<const double> xy, std::string_view what = "data");
Vec2Map as_vec2(std::span<double> xy, std::string_view what = "data");

enum class Constraint { consistent, conservative };
Constraint constraint_from_string(std::string_view s);  // "consistent" | "conservative"
std::string_view to_string(Constraint c);

struct Options {
  Constraint constraint = Constraint::consistent;
  // "rbf": Wendland C2 support radius in the points' length unit. 0 = automatic:
  // support_factor × (largest nearest-neighbour distance in the interpolation's source mesh).
  double support_radius = 0.0;
  double support_factor = 8.0;
  // "rbf": add the linear polynomial 1, x, y (separate least-squares fit, then RBF on the
  // remainder), so constants and linear fields are reproduced exactly. Off = pure RBF.
  bool polynomial = true;
};

// An interpolation operator H from a `source` point set to a `target` point set, held in
// whatever form its implementation likes (sparse matrix, factorised RBF system, ...).
class Interpolant {
 public:
  virtual ~Interpolant() = default;
  // target = H · source
  virtual void apply(ConstVec2Ref source_values, Vec2Ref target_values) const = 0;
  // source = Hᵀ · target
  virtual void apply_transpose(ConstVec2Ref target_values, Vec2Ref source_values) const = 0;
};

// What every style shares: its name and options, the checks, the constraint (which side the
// interpolation runs from, and the transpose) and the k-d tree of the interpolation's source
// points. A style only states how it builds its interpolation (build()); it is registered by a
// Style entry in its own file (builtin.hpp), which gives it its name.
class Mapping {
 public:
  Mapping(std::string_view name, Options options);
  virtual ~Mapping() = default;
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;

  std::string_view name() const { return name_; }
  const Options& options() const { return options_; }
  Constraint constraint() const { return options_.constraint; }

  // Builds the operator. Throws std::invalid_argument on empty or non-finite points,
  // std::runtime_error when the operator cannot be built (message names the fix).
  void compute(ConstVec2Ref from_points, ConstVec2Ref to_points);
  void compute(std::span<const double> from_xy, std::span<const double> to_xy);
  bool computed() const { return op_ != nullptr; }
  Eigen::Index from_size() const { return n_from_; }
  Eigen::Index to_size() const { return n_to_; }

  // to_values = M · from_values; sizes must match compute()'s meshes and the input must be
  // finite (std::invalid_argument / std::domain_error otherwise, naming the row).
  void map(ConstVec2Ref from_values, Vec2Ref to_values) const;
  void map(std::span<const double> from_xy, std::span<double> to_xy) const;
  Vec2Array map(ConstVec2Ref from_values) const;

 protected:
  // The consistent interpolation from `source` (searched through `source_tree`) to `target`.
  virtual std::unique_ptr<Interpolant> build(ConstVec2Ref source, const KdTree& source_tree, ConstVec2Ref target) const = 0;

 private:
  std::string name_;
  Options options_;
  std::unique_ptr<Interpolant> op_;
  Eigen::Index n_from_ = 0, n_to_ = 0;
};

// ---- registry (by name, LAMMPS style) ---------------------------------------------------
using Factory = std::function<std::unique_ptr<Mapping>(const Options&)>;
// Adds an implementation; throws std::invalid_argument if the name is taken.
void register_mapping(const std::string& name, Factory factory);
// Throws std::invalid_argument naming the accepted names when `name` is unknown.
std::unique_ptr<Mapping> make(std::string_view name, const Options& options = {});
std::vector<std::string> names();  // sorted: "nearest-neighbor", "rbf", ...

// A mapping's settings from a scene table (the coupler decides where it lives, e.g.
// [coupling.mapping]); from_scene.cpp. Keys, all optional:
//   type           = "rbf" | "nearest-neighbor" | "nearest-projection" | any registered name  ("rbf")
//   support_radius = 0.0   # rbf: Wendland C2 radius, in the unit the coupler gives the points; 0 = auto
//   support_factor = 8.0   # rbf: auto radius = factor x largest nearest-neighbour spacing
//   polynomial     = true  # rbf: linear polynomial (exact rigid motions, moment conservation)
// The constraint is not read: the coupler uses consistent for displacements/velocities and
// conservative for forces. Calls table.finish() (unknown keys are refused).
struct SceneSettings {
  std::string type = "rbf";
  Options options;
};
SceneSettings read_scene(const scene::Table& table);

}  // namespace fsi::mapping
