#include "fsi/structure/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace fsi::structure {

bool Primitive::contains(double x, double y) const {
  if (kind == Kind::rectangle) return x >= min_m[0] && x <= max_m[0] && y >= min_m[1] && y <= max_m[1];
  const double dx = x - center_m[0], dy = y - center_m[1];
  return dx * dx + dy * dy <= radius_m * radius_m;
}

bool Shape::contains(double x, double y) const {
  bool in = false;
  for (const auto& p : primitives) {
    if (p.subtract) { if (in && p.contains(x, y)) in = false; }
    else if (!in && p.contains(x, y)) in = true;
  }
  return in;
}

void Shape::bounding_box(double lo[2], double hi[2]) const {
  lo[0] = lo[1] = std::numeric_limits<double>::infinity();
  hi[0] = hi[1] = -std::numeric_limits<double>::infinity();
  for (const auto& p : primitives) {
    if (p.subtract) continue;
    double plo[2], phi[2];
    if (p.kind == Primitive::Kind::rectangle) {
      plo[0] = p.min_m[0]; plo[1] = p.min_m[1]; phi[0] = p.max_m[0]; phi[1] = p.max_m[1];
    } else {
      plo[0] = p.center_m[0] - p.radius_m; plo[1] = p.center_m[1] - p.radius_m;
      phi[0] = p.center_m[0] + p.radius_m; phi[1] = p.center_m[1] + p.radius_m;
    }
    for (int d = 0; d < 2; ++d) { lo[d] = std::min(lo[d], plo[d]); hi[d] = std::max(hi[d], phi[d]); }
  }
}

Lattice lattice_from_shape(const Shape& shape, double dx_m, bool one_d) {
  if (!(dx_m > 0)) throw std::invalid_argument("lattice spacing must be > 0 (got " + std::to_string(dx_m) + ")");
  double lo[2], hi[2];
  shape.bounding_box(lo, hi);
  if (!(hi[0] > lo[0]) || (!one_d && !(hi[1] > lo[1])))
    throw std::invalid_argument("the body shape is empty: add at least one rectangle or disk with positive size");
  Lattice L;
  L.dx_m = dx_m;
  // Cell centres of the bounding box: a box of length ℓ holds round(ℓ/Δx) nodes.
  L.nx = std::max(1, int(std::lround((hi[0] - lo[0]) / dx_m)));
  L.ny = one_d ? 1 : std::max(1, int(std::lround((hi[1] - lo[1]) / dx_m)));
  L.origin_m[0] = lo[0];
  L.origin_m[1] = one_d ? 0.5 * (lo[1] + hi[1]) - 0.5 * dx_m : lo[1];
  L.present.assign(std::size_t(L.nx) * L.ny, 0);
  std::size_t count = 0;
  for (int iy = 0; iy < L.ny; ++iy)
    for (int ix = 0; ix < L.nx; ++ix) {
      const bool in = shape.contains(L.site_x(ix), L.site_y(iy));
      L.present[std::size_t(iy) * L.nx + ix] = in;
      count += in;
    }
  if (count == 0) throw std::invalid_argument("no lattice node falls inside the body: make Δx smaller than the body");
  return L;
}

Lattice lattice_from_points(const std::string& path, double dx_m) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read point file '" + path + "': check the path (relative to the scene file)");
  std::vector<std::pair<double, double>> pts;
  std::string line;
  int ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ss(line);
    double x, y;
    if (!(ss >> x)) continue;
    if (!(ss >> y)) throw std::invalid_argument(path + ":" + std::to_string(ln) + ": expected 'x y' in metres");
    pts.emplace_back(x, y);
  }
  if (pts.empty()) throw std::invalid_argument(path + ": no points");
  double lo[2] = {pts[0].first, pts[0].second}, hi[2] = {lo[0], lo[1]};
  for (auto [x, y] : pts) { lo[0] = std::min(lo[0], x); lo[1] = std::min(lo[1], y); hi[0] = std::max(hi[0], x); hi[1] = std::max(hi[1], y); }
  Lattice L;
  L.dx_m = dx_m;
  L.origin_m[0] = lo[0] - 0.5 * dx_m;
  L.origin_m[1] = lo[1] - 0.5 * dx_m;
  L.nx = int(std::lround((hi[0] - lo[0]) / dx_m)) + 1;
  L.ny = int(std::lround((hi[1] - lo[1]) / dx_m)) + 1;
  L.present.assign(std::size_t(L.nx) * L.ny, 0);
  ln = 0;
  for (auto [x, y] : pts) {
    ++ln;
    const double fx = (x - lo[0]) / dx_m, fy = (y - lo[1]) / dx_m;
    const long ix = std::lround(fx), iy = std::lround(fy);
    if (std::abs(fx - ix) > 1e-6 || std::abs(fy - iy) > 1e-6)
      throw std::invalid_argument(path + ": point " + std::to_string(ln) + " (" + std::to_string(x) + ", " + std::to_string(y) +
                                  ") is not on the lattice of spacing " + std::to_string(dx_m) +
                                  " m through the lowest point: the point-file input needs lattice points");
    L.present[std::size_t(iy) * L.nx + ix] = 1;
  }
  return L;
}

}  // namespace fsi::structure
