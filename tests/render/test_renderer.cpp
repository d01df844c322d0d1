// SPDX-License-Identifier: Apache-2.0
// The layout renderer through the C API, with OpenCV as the reference projector model:
// corner positions (with and without lens distortion, near and far from the bim origin),
// outlines that stay on the projected straight edges, occlusion by the site mesh, several
// surfaces in one frame, line width on the surface, and every bad-input path.
#include <gtest/gtest.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <array>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

using Vec3 = std::array<double, 3>;

Vec3 add(Vec3 a, Vec3 b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 mul(Vec3 a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3 cross(Vec3 a, Vec3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
Vec3 unit(Vec3 a) { return mul(a, 1.0 / std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])); }

/// T_bim_projector for a projector at `eye` looking along `fwd`, image x horizontal (bim z up).
std::array<double, 16> look(Vec3 eye, Vec3 fwd) {
  const Vec3 z = unit(fwd), x = unit(cross(z, {0, 0, 1})), y = cross(z, x);
  return {x[0], y[0], z[0], eye[0], x[1], y[1], z[1], eye[1], x[2], y[2], z[2], eye[2], 0, 0, 0, 1};
}

struct Cam {
  int w, h;
  double K[9];
  double dist[5];
};

Cam cam(int w, int h, double f, std::array<double, 5> d = {0, 0, 0, 0, 0}) {
  Cam c{w, h, {f, 0, w / 2.0 - 0.5 + 3.25, 0, f, h / 2.0 - 0.5 - 2.5, 0, 0, 1}, {d[0], d[1], d[2], d[3], d[4]}};
  return c;
}

/// OpenCV's pixel of bim points seen from T_bim_projector.
std::vector<cv::Point2d> cv_project(const Cam& c, const std::array<double, 16>& T, const std::vector<Vec3>& pts) {
  cv::Matx33d R_bp(T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]);
  cv::Vec3d t_bp(T[3], T[7], T[11]);
  const cv::Matx33d R = R_bp.t();
  const cv::Vec3d t = -(R * t_bp);
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(R), rvec);
  std::vector<cv::Point3d> P;
  // Relative to the pose, so far-from-origin coordinates keep their precision in OpenCV too.
  for (const Vec3& p : pts) {
    const cv::Vec3d q = R * cv::Vec3d(p[0] - t_bp[0], p[1] - t_bp[1], p[2] - t_bp[2]);
    P.emplace_back(q[0], q[1], q[2]);
  }
  (void)t;
  std::vector<cv::Point2d> out;
  cv::Mat K(3, 3, CV_64F, const_cast<double*>(c.K)), D(1, 5, CV_64F, const_cast<double*>(c.dist));
  cv::projectPoints(P, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, out);
  return out;
}

struct R {
  bimproj_renderer* r = nullptr;
  Cam c;
  explicit R(const Cam& cam_) : c(cam_) {
    EXPECT_EQ(bimproj_renderer_new(&r), BIMPROJ_OK);
    const bimproj_status s = bimproj_renderer_open(r, c.w, c.h, c.K, c.dist);
    EXPECT_EQ(s, BIMPROJ_OK) << bimproj_renderer_last_error(r);
  }
  ~R() { bimproj_renderer_free(r); }
  std::vector<uint8_t> frame(const std::array<double, 16>& T) {
    std::vector<uint8_t> img(static_cast<size_t>(c.w) * c.h);
    EXPECT_EQ(bimproj_renderer_render(r, T.data()), BIMPROJ_OK) << bimproj_renderer_last_error(r);
    EXPECT_EQ(bimproj_renderer_read_gray8(r, img.data(), img.size()), BIMPROJ_OK) << bimproj_renderer_last_error(r);
    return img;
  }
  void cross(uint32_t item, Vec3 p, Vec3 dir, Vec3 n, double size) {
    ASSERT_EQ(bimproj_renderer_add_mark(r, item, BIMPROJ_MARK_CROSS, p.data(), dir.data(), n.data(), size, nullptr),
              BIMPROJ_OK)
        << bimproj_renderer_last_error(r);
  }
  void outline(uint32_t item, Vec3 n, const std::vector<Vec3>& v, std::vector<uint32_t> rings = {}) {
    std::vector<double> flat;
    for (const Vec3& p : v) flat.insert(flat.end(), p.begin(), p.end());
    ASSERT_EQ(bimproj_renderer_add_outline(r, item, n.data(), flat.data(), v.size(),
                                           rings.empty() ? nullptr : rings.data(), rings.size()),
              BIMPROJ_OK)
        << bimproj_renderer_last_error(r);
  }
  void mesh(const std::vector<Vec3>& v, const std::vector<uint32_t>& t) {
    std::vector<double> flat;
    for (const Vec3& p : v) flat.insert(flat.end(), p.begin(), p.end());
    ASSERT_EQ(bimproj_renderer_set_occluder(r, flat.data(), v.size(), t.data(), t.size() / 3), BIMPROJ_OK)
        << bimproj_renderer_last_error(r);
  }
};

