// SPDX-License-Identifier: Apache-2.0
#include "check/camera_check.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/tolerances.hpp"
#include "geometry/transform.hpp"

namespace bimproj::check {

// search_px and max_error_mm: bimprojd's check.* ranges (2-100 px, 0.1-100 mm) won here (issue #15);
// the daemon's keys take their range from this table.
std::vector<SettingEntry> CameraCheckSettings::table() {
  return {
      {"sample_step", &sample_step, 0.001, 1.0, false, "m", "outline samples this far apart on the surface"},
      {"corner_margin", &corner_margin, 0.0, 1.0, false, "m",
       "no samples this close to a vertex, where two lines meet"},
      {"search_px", &search_px, 2.0, 100.0, false, "px", "profile half-length across the expected line"},
      {"min_contrast", &min_contrast, 1.0, 255.0, false, "grey levels", "stripe peak above the profile's median"},
      {"min_found_fraction", &min_found_fraction, 0.0, 1.0, false, "",
       "of the samples in view, found ones at least (else not found)"},
      {"min_samples", &min_samples, 3, 1e6, true, "", "found samples of an outline at least"},
      {"min_in_view", &min_in_view, 0.0, 1.0, false, "",
       "share of an outline's samples in the image at least (else not in view)"},
      {"outlier_mm", &outlier_mm, 0.01, 1000.0, false, "mm",
       "smallest robust gate on a sample's residual from its outline's fit"},
      {"max_error_mm", &max_error_mm, 0.1, 100.0, false, "mm", "an outline whose worst point is farther fails"},
      {"refine", &refine, 0, 1, true, "", "1 = refine T_bim_projector from all found outlines"},
      {"refine_min_samples", &refine_min_samples, 6, 1e7, true, "", "found samples needed for a refinement"},
      {"iterations", &iterations, 1, 100, true, "", "Gauss-Newton steps at most"},
      {"max_direction_std_mm", &max_direction_std_mm, 0.001, 1000.0, false, "mm",
       "a pose direction whose 1-sigma at the surfaces is larger is left alone"},
      {"noise_floor_mm", &noise_floor_mm, 0.0, 100.0, false, "mm", "residual RMS assumed at least this for that sigma"},
      {"max_correction_m", &max_correction_m, 0.0, 10.0, false, "m", "larger refinements are refused (a wrong match)"},
      {"max_correction_deg", &max_correction_deg, 0.0, 90.0, false, "deg", "likewise for rotation"},
  };
}

namespace {

// Largest side of the camera image [px] (the error message spells the value).
constexpr int kMaxCameraSidePx = 16384;
// An outline normal shorter than this is zero (inputs are unit-scale).
constexpr double kMinNormalNorm = 1e-9;
// Largest distance of an outline vertex from the outline's mean plane [m] (the message says 1 mm).
constexpr double kMaxOffPlaneM = 1e-3;
// Twice the outer ring's area below this is no area [m^2] (collinear vertices).
constexpr double kMinTwiceAreaM2 = 1e-8;
// An outline edge shorter than this gets no samples [m].
constexpr double kMinEdgeM = 1e-6;
// The step along a sample's in-plane edge normal projected to find the image normal [m], and the
// shortest image step that still gives it a direction [px].
constexpr double kNormalProbeM = 1e-3;
constexpr double kMinNormalProbePx = 1e-9;
// Samples nearer the camera plane than this are out of the lens model's reach [m].
constexpr double kCameraNearM = 0.05;
// cv::undistortPoints iterated to convergence (step cap, epsilon) rather than OpenCV's default
// 5 steps: a strong lens would leave a bias of a good fraction of a pixel at the image corners.
constexpr int kUndistortMaxIterations = 50;
constexpr double kUndistortEps = 1e-12;
// fit_outline: rounds of fit and outlier gating at most; the smallest eigenvalue per sample of
// the normal matrix (unit in-plane normals) below which the found edges are too nearly parallel;
// the gate at kGateSigmas robust sigmas (MAD scaled by 1.4826, its ratio to sigma for Gaussian noise).
constexpr int kOutlineFitRounds = 4;
constexpr double kMinEigenPerSample = 0.02;
constexpr double kGateSigmas = 3.0, kMadToSigma = 1.4826;
// A projector ray closer than this to parallel with the outline's plane (|n . w|, unit vectors)
// meets it nowhere useful: the sample is skipped in that linearisation.
constexpr double kMinRayIncidence = 1e-9;
// Gauss-Newton stops when a step moves the projector less than this [m] and turns it less [rad].
constexpr double kConvergedStepM = 1e-7, kConvergedStepRad = 1e-8;

}  // namespace

Error camera_from_arrays(int width, int height, const double* K, const double* dist, const double* T_pc,
                         CameraModel* out) {
  if (!K || !T_pc) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "camera K or T_projector_camera is NULL");
  if (width <= 0 || height <= 0 || width > kMaxCameraSidePx || height > kMaxCameraSidePx)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "camera image size must be in [1, 16384] px");
  CameraModel c;
  c.width = width;
  c.height = height;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(K[i])) return make_error(BIMPROJ_E_NOT_FINITE, "camera K is NaN or infinite");
    c.K(i / 3, i % 3) = K[i];
  }
  if (!(c.K(0, 0) > 0.0) || !(c.K(1, 1) > 0.0) || c.K(0, 1) != 0.0 || c.K(1, 0) != 0.0 || c.K(2, 0) != 0.0 ||
      c.K(2, 1) != 0.0 || c.K(2, 2) != 1.0)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "camera K must be [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  if (dist)
    for (int i = 0; i < 5; ++i) {
      if (!std::isfinite(dist[i])) return make_error(BIMPROJ_E_NOT_FINITE, "camera distortion is NaN or infinite");
      c.dist[i] = dist[i];
    }
  if (auto e = transform_from_array(T_pc, kRigidTol, &c.T_projector_camera)) {
    e.message = "T_projector_camera: " + e.message;
    return e;
  }
  *out = c;
  return Error::ok();
}

