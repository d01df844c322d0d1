// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_set>

#include "geometry/polygon.hpp"

namespace bimproj {

// Ranges: where bimprojd's align.* keys had narrower ones (max_distance 0.01-2 m, min_score and
// ambiguity_area up to 1000), those won here (issue #15): a gate of 10 m or a score of 1e6 is a
// typo for any caller, and the daemon's keys now take their range from this table.
std::vector<SettingEntry> AlignmentSettings::table() {
  return {
      {"min_cos", &min_cos, 0.5, 1.0, false, "",
       "eq. 4 gate on cos(theta) between a map plane's and a BIM surface's normals"},
      {"max_distance", &max_distance, 0.01, 2.0, false, "m",
       "match gate, map plane centroid to BIM plane (paper: 0.2 m)"},
      {"lambda", &lambda, 0.0, 10.0, false, "", "eq. 5 weight of semantic agreement in S = N_geom + lambda N_sem"},
      {"min_pair_angle", &min_pair_angle, 0.05, 1.5708, false, "rad",
       "pairs of walls closer to parallel than this give no hypothesis"},
      {"extent_tolerance", &extent_tolerance, 0.0, 100.0, false, "m",
       "BIM extents are grown by this before overlap tests"},
      {"min_overlap", &min_overlap, 0.0, 1.0, false, "",
       "share of a map plane's extent that must lie on its BIM surface"},
      {"max_pair_planes", &max_pair_planes, 2, 1000, true, "",
       "hypotheses come from pairs of the largest this-many walls"},
      {"max_hypotheses", &max_hypotheses, 1, 10000, true, "",
       "distinct hypotheses carried to full scoring and refinement"},
      {"ambiguity_margin", &ambiguity_margin, 0.0, 1000.0, false, "",
       "best S - runner-up S below this: ambiguous (verify = 0)"},
      {"min_score", &min_score, 0.0, 1000.0, false, "", "best S below this: refused"},
      {"min_match_ratio", &min_match_ratio, 0.0, 1.0, false, "",
       "matched / detected walls below this: refused (verify = 0)"},
      {"distinct_yaw", &distinct_yaw, 0.0, 3.2, false, "rad", "hypotheses closer than this in yaw ..."},
      {"distinct_translation", &distinct_translation, 0.0, 1000.0, false, "m",
       "... and in translation are the same solution"},
      {"refine_iterations", &refine_iterations, 0, 100, true, "", "Gauss-Newton iterations of the final least squares"},
      {"refine_robust_scale", &refine_robust_scale, 0.0, 1.0, false, "m",
       "Cauchy scale of the last refinement round (0 = plain least squares)"},
      {"vertical_tolerance", &vertical_tolerance, 0.0, 0.7, false, "rad",
       "a BIM surface within this of vertical / horizontal counts as such"},
      {"door_floor_tolerance", &door_floor_tolerance, 0.0, 2.0, false, "m",
       "a BIM hole starting this close to the wall bottom is a door"},
      {"verify", &verify, 0, 1, true, "",
       "1 = decide on verified area evidence; 0 = on S and ambiguity_margin alone (the paper)"},
      {"verify_distance", &verify_distance, 0.005, 1.0, false, "m",
       "a sample supports a BIM surface within this of its plane ..."},
      {"verify_edge", &verify_edge, 0.0, 2.0, false, "m", "... and within this of its polygon (holes are not surface)"},
      {"verify_cell", &verify_cell, 0.02, 5.0, false, "m",
       "sample grid over the hull of planes without support samples"},
      {"verify_max_samples", &verify_max_samples, 10, 1e6, true, "",
       "samples per plane; beyond it they are strided (weights kept)"},
      {"min_support", &min_support, 0.0, 1.0, false, "",
       "verified share of the observed plane area below this: refused"},
      {"ambiguity_area", &ambiguity_area, 0.0, 1000.0, false, "m^2",
       "the runner-up must be contradicted by this much more observed area than the best"},
      {"ambiguity_ratio", &ambiguity_ratio, 0.0, 1.0, false, "", "... and by at least this share of the observed area"},
      {"verify_angle", &verify_angle, 0.001, 0.5, false, "rad",
       "a BIM surface's normal within this of the aligned map normal supports"},
      {"semantic_area", &semantic_area, 0.0, 100.0, false, "m^2",
       "contradiction of a hand-given wall whose opening mask disagrees"},
      {"verify_coarse_samples", &verify_coarse_samples, 1, 1e6, true, "",
       "samples per plane in the first pass over every hypothesis"},
      {"verify_full", &verify_full, 2, 1000, true, "",
       "hypotheses (best by the coarse pass) verified with every sample"},
      {"zone_floor_tolerance", &zone_floor_tolerance, 0.01, 10.0, false, "m",
       "the map floor under the robot within this of a zone region's floor_z is its floor"},
      {"zone_max_base_height", &zone_max_base_height, 0.1, 20.0, false, "m",
       "no floor plane under the robot: its base at most this above floor_z"},
  };
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kBins = 72;  // azimuth bins of the BIM wall index (5 degrees)
// Storeys a wall-pair hypothesis is tried at when several heights score alike (stacked
// identical rooms): each becomes a hypothesis of its own (Aligner::run).
constexpr size_t kMaxHeightsPerHypothesis = 4;

double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}
double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
Eigen::Vector2d rot(double th, const Eigen::Vector2d& v) {
  const double c = std::cos(th), s = std::sin(th);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
double interval_overlap(double lo, double hi, double blo, double bhi) { return std::min(hi, bhi) - std::max(lo, blo); }

struct BimWall {
  size_t idx;
  Eigen::Vector2d n, t;
  double d, tmin, tmax, zmin, zmax;
  uint32_t sem;
};
struct BimFlat {
  size_t idx;
  bool up;
  double height;
  bool sem_ok;             // its label says floor (up) / ceiling (down)
  Eigen::Vector2d lo, hi;  // xy bounds of the polygon, a cheap reject before the exact test
};
struct MapWall {
  size_t idx;
  Eigen::Vector2d n, t, c, emin, emax;
  double d, zmin, zmax, area, az;  // az: azimuth of n [rad]
  uint32_t sem;
};
struct MapFlat {
  size_t idx;
  bool up;
  double h;
  Eigen::Vector2d c;
};

struct Pose {
  double th = 0;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Isometry3d iso() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(th, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = t;
    return T;
  }
};

// A BIM surface as the verification sees it: its plane and its rings in the plane's 2-D basis.
struct BimPatch {
  Eigen::Vector3d n, o, u, v;
  double d;
  Eigen::Vector2d lo, hi;                           // 2-D bounds of the outer ring
  std::vector<std::vector<Eigen::Vector2d>> rings;  // outer first, then holes
};
// Observed area of one map plane: samples in the map frame, each standing for `w` m^2.
struct MapSamples {
  size_t idx;
  Eigen::Vector3d n, c;
  double w;
  double reach;      // largest sample distance from c [m]
  bool extent_only;  // a hull given by hand: where its points were is unknown, so it cannot contradict an opening
  std::vector<Eigen::Vector3d> pts;
};
struct Evidence {
  double support = 0, conflict = 0;  // [m^2]
};

bool in_rings(const std::vector<std::vector<Eigen::Vector2d>>& rings, size_t nrings, const Eigen::Vector2d& p,
              double tol) {
  // Even-odd over the rings = inside the outer ring and outside every hole; else within tol of an edge.
  bool in = false;
  for (size_t k = 0; k < nrings; ++k) {
    const auto& r = rings[k];
    for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
      const Eigen::Vector2d &a = r[i], &b = r[j];
      if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
        in = !in;
    }
  }
  if (in || tol <= 0) return in;
  const double t2 = tol * tol;
  for (size_t k = 0; k < nrings; ++k) {
    const auto& r = rings[k];
    for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
      const Eigen::Vector2d &a = r[i], ab = r[j] - r[i];
      const double L = ab.squaredNorm();
      const double t = L > 0 ? std::clamp((p - a).dot(ab) / L, 0.0, 1.0) : 0.0;
      if ((a + t * ab - p).squaredNorm() <= t2) return true;
    }
  }
  return false;
}