/// Intensity-weighted centroid of the window of half-size `hw` around `at`; sum of weights.
cv::Point2d centroid(const std::vector<uint8_t>& img, int w, int h, cv::Point2d at, int hw, double* mass) {
  double sx = 0, sy = 0, m = 0;
  for (int v = static_cast<int>(at.y) - hw; v <= static_cast<int>(at.y) + hw; ++v)
    for (int u = static_cast<int>(at.x) - hw; u <= static_cast<int>(at.x) + hw; ++u) {
      if (u < 0 || v < 0 || u >= w || v >= h) continue;
      const double g = img[static_cast<size_t>(v) * w + u];
      sx += g * u;
      sy += g * v;
      m += g;
    }
  *mass = m / 255.0;
  return m > 0 ? cv::Point2d(sx / m, sy / m) : cv::Point2d(NAN, NAN);
}

double lit_in(const std::vector<uint8_t>& img, int w, int h, cv::Point2d at, int hw) {
  double m;
  centroid(img, w, h, at, hw, &m);
  return m;
}

// A wall in front of the projector: y = 2 m, facing it (normal -y).
const Vec3 kWallN = {0, -1, 0};

void corner_test(const Cam& c, Vec3 origin) {
  R r(c);
  const auto T = look(add(origin, {0.1, 0, 1.4}), {0.05, 1, 0.03});
  ASSERT_EQ(bimproj_renderer_set_line_width_mm(r.r, 5.0), BIMPROJ_OK);
  // A known quadrilateral on the wall, reaching into the image corners where distortion is strongest.
  const std::vector<Vec3> poly = {add(origin, {-1.2, 2, 0.72}), add(origin, {1.4, 2, 0.78}),
                                  add(origin, {1.3, 2, 2.05}), add(origin, {-1.1, 2, 1.98})};
  const Vec3 dir = unit({std::cos(0.5), 0, std::sin(0.5)});  // strokes off the pixel axes
  for (size_t i = 0; i < poly.size(); ++i) r.cross(static_cast<uint32_t>(i), poly[i], dir, kWallN, 0.06);
  const auto img = r.frame(T);
  const auto want = cv_project(c, T, poly);
  for (size_t i = 0; i < poly.size(); ++i) {
    ASSERT_TRUE(want[i].x > 25 && want[i].y > 25 && want[i].x < c.w - 25 && want[i].y < c.h - 25) << want[i];
    double mass = 0;
    const cv::Point2d got = centroid(img, c.w, c.h, want[i], 22, &mass);
    EXPECT_GT(mass, 20.0) << "corner " << i << " not drawn";
    EXPECT_LT(cv::norm(got - want[i]), 0.5) << "corner " << i << ": rendered " << got << ", OpenCV " << want[i];
  }

  // The outline itself: every lit pixel lies on the projected (curved, when distorted) edges and
  // every edge point is lit, i.e. straight lines on the wall stay straight.
  ASSERT_EQ(bimproj_renderer_clear_items(r.r), BIMPROJ_OK);
  r.outline(0, kWallN, poly);
  const auto img2 = r.frame(T);
  std::vector<Vec3> samples;
  for (size_t e = 0; e < poly.size(); ++e)
    for (int k = 0; k <= 400; ++k) {
      const double s = k / 400.0;
      const Vec3 a = poly[e], b = poly[(e + 1) % poly.size()];
      samples.push_back(add(mul(a, 1 - s), mul(b, s)));
    }
  const auto edge = cv_project(c, T, samples);
  cv::Mat lit(c.h, c.w, CV_8U, const_cast<uint8_t*>(img2.data()));
  size_t n_lit = 0, far = 0;
  for (int v = 0; v < c.h; ++v)
    for (int u = 0; u < c.w; ++u) {
      if (lit.at<uint8_t>(v, u) < 128) continue;
      ++n_lit;
      double best = 1e9;
      for (const auto& q : edge) best = std::min(best, std::hypot(q.x - u, q.y - v));
      if (best > 3.0) ++far;  // half the 5 mm line (< 2 px here) + a pixel
    }
  EXPECT_GT(n_lit, 1000u);
  EXPECT_EQ(far, 0u) << far << " of " << n_lit << " lit pixels are off the projected edges";
  size_t unlit = 0;
  for (const auto& q : edge)
    if (lit_in(img2, c.w, c.h, q, 1) < 1.0) ++unlit;
  EXPECT_EQ(unlit, 0u) << unlit << " of " << edge.size() << " edge points are dark";
}

}  // namespace

TEST(Renderer, CornersMatchOpenCvWithoutDistortion) { corner_test(cam(1280, 800, 800), {0, 0, 0}); }

TEST(Renderer, CornersMatchOpenCvWithDistortion) {
  corner_test(cam(1280, 800, 800, {-0.18, 0.05, 0.0015, -0.002, -0.004}), {0, 0, 0});
}

TEST(Renderer, CornersMatchOpenCvFarFromTheOrigin) {
  corner_test(cam(1280, 800, 800, {0.08, -0.02, 0, 0, 0}), {500000.0, 5300000.0, 250.0});
}