Error make_outline(uint32_t item, const char* guid, const double* normal, const double* v, size_t nv,
                   const uint32_t* ring_start, size_t num_rings, CheckOutline* out) {
  if (!normal) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "outline normal is NULL");
  if (nv == 0) return make_error(BIMPROJ_E_GEOMETRY, "outline has no vertices");
  if (!v) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "outline vertices are NULL");
  if (num_rings > 0 && !ring_start) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "ring_start is NULL");
  if (nv > kMaxOutlineVertices) return make_error(BIMPROJ_E_OUT_OF_RANGE, "too many outline vertices");
  CheckOutline o;
  o.item = item;
  o.guid = guid ? guid : "";
  Eigen::Vector3d n(normal[0], normal[1], normal[2]);
  if (!n.allFinite()) return make_error(BIMPROJ_E_NOT_FINITE, "outline normal is NaN or infinite");
  if (!(n.norm() > kMinNormalNorm)) return make_error(BIMPROJ_E_GEOMETRY, "outline normal is zero");
  o.normal = n.normalized();
  o.vertices.reserve(nv);
  for (size_t i = 0; i < nv; ++i) {
    const Eigen::Vector3d p(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    if (!p.allFinite())
      return make_error(BIMPROJ_E_NOT_FINITE, "outline vertex " + std::to_string(i) + " is NaN or infinite");
    o.vertices.push_back(p);
  }
  if (num_rings == 0) {
    o.ring_start = {0};
  } else {
    o.ring_start.assign(ring_start, ring_start + num_rings);
    if (o.ring_start[0] != 0) return make_error(BIMPROJ_E_GEOMETRY, "ring_start[0] must be 0");
  }
  for (size_t r = 0; r < o.ring_start.size(); ++r) {
    const size_t b = o.ring_start[r], e = r + 1 < o.ring_start.size() ? o.ring_start[r + 1] : nv;
    if (e > nv || e < b + 3)
      return make_error(BIMPROJ_E_GEOMETRY,
                        "ring " + std::to_string(r) +
                            " must have at least 3 vertices (ring_start strictly increasing, within the vertices)");
  }
  // The plane's offset relative to the first vertex, so a georeferenced model keeps its precision.
  const Eigen::Vector3d p0 = o.vertices[0];
  double mean = 0;
  for (const auto& p : o.vertices) mean += o.normal.dot(p - p0);
  mean /= static_cast<double>(nv);
  for (size_t i = 0; i < nv; ++i)
    if (std::fabs(o.normal.dot(o.vertices[i] - p0) - mean) > kMaxOffPlaneM)
      return make_error(BIMPROJ_E_GEOMETRY,
                        "outline vertex " + std::to_string(i) + " is more than 1 mm off the outline's plane");
  o.offset = o.normal.dot(p0) + mean;
  double area2 = 0;
  {
    const size_t e = o.ring_start.size() > 1 ? o.ring_start[1] : nv;
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < e; ++i) acc += (o.vertices[i] - p0).cross(o.vertices[(i + 1) % e] - p0);
    area2 = std::fabs(acc.dot(o.normal));
  }
  if (!(area2 > kMinTwiceAreaM2))
    return make_error(BIMPROJ_E_GEOMETRY, "outline's outer ring has no area (collinear vertices)");
  *out = std::move(o);
  return Error::ok();
}