bool in_polygon(const std::vector<Eigen::Vector2d>& r, const Eigen::Vector2d& p) {
  bool in = false;
  for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
    const Eigen::Vector2d &a = r[i], &b = r[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

// Table 1's distance and angle statistics of the matches.
void fill_match_metrics(AlignmentMetrics* out, const std::vector<PlaneMatch>& matches) {
  AlignmentMetrics& M = *out;
  M.matched = matches.size();
  M.ratio = M.detected ? double(M.matched) / double(M.detected) : 0.0;
  for (const PlaneMatch& m : matches) {
    M.dist_mean += m.distance;
    M.dist_rmse += m.distance * m.distance;
    M.dist_max = std::max(M.dist_max, m.distance);
    M.normal_mean += m.angle;
    M.normal_rmse += m.angle * m.angle;
    M.normal_max = std::max(M.normal_max, m.angle);
  }
  if (M.matched) {
    M.dist_mean /= M.matched;
    M.normal_mean /= M.matched;
    M.dist_rmse = std::sqrt(M.dist_rmse / M.matched);
    M.normal_rmse = std::sqrt(M.normal_rmse / M.matched);
  }
}

struct Eval {
  double score = 0;
  size_t n_geom = 0, n_sem = 0, walls_matched = 0;
  double wall_area = 0;  // area of the matched map walls [m^2]
  std::vector<PlaneMatch> matches;
};

class Aligner {
 public:
  Aligner(const std::vector<DetectedPlane>& planes, const SiteMap& site, const AlignmentSettings& s,
          const AlignmentZone* zone)
      : P_(planes), site_(site), s_(s), zone_(zone && zone->active() ? zone : nullptr) {}

  Error run(AlignmentResult* out);

 private:
  void prepare_site();
  void prepare_map();
  Eval evaluate(const Pose& p, bool use_z, size_t n_walls, bool collect) const;
  void refine(Pose* p, const std::vector<PlaneMatch>& m, double robust_scale) const;
  void prepare_verification();
  Evidence verify(const Pose& p, size_t max_per_plane) const;
  // The work-zone prior: where a hypothesis puts the robot. The xy test needs only yaw and
  // translation (applied to every pair hypothesis, so copies outside the zone cannot crowd the
  // zone's own out of max_hypotheses); the floor test needs the height as well.
  bool zone_xy_ok(const Pose& p) const;
  bool zone_ok(const Pose& p) const;
  // The map floor plane the robot stands on, for zone_ok (robot_floor_map_).
  void find_robot_floor();
  // A wall-pair hypothesis with its cheap score (largest walls only, no z).
  struct Cand {
    Pose pose;
    double score;
    double area;   // matched map wall area [m^2]
    bool in_zone;  // its robot xy is in the zone (true without one)
  };
  // The distinct hypotheses carried to full scoring (sorts `cands`); `kept_in`: each in the zone.
  std::vector<Pose> select_hypotheses(std::vector<Cand>* cands, std::vector<bool>* kept_in) const;
  bool distinct(const Pose& a, const Pose& b) const {
    return std::abs(wrap(a.th - b.th)) > s_.distinct_yaw || (a.t - b.t).head<2>().norm() > s_.distinct_translation ||
           std::abs(a.t.z() - b.t.z()) > s_.distinct_translation;
  }

  const std::vector<DetectedPlane>& P_;
  const SiteMap& site_;
  const AlignmentSettings& s_;
  const AlignmentZone* zone_;                                          // null: the whole site
  double robot_floor_map_ = std::numeric_limits<double>::quiet_NaN();  // map floor plane under the robot (NaN: none)
  std::vector<BimWall> bw_;
  std::vector<BimFlat> bf_;
  // The BIM walls by azimuth bin, and inside a bin by exactly equal normal (BIM walls share a
  // few directions), each group sorted by offset: a map wall's distance gate becomes a binary
  // search instead of a scan of every wall facing its way.
  struct WallGroup {
    Eigen::Vector2d n;
    std::vector<std::pair<double, uint32_t>> by_d;  // (offset, index into bw_), ascending
  };
  std::vector<std::vector<WallGroup>> bins_;
  std::vector<MapWall> mw_;  // sorted by area, largest first
  std::vector<MapFlat> mf_;
  std::vector<BimPatch> patches_;
  // Patches by normal: kBins azimuth bins of the (near-)vertical ones, then up, down, other.
  std::vector<std::vector<uint32_t>> patch_bins_;
  std::vector<MapSamples> samples_;
  double observed_area_ = 0;
};

void Aligner::prepare_verification() {
  // Every BIM surface can carry observed area, door leaves and glass included (a closed door
  // is seen where it is); what is not on one of them contradicts the hypothesis.
  for (const Surface& f : site_.surfaces()) {
    BimPatch b;
    b.n = f.plane.normal;
    b.d = f.plane.offset;
    plane_basis(b.n, &b.u, &b.v);
    b.o = f.polygon.vertices.empty() ? Eigen::Vector3d::Zero() : f.polygon.vertices[0];
    b.lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    b.hi = -b.lo;
    for (size_t r = 0; r < f.polygon.ring_count(); ++r) {
      std::vector<Eigen::Vector2d> ring;
      for (size_t k = f.polygon.ring_begin(r); k < f.polygon.ring_end(r); ++k) {
        const Eigen::Vector3d q = f.polygon.vertices[k] - b.o;
        ring.emplace_back(b.u.dot(q), b.v.dot(q));
        if (r == 0) b.lo = b.lo.cwiseMin(ring.back()), b.hi = b.hi.cwiseMax(ring.back());
      }
      if (ring.size() >= 3) b.rings.push_back(std::move(ring));
    }
    if (!b.rings.empty()) patches_.push_back(std::move(b));
  }
  patch_bins_.assign(kBins + 3, {});
  const double sin_v = std::sin(s_.vertical_tolerance), cos_v = std::cos(s_.vertical_tolerance);
  for (uint32_t k = 0; k < patches_.size(); ++k) {
    const Eigen::Vector3d& n = patches_[k].n;
    if (std::abs(n.z()) <= sin_v) {
      const double az = std::atan2(n.y(), n.x());
      patch_bins_[std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * kBins), 0, kBins - 1)].push_back(k);
    } else {
      patch_bins_[n.z() >= cos_v ? kBins : n.z() <= -cos_v ? kBins + 1 : kBins + 2].push_back(k);
    }
  }
  auto add = [&](size_t i) {
    const DetectedPlane& p = P_[i];
    MapSamples m;
    m.idx = i;
    m.n = p.normal;
    m.c = p.centroid;
    m.extent_only = p.support.empty();
    if (!p.support.empty() && p.support_cell > 0) {
      m.pts = p.support;
      m.w = p.support_cell * p.support_cell;
    } else if (p.hull.size() >= 3) {
      // Given by hand: assume the hull is filled, sampled on a grid.
      const double cell = s_.verify_cell;
      Eigen::Vector3d au, av;  // not p.axis_*: a plane built by hand need not set them
      plane_basis(p.normal, &au, &av);
      std::vector<Eigen::Vector2d> h;
      Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
      for (const auto& v : p.hull) {
        const Eigen::Vector3d q = v - p.centroid;
        h.emplace_back(au.dot(q), av.dot(q));
        lo = lo.cwiseMin(h.back()), hi = hi.cwiseMax(h.back());
      }
      const std::vector<std::vector<Eigen::Vector2d>> ring{h};
      const double nu = std::ceil((hi.x() - lo.x()) / cell), nv = std::ceil((hi.y() - lo.y()) / cell);
      if (nu * nv > 4e6) return;
      for (int a = 0; a < nu; ++a)
        for (int b = 0; b < nv; ++b) {
          const Eigen::Vector2d q(lo.x() + (a + 0.5) * cell, lo.y() + (b + 0.5) * cell);
          if (in_rings(ring, 1, q, 0.0)) m.pts.push_back(p.centroid + q.x() * au + q.y() * av);
        }
      m.w = cell * cell;
    }
    if (m.pts.empty()) return;
    const size_t cap = static_cast<size_t>(s_.verify_max_samples);
    if (m.pts.size() > cap) {
      const double stride = double(m.pts.size()) / double(cap);
      std::vector<Eigen::Vector3d> kept;
      for (size_t k = 0; k < cap; ++k) kept.push_back(m.pts[static_cast<size_t>(k * stride)]);
      m.w *= stride;
      m.pts = std::move(kept);
    }
    observed_area_ += m.w * double(m.pts.size());
    m.reach = 0;
    for (const auto& q : m.pts) m.reach = std::max(m.reach, (q - m.c).norm());
    // Interleave, so that a strided prefix is spread over the whole plane (coarse pass).
    std::vector<Eigen::Vector3d> mixed;
    mixed.reserve(m.pts.size());
    for (size_t step = 16; step >= 1; step /= 2)
      for (size_t k = 0; k < m.pts.size(); k += step)
        if (step == 16 || k % (2 * step) != 0) mixed.push_back(m.pts[k]);
    m.pts = std::move(mixed);
    samples_.push_back(std::move(m));
  };
  for (const MapWall& w : mw_) add(w.idx);
  for (const MapFlat& f : mf_) add(f.idx);
}

