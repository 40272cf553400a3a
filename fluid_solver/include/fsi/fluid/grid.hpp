// The staggered (MAC) grid and its field storage: the contract every fluid routine
// (operators, Poisson, IBM) indexes by. Nondimensional units throughout (lengths in L0).
//
//   cells        i = 0..nx-1, j = 0..ny-1, centre at ((i+1/2)dx, (j+1/2)dy)
//   p(i,j)       cell centre
//   u(i,j)       east face of cell i:  x = (i+1)dx, y = (j+1/2)dy   (u(-1,j) is the west boundary face)
//   v(i,j)       north face of cell j: x = (i+1/2)dx, y = (j+1)dy   (v(i,-1) is the south boundary face)
//   storage      one ghost layer on each side, i in [-1, nx], j in [-1, ny], x fastest (CaNS-like)
#pragma once
#include <cstddef>
#include <algorithm>
#include <vector>

namespace fsi::fluid {

struct Grid {
  int nx = 0, ny = 0;       // cells
  double lx = 0, ly = 0;    // domain size, nondimensional
  double dx = 0, dy = 0;    // lx/nx, ly/ny
  static constexpr int ghost = 1;

  Grid() = default;
  Grid(int nx_, int ny_, double lx_, double ly_)
      : nx(nx_), ny(ny_), lx(lx_), ly(ly_), dx(lx_ / nx_), dy(ly_ / ny_) {}

  int stride() const { return nx + 2 * ghost; }
  std::size_t size() const { return std::size_t(nx + 2 * ghost) * std::size_t(ny + 2 * ghost); }
  std::size_t idx(int i, int j) const { return std::size_t(i + ghost) + std::size_t(j + ghost) * std::size_t(stride()); }

  double xc(int i) const { return (i + 0.5) * dx; }  // cell centre / v position
  double yc(int j) const { return (j + 0.5) * dy; }  // cell centre / u position
  double xf(int i) const { return (i + 1) * dx; }    // u face
  double yf(int j) const { return (j + 1) * dy; }    // v face
};

// A scalar field on the grid with ghost cells, contiguous, x fastest.
struct Field {
  const Grid* grid = nullptr;
  std::vector<double> data;

  Field() = default;
  explicit Field(const Grid& g, double value = 0.0) : grid(&g), data(g.size(), value) {}
  double& operator()(int i, int j) { return data[grid->idx(i, j)]; }
  double operator()(int i, int j) const { return data[grid->idx(i, j)]; }
  void fill(double value) { std::fill(data.begin(), data.end(), value); }
};

// Which staggered location a field lives at (IBM interpolation/spreading needs it).
enum class Stagger { u_face, v_face, centre };

inline double x_of(const Grid& g, Stagger s, int i) { return s == Stagger::u_face ? g.xf(i) : g.xc(i); }
inline double y_of(const Grid& g, Stagger s, int j) { return s == Stagger::v_face ? g.yf(j) : g.yc(j); }

}  // namespace fsi::fluid