namespace {

// Walls: u horizontal (z x n), v up; floors and ceilings (|n_z| > kHelperAxisMaxAbsZ): u along
// bim x, v = n x u.
void surface_basis(const Eigen::Vector3d& n, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  if (std::fabs(n.z()) > kHelperAxisMaxAbsZ) *u = (Eigen::Vector3d::UnitX() - n.x() * n).normalized();
  else *u = Eigen::Vector3d::UnitZ().cross(n).normalized();
  *v = n.cross(*u);
}

struct Sample {
  size_t outline = 0;
  Eigen::Vector3d X, m;  // expected point (bim) and the in-plane unit normal of its edge
  Eigen::Vector2d c_pred = Eigen::Vector2d::Zero(), g = Eigen::Vector2d::Zero();  // predicted pixel, image normal
  bool in_view = false, found = false, inlier = false;
  Eigen::Vector3d q = Eigen::Vector3d::Zero();  // the light, back-projected onto the plane (bim)
  double r = 0;                                 // m . (q - X) [m]
};

void sample_outlines(const std::vector<CheckOutline>& outlines, const CameraCheckSettings& s,
                     std::vector<Sample>* out) {
  constexpr double kSharpTurn = 0.94;  // cos 20 deg: only real corners get the margin, not a polygonised arc
  for (size_t k = 0; k < outlines.size(); ++k) {
    const auto& o = outlines[k];
    for (size_t r = 0; r < o.ring_start.size(); ++r) {
      const size_t b = o.ring_start[r], e = r + 1 < o.ring_start.size() ? o.ring_start[r + 1] : o.vertices.size();
      const size_t n = e - b;
      auto V = [&](size_t i) { return o.vertices[b + (i + n) % n]; };
      auto sharp = [&](size_t i) {
        const Eigen::Vector3d d0 = (V(i) - V(i - 1)).normalized(), d1 = (V(i + 1) - V(i)).normalized();
        return d0.dot(d1) < kSharpTurn;
      };
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d a = V(i), c = V(i + 1);
        const double len = (c - a).norm();
        if (!(len > kMinEdgeM)) continue;
        const Eigen::Vector3d dir = (c - a) / len;
        const double m0 = sharp(i) ? s.corner_margin : 0.0, m1 = sharp(i + 1) ? s.corner_margin : 0.0;
        const double span = len - m0 - m1;
        if (span < 0) continue;
        const int cnt = std::max(1, static_cast<int>(std::floor(span / s.sample_step)) + 1);
        for (int j = 0; j < cnt; ++j) {
          Sample x;
          x.outline = k;
          x.X = a + (m0 + (cnt == 1 ? 0.5 * span : span * j / (cnt - 1))) * dir;
          x.m = o.normal.cross(dir);
          out->push_back(x);
        }
      }
    }
  }
}