Evidence Aligner::verify(const Pose& p, size_t max_per_plane) const {
  Evidence ev;
  const Eigen::Isometry3d T = p.iso();
  const double cos_v = std::cos(s_.verify_angle);
  std::vector<std::pair<const BimPatch*, double>> cand;  // surface, slack for the tilt [m]
  for (const MapSamples& m : samples_) {
    const Eigen::Vector3d n = T.linear() * m.n, c = T * m.c;
    cand.clear();
    auto consider = [&](const std::vector<uint32_t>& bin) {
      for (uint32_t k : bin) {
        const BimPatch& b = patches_[k];
        const double cs = b.n.dot(n);
        if (cs < cos_v) continue;
        // A plane tilted by the small residual angle departs from the BIM plane by up to
        // reach * sin(angle) at its far end; allow that, not more.
        const double slack = m.reach * std::sqrt(std::max(0.0, 1 - cs * cs));
        if (std::abs(b.n.dot(c) - b.d) > s_.verify_distance + slack) continue;
        // ... and whose extent the plane's samples can reach (floors of a storey share one plane).
        const Eigen::Vector3d r = c - b.o;
        const double gu = b.u.dot(r), gv = b.v.dot(r), g = m.reach + s_.verify_edge;
        if (gu < b.lo.x() - g || gv < b.lo.y() - g || gu > b.hi.x() + g || gv > b.hi.y() + g) continue;
        cand.emplace_back(&b, slack);
      }
    };
    if (std::abs(n.z()) <= std::sin(s_.vertical_tolerance)) {
      const double az = std::atan2(n.y(), n.x());
      const int b0 = std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * kBins), 0, kBins - 1);
      const int span = static_cast<int>(std::ceil(s_.verify_angle / (2 * kPi / kBins))) + 1;
      for (int db = -span; db <= span; ++db) consider(patch_bins_[(b0 + db + 2 * kBins) % kBins]);
      consider(patch_bins_[kBins + 2]);
    } else {
      for (int k = kBins; k < kBins + 3; ++k) consider(patch_bins_[k]);
    }
    const size_t n_use = std::min(m.pts.size(), max_per_plane);
    double on = 0;
    for (size_t k = 0; k < n_use; ++k) {
      const Eigen::Vector3d x = T * m.pts[k];
      for (const auto& [b, slack] : cand) {
        if (std::abs(b->n.dot(x) - b->d) > s_.verify_distance + slack) continue;
        const Eigen::Vector3d r = x - b->o;
        const Eigen::Vector2d uv(b->u.dot(r), b->v.dot(r));
        if (uv.x() < b->lo.x() - s_.verify_edge || uv.y() < b->lo.y() - s_.verify_edge ||
            uv.x() > b->hi.x() + s_.verify_edge || uv.y() > b->hi.y() + s_.verify_edge)
          continue;
        if (in_rings(b->rings, m.extent_only ? 1 : b->rings.size(), uv, s_.verify_edge)) {
          on += 1;
          break;
        }
      }
    }
    const double w = m.w * double(m.pts.size()) / double(std::max<size_t>(1, n_use));
    ev.support += w * on;
    ev.conflict += w * (double(n_use) - on);
  }
  return ev;
}

