// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/polygon.hpp"

namespace bimproj::align {

Scene::Scene(const std::vector<DetectedPlane>& planes, const SiteMap& site, const AlignmentSettings& s)
    : planes(planes), site(site), s(s) {
  prepare_site();
  prepare_map();
}

void Scene::prepare_site() {
  const auto& S = site.surfaces();
  const double sin_v = std::sin(s.vertical_tolerance), cos_v = std::cos(s.vertical_tolerance);
  bins_.assign(kBins, {});
  for (size_t k = 0; k < S.size(); ++k) {
    const Surface& f = S[k];
    const Eigen::Vector3d& n = f.plane.normal;
    if (std::abs(n.z()) <= sin_v) {
      // Glass and door leaves are not what a LiDAR sees as the wall; they only annotate walls.
      if (f.label == BIMPROJ_LABEL_DOOR || f.label == BIMPROJ_LABEL_WINDOW) continue;
      BimWall w;
      w.idx = k;
      w.n = n.head<2>().normalized();
      w.t = {-w.n.y(), w.n.x()};
      w.tmin = w.zmin = std::numeric_limits<double>::infinity();
      w.tmax = w.zmax = -std::numeric_limits<double>::infinity();
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      const size_t e0 = f.polygon.ring_end(0);
      for (size_t v = 0; v < e0; ++v) {
        const Eigen::Vector3d& p = f.polygon.vertices[v];
        c += p.head<2>();
        w.tmin = std::min(w.tmin, w.t.dot(p.head<2>()));
        w.tmax = std::max(w.tmax, w.t.dot(p.head<2>()));
        w.zmin = std::min(w.zmin, p.z());
        w.zmax = std::max(w.zmax, p.z());
      }
      c /= double(e0);
      w.d = w.n.dot(c);
      // Semantic class from holes: a hole starting at the wall's bottom is a door, else a window.
      w.sem = 0;
      for (size_t r = 1; r < f.polygon.ring_count(); ++r) {
        double hz = std::numeric_limits<double>::infinity();
        for (size_t v = f.polygon.ring_begin(r); v < f.polygon.ring_end(r); ++v)
          hz = std::min(hz, f.polygon.vertices[v].z());
        w.sem |= opening_bit(hz - w.zmin <= s.door_floor_tolerance ? kOpeningDoor : kOpeningWindow);
      }
      bw.push_back(w);
    } else if (std::abs(n.z()) >= cos_v) {
      const bool up = n.z() > 0;
      const bool sem = up ? (f.label == BIMPROJ_LABEL_FLOOR || f.label == BIMPROJ_LABEL_SLAB)
                          : (f.label == BIMPROJ_LABEL_CEILING || f.label == BIMPROJ_LABEL_SLAB);
      Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
      for (const auto& v : f.polygon.vertices) lo = lo.cwiseMin(v.head<2>()), hi = hi.cwiseMax(v.head<2>());
      bf.push_back({k, up, f.plane.offset / n.z(), sem, lo, hi});
    }
  }
  // ... and from door / window surfaces lying in a wall.
  for (const Surface& f : S) {
    if (f.label != BIMPROJ_LABEL_DOOR && f.label != BIMPROJ_LABEL_WINDOW) continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& v : f.polygon.vertices) c += v;
    c /= double(f.polygon.vertices.size());
    for (BimWall& w : bw) {
      const double along = w.t.dot(c.head<2>());
      if (std::abs(w.n.dot(c.head<2>()) - w.d) <= 0.3 && along > w.tmin && along < w.tmax && c.z() > w.zmin &&
          c.z() < w.zmax)
        w.sem |= opening_bit(f.label == BIMPROJ_LABEL_DOOR ? kOpeningDoor : kOpeningWindow);
    }
  }
  for (uint32_t k = 0; k < bw.size(); ++k) {
    const double az = std::atan2(bw[k].n.y(), bw[k].n.x());
    const int b = std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * kBins), 0, kBins - 1);
    auto& groups = bins_[b];
    auto g = std::find_if(groups.begin(), groups.end(), [&](const WallGroup& x) { return x.n == bw[k].n; });
    if (g == groups.end()) g = groups.insert(groups.end(), WallGroup{bw[k].n, {}});
    g->by_d.emplace_back(bw[k].d, k);
  }
  for (auto& groups : bins_)
    for (WallGroup& g : groups) std::sort(g.by_d.begin(), g.by_d.end());
}