// Predicts each sample in the image and finds the lit stripe across it. The stripe centre is the
// intensity centroid around the peak, on a profile sampled every quarter pixel, bilinearly.
void find_stripes(const CameraModel& cam, const std::vector<CheckOutline>& outlines, const cv::Mat& img,
                  const Eigen::Isometry3d& T_bim_camera, const CameraCheckSettings& s, std::vector<Sample>* samples) {
  const Eigen::Isometry3d T_cb = T_bim_camera.inverse();
  const Eigen::Vector3d centre = T_bim_camera.translation();
  const cv::Matx33d K(cam.K(0, 0), 0, cam.K(0, 2), 0, cam.K(1, 1), cam.K(1, 2), 0, 0, 1);
  const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(cam.dist));
  constexpr double kStepPx = 0.25;
  const int half = static_cast<int>(std::ceil(s.search_px / kStepPx));
  const int len = 2 * half + 1;

  std::vector<cv::Point3d> pts;
  std::vector<size_t> idx;
  pts.reserve(2 * samples->size());
  for (size_t i = 0; i < samples->size(); ++i) {
    const Sample& x = (*samples)[i];
    const auto& n = outlines[x.outline].normal;
    const Eigen::Vector3d a = T_cb * x.X, b = T_cb * (x.X + kNormalProbeM * x.m);
    // Seen from behind, or too close to the camera plane for the lens model: not in view.
    if (n.dot(centre - x.X) <= 0.0 || a.z() < kCameraNearM || b.z() < kCameraNearM) continue;
    pts.emplace_back(a.x(), a.y(), a.z());
    pts.emplace_back(b.x(), b.y(), b.z());
    idx.push_back(i);
  }
  if (idx.empty()) return;
  std::vector<cv::Point2d> uv;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, uv);

  std::vector<size_t> vis;
  cv::Mat mapx(static_cast<int>(idx.size()), len, CV_32F), mapy(static_cast<int>(idx.size()), len, CV_32F);
  for (size_t j = 0; j < idx.size(); ++j) {
    Sample& x = (*samples)[idx[j]];
    const Eigen::Vector2d c(uv[2 * j].x, uv[2 * j].y), d(uv[2 * j + 1].x - c.x(), uv[2 * j + 1].y - c.y());
    if (!(d.norm() > kMinNormalProbePx)) continue;
    x.c_pred = c;
    x.g = d.normalized();
    const Eigen::Vector2d p0 = c - half * kStepPx * x.g, p1 = c + half * kStepPx * x.g;
    auto inside = [&](const Eigen::Vector2d& p) {
      return p.x() >= 0 && p.y() >= 0 && p.x() <= cam.width - 1 && p.y() <= cam.height - 1;
    };
    if (!inside(p0) || !inside(p1)) continue;
    x.in_view = true;
    const int row = static_cast<int>(vis.size());
    for (int k = 0; k < len; ++k) {
      const Eigen::Vector2d p = c + (k - half) * kStepPx * x.g;
      mapx.at<float>(row, k) = static_cast<float>(p.x());
      mapy.at<float>(row, k) = static_cast<float>(p.y());
    }
    vis.push_back(idx[j]);
  }
  if (vis.empty()) return;
  const cv::Rect rows(0, 0, len, static_cast<int>(vis.size()));
  cv::Mat prof;
  cv::remap(img, prof, mapx(rows), mapy(rows), cv::INTER_LINEAR, cv::BORDER_REPLICATE);

  std::vector<float> tmp(len);
  for (size_t j = 0; j < vis.size(); ++j) {
    Sample& x = (*samples)[vis[j]];
    const float* p = prof.ptr<float>(static_cast<int>(j));
    tmp.assign(p, p + len);
    std::nth_element(tmp.begin(), tmp.begin() + len / 2, tmp.end());
    const double bg = tmp[len / 2];
    const int top = static_cast<int>(std::max_element(p, p + len) - p);
    const double contrast = p[top] - bg;
    if (contrast < s.min_contrast) continue;
    const double half_max = bg + 0.5 * contrast;
    int a = top, b = top;
    while (a > 0 && p[a - 1] > half_max) --a;
    while (b < len - 1 && p[b + 1] > half_max) ++b;
    // A run touching the window's end is a line beyond the search or a filled area, not a stripe.
    if (a == 0 || b == len - 1) continue;
    bool other = false;  // a second line in the window: which one is ours cannot be told
    for (int k = 0; k < len && !other; ++k)
      if ((k < a - 1 || k > b + 1) && p[k] > half_max) other = true;
    if (other) continue;
    const int margin = static_cast<int>(std::lround(1.0 / kStepPx));
    double sw = 0, swk = 0;
    for (int k = std::max(0, a - margin); k <= std::min(len - 1, b + margin); ++k) {
      const double w = std::max(0.0, p[k] - bg);
      sw += w;
      swk += w * k;
    }
    if (!(sw > 0)) continue;
    const double shift = (swk / sw - half) * kStepPx;
    x.found = true;
    x.c_pred = x.c_pred + shift * x.g;  // from here on: the observed stripe centre
  }
}

