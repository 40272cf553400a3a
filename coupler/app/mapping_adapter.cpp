// Registers the mappings of coupler/mapping/ (fsi::mapping) in the coupler's registry, so
// `[coupling] mapping = "rbf"` etc. work. Each wraps an fsi::mapping::Mapping behind the
// coupler's small Mapping seam (interleaved {x, y} doubles on both sides, no copies).
#include <fsi/mapping/mapping.hpp>

#include "core/mapping.hpp"

namespace fsi::coupler {
namespace {
class LibraryMapping final : public Mapping {
 public:
  LibraryMapping(const std::string& name, Constraint c) {
    mapping::Options o;
    o.constraint = c == Constraint::Consistent ? mapping::Constraint::consistent : mapping::Constraint::conservative;
    impl_ = mapping::make(name, o);
  }
  std::string name() const override { return std::string(impl_->name()); }
  void compute(std::span<const Vec2> from, std::span<const Vec2> to) override {
    impl_->compute(flat(from), flat(to));
  }
  void map(std::span<const Vec2> in, std::span<Vec2> out) const override {
    impl_->map(flat(in), std::span<double>(reinterpret_cast<double*>(out.data()), 2 * out.size()));
  }

 private:
  static std::span<const double> flat(std::span<const Vec2> v) {
    return {reinterpret_cast<const double*>(v.data()), 2 * v.size()};
  }
  std::unique_ptr<mapping::Mapping> impl_;
};
}  // namespace

void register_mappings(MappingRegistry& registry) {
  for (const std::string& n : mapping::names()) {
    if (n == "nearest-neighbor") continue;  // the coupler's own nearest-neighbour stays the default
    registry.add(n, [n](Constraint c) { return std::make_unique<LibraryMapping>(n, c); });
  }
}
}  // namespace fsi::coupler
