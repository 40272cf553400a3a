// Lagrangian markers X_l with velocities U_l and volumes ΔV_l (seed eq. 3.6–3.8), and the
// generators that place them about one grid cell h apart on circles, rectangles and closed or
// open polylines. All quantities nondimensional (lengths in L0, velocities in U0).
//
// Retraction (Breugem 2012, J. Comput. Phys. 231, 4469–4498, §2.4): the markers of a closed
// body are moved inward by r_d·h; Breugem's optimum for the Roma kernel is r_d = 0.3. The
// marker volume stays a shell of thickness h at the retracted surface, ΔV_l = Δs_l · h.
#pragma once
#include <cstddef>
#include <vector>

namespace fsi::fluid::ibm {

inline constexpr double breugem_retraction = 0.3;  // r_d, in grid cells (Breugem 2012)

struct MarkerSet {
  std::vector<double> x, y;    // positions X_l
  std::vector<double> u, v;    // desired (body) velocity U_p(X_l)
  std::vector<double> dv;      // volume ΔV_l (area in 2D)
  std::vector<double> fx, fy;  // IBM force density F_l on the fluid, accumulated over N_s
  bool closed = true;          // markers form a closed loop (for connectivity / output)

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  // Line connectivity (pairs of indices) for .vtp output.
  std::vector<int> line_pairs() const;
};

// Positions of a shape in its own frame (centre at the origin, angle 0), with ΔV_l.
struct MarkerShape {
  std::vector<double> x, y, dv;
  bool closed = true;
};

// Circle of radius R: N = ceil(2π(R − r_d h)/h) markers on the retracted circle (seed eq. 3.7).
MarkerShape circle_markers(double radius, double h, double retraction_cells);
// Rectangle a × b (along x × along y), retracted by r_d h on each side (seed eq. 3.8).
MarkerShape rectangle_markers(double a, double b, double h, double retraction_cells);
// Polyline through the given vertices (x0,y0,x1,y1,...), resampled at spacing ≤ h. A closed
// polyline may be retracted (vertices moved inward along the bisector); an open one may not.
MarkerShape polyline_markers(const std::vector<double>& vertices_xy, bool closed, double h,
                             double retraction_cells);

// Area and polar second moment ∫ r² dA about the origin of the region a closed polygon bounds.
struct PolygonMoments {
  double area = 0, cx = 0, cy = 0, polar = 0;  // polar about (cx, cy)
};
PolygonMoments polygon_moments(const std::vector<double>& vertices_xy);

}  // namespace fsi::fluid::ibm