void back_project(const CameraModel& cam, const std::vector<CheckOutline>& outlines,
                  const Eigen::Isometry3d& T_bim_camera, std::vector<Sample>* samples) {
  std::vector<cv::Point2d> px;
  std::vector<size_t> idx;
  for (size_t i = 0; i < samples->size(); ++i)
    if ((*samples)[i].found) {
      px.emplace_back((*samples)[i].c_pred.x(), (*samples)[i].c_pred.y());
      idx.push_back(i);
    }
  if (px.empty()) return;
  const cv::Matx33d K(cam.K(0, 0), 0, cam.K(0, 2), 0, cam.K(1, 1), cam.K(1, 2), 0, 0, 1);
  const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(cam.dist));
  std::vector<cv::Point2d> xy;
  cv::undistortPoints(
      px, xy, K, dist, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kUndistortMaxIterations, kUndistortEps));
  const Eigen::Vector3d o = T_bim_camera.translation();
  for (size_t j = 0; j < idx.size(); ++j) {
    Sample& x = (*samples)[idx[j]];
    const auto& ol = outlines[x.outline];
    const Eigen::Vector3d d = T_bim_camera.linear() * Eigen::Vector3d(xy[j].x, xy[j].y, 1.0);
    const double nd = ol.normal.dot(d);
    // Relative to the expected point, so far-from-origin coordinates keep their precision.
    const double t = nd != 0.0 ? ol.normal.dot(x.X - o) / nd : -1.0;
    if (!(t > 0.0) || !std::isfinite(t)) {
      x.found = false;
      continue;
    }
    x.q = o + t * d;
    x.r = x.m.dot(x.q - x.X);
  }
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// Offset (t_u, t_v) and rotation about the normal through the samples' centroid, from the
// residuals across each edge (the light's position along an edge cannot be seen on a line).
void fit_outline(const CheckOutline& o, const CameraCheckSettings& s, std::vector<Sample*>& found, OutlineCheck* res) {
  surface_basis(o.normal, &res->axis_u, &res->axis_v);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (auto* x : found) c += x->X - found[0]->X;
  c = found[0]->X + c / static_cast<double>(found.size());
  double rho = 0;
  for (auto* x : found) rho += (x->X - c).squaredNorm();
  rho = std::sqrt(rho / found.size());
  for (auto* x : found) x->inlier = true;
  Eigen::Vector3d sol = Eigen::Vector3d::Zero();
  for (int round = 0; round < kOutlineFitRounds; ++round) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    size_t n = 0;
    for (auto* x : found) {
      if (!x->inlier) continue;
      const Eigen::Vector3d a(x->m.dot(res->axis_u), x->m.dot(res->axis_v), x->m.dot(o.normal.cross(x->X - c)) / rho);
      A += a * a.transpose();
      b += a * x->r;
      ++n;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
    if (n < 3 || !(es.eigenvalues()[0] > kMinEigenPerSample * static_cast<double>(n))) {
      res->outcome = kCheckNotFound;
      res->reason = "the light's found edges are nearly parallel: its offset along them cannot be measured";
      return;
    }
    sol = es.eigenvectors() * ((es.eigenvectors().transpose() * b).array() / es.eigenvalues().array()).matrix();
    std::vector<double> dev;
    for (auto* x : found) {
      const Eigen::Vector3d a(x->m.dot(res->axis_u), x->m.dot(res->axis_v), x->m.dot(o.normal.cross(x->X - c)) / rho);
      dev.push_back(std::fabs(x->r - a.dot(sol)));
    }
    std::vector<double> tmp = dev;
    std::nth_element(tmp.begin(), tmp.begin() + tmp.size() / 2, tmp.end());
    const double gate = std::max(kGateSigmas * kMadToSigma * tmp[tmp.size() / 2], s.outlier_mm * 1e-3);
    bool changed = false;
    for (size_t i = 0; i < found.size(); ++i) {
      const bool in = dev[i] <= gate;
      changed |= in != found[i]->inlier;
      found[i]->inlier = in;
    }
    if (!changed) break;
  }
  double worst = 0, ss = 0;
  size_t used = 0;
  for (auto* x : found)
    if (x->inlier) {
      worst = std::max(worst, std::fabs(x->r));
      ss += x->r * x->r;
      ++used;
    }
  res->used = used;
  res->offset_mm[0] = 1e3 * sol[0];
  res->offset_mm[1] = 1e3 * sol[1];
  res->rotation_deg = sol[2] / rho * 180.0 / M_PI;
  res->max_error_mm = 1e3 * worst;
  res->rms_mm = used ? 1e3 * std::sqrt(ss / used) : 0.0;
  if (res->max_error_mm > s.max_error_mm) {
    res->outcome = kCheckFailed;
    res->reason = fmt("worst point %.2f mm from where it should be (limit %.2f mm)", res->max_error_mm, s.max_error_mm);
  } else {
    res->outcome = kCheckPassed;
    res->reason.clear();
  }
}

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// The refinement's problem: the samples in use, each one's projector ray direction (fixed by the
// frame rendered at T0), the scaling of rotations to displacements at the lever arm, and the
// current pose (R, t relative to t0).
struct PoseFit {
  const std::vector<CheckOutline>& outlines;
  std::vector<const Sample*> use;
  Eigen::Vector3d t0;
  std::vector<Eigen::Vector3d> dirs;
  Vec6 S;
  Eigen::Matrix3d R;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  // relative to t0
  std::vector<double> resid;                    // each sample's residual at the last linearisation [m]