void Scene::prepare_map() {
  for (size_t i = 0; i < planes.size(); ++i) {
    const DetectedPlane& p = planes[i];
    if (p.orientation == kPlaneVertical && p.label == BIMPROJ_LABEL_WALL) {
      MapWall w;
      w.idx = i;
      w.n = p.normal.head<2>().normalized();
      w.t = {-w.n.y(), w.n.x()};
      w.c = p.centroid.head<2>();
      w.d = w.n.dot(w.c);
      w.area = p.area;
      w.sem = p.opening_mask;
      w.az = std::atan2(w.n.y(), w.n.x());
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      w.zmin = w.zmax = p.centroid.z();
      w.emin = w.emax = w.c;
      for (const auto& h : p.hull) {
        const double a = w.t.dot(h.head<2>());
        if (a < lo) lo = a, w.emin = h.head<2>();
        if (a > hi) hi = a, w.emax = h.head<2>();
        w.zmin = std::min(w.zmin, h.z());
        w.zmax = std::max(w.zmax, h.z());
      }
      mw.push_back(w);
    } else if (p.orientation == kPlaneHorizontal &&
               (p.label == BIMPROJ_LABEL_FLOOR || p.label == BIMPROJ_LABEL_CEILING)) {
      mf.push_back({i, p.normal.z() > 0, p.centroid.z(), p.centroid.head<2>()});
    }
  }
  std::stable_sort(mw.begin(), mw.end(), [](const MapWall& a, const MapWall& b) { return a.area > b.area; });
  // The walls that seed hypotheses (the first max_pair_planes) must span two directions:
  // in long rooms the largest walls are all parallel. Half by area, then the largest walls
  // not parallel to the first one, then the rest by area.
  const size_t P = std::min(mw.size(), static_cast<size_t>(s.max_pair_planes));
  if (mw.size() > P && P >= 2) {
    const double c = std::cos(s.min_pair_angle);
    std::vector<MapWall> sel(mw.begin(), mw.begin() + (P + 1) / 2), rest;
    for (size_t k = sel.size(); k < mw.size(); ++k) {
      if (sel.size() < P && std::abs(mw[k].n.dot(mw[0].n)) < c) sel.push_back(mw[k]);
      else rest.push_back(mw[k]);
    }
    sel.insert(sel.end(), rest.begin(), rest.end());
    mw = std::move(sel);
  }
}

Eval Scene::evaluate(const Pose& p, bool use_z, size_t n_walls, bool collect) const {
  Eval e;
  const double ang_tol = std::acos(s.min_cos);
  const int bin_span = static_cast<int>(std::ceil(ang_tol / (2 * kPi / kBins))) + 1;
  const Eigen::Vector2d t2 = p.t.head<2>();
  const auto& S = site.surfaces();
  Eigen::Matrix2d R2;
  R2 << std::cos(p.th), -std::sin(p.th), std::sin(p.th), std::cos(p.th);
  for (size_t q = 0; q < n_walls && q < mw.size(); ++q) {
    const MapWall& m = mw[q];
    const Eigen::Vector2d n = R2 * m.n, x = R2 * m.c + t2;
    const Eigen::Vector2d a0 = R2 * m.emin + t2, b0 = R2 * m.emax + t2;
    const double az = wrap(m.az + p.th);
    const int b = std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * kBins), 0, kBins - 1);
    int best = -1, best_db = 0;
    double best_cost = std::numeric_limits<double>::infinity(), best_dist = 0;
    bool best_sem = false;
    for (int db = -bin_span; db <= bin_span; ++db) {
      for (const WallGroup& g : bins_[(b + db + kBins) % kBins]) {
        if (g.n.dot(n) < s.min_cos) continue;
        const double y = g.n.dot(x);
        auto it = std::lower_bound(g.by_d.begin(), g.by_d.end(), std::make_pair(y - s.max_distance, uint32_t(0)));
        for (; it != g.by_d.end() && it->first <= y + s.max_distance; ++it) {
          const uint32_t k = it->second;
          const BimWall& w = bw[k];
          const double dist = std::abs(w.n.dot(x) - w.d);
          if (dist > s.max_distance) continue;
          // Extent overlap, not infinite planes: the map wall must lie on the BIM surface.
          const double ta = w.t.dot(a0), tb = w.t.dot(b0);
          const double lo = std::min(ta, tb), hi = std::max(ta, tb);
          if (interval_overlap(lo, hi, w.tmin - s.extent_tolerance, w.tmax + s.extent_tolerance) <
              s.min_overlap * (hi - lo))
            continue;
          if (use_z && interval_overlap(m.zmin + p.t.z(), m.zmax + p.t.z(), w.zmin - s.extent_tolerance,
                                        w.zmax + s.extent_tolerance) < s.min_overlap * (m.zmax - m.zmin))
            continue;
          const bool sem = m.sem == w.sem;
          const double cost = dist - (sem ? 0.05 : 0.0);
          // Ties go to the wall a plain scan of the bins would meet first: earlier bin, lower index.
          if (cost < best_cost || (cost == best_cost && db == best_db && int(k) < best))
            best_cost = cost, best = int(k), best_db = db, best_dist = dist, best_sem = sem;
        }
      }
    }
    if (best < 0) continue;
    ++e.n_geom;
    ++e.walls_matched;
    e.wall_area += m.area;
    if (best_sem) ++e.n_sem;
    if (collect) {
      const DetectedPlane& dp = planes[m.idx];
      const Eigen::Vector3d nb = S[bw[best].idx].plane.normal;
      const Eigen::Vector3d nm = p.iso().linear() * dp.normal;
      e.matches.push_back({m.idx, bw[best].idx, best_dist, std::acos(std::clamp(nb.dot(nm), -1.0, 1.0)), best_sem});
    }
  }
  if (use_z) {
    for (const MapFlat& m : mf) {
      const Eigen::Vector2d x = R2 * m.c + t2;
      const double z = m.h + p.t.z();
      int best = -1;
      double bd = s.max_distance;
      for (size_t k = 0; k < bf.size(); ++k) {
        const BimFlat& f = bf[k];
        if (f.up != m.up || std::abs(f.height - z) > bd) continue;
        const double tol = s.extent_tolerance;
        if (x.x() < f.lo.x() - tol || x.y() < f.lo.y() - tol || x.x() > f.hi.x() + tol || x.y() > f.hi.y() + tol)
          continue;
        const Surface& sf = S[f.idx];
        if (distance_to_polygon(sf.polygon, sf.plane, Eigen::Vector3d(x.x(), x.y(), f.height)) > s.extent_tolerance)
          continue;
        bd = std::abs(f.height - z);
        best = int(k);
      }
      if (best < 0) continue;
      ++e.n_geom;
      if (bf[best].sem_ok) ++e.n_sem;
      if (collect) {
        const Eigen::Vector3d nb = S[bf[best].idx].plane.normal;
        e.matches.push_back(
            {m.idx, bf[best].idx, bd, std::acos(std::clamp(nb.dot(planes[m.idx].normal), -1.0, 1.0)), bf[best].sem_ok});
      }
    }
  }
  e.score = double(e.n_geom) + s.lambda * double(e.n_sem);  // eq. 5
  return e;
}