// The remap pass (ideal image + warp) is the fallback for lenses the vertex shader cannot
// model monotonically over the image; BIMPROJ_RENDER_DISTORT=remap forces it.
struct RemapPath {
  RemapPath() { setenv("BIMPROJ_RENDER_DISTORT", "remap", 1); }
  ~RemapPath() { unsetenv("BIMPROJ_RENDER_DISTORT"); }
};

TEST(Renderer, CornersMatchOpenCvWithDistortionOnTheRemapPath) {
  RemapPath remap;
  corner_test(cam(1280, 800, 800, {-0.18, 0.05, 0.0015, -0.002, -0.004}), {0, 0, 0});
}

TEST(Renderer, RemapCoversTheDistortedField) {
  const Cam c = cam(1280, 800, 800, {-0.18, 0.05, 0.0015, -0.002, -0.004});
  int w = 0, h = 0, rw = 0, rh = 0;
  const char* name = nullptr;
  {
    R r(c);  // per-vertex distortion: one pass straight into the output image
    ASSERT_EQ(bimproj_renderer_info(r.r, &w, &h, &rw, &rh, &name), BIMPROJ_OK);
    EXPECT_EQ(rw, 1280);
    EXPECT_EQ(rh, 800);
  }
  RemapPath remap;
  R r(c);
  ASSERT_EQ(bimproj_renderer_info(r.r, &w, &h, &rw, &rh, &name), BIMPROJ_OK);
  EXPECT_EQ(w, 1280);
  EXPECT_EQ(h, 800);
  EXPECT_GT(rw, 1280);  // barrel distortion: the ideal image must see wider than the output
  EXPECT_GT(rh, 800);
  ASSERT_NE(name, nullptr);
  EXPECT_GT(std::string(name).size(), 0u);
}

namespace {

void hidden_mark_test(const Cam& c) {
  R r(c);
  // Back wall y = 3 facing the projector; a panel y = 2, x in [0.2, 2.5] in front of its right half.
  r.mesh({{-3, 3, -1}, {3, 3, -1}, {3, 3, 4}, {-3, 3, 4}, {0.2, 2, -1}, {2.5, 2, -1}, {2.5, 2, 4}, {0.2, 2, 4}},
         {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7});
  const Vec3 d = {1, 0, 0};
  r.cross(0, {-0.8, 3, 1.4}, d, kWallN, 0.1);     // visible part of the back wall
  r.cross(1, {0.9, 3, 1.4}, d, kWallN, 0.1);      // behind the panel
  r.cross(2, {0.9, 2, 1.4}, d, kWallN, 0.1);      // on the panel, in front of mark 1
  r.cross(3, {-1.5, 3, 1.9}, d, {0, 1, 0}, 0.1);  // visible spot, but on the far side of the wall
  const auto T = look({0, 0, 1.4}, {0, 1, 0});
  const auto pts = cv_project(c, T, {{-0.8, 3, 1.4}, {0.9, 3, 1.4}, {0.9, 2, 1.4}, {-1.5, 3, 1.9}});
  auto img = r.frame(T);
  ASSERT_GT(std::abs(pts[1].x - pts[2].x), 60.0);  // the hidden mark and the panel's do not overlap
  EXPECT_GT(lit_in(img, c.w, c.h, pts[0], 25), 5.0);
  EXPECT_GT(lit_in(img, c.w, c.h, pts[2], 25), 5.0);
  EXPECT_EQ(lit_in(img, c.w, c.h, pts[1], 12), 0.0) << "a mark behind the panel was drawn";
  EXPECT_EQ(lit_in(img, c.w, c.h, pts[3], 25), 0.0) << "a mark on a surface facing away was drawn";
  // Without the occluder the same mark shows: it was the mesh that hid it.
  ASSERT_EQ(bimproj_renderer_set_occluder(r.r, nullptr, 0, nullptr, 0), BIMPROJ_OK);
  img = r.frame(T);
  EXPECT_GT(lit_in(img, c.w, c.h, pts[1], 12), 5.0);
  EXPECT_EQ(lit_in(img, c.w, c.h, pts[3], 25), 0.0);
  // Hiding an item takes it out of the next frame.
  ASSERT_EQ(bimproj_renderer_set_item_visible(r.r, 0, 0), BIMPROJ_OK);
  img = r.frame(T);
  EXPECT_EQ(lit_in(img, c.w, c.h, pts[0], 25), 0.0);
  EXPECT_GT(lit_in(img, c.w, c.h, pts[1], 12), 5.0);
}

}  // namespace

TEST(Renderer, MarkBehindACornerIsHidden) { hidden_mark_test(cam(960, 600, 600)); }

// The occluder is distorted per vertex too: tessellated, so its silhouette bends with the marks.
TEST(Renderer, MarkBehindACornerIsHiddenWithDistortion) {
  hidden_mark_test(cam(960, 600, 600, {-0.12, 0.03, 0.001, -0.001, 0}));
}