  // Normal equations (scaled by S) and the sum of squared residuals at the current pose.
  void linearise(Mat6* H, Vec6* g, double* ss) {
    H->setZero();
    g->setZero();
    *ss = 0;
    for (size_t i = 0; i < use.size(); ++i) {
      const Sample& x = *use[i];
      const Eigen::Vector3d& n = outlines[x.outline].normal;
      const Eigen::Vector3d w = R * dirs[i];
      const double nw = n.dot(w);
      if (std::fabs(nw) < kMinRayIncidence) continue;
      const double sc = n.dot(x.X - t0 - t) / nw;
      const Eigen::Vector3d Y = t + sc * w;  // relative to t0
      const double e = x.m.dot(x.q - t0 - Y);
      resid[i] = e;
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - w * n.transpose() / nw;
      Eigen::Matrix<double, 1, 6> J;
      J.leftCols<3>() = -x.m.transpose() * P;
      J.rightCols<3>() = sc * x.m.transpose() * P * skew(w);
      const Eigen::Matrix<double, 1, 6> Jz = J.cwiseProduct(S.transpose());
      *H += Jz.transpose() * Jz;
      *g += Jz.transpose() * e;
      *ss += e * e;
    }
  }
};

// The constrained subspace from the first linearisation: the 1-sigma a direction would have
// at the surfaces, for the residual noise the fit shows (never assumed below a floor). The
// others go to res->unconstrained; returns the eigenvectors kept (columns of es).
std::vector<int> constrained_directions(const Eigen::SelfAdjointEigenSolver<Mat6>& es, const Vec6& g, double ss,
                                        size_t n, const Vec6& S, const CameraCheckSettings& s, CameraCheckResult* res) {
  const Vec6 z0 = es.eigenvectors().transpose() * (-g);
  double rr = 0;
  for (int k = 0; k < 6; ++k)
    if (es.eigenvalues()[k] > 0) rr += z0[k] * z0[k] / es.eigenvalues()[k];
  const double dof = std::max(1.0, static_cast<double>(n) - 6.0);
  const double sigma = std::max(std::sqrt(std::max(0.0, ss - rr) / dof), s.noise_floor_mm * 1e-3);
  std::vector<int> keep;
  for (int k = 0; k < 6; ++k) {
    const double lam = es.eigenvalues()[k];
    const double sd = lam > 0 ? sigma / std::sqrt(lam) : INFINITY;
    if (1e3 * sd > s.max_direction_std_mm) {
      UnconstrainedDirection u;
      u.twist = es.eigenvectors().col(k).cwiseProduct(S);
      u.std_mm = 1e3 * sd;
      res->unconstrained.push_back(u);
    } else {
      keep.push_back(k);
    }
  }
  return keep;
}

// Gauss-Newton steps restricted to the constrained subspace V (columns), from the normal
// equations H, g already at f's pose; stops when a step no longer moves the pose.
void gauss_newton_steps(const Eigen::Matrix<double, 6, Eigen::Dynamic>& V, int iterations, PoseFit* f, Mat6* H, Vec6* g,
                        double* ss) {
  for (int it = 0; it < iterations; ++it) {
    if (it > 0) f->linearise(H, g, ss);
    const Eigen::MatrixXd Hr = V.transpose() * *H * V;
    const Eigen::VectorXd dz = V * Hr.ldlt().solve(-(V.transpose() * *g));
    const Vec6 d = dz.cwiseProduct(f->S);
    f->t += d.head<3>();
    const Eigen::Vector3d w = d.tail<3>();
    if (w.norm() > 0) f->R = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * f->R;
    if (d.head<3>().norm() < kConvergedStepM && w.norm() < kConvergedStepRad) break;
  }
}

