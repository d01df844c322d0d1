// SPDX-License-Identifier: Apache-2.0
#include "planning/stand_area.hpp"

#include <algorithm>
#include <cmath>

namespace bimproj::planning {

namespace {

constexpr double kMaxCoordinate = 1e7;  // [m]: beyond any site; keeps the grid arithmetic finite
constexpr int kMaxCells = 1 << 20;      // grid cells at most (the cell grows to fit)
constexpr double kEdge = 1e-9;          // [m^2]: a point on an edge is inside

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

}  // namespace

Error StandArea::set(const double* xy, size_t num_triangles) {
  if (num_triangles == 0) {
    *this = StandArea();
    return Error::ok();
  }
  if (!xy) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "stand area: NULL triangles");
  std::vector<Tri> tris;
  tris.reserve(num_triangles);
  Eigen::AlignedBox2d box;
  for (size_t i = 0; i < num_triangles; ++i) {
    const double* t = xy + 6 * i;
    for (int k = 0; k < 6; ++k) {
      if (!std::isfinite(t[k]))
        return make_error(BIMPROJ_E_NOT_FINITE, "stand area: triangle " + std::to_string(i) + " is not finite");
      if (std::abs(t[k]) > kMaxCoordinate)
        return make_error(BIMPROJ_E_OUT_OF_RANGE, "stand area: triangle " + std::to_string(i) + " lies beyond 1e7 m");
    }
    Tri tr{{t[0], t[1]}, {t[2], t[3]}, {t[4], t[5]}};
    const double area2 = cross(tr.a, tr.b, tr.c);
    if (std::abs(area2) < 1e-12) continue;  // a sliver stands for no floor
    if (area2 < 0) std::swap(tr.b, tr.c);   // counter-clockwise, so one sign test serves all
    box.extend(tr.a);
    box.extend(tr.b);
    box.extend(tr.c);
    tris.push_back(tr);
  }
  if (tris.empty()) return make_error(BIMPROJ_E_GEOMETRY, "stand area: every triangle has zero area");

  StandArea a;
  a.tris_ = std::move(tris);
  a.lo_ = box.min();
  const Eigen::Vector2d size = box.sizes().cwiseMax(1e-3);
  a.cell_ = std::max({0.5, std::sqrt(size.x() * size.y() / kMaxCells), 1e-3});
  a.nx_ = std::max(1, int(std::ceil(size.x() / a.cell_)));
  a.ny_ = std::max(1, int(std::ceil(size.y() / a.cell_)));
  // Two passes (count, then fill) over the cells each triangle's box meets.
  std::vector<uint32_t> count(size_t(a.nx_) * a.ny_ + 1, 0);
  auto cells_of = [&](const Tri& t, auto&& fn) {
    Eigen::AlignedBox2d b;
    b.extend(t.a);
    b.extend(t.b);
    b.extend(t.c);
    const int x0 = std::clamp(int((b.min().x() - a.lo_.x()) / a.cell_), 0, a.nx_ - 1);
    const int x1 = std::clamp(int((b.max().x() - a.lo_.x()) / a.cell_), 0, a.nx_ - 1);
    const int y0 = std::clamp(int((b.min().y() - a.lo_.y()) / a.cell_), 0, a.ny_ - 1);
    const int y1 = std::clamp(int((b.max().y() - a.lo_.y()) / a.cell_), 0, a.ny_ - 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) fn(size_t(y) * a.nx_ + x);
  };
  for (const Tri& t : a.tris_) cells_of(t, [&](size_t c) { ++count[c + 1]; });
  for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
  a.cell_begin_ = count;
  a.cell_tris_.assign(count.back(), 0);
  for (uint32_t i = 0; i < a.tris_.size(); ++i) cells_of(a.tris_[i], [&](size_t c) { a.cell_tris_[count[c]++] = i; });
  *this = std::move(a);
  return Error::ok();
}

bool StandArea::contains(const Eigen::Vector2d& p) const {
  if (tris_.empty()) return true;
  const double fx = (p.x() - lo_.x()) / cell_, fy = (p.y() - lo_.y()) / cell_;
  // Points on the area's outer edge fall just outside the last cell: clamp them back in.
  if (fx < -1e-9 || fy < -1e-9 || fx > nx_ + 1e-9 || fy > ny_ + 1e-9) return false;
  const int x = std::clamp(int(fx), 0, nx_ - 1), y = std::clamp(int(fy), 0, ny_ - 1);
  const size_t c = size_t(y) * nx_ + x;
  for (uint32_t k = cell_begin_[c]; k < cell_begin_[c + 1]; ++k) {
    const Tri& t = tris_[cell_tris_[k]];
    if (cross(t.a, t.b, p) >= -kEdge && cross(t.b, t.c, p) >= -kEdge && cross(t.c, t.a, p) >= -kEdge) return true;
  }
  return false;
}

}  // namespace bimproj::planning
