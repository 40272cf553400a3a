// Body geometry for the peridynamics lattice: unions and differences of rectangles and disks,
// or a point file whose points lie on a lattice of spacing dx. SI units (metres).
//
// The nodes always sit on a regular lattice x = origin + (i + 1/2) dx (cell centres of the body's
// bounding box), which lets the force kernel use neighbour offsets instead of index lists.
#pragma once
#include <string>
#include <vector>

namespace fsi::structure {

struct Primitive {
  enum class Kind { rectangle, disk } kind = Kind::rectangle;
  bool subtract = false;       // false: union with what came before; true: difference
  double min_m[2]{0, 0};       // rectangle corners
  double max_m[2]{0, 0};
  double center_m[2]{0, 0};    // disk
  double radius_m = 0;
  bool contains(double x, double y) const;
};

// A shape built left to right: each primitive is added to or removed from the previous result.
struct Shape {
  std::vector<Primitive> primitives;
  bool contains(double x, double y) const;
  void bounding_box(double lo[2], double hi[2]) const;  // of the added primitives
  bool is_single_rectangle() const { return primitives.size() == 1 && primitives[0].kind == Primitive::Kind::rectangle; }
};

// A regular lattice of nx × ny sites, x fastest; `present[g]` marks sites inside the body.
struct Lattice {
  int nx = 0, ny = 0;
  double dx_m = 0;
  double origin_m[2]{0, 0};  // site (ix, iy) sits at origin + (ix + 1/2, iy + 1/2) dx
  std::vector<unsigned char> present;
  double site_x(int ix) const { return origin_m[0] + (ix + 0.5) * dx_m; }
  double site_y(int iy) const { return origin_m[1] + (iy + 0.5) * dx_m; }
};

// Lattice sites at cell centres of the bounding box of `shape`, kept where the shape contains them.
// `one_d`: a single row at the box's mid-height (a 1D chain). Throws std::invalid_argument when
// the shape is empty or the lattice would have no node.
Lattice lattice_from_shape(const Shape& shape, double dx_m, bool one_d);

// Points read from a text file (one "x y" per line in metres, '#' comments). Every point must lie on
// a lattice of spacing dx (to 1e-6 dx); the error names the file, the line and the fix otherwise.
Lattice lattice_from_points(const std::string& path, double dx_m);

}  // namespace fsi::structure