// What the refined pose predicts for each outline: its samples' residuals once the projector
// is where the refinement puts it (the daemon re-shows a failed item only if this is small).
void report_refined_residuals(const PoseFit& f, CameraCheckResult* res) {
  const size_t m = f.outlines.size();
  std::vector<double> worst_after(m, 0.0), ss_after(m, 0.0);
  std::vector<size_t> n_after(m, 0);
  for (size_t i = 0; i < f.use.size(); ++i) {
    const size_t k = f.use[i]->outline;
    worst_after[k] = std::max(worst_after[k], std::fabs(f.resid[i]));
    ss_after[k] += f.resid[i] * f.resid[i];
    ++n_after[k];
    res->worst_after_mm = std::max(res->worst_after_mm, 1e3 * std::fabs(f.resid[i]));
  }
  for (size_t k = 0; k < m && k < res->outlines.size(); ++k)
    if (n_after[k]) {
      res->outlines[k].refined_max_mm = 1e3 * worst_after[k];
      res->outlines[k].refined_rms_mm = 1e3 * std::sqrt(ss_after[k] / n_after[k]);
    }
}

// Gauss-Newton over (translation, rotation about the projector centre) in bim: where the
// projector's ray for each sample (its direction fixed by the frame rendered at T0) meets the
// outline's plane, against where the camera saw it, across the edge.
void refine_pose(const std::vector<CheckOutline>& outlines, const std::vector<Sample>& samples,
                 const Eigen::Isometry3d& T0, const CameraCheckSettings& s, CameraCheckResult* res) {
  res->T_bim_projector = T0;
  PoseFit f{outlines, {}, T0.translation(), {}, Vec6::Zero(), T0.linear(), Eigen::Vector3d::Zero(), {}};
  for (const auto& x : samples)
    if (x.found && x.inlier) f.use.push_back(&x);
  res->samples_used = f.use.size();
  if (!s.refine) {
    res->refine_reason = "refinement is off";
    return;
  }
  if (f.use.size() < static_cast<size_t>(s.refine_min_samples)) {
    res->refine_reason = "only " + std::to_string(f.use.size()) + " usable samples; the refinement needs " +
                         std::to_string(static_cast<size_t>(s.refine_min_samples));
    return;
  }
  double L2 = 0;
  for (const Sample* x : f.use) {
    f.dirs.push_back(f.R.transpose() * (x->X - f.t0));
    L2 += (x->X - f.t0).squaredNorm();
  }
  const double L = std::sqrt(L2 / f.use.size());
  res->lever_arm_m = L;
  f.S << 1, 1, 1, 1 / L, 1 / L, 1 / L;
  f.resid.assign(f.use.size(), 0.0);
  Mat6 H;
  Vec6 g;
  double ss = 0;
  f.linearise(&H, &g, &ss);
  res->rms_before_mm = 1e3 * std::sqrt(ss / f.use.size());
  Eigen::SelfAdjointEigenSolver<Mat6> es(H);
  const std::vector<int> keep = constrained_directions(es, g, ss, f.use.size(), f.S, s, res);
  if (keep.empty()) {
    res->refine_reason = "no direction of the projector pose is constrained by the outlines found";
    return;
  }
  gauss_newton_steps(es.eigenvectors()(Eigen::all, keep), static_cast<int>(s.iterations), &f, &H, &g, &ss);
  f.linearise(&H, &g, &ss);
  res->rms_after_mm = 1e3 * std::sqrt(ss / f.use.size());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = f.R;
  T.translation() = f.t0 + f.t;
  T = orthonormalized(T);
  double ang = 0, dist = 0;
  transform_distance(T0, T, &ang, &dist);
  res->correction_m = dist;
  res->correction_deg = ang * 180.0 / M_PI;
  if (dist > s.max_correction_m || res->correction_deg > s.max_correction_deg) {
    res->refine_reason = fmt("the refinement would move the projector %.1f mm / %.2f deg, beyond its limits (%.0f mm)",
                             1e3 * dist, res->correction_deg, 1e3 * s.max_correction_m);
    return;
  }
  report_refined_residuals(f, res);
  res->refined = true;
  res->observable = res->unconstrained.empty();
  res->T_bim_projector = T;
  if (!res->observable)
    res->refine_reason =
        std::to_string(res->unconstrained.size()) + " of 6 pose directions not constrained; left as they were";
}

}  // namespace

