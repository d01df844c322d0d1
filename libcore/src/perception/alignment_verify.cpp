// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment_verify.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "geometry/polygon.hpp"

namespace bimproj::align {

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

Verifier::Verifier(const Scene& scene) : scene_(scene) {
  // Every BIM surface can carry observed area, door leaves and glass included (a closed door
  // is seen where it is); what is not on one of them contradicts the hypothesis.
  for (const Surface& f : scene_.site.surfaces()) {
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
  const double sin_v = std::sin(scene_.s.vertical_tolerance), cos_v = std::cos(scene_.s.vertical_tolerance);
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
    const DetectedPlane& p = scene_.planes[i];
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
      const double cell = scene_.s.verify_cell;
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
    const size_t cap = static_cast<size_t>(scene_.s.verify_max_samples);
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
  for (const MapWall& w : scene_.mw) add(w.idx);
  for (const MapFlat& f : scene_.mf) add(f.idx);
}

Evidence Verifier::verify(const Pose& p, size_t max_per_plane) const {
  Evidence ev;
  const Eigen::Isometry3d T = p.iso();
  const double cos_v = std::cos(scene_.s.verify_angle);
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
        if (std::abs(b.n.dot(c) - b.d) > scene_.s.verify_distance + slack) continue;
        // ... and whose extent the plane's samples can reach (floors of a storey share one plane).
        const Eigen::Vector3d r = c - b.o;
        const double gu = b.u.dot(r), gv = b.v.dot(r), g = m.reach + scene_.s.verify_edge;
        if (gu < b.lo.x() - g || gv < b.lo.y() - g || gu > b.hi.x() + g || gv > b.hi.y() + g) continue;
        cand.emplace_back(&b, slack);
      }
    };
    if (std::abs(n.z()) <= std::sin(scene_.s.vertical_tolerance)) {
      const double az = std::atan2(n.y(), n.x());
      const int b0 = std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * kBins), 0, kBins - 1);
      const int span = static_cast<int>(std::ceil(scene_.s.verify_angle / (2 * kPi / kBins))) + 1;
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
        if (std::abs(b->n.dot(x) - b->d) > scene_.s.verify_distance + slack) continue;
        const Eigen::Vector3d r = x - b->o;
        const Eigen::Vector2d uv(b->u.dot(r), b->v.dot(r));
        if (uv.x() < b->lo.x() - scene_.s.verify_edge || uv.y() < b->lo.y() - scene_.s.verify_edge ||
            uv.x() > b->hi.x() + scene_.s.verify_edge || uv.y() > b->hi.y() + scene_.s.verify_edge)
          continue;
        if (in_rings(b->rings, m.extent_only ? 1 : b->rings.size(), uv, scene_.s.verify_edge)) {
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

void verify_and_rank(const Scene& scene, std::vector<Hypothesis>* hyps, double* observed_area) {
  const AlignmentSettings& s = scene.s;
  std::vector<Hypothesis>& full = *hyps;
  const bool verified = s.verify > 0.5;
  if (verified) {
    const Verifier V(scene);
    *observed_area = V.observed_area();
    // Coarse pass over every hypothesis, the full pass on the strongest few (the runner-up
    // decides ambiguity, so it must be verified as carefully as the best).
    const size_t coarse = static_cast<size_t>(s.verify_coarse_samples);
    for (Hypothesis& f : full) f.ev = V.verify(f.pose, coarse);
    std::stable_sort(full.begin(), full.end(),
                     [](const Hypothesis& a, const Hypothesis& b) { return a.ev.support > b.ev.support; });
    // With a zone the strongest few inside it as well: they decide, the best outside only warns.
    const size_t nfull = static_cast<size_t>(s.verify_full);
    for (size_t k = 0, in = 0; k < full.size(); ++k) {
      const bool top = k < nfull, top_in = full[k].in_zone && in < nfull;
      if (full[k].in_zone) ++in;
      full[k].full_verified = top || top_in;
      if (full[k].full_verified) full[k].ev = V.verify(full[k].pose, std::numeric_limits<size_t>::max());
    }
    // A plane given by hand says where its openings are only through its mask: a wall whose
    // mask disagrees with the BIM wall it lands on contradicts the hypothesis by one opening.
    for (Hypothesis& f : full)
      for (const PlaneMatch& m : f.eval.matches)
        if (!m.semantic && scene.planes[m.plane_index].support.empty()) f.ev.conflict += s.semantic_area;
  }
  // Verified: the hypothesis with the most net evidence (observed area on BIM surfaces minus
  // area contradicting it) wins, S breaks ties; else the paper's S. A fragmented wall adds to N_geom once per fragment
  // but only its area to the support, so fragments cannot outvote the geometry.
  std::stable_sort(full.begin(), full.end(), [&](const Hypothesis& a, const Hypothesis& b) {
    if (verified) {
      const double ea = a.ev.support - a.ev.conflict, eb = b.ev.support - b.ev.conflict;
      if (std::abs(ea - eb) > 1e-9) return ea > eb;
    }
    return a.eval.score > b.eval.score;
  });
}

}  // namespace bimproj::align