void Scene::refine(Pose* p, const std::vector<PlaneMatch>& matches, double robust_scale) const {
  // Gauss-Newton over (yaw, tx, ty, tz): point-to-plane residuals of each matched map
  // plane's centroid and hull vertices against its BIM plane, each plane weighted equally.
  // With robust_scale > 0 each plane's weight is also Cauchy in its mean residual (IRLS): a
  // plane that passes the match gates but is not on the surface (a door leaf or glass set
  // back in its wall, a cabinet against it) must not pull the walls that are.
  const auto& S = site.surfaces();
  for (int it = 0; it < s.refine_iterations; ++it) {
    Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    const Eigen::Isometry3d T = p->iso();
    for (const PlaneMatch& m : matches) {
      const DetectedPlane& dp = planes[m.plane_index];
      const Plane& bp = S[m.surface_index].plane;
      double w = 1.0 / double(dp.hull.size() + 1);
      if (robust_scale > 0) {
        double rsum = std::abs(bp.normal.dot(T * dp.centroid) - bp.offset);
        for (const auto& h : dp.hull) rsum += std::abs(bp.normal.dot(T * h) - bp.offset);
        const double u = w * rsum / robust_scale;
        w /= 1.0 + u * u;
      }
      auto add = [&](const Eigen::Vector3d& pm) {
        const Eigen::Vector3d rp = T.linear() * pm;
        const double r = bp.normal.dot(rp + T.translation()) - bp.offset;
        Eigen::Vector4d J;
        J(0) = bp.normal.dot(Eigen::Vector3d::UnitZ().cross(rp));
        J.tail<3>() = bp.normal;
        H += w * J * J.transpose();
        g += w * J * r;
      };
      add(dp.centroid);
      for (const auto& h : dp.hull) add(h);
    }
    H.diagonal().array() += 1e-9;
    const Eigen::Vector4d dx = H.ldlt().solve(-g);
    if (!dx.allFinite()) return;
    // The yaw enters R (c + t) around the map origin: keep that parameterisation.
    p->th = wrap(p->th + dx(0));
    p->t += dx.tail<3>();
    if (dx.norm() < 1e-9) break;
  }
}

std::vector<double> Scene::vertical_offsets() const {
  std::vector<double> tz;
  for (const MapFlat& m : mf)
    for (const BimFlat& f : bf)
      if (m.up == f.up) tz.push_back(f.height - m.h);
  std::sort(tz.begin(), tz.end());
  tz.erase(std::unique(tz.begin(), tz.end(), [](double a, double b) { return std::abs(a - b) < 0.02; }), tz.end());
  return tz;
}

}  // namespace bimproj::align