Error check_frame(const CameraModel& cam, const std::vector<CheckOutline>& outlines, const uint8_t* gray, int width,
                  int height, size_t stride, const Eigen::Isometry3d& T_bim_projector, const CameraCheckSettings& s,
                  CameraCheckResult* out) {
  const auto t_start = std::chrono::steady_clock::now();
  if (!gray) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "camera image is NULL");
  if (width <= 0 || height <= 0) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "camera image is empty");
  if (width != cam.width || height != cam.height)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "camera image is " + std::to_string(width) + "x" +
                                                      std::to_string(height) + ", the camera model " +
                                                      std::to_string(cam.width) + "x" + std::to_string(cam.height));
  if (stride < static_cast<size_t>(width))
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "image stride is less than its width");
  if (outlines.empty()) return make_error(BIMPROJ_E_STATE, "no outlines to check");
  if (!T_bim_projector.matrix().allFinite())
    return make_error(BIMPROJ_E_NOT_FINITE, "T_bim_projector is NaN or infinite");

  CameraCheckResult res;
  const Eigen::Isometry3d T_bim_camera = T_bim_projector * cam.T_projector_camera;
  const cv::Mat img8(height, width, CV_8U, const_cast<uint8_t*>(gray), stride);
  cv::Mat img;
  img8.convertTo(img, CV_32F);  // sub-grey-level profiles: the centroid needs them

  std::vector<Sample> samples;
  sample_outlines(outlines, s, &samples);
  find_stripes(cam, outlines, img, T_bim_camera, s, &samples);
  back_project(cam, outlines, T_bim_camera, &samples);

  std::vector<std::vector<Sample*>> per(outlines.size());
  res.outlines.resize(outlines.size());
  for (auto& x : samples) {
    OutlineCheck& oc = res.outlines[x.outline];
    ++oc.samples;
    oc.in_view += x.in_view;
    oc.found += x.found;
    if (x.found) per[x.outline].push_back(&x);
  }
  for (size_t k = 0; k < outlines.size(); ++k) {
    OutlineCheck& oc = res.outlines[k];
    oc.item = outlines[k].item;
    oc.index = outlines[k].index;
    oc.guid = outlines[k].guid;
    surface_basis(outlines[k].normal, &oc.axis_u, &oc.axis_v);
    if (oc.samples == 0 || oc.in_view < s.min_in_view * oc.samples || oc.in_view == 0) {
      oc.outcome = kCheckNotInView;
      oc.reason = "only " + std::to_string(oc.in_view) + " of its " + std::to_string(oc.samples) +
                  " samples lie in the camera image, facing it";
    } else if (oc.found < std::max(s.min_samples, s.min_found_fraction * oc.in_view)) {
      oc.outcome = kCheckNotFound;
      oc.reason = fmt("no light found within %.0f px of %.0f%% of the expected outline", s.search_px,
                      100.0 * (1.0 - static_cast<double>(oc.found) / oc.in_view)) +
                  " (" + std::to_string(oc.found) + " of " + std::to_string(oc.in_view) + " samples found)";
    } else {
      fit_outline(outlines[k], s, per[k], &oc);
    }
    if (oc.outcome == kCheckPassed || oc.outcome == kCheckFailed) {
      res.worst_error_mm = std::max(res.worst_error_mm, oc.max_error_mm);
    } else {
      for (auto* x : per[k]) x->inlier = false;  // an outline not measured feeds no refinement
      oc.offset_mm[0] = oc.offset_mm[1] = oc.rotation_deg = oc.max_error_mm = oc.rms_mm = 0;
    }
    res.passed += oc.outcome == kCheckPassed;
    res.failed += oc.outcome == kCheckFailed;
    res.not_found += oc.outcome == kCheckNotFound || oc.outcome == kCheckNotInView;
  }
  refine_pose(outlines, samples, T_bim_projector, s, &res);
  res.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  *out = std::move(res);
  return Error::ok();
}

}  // namespace bimproj::check
