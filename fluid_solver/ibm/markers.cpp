#include "ibm/markers.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace fsi::fluid::ibm {

void MarkerSet::resize(std::size_t n) {
  for (auto* a : {&x, &y, &u, &v, &dv, &fx, &fy}) a->assign(n, 0.0);
}

std::vector<int> MarkerSet::line_pairs() const {
  std::vector<int> pairs;
  const int n = int(size());
  for (int l = 0; l + 1 < n; ++l) pairs.insert(pairs.end(), {l, l + 1});
  if (closed && n > 2) pairs.insert(pairs.end(), {n - 1, 0});
  return pairs;
}

MarkerShape circle_markers(double radius, double h, double retraction_cells) {
  const double r_m = radius - retraction_cells * h;
  if (!(h > 0) || !(r_m > 0))
    throw std::invalid_argument("circle markers: radius " + std::to_string(radius) + " minus retraction " +
                                std::to_string(retraction_cells) + "·h leaves no circle; refine the grid or reduce the retraction");
  const int n = std::max(3, int(std::ceil(2.0 * std::numbers::pi * r_m / h)));
  MarkerShape s;
  s.closed = true;
  const double ds = 2.0 * std::numbers::pi * r_m / n;
  for (int l = 0; l < n; ++l) {
    const double th = 2.0 * std::numbers::pi * l / n;
    s.x.push_back(r_m * std::cos(th));
    s.y.push_back(r_m * std::sin(th));
    s.dv.push_back(ds * h);  // ΔV_l = Δs·h, a shell one cell thick
  }
  return s;
}

MarkerShape rectangle_markers(double a, double b, double h, double retraction_cells) {
  const double a2 = 0.5 * a - retraction_cells * h, b2 = 0.5 * b - retraction_cells * h;
  if (!(a2 > 0) || !(b2 > 0))
    throw std::invalid_argument("rectangle markers: the rectangle is thinner than twice the retraction; "
                                "refine the grid, reduce the retraction or use an open polyline");
  return polyline_markers({-a2, -b2, a2, -b2, a2, b2, -a2, b2}, true, h, 0.0);
}

MarkerShape polyline_markers(const std::vector<double>& vxy, bool closed, double h, double retraction_cells) {
  const int nv = int(vxy.size() / 2);
  if (vxy.size() % 2 != 0 || nv < (closed ? 3 : 2))
    throw std::invalid_argument("polyline markers: need x,y pairs for at least " + std::to_string(closed ? 3 : 2) +
                                " vertices, got " + std::to_string(vxy.size()) + " numbers");
  if (!(h > 0)) throw std::invalid_argument("polyline markers: grid spacing must be positive");
  std::vector<double> px(nv), py(nv);
  for (int k = 0; k < nv; ++k) px[k] = vxy[2 * k], py[k] = vxy[2 * k + 1];
  if (retraction_cells != 0.0) {
    if (!closed) throw std::invalid_argument("polyline markers: an open polyline has no inside to retract into; set retraction = 0");
    const double area2 = [&] { double s = 0; for (int k = 0; k < nv; ++k) { int m = (k + 1) % nv; s += px[k] * py[m] - px[m] * py[k]; } return s; }();
    const double orient = area2 > 0 ? 1.0 : -1.0;  // counter-clockwise: inward normal is left of each edge
    std::vector<double> qx(nv), qy(nv);
    for (int k = 0; k < nv; ++k) {
      const int kp = (k + nv - 1) % nv, kn = (k + 1) % nv;
      auto inward = [&](int a, int b, double& nx, double& ny) {
        const double tx = px[b] - px[a], ty = py[b] - py[a], len = std::hypot(tx, ty);
        nx = -orient * ty / len;  // the left normal (−ty, tx) of a counter-clockwise edge points inward
        ny = orient * tx / len;
      };
      double n1x, n1y, n2x, n2y;
      inward(kp, k, n1x, n1y);
      inward(k, kn, n2x, n2y);
      // Offset both edges inward by d: the vertex moves along the bisector by d / cos(half angle).
      const double bx = n1x + n2x, by = n1y + n2y, c = 1.0 + n1x * n2x + n1y * n2y;
      const double d = retraction_cells * h;
      qx[k] = px[k] + d * bx / c;
      qy[k] = py[k] + d * by / c;
    }
    px = qx; py = qy;
  }
  MarkerShape s;
  s.closed = closed;
  const int nseg = closed ? nv : nv - 1;
  std::vector<double> seg_ds;
  for (int k = 0; k < nseg; ++k) {
    const int m = (k + 1) % nv;
    const double len = std::hypot(px[m] - px[k], py[m] - py[k]);
    const int n = std::max(1, int(std::ceil(len / h - 1e-9)));
    for (int q = 0; q < n; ++q) {
      s.x.push_back(px[k] + (px[m] - px[k]) * q / n);
      s.y.push_back(py[k] + (py[m] - py[k]) * q / n);
      seg_ds.push_back(len / n);  // length of the piece after this marker
    }
  }
  if (!closed) { s.x.push_back(px[nv - 1]); s.y.push_back(py[nv - 1]); seg_ds.push_back(0.0); }
  const int n = int(s.x.size());
  s.dv.resize(n);
  for (int l = 0; l < n; ++l) {
    const double before = (l > 0) ? seg_ds[l - 1] : (closed ? seg_ds[n - 1] : 0.0);
    s.dv[l] = 0.5 * (before + seg_ds[l]) * h;  // ΔV_l = Δs_l · h
  }
  return s;
}

PolygonMoments polygon_moments(const std::vector<double>& v) {
  const int n = int(v.size() / 2);
  double a2 = 0, cx = 0, cy = 0, ixx = 0, iyy = 0;
  for (int k = 0; k < n; ++k) {
    const int m = (k + 1) % n;
    const double x0 = v[2 * k], y0 = v[2 * k + 1], x1 = v[2 * m], y1 = v[2 * m + 1];
    const double c = x0 * y1 - x1 * y0;
    a2 += c;
    cx += (x0 + x1) * c;
    cy += (y0 + y1) * c;
    ixx += (y0 * y0 + y0 * y1 + y1 * y1) * c;
    iyy += (x0 * x0 + x0 * x1 + x1 * x1) * c;
  }
  PolygonMoments pm;
  pm.area = 0.5 * a2;
  if (pm.area == 0) return pm;
  pm.cx = cx / (3 * a2);
  pm.cy = cy / (3 * a2);
  const double polar_origin = (ixx + iyy) / 12.0;
  pm.polar = polar_origin - pm.area * (pm.cx * pm.cx + pm.cy * pm.cy);
  if (pm.area < 0) { pm.area = -pm.area; pm.polar = -pm.polar; }
  return pm;
}

}  // namespace fsi::fluid::ibm