void Aligner::prepare_site() {
  const auto& S = site_.surfaces();
  const double sin_v = std::sin(s_.vertical_tolerance), cos_v = std::cos(s_.vertical_tolerance);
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
        w.sem |= opening_bit(hz - w.zmin <= s_.door_floor_tolerance ? kOpeningDoor : kOpeningWindow);
      }
      bw_.push_back(w);
    } else if (std::abs(n.z()) >= cos_v) {
      const bool up = n.z() > 0;
      const bool sem = up ? (f.label == BIMPROJ_LABEL_FLOOR || f.label == BIMPROJ_LABEL_SLAB)
                          : (f.label == BIMPROJ_LABEL_CEILING || f.label == BIMPROJ_LABEL_SLAB);
      Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
      for (const auto& v : f.polygon.vertices) lo = lo.cwiseMin(v.head<2>()), hi = hi.cwiseMax(v.head<2>());
      bf_.push_back({k, up, f.plane.offset / n.z(), sem, lo, hi});
    }
  }
  // ... and from door / window surfaces lying in a wall.
  for (const Surface& f : S) {
    if (f.label != BIMPROJ_LABEL_DOOR && f.label != BIMPROJ_LABEL_WINDOW) continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& v : f.polygon.vertices) c += v;
    c /= double(f.polygon.vertices.size());
    for (BimWall& w : bw_) {
      const double along = w.t.dot(c.head<2>());
      if (std::abs(w.n.dot(c.head<2>()) - w.d) <= 0.3 && along > w.tmin && along < w.tmax && c.z() > w.zmin &&
          c.z() < w.zmax)
        w.sem |= opening_bit(f.label == BIMPROJ_LABEL_DOOR ? kOpeningDoor : kOpeningWindow);
    }
  }
  for (uint32_t k = 0; k < bw_.size(); ++k) {
    const double az = std::atan2(bw_[k].n.y(), bw_[k].n.x());
    const int b = std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * kBins), 0, kBins - 1);
    auto& groups = bins_[b];
    auto g = std::find_if(groups.begin(), groups.end(), [&](const WallGroup& x) { return x.n == bw_[k].n; });
    if (g == groups.end()) g = groups.insert(groups.end(), WallGroup{bw_[k].n, {}});
    g->by_d.emplace_back(bw_[k].d, k);
  }
  for (auto& groups : bins_)
    for (WallGroup& g : groups) std::sort(g.by_d.begin(), g.by_d.end());
}

void Aligner::prepare_map() {
  for (size_t i = 0; i < P_.size(); ++i) {
    const DetectedPlane& p = P_[i];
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
      mw_.push_back(w);
    } else if (p.orientation == kPlaneHorizontal &&
               (p.label == BIMPROJ_LABEL_FLOOR || p.label == BIMPROJ_LABEL_CEILING)) {
      mf_.push_back({i, p.normal.z() > 0, p.centroid.z(), p.centroid.head<2>()});
    }
  }
  std::stable_sort(mw_.begin(), mw_.end(), [](const MapWall& a, const MapWall& b) { return a.area > b.area; });
  // The walls that seed hypotheses (the first max_pair_planes) must span two directions:
  // in long rooms the largest walls are all parallel. Half by area, then the largest walls
  // not parallel to the first one, then the rest by area.
  const size_t P = std::min(mw_.size(), static_cast<size_t>(s_.max_pair_planes));
  if (mw_.size() > P && P >= 2) {
    const double c = std::cos(s_.min_pair_angle);
    std::vector<MapWall> sel(mw_.begin(), mw_.begin() + (P + 1) / 2), rest;
    for (size_t k = sel.size(); k < mw_.size(); ++k) {
      if (sel.size() < P && std::abs(mw_[k].n.dot(mw_[0].n)) < c) sel.push_back(mw_[k]);
      else rest.push_back(mw_[k]);
    }
    sel.insert(sel.end(), rest.begin(), rest.end());
    mw_ = std::move(sel);
  }
}