TEST(Renderer, TwoWallsAndACeilingInOneFrame) {
  const Cam c = cam(1280, 800, 640, {-0.05, 0.01, 0, 0, 0});
  R r(c);
  // Room corner: walls y = 3 (normal -y), x = 3 (normal -x), ceiling z = 2.7 (normal -z).
  r.mesh({{-1, 3, 0},
          {3, 3, 0},
          {3, 3, 2.7},
          {-1, 3, 2.7},
          {3, -1, 0},
          {3, 3, 0},
          {3, 3, 2.7},
          {3, -1, 2.7},
          {-1, -1, 2.7},
          {3, -1, 2.7},
          {3, 3, 2.7},
          {-1, 3, 2.7}},
         {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 8, 9, 10, 8, 10, 11});
  const std::vector<Vec3> normals = {{0, -1, 0}, {-1, 0, 0}, {0, 0, -1}};
  const std::vector<Vec3> centres = {{1.6, 3, 1.8}, {3, 1.6, 1.8}, {1.6, 1.6, 2.7}};
  const std::vector<Vec3> us = {{1, 0, 0}, {0, 1, 0}, {1, 0, 0}};
  for (uint32_t i = 0; i < 3; ++i) {
    const Vec3 u = us[i], v = cross(normals[i], u);
    std::vector<Vec3> sq;
    for (auto [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
      sq.push_back(add(centres[i], add(mul(u, 0.2 * a), mul(v, 0.2 * b))));
    r.outline(i, normals[i], sq);
  }
  const auto T = look({0.4, 0.4, 1.2}, {1, 1, 0.55});
  const auto img = r.frame(T);
  for (uint32_t i = 0; i < 3; ++i) {
    const Vec3 u = us[i], v = cross(normals[i], u);
    const auto px = cv_project(c, T, {add(centres[i], add(mul(u, 0.2), mul(v, 0.0)))});  // right edge midpoint
    ASSERT_TRUE(px[0].x > 5 && px[0].y > 5 && px[0].x < c.w - 5 && px[0].y < c.h - 5) << i;
    EXPECT_GT(lit_in(img, c.w, c.h, px[0], 3), 2.0) << "surface " << i << " shows nothing at " << px[0];
    const auto mid = cv_project(c, T, {centres[i]});
    EXPECT_EQ(lit_in(img, c.w, c.h, mid[0], 3), 0.0) << "inside of outline " << i << " is lit";
  }
}

TEST(Renderer, LineWidthOnTheSurface) {
  const Cam c = cam(1280, 800, 960);
  for (double mm : {10.0, 3.0}) {
    R r(c);
    ASSERT_EQ(bimproj_renderer_set_line_width_mm(r.r, mm), BIMPROJ_OK);
    const double dist = 1.5, tilt = 0.09;  // fronto-parallel wall at 1.5 m, line 5 degrees off horizontal
    const Vec3 a = {-0.3, dist, 1.4 - 0.3 * std::tan(tilt)}, b = {0.3, dist, 1.4 + 0.3 * std::tan(tilt)};
    r.outline(0, kWallN, {a, b});
    const auto T = look({0, 0, 1.4}, {0, 1, 0});
    const auto img = r.frame(T);
    const auto ends = cv_project(c, T, {a, b});
    // Sum of light per column across the middle half of the line, as a width normal to it.
    double sum = 0;
    int cols = 0;
    for (int u = static_cast<int>(ends[0].x + 0.25 * (ends[1].x - ends[0].x));
         u < static_cast<int>(ends[0].x + 0.75 * (ends[1].x - ends[0].x)); ++u, ++cols)
      for (int v = 0; v < c.h; ++v) sum += img[static_cast<size_t>(v) * c.w + u] / 255.0;
    const double width_px = sum / cols * std::cos(tilt);
    const double want_px = mm * 1e-3 * 960 / dist;
    EXPECT_NEAR(width_px, want_px, 0.1 * want_px) << mm << " mm";
  }
}

// Edges between pixel centres: a frame of on/off pixels puts every edge on the nearest pixel
// boundary (up to half a pixel off, 1.3-1.8 mm at the sim projector's throws); with coverage
// per pixel, every column of a slightly tilted stroke carries its exact width and centre.
void subpixel_stroke_test(const Cam& c) {
  R r(c);
  const double mm = 4.0, dist = 1.5, tilt = 0.031;  // 2.56 px wide at f 960; phase sweeps over the columns
  ASSERT_EQ(bimproj_renderer_set_line_width_mm(r.r, mm), BIMPROJ_OK);
  const Vec3 a = {-0.25, dist, 1.4 - 0.25 * std::tan(tilt)}, b = {0.25, dist, 1.4 + 0.25 * std::tan(tilt)};
  r.outline(0, kWallN, {a, b});
  const auto T = look({0, 0, 1.4}, {0, 1, 0});
  const auto img = r.frame(T);
  // The stroke's two edges on the wall, densely, through OpenCV (curved when distorted).
  const Vec3 up = {0, 0, 0.5 * mm * 1e-3 / std::cos(tilt)};
  std::vector<Vec3> lo_pts, hi_pts;
  for (int k = 0; k <= 2000; ++k) {
    const Vec3 p = add(mul(a, 1 - k / 2000.0), mul(b, k / 2000.0));
    lo_pts.push_back(add(p, mul(up, -1)));
    hi_pts.push_back(add(p, up));
  }
  const auto lo = cv_project(c, T, lo_pts), hi = cv_project(c, T, hi_pts);
  auto v_at = [](const std::vector<cv::Point2d>& e, double u) {  // the edge's row at column u
    for (size_t k = 0; k + 1 < e.size(); ++k)
      if ((e[k].x - u) * (e[k + 1].x - u) <= 0)
        return e[k].y + (u - e[k].x) / (e[k + 1].x - e[k].x) * (e[k + 1].y - e[k].y);
    return std::nan("");
  };
  double worst_w = 0, worst_c = 0;
  int cols = 0;
  for (int u = static_cast<int>(lo[200].x); u < static_cast<int>(lo[1800].x); ++u, ++cols) {
    const double v0 = v_at(lo, u), v1 = v_at(hi, u);  // v1 < v0: image y points down
    double sum = 0, sv = 0;
    for (int v = static_cast<int>(v1) - 4; v <= static_cast<int>(v0) + 4; ++v) {
      const double g = img[static_cast<size_t>(v) * c.w + u] / 255.0;
      sum += g;
      sv += g * v;
    }
    worst_w = std::max(worst_w, std::abs(sum - (v0 - v1)));
    worst_c = std::max(worst_c, std::abs(sv / sum - 0.5 * (v0 + v1)));
  }
  EXPECT_GT(cols, 200);
  EXPECT_LT(worst_w, 0.1) << "stroke width per column off by up to " << worst_w << " px";
  EXPECT_LT(worst_c, 0.1) << "stroke centre per column off by up to " << worst_c << " px";
}

TEST(Renderer, StrokeEdgesLandBetweenPixelCentres) { subpixel_stroke_test(cam(1280, 800, 960)); }

TEST(Renderer, StrokeEdgesLandBetweenPixelCentresWithDistortion) {
  subpixel_stroke_test(cam(1280, 800, 960, {-0.12, 0.03, 0.001, -0.0015, 0.0}));
}

TEST(Renderer, SubPixelLinesAreWidenedToOnePixelUnlessAskedNotTo) {
  const Cam c = cam(640, 400, 480);
  for (double min_px : {1.0, 0.0}) {
    R r(c);
    ASSERT_EQ(bimproj_renderer_set_line_width_mm(r.r, 0.5), BIMPROJ_OK);  // 0.08 px at 3 m
    ASSERT_EQ(bimproj_renderer_set_min_line_px(r.r, min_px), BIMPROJ_OK);
    const Vec3 a = {-1.0, 3, 1.2}, b = {1.0, 3, 1.55};
    r.outline(0, kWallN, {a, b});
    const auto T = look({0, 0, 1.4}, {0, 1, 0});
    const auto img = r.frame(T);
    const auto ends = cv_project(c, T, {a, b});
    // Light per column (coverage, the frame is anti-aliased), across the line: its width in pixels.
    int cols = 0, lit_cols = 0;
    double sum = 0;
    for (int u = static_cast<int>(ends[0].x) + 2; u < static_cast<int>(ends[1].x) - 2; ++u, ++cols) {
      double in_col = 0;
      for (int v = 0; v < c.h; ++v) in_col += img[static_cast<size_t>(v) * c.w + u] / 255.0;
      lit_cols += in_col > 0.5;
      sum += in_col;
    }
    const double across = std::cos(std::atan2(0.35, 2.0));  // column sums are 1/cos(slope) of the width
    if (min_px > 0) {
      EXPECT_EQ(lit_cols, cols) << "a widened line still has gaps";
      EXPECT_NEAR(sum / cols * across, 1.0, 0.1) << "not widened to one pixel";
    } else {
      EXPECT_LT(sum / cols * across, 0.2) << "a 0.08 px line carries 0.08 px of light";
    }
  }
  {
    // An oblique wall (70 degrees off the view) sheared the in-plane side offset away from the
    // on-screen normal of the line: the minimum must hold across the line as drawn.
    R r(c);
    ASSERT_EQ(bimproj_renderer_set_line_width_mm(r.r, 0.5), BIMPROJ_OK);
    const Vec3 n = unit({-std::sin(1.22), -std::cos(1.22), 0}), u = {n[1], -n[0], 0};
    const Vec3 m = {0.4, 3, 1.4};
    const Vec3 a = add(m, add(mul(u, -0.35), Vec3{0, 0, -0.3})), b = add(m, add(mul(u, 0.35), Vec3{0, 0, 0.3}));
    r.outline(0, n, {a, b});
    const auto T = look({0, 0, 1.4}, {0, 1, 0});
    const auto img = r.frame(T);
    const auto ends = cv_project(c, T, {a, b});
    int rows = 0, lit_rows = 0;
    for (int v = static_cast<int>(std::min(ends[0].y, ends[1].y)) + 3;
         v < static_cast<int>(std::max(ends[0].y, ends[1].y)) - 3; ++v, ++rows) {
      int in_row = 0;
      for (int uu = 0; uu < c.w; ++uu) in_row += img[static_cast<size_t>(v) * c.w + uu] > 0;
      lit_rows += in_row > 0;
    }
    EXPECT_GT(rows, 50);
    EXPECT_EQ(lit_rows, rows) << "the widened line on an oblique wall has gaps";
  }
  R r(c);
  EXPECT_EQ(bimproj_renderer_set_min_line_px(r.r, -1), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_set_min_line_px(r.r, NAN), BIMPROJ_E_NOT_FINITE);
}

TEST(Renderer, LabelsAndIdsAreDrawnOnTheirSide) {
  const Cam c = cam(960, 600, 900);
  R r(c);
  const Vec3 p = {0, 1.5, 1.4};
  ASSERT_EQ(bimproj_renderer_add_mark(r.r, 0, BIMPROJ_MARK_LABEL, p.data(), Vec3{1, 0, 0}.data(), kWallN.data(), 0.04,
                                      "Socket A-12"),
            BIMPROJ_OK);
  const auto T = look({0, 0, 1.4}, {0, 1, 0});
  auto img = r.frame(T);
  const auto above = cv_project(c, T, {{0, 1.5, 1.42}, {0, 1.5, 1.38}});
  EXPECT_GT(lit_in(img, c.w, c.h, above[0], 20), 20.0);
  EXPECT_EQ(lit_in(img, c.w, c.h, above[1], 8), 0.0);
  ASSERT_EQ(bimproj_renderer_clear_items(r.r), BIMPROJ_OK);
  ASSERT_EQ(bimproj_renderer_add_mark(r.r, 0, BIMPROJ_MARK_ELEMENT_ID, p.data(), Vec3{1, 0, 0}.data(), kWallN.data(),
                                      0.04, "2O2Fr$t4X7Zf8NOew3FLOH"),
            BIMPROJ_OK);
  img = r.frame(T);
  EXPECT_EQ(lit_in(img, c.w, c.h, above[0], 8), 0.0);
  EXPECT_GT(lit_in(img, c.w, c.h, above[1], 20), 20.0);
}

TEST(Renderer, BackgroundAndForegroundLevels) {
  const Cam c = cam(320, 200, 200, {0.05, 0, 0, 0, 0});
  R r(c);
  ASSERT_EQ(bimproj_renderer_set_brightness(r.r, 16, 200), BIMPROJ_OK);
  ASSERT_EQ(bimproj_renderer_set_line_width_mm(r.r, 50), BIMPROJ_OK);
  r.cross(0, {0, 2, 1.4}, {1, 0, 0}, kWallN, 0.5);
  const auto img = r.frame(look({0, 0, 1.4}, {0, 1, 0}));
  int lo = 255, hi = 0;
  for (uint8_t g : img) {
    lo = std::min<int>(lo, g);
    hi = std::max<int>(hi, g);
  }
  EXPECT_EQ(lo, 16);
  EXPECT_EQ(hi, 200);
}

TEST(Renderer, BadInput) {
  EXPECT_EQ(bimproj_renderer_new(nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_renderer_open(nullptr, 10, 10, nullptr, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_renderer_render(nullptr, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_STREQ(bimproj_renderer_last_error(nullptr), "invalid handle (NULL)");
  bimproj_renderer_free(nullptr);

  bimproj_renderer* r = nullptr;
  ASSERT_EQ(bimproj_renderer_new(&r), BIMPROJ_OK);
  const double K[9] = {500, 0, 320, 0, 500, 240, 0, 0, 1};
  const auto T = look({0, 0, 1}, {0, 1, 0});
  uint8_t buf[16];
  // Not open yet.
  EXPECT_EQ(bimproj_renderer_render(r, T.data()), BIMPROJ_E_STATE);
  EXPECT_NE(std::string(bimproj_renderer_last_error(r)).find("not open"), std::string::npos);
  EXPECT_EQ(bimproj_renderer_info(r, nullptr, nullptr, nullptr, nullptr, nullptr), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_renderer_set_line_width_mm(r, 3), BIMPROJ_E_STATE);
  // Bad projector.
  EXPECT_EQ(bimproj_renderer_open(r, 0, 480, K, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_open(r, 640, 100000, K, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_open(r, 640, 480, nullptr, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  const double Knan[9] = {NAN, 0, 320, 0, 500, 240, 0, 0, 1};
  EXPECT_EQ(bimproj_renderer_open(r, 640, 480, Knan, nullptr), BIMPROJ_E_NOT_FINITE);
  const double Kskew[9] = {500, 1, 320, 0, 500, 240, 0, 0, 1};
  EXPECT_EQ(bimproj_renderer_open(r, 640, 480, Kskew, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  const double Kneg[9] = {-500, 0, 320, 0, 500, 240, 0, 0, 1};
  EXPECT_EQ(bimproj_renderer_open(r, 640, 480, Kneg, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  const double dnan[5] = {0, NAN, 0, 0, 0};
  EXPECT_EQ(bimproj_renderer_open(r, 640, 480, K, dnan), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_renderer_open_on_display(r, nullptr, 640, 480, K, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  // Now properly.
  ASSERT_EQ(bimproj_renderer_open(r, 640, 480, K, nullptr), BIMPROJ_OK) << bimproj_renderer_last_error(r);
  EXPECT_EQ(bimproj_renderer_open(r, 640, 480, K, nullptr), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_renderer_read_gray8(r, buf, sizeof buf), BIMPROJ_E_BUFFER_TOO_SMALL);
  std::vector<uint8_t> img(640 * 480);
  EXPECT_EQ(bimproj_renderer_read_gray8(r, img.data(), img.size()), BIMPROJ_E_STATE);  // nothing rendered
  EXPECT_EQ(bimproj_renderer_read_gray8(r, nullptr, img.size()), BIMPROJ_E_INVALID_ARGUMENT);
  // Poses.
  EXPECT_EQ(bimproj_renderer_render(r, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  auto Tn = T;
  Tn[3] = NAN;
  EXPECT_EQ(bimproj_renderer_render(r, Tn.data()), BIMPROJ_E_NOT_FINITE);
  EXPECT_NE(std::string(bimproj_renderer_last_error(r)).find("T_bim_projector"), std::string::npos);
  auto Ts = T;
  Ts[0] *= 2;
  EXPECT_EQ(bimproj_renderer_render(r, Ts.data()), BIMPROJ_E_GEOMETRY);
  // Settings.
  EXPECT_EQ(bimproj_renderer_set_line_width_mm(r, 0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_set_line_width_mm(r, NAN), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_renderer_set_brightness(r, -1, 255), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_set_brightness(r, 0, 256), BIMPROJ_E_OUT_OF_RANGE);
  // Occluder.
  const double v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t bad_t[3] = {0, 1, 3};
  EXPECT_EQ(bimproj_renderer_set_occluder(r, v, 3, bad_t, 1), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_set_occluder(r, nullptr, 3, bad_t, 1), BIMPROJ_E_INVALID_ARGUMENT);
  const double vn[9] = {0, 0, 0, 1, NAN, 0, 0, 1, 0};
  const uint32_t t[3] = {0, 1, 2};
  EXPECT_EQ(bimproj_renderer_set_occluder(r, vn, 3, t, 1), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_renderer_set_site_mesh(r, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_site_map* empty = nullptr;
  ASSERT_EQ(bimproj_site_map_new(&empty), BIMPROJ_OK);
  EXPECT_EQ(bimproj_renderer_set_site_mesh(r, empty), BIMPROJ_E_STATE);
  bimproj_site_map_free(empty);
  // Outlines.
  const double n[3] = {0, -1, 0};
  const double sq[12] = {0, 2, 0, 1, 2, 0, 1, 2, 1, 0, 2, 1};
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, nullptr, sq, 4, nullptr, 0), BIMPROJ_E_INVALID_ARGUMENT);
  const double n0[3] = {0, 0, 0};
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n0, sq, 4, nullptr, 0), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n, nullptr, 4, nullptr, 0), BIMPROJ_E_INVALID_ARGUMENT);
  double sqn[12];
  std::copy(sq, sq + 12, sqn);
  sqn[7] = INFINITY;
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n, sqn, 4, nullptr, 0), BIMPROJ_E_NOT_FINITE);
  const uint32_t rings_bad0[2] = {1, 2};
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n, sq, 4, rings_bad0, 2), BIMPROJ_E_INVALID_ARGUMENT);
  const uint32_t rings_dec[2] = {0, 0};
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n, sq, 4, rings_dec, 2), BIMPROJ_E_INVALID_ARGUMENT);
  const uint32_t rings_one[2] = {0, 3};
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n, sq, 4, rings_one, 2), BIMPROJ_E_GEOMETRY);
  const uint32_t rings_far[2] = {0, 9};
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n, sq, 4, rings_far, 2), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_add_outline(r, 0, n, sq, 4, nullptr, 1), BIMPROJ_E_INVALID_ARGUMENT);
  // Marks.
  const double p[3] = {0, 2, 0}, d[3] = {1, 0, 0}, dn[3] = {0, 1, 0};
  EXPECT_EQ(bimproj_renderer_add_mark(r, 0, 7, p, d, n, 0.1, ""), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_renderer_add_mark(r, 0, BIMPROJ_MARK_CROSS, p, d, n, 0.0, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_renderer_add_mark(r, 0, BIMPROJ_MARK_CROSS, p, d, n, NAN, nullptr), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_renderer_add_mark(r, 0, BIMPROJ_MARK_CROSS, p, dn, n, 0.1, nullptr), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_renderer_add_mark(r, 0, BIMPROJ_MARK_LABEL, p, d, n, 0.1, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_renderer_add_mark(r, 0, BIMPROJ_MARK_CROSS, nullptr, d, n, 0.1, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  size_t items = 9, quads = 9;
  ASSERT_EQ(bimproj_renderer_stats(r, &items, &quads), BIMPROJ_OK);
  EXPECT_EQ(items, 0u) << "a rejected call added something";
  EXPECT_EQ(quads, 0u);
  EXPECT_EQ(bimproj_renderer_set_item_visible(r, 42, 0), BIMPROJ_E_NOT_FOUND);
  ASSERT_EQ(bimproj_renderer_add_outline(r, 5, n, sq, 4, nullptr, 0), BIMPROJ_OK);
  EXPECT_EQ(bimproj_renderer_set_item_visible(r, 5, 2), BIMPROJ_E_INVALID_ARGUMENT);
  // After all those failures the renderer still works.
  ASSERT_EQ(bimproj_renderer_render(r, T.data()), BIMPROJ_OK) << bimproj_renderer_last_error(r);
  EXPECT_EQ(bimproj_renderer_read_gray8(r, img.data(), img.size()), BIMPROJ_OK);
  bimproj_renderer_free(r);
}

TEST(Renderer, SeveralRenderersInOneThread) {
  const Cam c1 = cam(320, 240, 300), c2 = cam(200, 100, 150, {0.1, 0, 0, 0, 0});
  R a(c1), b(c2);
  ASSERT_EQ(bimproj_renderer_set_line_width_mm(b.r, 20), BIMPROJ_OK);  // 3 mm is a fifth of a pixel here
  a.cross(0, {0, 2, 1.4}, {1, 0, 0}, kWallN, 0.2);
  b.cross(0, {0, 2, 1.4}, {1, 0, 0}, kWallN, 0.2);
  const auto T = look({0, 0, 1.4}, {0, 1, 0});
  const auto ia = a.frame(T), ib = b.frame(T), ia2 = a.frame(T);
  EXPECT_EQ(ia, ia2);
  EXPECT_GT(lit_in(ia, c1.w, c1.h, cv_project(c1, T, {{0, 2, 1.4}})[0], 10), 10.0);
  EXPECT_GT(lit_in(ib, c2.w, c2.h, cv_project(c2, T, {{0, 2, 1.4}})[0], 10), 5.0);
}

// The daemon's path: a display it initialised itself, and its own context current on the
// thread, which every renderer call must leave current.
TEST(Renderer, OpensOnACallerDisplayAndRestoresTheCallerContext) {
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  ASSERT_NE(get_display, nullptr);
  EGLDisplay dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  ASSERT_NE(dpy, EGL_NO_DISPLAY);
  ASSERT_TRUE(eglInitialize(dpy, nullptr, nullptr));
  ASSERT_TRUE(eglBindAPI(EGL_OPENGL_ES_API));
  const EGLint attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
  EGLContext mine = eglCreateContext(dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attr);
  ASSERT_NE(mine, EGL_NO_CONTEXT);
  ASSERT_TRUE(eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, mine));

  const Cam c = cam(320, 240, 300, {0.05, 0, 0, 0, 0});
  bimproj_renderer* r = nullptr;
  ASSERT_EQ(bimproj_renderer_new(&r), BIMPROJ_OK);
  ASSERT_EQ(bimproj_renderer_open_on_display(r, dpy, c.w, c.h, c.K, c.dist), BIMPROJ_OK)
      << bimproj_renderer_last_error(r);
  EXPECT_EQ(eglGetCurrentContext(), mine);
  ASSERT_EQ(bimproj_renderer_set_line_width_mm(r, 20), BIMPROJ_OK);
  const Vec3 p = {0, 2, 1.4}, d = {1, 0, 0};
  ASSERT_EQ(bimproj_renderer_add_mark(r, 0, BIMPROJ_MARK_CROSS, p.data(), d.data(), kWallN.data(), 0.3, nullptr),
            BIMPROJ_OK);
  const auto T = look({0, 0, 1.4}, {0, 1, 0});
  ASSERT_EQ(bimproj_renderer_render(r, T.data()), BIMPROJ_OK) << bimproj_renderer_last_error(r);
  EXPECT_EQ(eglGetCurrentContext(), mine);
  std::vector<uint8_t> img(static_cast<size_t>(c.w) * c.h);
  ASSERT_EQ(bimproj_renderer_read_gray8(r, img.data(), img.size()), BIMPROJ_OK);
  EXPECT_EQ(eglGetCurrentContext(), mine);
  EXPECT_GT(lit_in(img, c.w, c.h, cv_project(c, T, {p})[0], 20), 20.0);
  bimproj_renderer_free(r);
  EXPECT_EQ(eglGetCurrentContext(), mine);
  // The display is still usable after the renderer is gone (it must not be terminated).
  EXPECT_NE(eglQueryString(dpy, EGL_VERSION), nullptr);
  eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(dpy, mine);
}
