// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment_hypotheses.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

namespace bimproj::align {

std::vector<PairCandidate> pair_hypotheses(const Scene& scene, const ZonePrior& zone, size_t* generated) {
  const AlignmentSettings& s = scene.s;
  // BIM wall pairs: signed angle, corner and each wall's extent measured from the corner
  // (rigid invariants, so a map pair can only come from BIM pairs that look the same).
  struct BPair {
    double phi;
    uint32_t k, l;
    double ak, bk, al, bl;
  };
  const double ang_tol = std::acos(s.min_cos);
  const double min_pair = std::max(0.0, s.min_pair_angle - ang_tol);
  std::vector<BPair> bpairs;
  for (uint32_t k = 0; k < scene.bw.size(); ++k)
    for (uint32_t l = 0; l < scene.bw.size(); ++l) {
      if (k == l) continue;
      const BimWall &A = scene.bw[k], &B = scene.bw[l];
      const double phi = std::atan2(cross2(A.n, B.n), A.n.dot(B.n));
      if (std::abs(phi) < min_pair || std::abs(phi) > kPi - min_pair) continue;
      Eigen::Matrix2d M;
      M << A.n.transpose(), B.n.transpose();
      const Eigen::Vector2d c = M.inverse() * Eigen::Vector2d(A.d, B.d);
      const double tk = A.t.dot(c), tl = B.t.dot(c);
      bpairs.push_back({phi, k, l, A.tmin - tk, A.tmax - tk, B.tmin - tl, B.tmax - tl});
    }
  std::sort(bpairs.begin(), bpairs.end(), [](const BPair& a, const BPair& b) { return a.phi < b.phi; });

  const size_t P = std::min(scene.mw.size(), static_cast<size_t>(s.max_pair_planes));
  std::vector<PairCandidate> cands;
  std::unordered_set<uint64_t> seen;
  const double tol = s.extent_tolerance;
  for (size_t i = 0; i < P; ++i)
    for (size_t j = i + 1; j < P; ++j) {
      const MapWall &A = scene.mw[i], &B = scene.mw[j];
      const double phi = std::atan2(cross2(A.n, B.n), A.n.dot(B.n));
      if (std::abs(phi) < s.min_pair_angle || std::abs(phi) > kPi - s.min_pair_angle) continue;
      Eigen::Matrix2d M;
      M << A.n.transpose(), B.n.transpose();
      const Eigen::Vector2d c = M.inverse() * Eigen::Vector2d(A.d, B.d);
      const double ai = A.t.dot(A.emin - c), bi = A.t.dot(A.emax - c), aj = B.t.dot(B.emin - c),
                   bj = B.t.dot(B.emax - c);
      auto lo_it = std::lower_bound(bpairs.begin(), bpairs.end(), phi - ang_tol,
                                    [](const BPair& p, double v) { return p.phi < v; });
      for (auto it = lo_it; it != bpairs.end() && it->phi <= phi + ang_tol; ++it) {
        if (interval_overlap(ai, bi, it->ak - tol, it->bk + tol) < s.min_overlap * (bi - ai)) continue;
        if (interval_overlap(aj, bj, it->al - tol, it->bl + tol) < s.min_overlap * (bj - aj)) continue;
        const BimWall &K = scene.bw[it->k], &L = scene.bw[it->l];
        const Eigen::Vector2d v = rot(-A.az, K.n) + rot(-B.az, L.n);
        Pose ps;
        ps.th = std::atan2(v.y(), v.x());
        Eigen::Matrix2d N;
        N << K.n.transpose(), L.n.transpose();
        const Eigen::Vector2d rhs(K.d - K.n.dot(rot(ps.th, A.c)), L.d - L.n.dot(rot(ps.th, B.c)));
        const Eigen::Vector2d t = N.inverse() * rhs;
        if (!t.allFinite()) continue;
        ps.t = Eigen::Vector3d(t.x(), t.y(), 0);
        ++*generated;
        const uint64_t key = (uint64_t(int64_t(std::lround(ps.th / 0.0087)) & 0xFFFF) << 48) ^
                             (uint64_t(int64_t(std::lround(t.x() / 0.05)) & 0xFFFFFF) << 24) ^
                             uint64_t(int64_t(std::lround(t.y() / 0.05)) & 0xFFFFFF);
        if (!seen.insert(key).second) continue;
        const Eval e = scene.evaluate(ps, false, P, false);
        cands.push_back({ps, e.score, e.wall_area, zone.xy_ok(ps)});
      }
    }
  return cands;
}

std::vector<Pose> keep_hypotheses(const Scene& scene, std::vector<PairCandidate>* cands, std::vector<bool>* kept_in) {
  const AlignmentSettings& s = scene.s;
  // Best distinct hypotheses by the cheap score (largest walls only, no z), then full scoring.
  // With a zone, up to max_hypotheses inside it and as many outside: copies elsewhere in the
  // building cannot crowd out the zone's own, and the best outside stays known (alignment_verdict: zone_refuses).
  // S counts matched walls, not what they cover: in a building of repeated units, dozens of
  // turned and mirrored copies match as many (small: furniture, reveals, fragments) walls as the
  // true pose and the true pose can rank below max_hypotheses of them, to be lost before the
  // evidence that would pick it is weighed (issue 12: the mirrored house at a 3 m LiDAR range,
  // true pose 33rd-48th by S; the verdict then stood between two wrong units). So as many again
  // are kept by the matched wall area (the cheap stand-in for the verified support): up to
  // max_hypotheses more, each distinct from every one kept.
  std::sort(cands->begin(), cands->end(),
            [](const PairCandidate& a, const PairCandidate& b) { return a.score > b.score; });
  std::vector<Pose> kept;
  auto keep_best = [&](const std::vector<const PairCandidate*>& order) {
    size_t n_in = 0, n_out = 0;
    for (const PairCandidate* c : order) {
      size_t& n = c->in_zone ? n_in : n_out;
      if (n >= s.max_hypotheses) continue;
      bool dup = false;
      for (const Pose& k : kept)
        if (!scene.distinct(k, c->pose)) {
          dup = true;
          break;
        }
      if (dup) continue;
      kept.push_back(c->pose);
      kept_in->push_back(c->in_zone);
      ++n;
    }
  };
  std::vector<const PairCandidate*> order;
  for (const PairCandidate& c : *cands) order.push_back(&c);
  keep_best(order);
  std::stable_sort(order.begin(), order.end(),
                   [](const PairCandidate* a, const PairCandidate* b) { return a->area > b->area; });
  keep_best(order);
  return kept;
}

}  // namespace bimproj::align