Eval Aligner::evaluate(const Pose& p, bool use_z, size_t n_walls, bool collect) const {
  Eval e;
  const double ang_tol = std::acos(s_.min_cos);
  const int bin_span = static_cast<int>(std::ceil(ang_tol / (2 * kPi / kBins))) + 1;
  const Eigen::Vector2d t2 = p.t.head<2>();
  const auto& S = site_.surfaces();
  Eigen::Matrix2d R2;
  R2 << std::cos(p.th), -std::sin(p.th), std::sin(p.th), std::cos(p.th);
  for (size_t q = 0; q < n_walls && q < mw_.size(); ++q) {
    const MapWall& m = mw_[q];
    const Eigen::Vector2d n = R2 * m.n, x = R2 * m.c + t2;
    const Eigen::Vector2d a0 = R2 * m.emin + t2, b0 = R2 * m.emax + t2;
    const double az = wrap(m.az + p.th);
    const int b = std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * kBins), 0, kBins - 1);
    int best = -1, best_db = 0;
    double best_cost = std::numeric_limits<double>::infinity(), best_dist = 0;
    bool best_sem = false;
    for (int db = -bin_span; db <= bin_span; ++db) {
      for (const WallGroup& g : bins_[(b + db + kBins) % kBins]) {
        if (g.n.dot(n) < s_.min_cos) continue;
        const double y = g.n.dot(x);
        auto it = std::lower_bound(g.by_d.begin(), g.by_d.end(), std::make_pair(y - s_.max_distance, uint32_t(0)));
        for (; it != g.by_d.end() && it->first <= y + s_.max_distance; ++it) {
          const uint32_t k = it->second;
          const BimWall& w = bw_[k];
          const double dist = std::abs(w.n.dot(x) - w.d);
          if (dist > s_.max_distance) continue;
          // Extent overlap, not infinite planes: the map wall must lie on the BIM surface.
          const double ta = w.t.dot(a0), tb = w.t.dot(b0);
          const double lo = std::min(ta, tb), hi = std::max(ta, tb);
          if (interval_overlap(lo, hi, w.tmin - s_.extent_tolerance, w.tmax + s_.extent_tolerance) <
              s_.min_overlap * (hi - lo))
            continue;
          if (use_z && interval_overlap(m.zmin + p.t.z(), m.zmax + p.t.z(), w.zmin - s_.extent_tolerance,
                                        w.zmax + s_.extent_tolerance) < s_.min_overlap * (m.zmax - m.zmin))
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
      const DetectedPlane& dp = P_[m.idx];
      const Eigen::Vector3d nb = S[bw_[best].idx].plane.normal;
      const Eigen::Vector3d nm = p.iso().linear() * dp.normal;
      e.matches.push_back({m.idx, bw_[best].idx, best_dist, std::acos(std::clamp(nb.dot(nm), -1.0, 1.0)), best_sem});
    }
  }
  if (use_z) {
    for (const MapFlat& m : mf_) {
      const Eigen::Vector2d x = R2 * m.c + t2;
      const double z = m.h + p.t.z();
      int best = -1;
      double bd = s_.max_distance;
      for (size_t k = 0; k < bf_.size(); ++k) {
        const BimFlat& f = bf_[k];
        if (f.up != m.up || std::abs(f.height - z) > bd) continue;
        const double tol = s_.extent_tolerance;
        if (x.x() < f.lo.x() - tol || x.y() < f.lo.y() - tol || x.x() > f.hi.x() + tol || x.y() > f.hi.y() + tol)
          continue;
        const Surface& sf = S[f.idx];
        if (distance_to_polygon(sf.polygon, sf.plane, Eigen::Vector3d(x.x(), x.y(), f.height)) > s_.extent_tolerance)
          continue;
        bd = std::abs(f.height - z);
        best = int(k);
      }
      if (best < 0) continue;
      ++e.n_geom;
      if (bf_[best].sem_ok) ++e.n_sem;
      if (collect) {
        const Eigen::Vector3d nb = S[bf_[best].idx].plane.normal;
        e.matches.push_back(
            {m.idx, bf_[best].idx, bd, std::acos(std::clamp(nb.dot(P_[m.idx].normal), -1.0, 1.0)), bf_[best].sem_ok});
      }
    }
  }
  e.score = double(e.n_geom) + s_.lambda * double(e.n_sem);  // eq. 5
  return e;
}

void Aligner::refine(Pose* p, const std::vector<PlaneMatch>& matches, double robust_scale) const {
  // Gauss-Newton over (yaw, tx, ty, tz): point-to-plane residuals of each matched map
  // plane's centroid and hull vertices against its BIM plane, each plane weighted equally.
  // With robust_scale > 0 each plane's weight is also Cauchy in its mean residual (IRLS): a
  // plane that passes the match gates but is not on the surface (a door leaf or glass set
  // back in its wall, a cabinet against it) must not pull the walls that are.
  const auto& S = site_.surfaces();
  for (int it = 0; it < s_.refine_iterations; ++it) {
    Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    const Eigen::Isometry3d T = p->iso();
    for (const PlaneMatch& m : matches) {
      const DetectedPlane& dp = P_[m.plane_index];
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

namespace {
// Whether `p` (robot position in bim) lies in one of `regions`; `floor_ok` judges a region's floor.
template <class F>
bool in_regions(const std::vector<ZoneRegion>& regions, const Eigen::Vector2d& p, F floor_ok) {
  for (const ZoneRegion& r : regions)
    if ((r.any_floor || floor_ok(r.floor_z)) && in_polygon(r.polygon, p)) return true;
  return false;
}
}  // namespace

bool Aligner::zone_xy_ok(const Pose& p) const {
  if (!zone_) return true;
  const Eigen::Vector2d xy = rot(p.th, zone_->robot_map.head<2>()) + p.t.head<2>();
  auto any = [](double) { return true; };
  if (!zone_->work.empty() && !in_regions(zone_->work, xy, any)) return false;
  if (!zone_->hint.empty() && !in_regions(zone_->hint, xy, any)) return false;
  if (zone_->has_yaw && std::abs(wrap(p.th + zone_->robot_yaw_map - zone_->yaw)) > zone_->yaw_tolerance) return false;
  return true;
}

bool Aligner::zone_ok(const Pose& p) const {
  if (!zone_) return true;
  if (!zone_xy_ok(p)) return false;
  const Eigen::Vector2d xy = rot(p.th, zone_->robot_map.head<2>()) + p.t.head<2>();
  // The map's floor under the robot lands at robot_floor_map_ + tz in bim (the rotation is about z).
  const double base_z = zone_->robot_map.z() + p.t.z();
  const bool have_floor = std::isfinite(robot_floor_map_);
  const double floor_bim = robot_floor_map_ + p.t.z();
  auto floor_ok = [&](double fz) {
    if (have_floor) return std::abs(floor_bim - fz) <= s_.zone_floor_tolerance;
    return base_z >= fz - s_.zone_floor_tolerance && base_z <= fz + s_.zone_max_base_height;
  };
  if (!zone_->work.empty() && !in_regions(zone_->work, xy, floor_ok)) return false;
  if (!zone_->hint.empty() && !in_regions(zone_->hint, xy, floor_ok)) return false;
  return true;
}

void Aligner::find_robot_floor() {
  if (!zone_) return;
  // The robot's floor: the highest map floor plane below its base whose extent is around it
  // (the floor it stands on, not a landing beside it), else the highest below it at all.
  const Eigen::Vector3d& r = zone_->robot_map;
  double best_near = -std::numeric_limits<double>::infinity(), best_any = best_near;
  for (const MapFlat& f : mf_) {
    if (!f.up || f.h > r.z() + 0.05) continue;
    best_any = std::max(best_any, f.h);
    const DetectedPlane& dp = P_[f.idx];
    std::vector<Eigen::Vector2d> hull;
    for (const auto& h : dp.hull) hull.push_back(h.head<2>());
    if (hull.size() >= 3 && in_polygon(hull, r.head<2>())) best_near = std::max(best_near, f.h);
  }
  const double h = std::isfinite(best_near) ? best_near : best_any;
  if (std::isfinite(h)) robot_floor_map_ = h;
}

std::vector<Pose> Aligner::select_hypotheses(std::vector<Cand>* cands, std::vector<bool>* kept_in) const {
  // Best distinct hypotheses by the cheap score (largest walls only, no z), then full scoring.
  // With a zone, up to max_hypotheses inside it and as many outside: copies elsewhere in the
  // building cannot crowd out the zone's own, and the best outside stays known (see below).
  // S counts matched walls, not what they cover: in a building of repeated units, dozens of
  // turned and mirrored copies match as many (small: furniture, reveals, fragments) walls as the
  // true pose and the true pose can rank below max_hypotheses of them, to be lost before the
  // evidence that would pick it is weighed (issue 12: the mirrored house at a 3 m LiDAR range,
  // true pose 33rd-48th by S; the verdict then stood between two wrong units). So as many again
  // are kept by the matched wall area (the cheap stand-in for the verified support): up to
  // max_hypotheses more, each distinct from every one kept.
  std::sort(cands->begin(), cands->end(), [](const Cand& a, const Cand& b) { return a.score > b.score; });
  std::vector<Pose> kept;
  auto keep_best = [&](const std::vector<const Cand*>& order) {
    size_t n_in = 0, n_out = 0;
    for (const Cand* c : order) {
      size_t& n = c->in_zone ? n_in : n_out;
      if (n >= s_.max_hypotheses) continue;
      bool dup = false;
      for (const Pose& k : kept)
        if (!distinct(k, c->pose)) {
          dup = true;
          break;
        }
      if (dup) continue;
      kept.push_back(c->pose);
      kept_in->push_back(c->in_zone);
      ++n;
    }
  };
  std::vector<const Cand*> order;
  for (const Cand& c : *cands) order.push_back(&c);
  keep_best(order);
  std::stable_sort(order.begin(), order.end(), [](const Cand* a, const Cand* b) { return a->area > b->area; });
  keep_best(order);
  return kept;
}

Error Aligner::run(AlignmentResult* out) {
  AlignmentResult res;
  if (zone_ && !zone_->has_robot)
    return make_error(BIMPROJ_E_STATE, "a work zone is set but not the robot's position (bimproj_alignment_set_robot)");
  prepare_site();
  prepare_map();
  find_robot_floor();
  auto finish = [&](int outcome, std::string why) {
    res.outcome = outcome;
    res.reason = std::move(why);
    *out = std::move(res);
    return Error::ok();
  };
  res.metrics.detected = mw_.size() + mf_.size();
  if (bw_.size() < 2) return finish(kInsufficient, "the site map has fewer than two wall surfaces");
  if (mw_.size() < 2)
    return finish(kInsufficient,
                  "the map has " + std::to_string(mw_.size()) + " wall plane(s); two non-parallel walls are needed");
  if (mf_.empty()) return finish(kInsufficient, "the map has no floor or ceiling plane for the vertical offset");
  std::vector<double> tz;
  for (const MapFlat& m : mf_)
    for (const BimFlat& f : bf_)
      if (m.up == f.up) tz.push_back(f.height - m.h);
  if (tz.empty()) return finish(kInsufficient, "no floor/ceiling correspondence between the map and the site map");
  std::sort(tz.begin(), tz.end());
  tz.erase(std::unique(tz.begin(), tz.end(), [](double a, double b) { return std::abs(a - b) < 0.02; }), tz.end());

  // BIM wall pairs: signed angle, corner and each wall's extent measured from the corner
  // (rigid invariants, so a map pair can only come from BIM pairs that look the same).
  struct BPair {
    double phi;
    uint32_t k, l;
    double ak, bk, al, bl;
  };
  const double ang_tol = std::acos(s_.min_cos);
  const double min_pair = std::max(0.0, s_.min_pair_angle - ang_tol);
  std::vector<BPair> bpairs;
  for (uint32_t k = 0; k < bw_.size(); ++k)
    for (uint32_t l = 0; l < bw_.size(); ++l) {
      if (k == l) continue;
      const BimWall &A = bw_[k], &B = bw_[l];
      const double phi = std::atan2(cross2(A.n, B.n), A.n.dot(B.n));
      if (std::abs(phi) < min_pair || std::abs(phi) > kPi - min_pair) continue;
      Eigen::Matrix2d M;
      M << A.n.transpose(), B.n.transpose();
      const Eigen::Vector2d c = M.inverse() * Eigen::Vector2d(A.d, B.d);
      const double tk = A.t.dot(c), tl = B.t.dot(c);
      bpairs.push_back({phi, k, l, A.tmin - tk, A.tmax - tk, B.tmin - tl, B.tmax - tl});
    }
  std::sort(bpairs.begin(), bpairs.end(), [](const BPair& a, const BPair& b) { return a.phi < b.phi; });

  const size_t P = std::min(mw_.size(), static_cast<size_t>(s_.max_pair_planes));
  std::vector<Cand> cands;
  std::unordered_set<uint64_t> seen;
  const double tol = s_.extent_tolerance;
  for (size_t i = 0; i < P; ++i)
    for (size_t j = i + 1; j < P; ++j) {
      const MapWall &A = mw_[i], &B = mw_[j];
      const double phi = std::atan2(cross2(A.n, B.n), A.n.dot(B.n));
      if (std::abs(phi) < s_.min_pair_angle || std::abs(phi) > kPi - s_.min_pair_angle) continue;
      Eigen::Matrix2d M;
      M << A.n.transpose(), B.n.transpose();
      const Eigen::Vector2d c = M.inverse() * Eigen::Vector2d(A.d, B.d);
      const double ai = A.t.dot(A.emin - c), bi = A.t.dot(A.emax - c), aj = B.t.dot(B.emin - c),
                   bj = B.t.dot(B.emax - c);
      auto lo_it = std::lower_bound(bpairs.begin(), bpairs.end(), phi - ang_tol,
                                    [](const BPair& p, double v) { return p.phi < v; });
      for (auto it = lo_it; it != bpairs.end() && it->phi <= phi + ang_tol; ++it) {
        if (interval_overlap(ai, bi, it->ak - tol, it->bk + tol) < s_.min_overlap * (bi - ai)) continue;
        if (interval_overlap(aj, bj, it->al - tol, it->bl + tol) < s_.min_overlap * (bj - aj)) continue;
        const BimWall &K = bw_[it->k], &L = bw_[it->l];
        const Eigen::Vector2d v = rot(-A.az, K.n) + rot(-B.az, L.n);
        Pose ps;
        ps.th = std::atan2(v.y(), v.x());
        Eigen::Matrix2d N;
        N << K.n.transpose(), L.n.transpose();
        const Eigen::Vector2d rhs(K.d - K.n.dot(rot(ps.th, A.c)), L.d - L.n.dot(rot(ps.th, B.c)));
        const Eigen::Vector2d t = N.inverse() * rhs;
        if (!t.allFinite()) continue;
        ps.t = Eigen::Vector3d(t.x(), t.y(), 0);
        ++res.hypotheses;
        const uint64_t key = (uint64_t(int64_t(std::lround(ps.th / 0.0087)) & 0xFFFF) << 48) ^
                             (uint64_t(int64_t(std::lround(t.x() / 0.05)) & 0xFFFFFF) << 24) ^
                             uint64_t(int64_t(std::lround(t.y() / 0.05)) & 0xFFFFFF);
        if (!seen.insert(key).second) continue;
        const Eval e = evaluate(ps, false, P, false);
        cands.push_back({ps, e.score, e.wall_area, zone_xy_ok(ps)});
      }
    }
  if (cands.empty()) return finish(kRefusedLowScore, "no pair of map walls matches a pair of site-map walls");
  std::vector<bool> kept_in;
  const std::vector<Pose> kept = select_hypotheses(&cands, &kept_in);
  struct Full {
    Pose pose;
    Eval eval;
    Evidence ev;
    bool in_zone = true;
    bool full_verified = false;  // verified with every sample (a contender must be)
  };
  std::vector<Full> full;
  for (size_t ki = 0; ki < kept.size(); ++ki) {
    const Pose& p0 = kept[ki];
    // Every height the map's floor/ceiling can take against a site-map floor/ceiling is scored.
    // Stacked identical storeys score the same at each of their heights: every height within
    // the ambiguity margin of the best stays a hypothesis of its own, so the evidence (and the
    // ambiguity rule) decides between storeys instead of the first height that scored best.
    // With a zone the heights on its floors and the others are chosen apart, so that another
    // storey cannot push the zone's own out of the kMaxHeightsPerHypothesis kept.
    std::vector<std::pair<double, double>> zs[2];  // (score, z), [0] outside the zone, [1] inside
    for (double z : tz) {
      Pose q = p0;
      q.t.z() = z;
      zs[kept_in[ki] && zone_ok(q) ? 1 : 0].emplace_back(evaluate(q, true, mw_.size(), false).score, z);
    }
    for (int side = 0; side < 2; ++side) {
      auto& zl = zs[side];
      if (zl.empty()) continue;
      std::stable_sort(zl.begin(), zl.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      std::vector<double> heights;
      for (const auto& [score, z] : zl) {
        if (score < zl.front().first - s_.ambiguity_margin || heights.size() >= kMaxHeightsPerHypothesis) break;
        bool near = false;
        for (double h : heights) near = near || std::abs(h - z) <= s_.distinct_translation;
        if (!near) heights.push_back(z);
      }
      for (double z : heights) {
        Pose p = p0;
        p.t.z() = z;
        for (int round = 0; round < 2; ++round) {
          Eval e = evaluate(p, true, mw_.size(), true);
          // Plain least squares first (the hypothesis may be centimetres off everywhere), the
          // robust weights once every true match sits near its surface.
          refine(&p, e.matches, round == 0 ? 0.0 : s_.refine_robust_scale);
        }
        // Judged after refinement (it moves the pose by centimetres): where it really puts the robot.
        const bool in = side == 1 && zone_ok(p);
        full.push_back({p, evaluate(p, true, mw_.size(), true), {}, in});
      }
    }
  }
  const bool verified = s_.verify > 0.5;
  if (verified) {
    prepare_verification();
    res.observed_area = observed_area_;
    // Coarse pass over every hypothesis, the full pass on the strongest few (the runner-up
    // decides ambiguity, so it must be verified as carefully as the best).
    const size_t coarse = static_cast<size_t>(s_.verify_coarse_samples);
    for (Full& f : full) f.ev = verify(f.pose, coarse);
    std::stable_sort(full.begin(), full.end(),
                     [](const Full& a, const Full& b) { return a.ev.support > b.ev.support; });
    // With a zone the strongest few inside it as well: they decide, the best outside only warns.
    const size_t nfull = static_cast<size_t>(s_.verify_full);
    for (size_t k = 0, in = 0; k < full.size(); ++k) {
      const bool top = k < nfull, top_in = full[k].in_zone && in < nfull;
      if (full[k].in_zone) ++in;
      full[k].full_verified = top || top_in;
      if (full[k].full_verified) full[k].ev = verify(full[k].pose, std::numeric_limits<size_t>::max());
    }
    // A plane given by hand says where its openings are only through its mask: a wall whose
    // mask disagrees with the BIM wall it lands on contradicts the hypothesis by one opening.
    for (Full& f : full)
      for (const PlaneMatch& m : f.eval.matches)
        if (!m.semantic && P_[m.plane_index].support.empty()) f.ev.conflict += s_.semantic_area;
  }
  // Verified: the hypothesis with the most net evidence (observed area on BIM surfaces minus
  // area contradicting it) wins, S breaks ties; else the paper's S. A fragmented wall adds to N_geom once per fragment
  // but only its area to the support, so fragments cannot outvote the geometry.
  std::stable_sort(full.begin(), full.end(), [&](const Full& a, const Full& b) {
    if (verified) {
      const double ea = a.ev.support - a.ev.conflict, eb = b.ev.support - b.ev.conflict;
      if (std::abs(ea - eb) > 1e-9) return ea > eb;
    }
    return a.eval.score > b.eval.score;
  });
  auto fmt = [](double a) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", a);
    return std::string(b);
  };
  auto m2 = [&](double a) { return fmt(a) + " m^2"; };
  if (zone_) {
    // The zone is a prior, not a licence: it drops copies of the room elsewhere that explain the
    // map as well as the zone's own, never a place that explains it clearly better. If the best
    // hypothesis is outside the zone by the ambiguity rule's margin, the robot is probably not
    // where the plan assumes: refuse rather than claim the best fit inside.
    std::vector<Full> in;
    for (Full& f : full)
      if (f.in_zone) in.push_back(std::move(f));
      else ++res.zone_discarded;
    const Full* outside = full.front().in_zone ? nullptr : &full.front();
    if (in.empty())
      return finish(kRefusedLowScore,
                    "every hypothesis (" + std::to_string(res.zone_discarded) +
                        ") puts the robot outside the work zone / hint (position or floor): is it in the plan's zone?");
    if (outside) {
      const Full& zb = in.front();
      bool clearly = false;
      std::string by;
      if (verified) {
        const double need = std::max(s_.ambiguity_area, s_.ambiguity_ratio * observed_area_);
        const double gap = (outside->ev.support - outside->ev.conflict) - (zb.ev.support - zb.ev.conflict);
        clearly = gap >= need;
        by = m2(gap) + " more net observed area";
      } else {
        clearly = outside->eval.score - zb.eval.score >= s_.ambiguity_margin;
        by = "S " + fmt(outside->eval.score) + " vs " + fmt(zb.eval.score);
      }
      if (clearly) {
        const Eigen::Vector3d p = outside->pose.iso() * zone_->robot_map;
        char at[96];
        std::snprintf(at, sizeof at, "(%.2f, %.2f, %.2f)", p.x(), p.y(), p.z());
        res.best = AlignmentHypothesis{true, outside->pose.iso(), outside->eval.score, outside->eval.n_geom,
                                       outside->eval.n_sem};
        res.best.support = outside->ev.support;
        res.best.conflict = outside->ev.conflict;
        return finish(kRefusedLowScore, "the map fits the site clearly better (" + by +
                                            ") with the robot outside the work zone, at " + at +
                                            " in bim: is the robot in the plan's zone?");
      }
    }
    full = std::move(in);
  }
  const Full& B = full.front();
  auto hyp = [](const Full& f) {
    AlignmentHypothesis h{true, f.pose.iso(), f.eval.score, f.eval.n_geom, f.eval.n_sem};
    h.support = f.ev.support;
    h.conflict = f.ev.conflict;
    return h;
  };
  res.best = hyp(B);
  for (size_t k = 1; k < full.size(); ++k)
    if (distinct(full[k].pose, B.pose)) {
      res.second = hyp(full[k]);
      break;
    }
  res.matches = B.eval.matches;
  fill_match_metrics(&res.metrics, res.matches);
  const double wall_ratio = double(B.eval.walls_matched) / double(mw_.size());
  if (B.eval.score < s_.min_score)
    return finish(kRefusedLowScore,
                  "best score " + std::to_string(B.eval.score) + " is below min_score " + std::to_string(s_.min_score));
  // Verified runs weigh the match by area (min_support below): furniture and fragments are many
  // small walls, so a count of unmatched walls would refuse every furnished room.
  if (!verified && wall_ratio < s_.min_match_ratio)
    return finish(kRefusedLowScore, "only " + std::to_string(B.eval.walls_matched) + " of " +
                                        std::to_string(mw_.size()) +
                                        " walls match the site map (a different building?)");
  // The hypotheses an ambiguous verdict leaves standing: best, runner-up, then any other distinct
  // one `still` keeps (the same rule that kept the runner-up).
  auto contenders = [&](auto still) {
    res.contenders = {res.best, res.second};
    std::vector<const Pose*> taken{&B.pose};
    for (size_t k = 1; k < full.size() && res.contenders.size() < AlignmentResult::kMaxContenders; ++k) {
      if (std::any_of(taken.begin(), taken.end(), [&](const Pose* t) { return !distinct(*t, full[k].pose); })) continue;
      taken.push_back(&full[k].pose);
      if (taken.size() > 2 && still(full[k])) res.contenders.push_back(hyp(full[k]));  // [1]: the runner-up, in
    }
  };
  if (!verified) {
    if (res.second.valid && B.eval.score - res.second.score < s_.ambiguity_margin) {
      contenders([&](const Full& f) { return B.eval.score - f.eval.score < s_.ambiguity_margin; });
      return finish(kAmbiguous, "runner-up hypothesis scores " + std::to_string(res.second.score) + " against " +
                                    std::to_string(B.eval.score) + " (symmetric room?)");
    }
    return finish(kAligned, "");
  }
  const double share = observed_area_ > 0 ? B.ev.support / observed_area_ : 0.0;
  if (share < s_.min_support)
    return finish(kRefusedLowScore, "only " + m2(B.ev.support) + " of " + m2(observed_area_) +
                                        " observed plane area lies on the site map's surfaces (min_support " +
                                        fmt(s_.min_support) + "; a different building?)");
  // The runner-up is ruled out only by evidence against it: observed surface where the BIM has
  // free space or an opening, more of it than the best leaves unexplained by a margin that grows
  // with the observed area (edge effects and residual misalignment do). Clutter and as-built
  // deviations contradict every hypothesis alike and cancel in the difference. Fewer matches
  // alone is no proof: a sparse map that never saw the door cannot tell a room from its mirror.
  if (res.second.valid) {
    const double excess = res.second.conflict - B.ev.conflict;
    const double need = std::max(s_.ambiguity_area, s_.ambiguity_ratio * observed_area_);
    if (excess < need) {
      // Name the likely cause: the same place on another storey, or a turned/shifted copy.
      const Eigen::Vector3d d = res.second.T_bim_map.translation() - B.pose.iso().translation();
      const bool storey =
          std::abs(d.z()) > s_.distinct_translation && d.head<2>().norm() <= s_.distinct_translation &&
          std::abs(wrap(std::atan2(res.second.T_bim_map.linear()(1, 0), res.second.T_bim_map.linear()(0, 0)) -
                        B.pose.th)) <= s_.distinct_yaw;
      char why[96];
      if (storey)
        std::snprintf(why, sizeof why, "the same place %.2f m %s: identical storeys?", std::abs(d.z()),
                      d.z() > 0 ? "higher" : "lower");
      else std::snprintf(why, sizeof why, "symmetric room, or openings not seen?");
      contenders([&](const Full& f) { return f.full_verified && f.ev.conflict - B.ev.conflict < need; });
      return finish(kAmbiguous, "runner-up (S " + fmt(res.second.score) + " vs " + fmt(B.eval.score) +
                                    ") is contradicted by only " + m2(std::max(0.0, excess)) +
                                    " more observed area than the best (" + m2(need) + " needed; " + why + ")");
    }
  }
  return finish(kAligned, "");
}

}  // namespace

Error align_planes(const std::vector<DetectedPlane>& planes, const SiteMap& site, const AlignmentSettings& s,
                   AlignmentResult* out, const AlignmentZone* zone) {
  Aligner a(planes, site, s, zone);
  return a.run(out);
}

}  // namespace bimproj
