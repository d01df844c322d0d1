// SPDX-License-Identifier: Apache-2.0
// The closed-loop camera check through the C API, against known truth: the real layout renderer
// draws the frame for the believed projector pose, the simulator's light model (bimproj_light_*)
// casts it from the true pose onto a wall and renders what the check camera sees; the check must
// then measure each outline's offset as the geometry says, and its refined pose must put the
// light back. Plus a blank image, the head-common error the camera cannot see, and bad inputs.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr int kW = 1280, kH = 720;       // the sim's default projector and camera sizes
constexpr double kFp = 1100, kFc = 920;  // their focal lengths [px]
constexpr double kWallY = 2.5;           // the wall plane y = 2.5 m, facing the projector (normal -y)

std::array<double, 16> arr(const Isometry3d& T) {
  std::array<double, 16> a;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a[4 * r + c] = T.matrix()(r, c);
  return a;
}

std::array<double, 9> K(double f) { return {f, 0, (kW - 1) / 2.0, 0, f, (kH - 1) / 2.0, 0, 0, 1}; }

/// Projector at `eye` looking along +y, image x along bim +x, image y down (bim -z).
Isometry3d believed_pose(const Vector3d& eye) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  T.translation() = eye;
  return T;
}

/// A projector pose error: `mm` along `dir` and `deg` about `axis`, in the projector frame.
Isometry3d error(double mm, Vector3d dir, double deg, Vector3d axis) {
  Isometry3d D = Isometry3d::Identity();
  D.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  D.translation() = 1e-3 * mm * dir.normalized();
  return D;
}

struct Rect {
  double x, z, w, h;  // centre on the wall and size [m]
  std::vector<Vector3d> corners() const {
    return {{x - w / 2, kWallY, z - h / 2},
            {x + w / 2, kWallY, z - h / 2},
            {x + w / 2, kWallY, z + h / 2},
            {x - w / 2, kWallY, z + h / 2}};
  }
};

const std::vector<Rect> kItems = {{-1.0, 0.45, 0.3, 0.2}, {0.0, 0.5, 0.25, 0.25},  {1.0, 0.4, 0.3, 0.2},
                                  {-1.0, -0.5, 0.2, 0.3}, {0.05, -0.45, 0.3, 0.2}, {1.0, -0.5, 0.25, 0.2}};
const Vector3d kNormal(0, -1, 0);

/// Where the light the projector at T_true sends along the ray rendered for X from T_bel lands.
Vector3d landing(const Isometry3d& T_bel, const Isometry3d& T_true, const Vector3d& X) {
  const Vector3d d = T_true.linear() * (T_bel.linear().transpose() * (X - T_bel.translation()));
  const Vector3d o = T_true.translation();
  return o + (kWallY - o.y()) / d.y() * d;
}

/// Samples of an outline's boundary, every 2 mm.
std::vector<Vector3d> boundary(const Rect& r) {
  std::vector<Vector3d> out;
  const auto c = r.corners();
  for (int i = 0; i < 4; ++i) {
    const Vector3d a = c[i], b = c[(i + 1) % 4];
    const int n = static_cast<int>((b - a).norm() / 0.002);
    for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * (k + 0.5) / n);
  }
  return out;
}

/// The true in-plane offset (x along +x, y along +z) [mm] and rotation about the normal [deg]
/// of an outline's light: a least-squares rigid fit (Procrustes) of its boundary points.
void true_offset(const Isometry3d& T_bel, const Isometry3d& T_true, const Rect& r, double off[2], double* deg) {
  const auto X = boundary(r);
  Vector3d cx = Vector3d::Zero(), cy = Vector3d::Zero();
  std::vector<Vector3d> Y;
  for (const auto& p : X) {
    Y.push_back(landing(T_bel, T_true, p));
    cx += p;
    cy += Y.back();
  }
  cx /= X.size();
  cy /= X.size();
  double sdot = 0, scross = 0;
  for (size_t i = 0; i < X.size(); ++i) {
    const Vector3d a = X[i] - cx, b = Y[i] - cy;
    sdot += a.dot(b);
    scross += kNormal.dot(a.cross(b));
  }
  off[0] = 1e3 * (cy - cx).x();
  off[1] = 1e3 * (cy - cx).z();
  *deg = std::atan2(scross, sdot) * 180.0 / M_PI;
}

/// Worst distance [mm] between where the outlines should be and where a frame rendered at
/// T_render lands when the projector truly is at T_true.
double worst_landing_mm(const Isometry3d& T_render, const Isometry3d& T_true) {
  double worst = 0;
  for (const auto& r : kItems)
    for (const auto& p : boundary(r)) worst = std::max(worst, 1e3 * (landing(T_render, T_true, p) - p).norm());
  return worst;
}

class CameraCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(bimproj_renderer_new(&renderer_), BIMPROJ_OK);
    const auto Kp = K(kFp);
    const bimproj_status s = bimproj_renderer_open(renderer_, kW, kH, Kp.data(), nullptr);
    if (s == BIMPROJ_E_UNSUPPORTED) GTEST_SKIP() << "no EGL/GLES 3: " << bimproj_renderer_last_error(renderer_);
    ASSERT_EQ(s, BIMPROJ_OK) << bimproj_renderer_last_error(renderer_);
    // 5 mm at 2.5 m is 2.2 projector px: the renderer draws without anti-aliasing, and a wider
    // line keeps its rasterised centre within a quarter pixel of the true one.
    ASSERT_EQ(bimproj_renderer_set_line_width_mm(renderer_, 5.0), BIMPROJ_OK);
    for (size_t i = 0; i < kItems.size(); ++i) {
      std::vector<double> v;
      for (const auto& c : kItems[i].corners()) v.insert(v.end(), {c.x(), c.y(), c.z()});
      ASSERT_EQ(
          bimproj_renderer_add_outline(renderer_, static_cast<uint32_t>(i), kNormal.data(), v.data(), 4, nullptr, 0),
          BIMPROJ_OK);
    }
    const std::vector<double> wall = {-5, kWallY, -3, 5, kWallY, -3, 5, kWallY, 3, -5, kWallY, 3};
    const std::vector<uint32_t> tri = {0, 1, 2, 0, 2, 3};
    ASSERT_EQ(bimproj_raycaster_new(wall.data(), 4, tri.data(), 2, nullptr, &rc_), BIMPROJ_OK);
    ASSERT_EQ(bimproj_light_new(&light_), BIMPROJ_OK);
    ASSERT_EQ(bimproj_light_set_projector(light_, kW, kH, Kp.data(), nullptr), BIMPROJ_OK);
    ASSERT_EQ(bimproj_camera_check_new(&cc_), BIMPROJ_OK);
    const auto Kc = K(kFc);
    ASSERT_EQ(bimproj_camera_check_set_camera(cc_, kW, kH, Kc.data(), nullptr, arr(T_pc_).data()), BIMPROJ_OK)
        << bimproj_camera_check_last_error(cc_);
    for (size_t i = 0; i < kItems.size(); ++i) {
      std::vector<double> v;
      for (const auto& c : kItems[i].corners()) v.insert(v.end(), {c.x(), c.y(), c.z()});
      const std::string guid = "item-" + std::to_string(i);
      ASSERT_EQ(bimproj_camera_check_add_outline(cc_, static_cast<uint32_t>(i), guid.c_str(), kNormal.data(), v.data(),
                                                 4, nullptr, 0),
                BIMPROJ_OK)
          << bimproj_camera_check_last_error(cc_);
    }
  }
  void TearDown() override {
    bimproj_camera_check_free(cc_);
    bimproj_light_free(light_);
    bimproj_raycaster_free(rc_);
    bimproj_renderer_free(renderer_);
  }

  /// The camera image of a frame rendered at T_render, lit from T_true, seen by a camera at
  /// T_camera (bim).
  std::vector<uint8_t> shoot(const Isometry3d& T_render, const Isometry3d& T_true, const Isometry3d& T_camera) {
    std::vector<uint8_t> frame(static_cast<size_t>(kW) * kH);
    EXPECT_EQ(bimproj_renderer_render(renderer_, arr(T_render).data()), BIMPROJ_OK);
    EXPECT_EQ(bimproj_renderer_read_gray8(renderer_, frame.data(), frame.size()), BIMPROJ_OK);
    const auto Kc = K(kFc);
    EXPECT_EQ(bimproj_light_set_camera(light_, kW, kH, Kc.data(), arr(T_true.inverse() * T_camera).data()), BIMPROJ_OK);
    std::vector<float> img(frame.size());
    EXPECT_EQ(bimproj_light_render(light_, rc_, arr(T_true).data(), frame.data(), frame.size(), img.data(), nullptr,
                                   nullptr, nullptr),
              BIMPROJ_OK)
        << bimproj_light_last_error(light_);
    std::vector<uint8_t> out(img.size());
    for (size_t i = 0; i < img.size(); ++i)
      out[i] = static_cast<uint8_t>(std::lround(std::clamp(img[i], 0.f, 1.f) * 255));
    return out;
  }

  void run(const std::vector<uint8_t>& img, const Isometry3d& T) {
    ASSERT_EQ(bimproj_camera_check_run(cc_, img.data(), kW, kH, 0, arr(T).data(), nullptr), BIMPROJ_OK)
        << bimproj_camera_check_last_error(cc_);
  }

  bimproj_renderer* renderer_ = nullptr;
  bimproj_raycaster* rc_ = nullptr;
  bimproj_light* light_ = nullptr;
  bimproj_camera_check* cc_ = nullptr;
  // The sim's default camera mount: 6 cm to the projector's right.
  const Isometry3d T_pc_ = Isometry3d(Eigen::Translation3d(0.06, 0, 0));
  const Isometry3d T_bel_ = believed_pose({0.2, 0.0, 0.1});
};

// The projector is off by 5 mm / 0.2 deg while the camera is where the daemon believes (an error
// between projector and camera: what the head-mounted check camera can see). The offsets must
// match the geometry within 1 mm (0.05 deg), and the refined pose must put the light back.
TEST_F(CameraCheck, MeasuresAndRemovesAnInjectedProjectorError) {
  const Isometry3d T_true = T_bel_ * error(5.0, {0.6, -0.3, 0.75}, 0.2, {0.3, 1.0, -0.5});
  ASSERT_GT(worst_landing_mm(T_bel_, T_true), 5.0);  // the error is there to be seen
  run(shoot(T_bel_, T_true, T_bel_ * T_pc_), T_bel_);
  size_t n = 0;
  ASSERT_EQ(bimproj_camera_check_count(cc_, &n), BIMPROJ_OK);
  ASSERT_EQ(n, kItems.size());
  for (size_t i = 0; i < n; ++i) {
    uint32_t item = 99;
    int outcome = -1;
    const char *guid = nullptr, *reason = nullptr;
    ASSERT_EQ(bimproj_camera_check_outline_get(cc_, i, &item, nullptr, &outcome, &guid, &reason), BIMPROJ_OK);
    EXPECT_EQ(item, i);
    EXPECT_EQ(std::string(guid), "item-" + std::to_string(i));
    // An error of this size is beyond the 2 mm verdict: measured, failed, with its reason.
    ASSERT_EQ(outcome, BIMPROJ_CHECK_FAILED) << reason;
    EXPECT_NE(std::string(reason).find("mm"), std::string::npos);
    double off[2], rot, worst, rms;
    ASSERT_EQ(bimproj_camera_check_outline_offset(cc_, i, off, &rot, &worst, &rms), BIMPROJ_OK);
    double t_off[2], t_rot;
    true_offset(T_bel_, T_true, kItems[i], t_off, &t_rot);
    EXPECT_NEAR(off[0], t_off[0], 1.0) << "item " << i;
    EXPECT_NEAR(off[1], t_off[1], 1.0) << "item " << i;
    EXPECT_NEAR(rot, t_rot, 0.05) << "item " << i;
    std::printf("item %zu: offset %.2f %.2f mm (true %.2f %.2f), rotation %.3f deg (true %.3f), max %.2f rms %.2f mm\n",
                i, off[0], off[1], t_off[0], t_off[1], rot, t_rot, worst, rms);
  }
  std::array<double, 16> Tr;
  int observable = -1;
  const char* why = nullptr;
  ASSERT_EQ(bimproj_camera_check_refined(cc_, Tr.data(), &observable, &why), BIMPROJ_OK) << why;
  EXPECT_EQ(observable, 1) << why;
  Isometry3d T_ref;
  T_ref.matrix() = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(Tr.data());
  const double after = worst_landing_mm(T_ref, T_true);
  std::printf("worst landing error: %.2f mm before, %.2f mm after refinement\n", worst_landing_mm(T_bel_, T_true),
              after);
  EXPECT_LT(after, 1.0);
  // What the refined pose predicts per outline is what it does: every outline's residual at it
  // small, and the worst one reported as a metric.
  double m0[BIMPROJ_CHECK_METRIC_COUNT];
  ASSERT_EQ(bimproj_camera_check_metrics(cc_, m0, BIMPROJ_CHECK_METRIC_COUNT, nullptr), BIMPROJ_OK);
  EXPECT_GT(m0[BIMPROJ_CHECK_METRIC_WORST_AFTER], 0.0);
  EXPECT_LT(m0[BIMPROJ_CHECK_METRIC_WORST_AFTER], 1.0);
  for (size_t i = 0; i < n; ++i) {
    double pmax = -1, prms = -1;
    ASSERT_EQ(bimproj_camera_check_outline_refined(cc_, i, &pmax, &prms), BIMPROJ_OK)
        << bimproj_camera_check_last_error(cc_);
    EXPECT_GE(pmax, prms);
    EXPECT_LE(pmax, m0[BIMPROJ_CHECK_METRIC_WORST_AFTER] + 1e-9);
  }
  // The pose itself: with six outlines over 2 m of wall, the injected 5 mm / 0.2 deg comes back.
  double ang = 0, dist = 0;
  ASSERT_EQ(bimproj_transform_distance(arr(T_ref).data(), arr(T_true).data(), &ang, &dist), BIMPROJ_OK);
  std::printf("refined pose vs truth: %.2f mm, %.3f deg\n", 1e3 * dist, ang * 180.0 / M_PI);
  EXPECT_LT(1e3 * dist, 1.0);
  EXPECT_LT(ang * 180.0 / M_PI, 0.05);
  // Closing the loop: re-rendered at the refined pose, every outline passes the camera check.
  run(shoot(T_ref, T_true, T_bel_ * T_pc_), T_bel_);
  double m[BIMPROJ_CHECK_METRIC_COUNT];
  ASSERT_EQ(bimproj_camera_check_metrics(cc_, m, BIMPROJ_CHECK_METRIC_COUNT, nullptr), BIMPROJ_OK);
  EXPECT_EQ(m[BIMPROJ_CHECK_METRIC_PASSED], static_cast<double>(kItems.size()));
  EXPECT_LT(m[BIMPROJ_CHECK_METRIC_WORST_ERROR], 1.5);
  std::printf("re-rendered: worst outline error %.2f mm, check took %.1f ms\n", m[BIMPROJ_CHECK_METRIC_WORST_ERROR],
              1e3 * m[BIMPROJ_CHECK_METRIC_TIME]);
}

// No error: every outline passes, the offsets are small and the refinement moves (almost) nothing.
TEST_F(CameraCheck, PassesACorrectFrame) {
  run(shoot(T_bel_, T_bel_, T_bel_ * T_pc_), T_bel_);
  size_t n = 0;
  ASSERT_EQ(bimproj_camera_check_count(cc_, &n), BIMPROJ_OK);
  for (size_t i = 0; i < n; ++i) {
    int outcome = -1;
    const char* reason = nullptr;
    ASSERT_EQ(bimproj_camera_check_outline_get(cc_, i, nullptr, nullptr, &outcome, nullptr, &reason), BIMPROJ_OK);
    EXPECT_EQ(outcome, BIMPROJ_CHECK_PASSED) << reason;
    double off[2], worst;
    ASSERT_EQ(bimproj_camera_check_outline_offset(cc_, i, off, nullptr, &worst, nullptr), BIMPROJ_OK);
    EXPECT_LT(std::hypot(off[0], off[1]), 0.5);
    EXPECT_STREQ(reason, "");
  }
  std::array<double, 16> Tr;
  ASSERT_EQ(bimproj_camera_check_refined(cc_, Tr.data(), nullptr, nullptr), BIMPROJ_OK);
  Isometry3d T_ref;
  T_ref.matrix() = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(Tr.data());
  EXPECT_LT(worst_landing_mm(T_ref, T_bel_), 1.0);
}

// What a camera on the head cannot see: the whole head off by 5 mm along the wall. The light
// lands 5 mm off, but the camera moved with it: the check sees (nearly) nothing.
TEST_F(CameraCheck, HeadCommonErrorShowsOnlyAsParallax) {
  const Isometry3d T_true = T_bel_ * error(5.0, {1, 0, 0}, 0.0, {0, 0, 1});
  run(shoot(T_bel_, T_true, T_true * T_pc_), T_bel_);
  for (size_t i = 0; i < kItems.size(); ++i) {
    double off[2], t_off[2], t_rot;
    ASSERT_EQ(bimproj_camera_check_outline_offset(cc_, i, off, nullptr, nullptr, nullptr), BIMPROJ_OK);
    true_offset(T_bel_, T_true, kItems[i], t_off, &t_rot);
    EXPECT_GT(std::hypot(t_off[0], t_off[1]), 4.9);
    EXPECT_LT(std::hypot(off[0], off[1]), 0.5);
  }
}

// One small outline alone: its offset is measured, but a 25 cm square cannot pin the projector's
// 6 DoF (shifting and turning the projector trade against each other): the directions it leaves
// open are reported and not moved.
TEST_F(CameraCheck, OneSmallOutlineLeavesPoseDirectionsUnconstrained) {
  const Isometry3d T_true = T_bel_ * error(5.0, {0.6, -0.3, 0.75}, 0.2, {0.3, 1.0, -0.5});
  ASSERT_EQ(bimproj_camera_check_clear_outlines(cc_), BIMPROJ_OK);
  std::vector<double> v;
  for (const auto& c : kItems[1].corners()) v.insert(v.end(), {c.x(), c.y(), c.z()});
  ASSERT_EQ(bimproj_camera_check_add_outline(cc_, 1, "item-1", kNormal.data(), v.data(), 4, nullptr, 0), BIMPROJ_OK);
  run(shoot(T_bel_, T_true, T_bel_ * T_pc_), T_bel_);
  double off[2], t_off[2], t_rot;
  ASSERT_EQ(bimproj_camera_check_outline_offset(cc_, 0, off, nullptr, nullptr, nullptr), BIMPROJ_OK);
  true_offset(T_bel_, T_true, kItems[1], t_off, &t_rot);
  EXPECT_NEAR(off[0], t_off[0], 1.0);
  EXPECT_NEAR(off[1], t_off[1], 1.0);
  size_t n = 0;
  ASSERT_EQ(bimproj_camera_check_unconstrained_count(cc_, &n), BIMPROJ_OK);
  EXPECT_GE(n, 1u);
  double limit = 0;
  ASSERT_EQ(bimproj_camera_check_get_param(cc_, "max_direction_std_mm", &limit), BIMPROJ_OK);
  for (size_t i = 0; i < n; ++i) {
    double tw[6], sd = 0;
    ASSERT_EQ(bimproj_camera_check_unconstrained_get(cc_, i, tw, &sd), BIMPROJ_OK);
    EXPECT_GT(sd, limit);
  }
  EXPECT_EQ(bimproj_camera_check_unconstrained_get(cc_, n, nullptr, nullptr), BIMPROJ_E_NOT_FOUND);
  int observable = -1;
  const char* why = nullptr;
  const bimproj_status s = bimproj_camera_check_refined(cc_, nullptr, &observable, &why);
  EXPECT_TRUE(s == BIMPROJ_OK || s == BIMPROJ_E_STATE);
  EXPECT_EQ(observable, 0);
  EXPECT_NE(std::string(why), "");
  std::printf("one outline: %zu unconstrained directions (%s)\n", n, why);
}

// A blank image: every outline "not found" with a reason, never an offset, no refined pose.
TEST_F(CameraCheck, BlankImageIsNotFound) {
  std::vector<uint8_t> img(static_cast<size_t>(kW) * kH, 13);
  size_t failed = 0;
  ASSERT_EQ(bimproj_camera_check_run(cc_, img.data(), kW, kH, kW, arr(T_bel_).data(), &failed), BIMPROJ_OK);
  EXPECT_EQ(failed, kItems.size());
  for (size_t i = 0; i < kItems.size(); ++i) {
    int outcome = -1;
    const char* reason = nullptr;
    ASSERT_EQ(bimproj_camera_check_outline_get(cc_, i, nullptr, nullptr, &outcome, nullptr, &reason), BIMPROJ_OK);
    EXPECT_EQ(outcome, BIMPROJ_CHECK_NOT_FOUND);
    EXPECT_NE(std::string(reason).find("no light found"), std::string::npos) << reason;
    double off[2];
    EXPECT_EQ(bimproj_camera_check_outline_offset(cc_, i, off, nullptr, nullptr, nullptr), BIMPROJ_E_STATE);
  }
  std::array<double, 16> Tr;
  EXPECT_EQ(bimproj_camera_check_refined(cc_, Tr.data(), nullptr, nullptr), BIMPROJ_E_STATE);
  double pmax = -1;
  EXPECT_EQ(bimproj_camera_check_outline_refined(cc_, 0, &pmax, nullptr), BIMPROJ_E_STATE);
  EXPECT_EQ(pmax, -1);
  EXPECT_EQ(bimproj_camera_check_outline_refined(cc_, kItems.size(), &pmax, nullptr), BIMPROJ_E_NOT_FOUND);
  // The camera turned away from the wall: "not in view".
  const Isometry3d away = T_bel_ * Isometry3d(Eigen::AngleAxisd(M_PI, Vector3d::UnitY()));
  ASSERT_EQ(bimproj_camera_check_run(cc_, img.data(), kW, kH, 0, arr(away).data(), nullptr), BIMPROJ_OK);
  int outcome = -1;
  ASSERT_EQ(bimproj_camera_check_outline_get(cc_, 0, nullptr, nullptr, &outcome, nullptr, nullptr), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_CHECK_NOT_IN_VIEW);
}

TEST(CameraCheckInputs, BadInputsGetClearErrorsAndChangeNothing) {
  bimproj_camera_check* cc = nullptr;
  ASSERT_EQ(bimproj_camera_check_new(&cc), BIMPROJ_OK);
  const auto Kc = K(kFc);
  const auto I = arr(Isometry3d::Identity());
  std::vector<uint8_t> img(static_cast<size_t>(kW) * kH, 0);
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), kW, kH, 0, I.data(), nullptr), BIMPROJ_E_STATE);  // no camera
  ASSERT_EQ(bimproj_camera_check_set_camera(cc, kW, kH, Kc.data(), nullptr, I.data()), BIMPROJ_OK);
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), kW, kH, 0, I.data(), nullptr), BIMPROJ_E_STATE);  // no outlines
  EXPECT_NE(std::string(bimproj_camera_check_last_error(cc)).find("no outlines"), std::string::npos);
  // Outlines: none, NaN, off-plane, a short ring, NULLs.
  const double n[3] = {0, -1, 0};
  const std::vector<double> sq = {0, 2, 0, 0.2, 2, 0, 0.2, 2, 0.2, 0, 2, 0.2};
  EXPECT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", n, sq.data(), 0, nullptr, 0), BIMPROJ_E_GEOMETRY);
  EXPECT_NE(std::string(bimproj_camera_check_last_error(cc)).find("no vertices"), std::string::npos);
  EXPECT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", n, nullptr, 4, nullptr, 0), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", nullptr, sq.data(), 4, nullptr, 0),
            BIMPROJ_E_INVALID_ARGUMENT);
  auto bad = sq;
  bad[4] = NAN;
  EXPECT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", n, bad.data(), 4, nullptr, 0), BIMPROJ_E_NOT_FINITE);
  bad = sq;
  bad[4] = 2.01;
  EXPECT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", n, bad.data(), 4, nullptr, 0), BIMPROJ_E_GEOMETRY);
  const uint32_t rings[2] = {0, 2};
  EXPECT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", n, sq.data(), 4, rings, 2), BIMPROJ_E_GEOMETRY);
  const double zero[3] = {0, 0, 0};
  EXPECT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", zero, sq.data(), 4, nullptr, 0), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), kW, kH, 0, I.data(), nullptr), BIMPROJ_E_STATE);  // still none
  ASSERT_EQ(bimproj_camera_check_add_outline(cc, 0, "g", n, sq.data(), 4, nullptr, 0), BIMPROJ_OK);
  // Camera: bad K, NaN distortion, non-rigid mount; the camera set before stays.
  auto Kb = Kc;
  Kb[1] = 0.5;
  EXPECT_EQ(bimproj_camera_check_set_camera(cc, kW, kH, Kb.data(), nullptr, I.data()), BIMPROJ_E_INVALID_ARGUMENT);
  const double dnan[5] = {0, NAN, 0, 0, 0};
  EXPECT_EQ(bimproj_camera_check_set_camera(cc, kW, kH, Kc.data(), dnan, I.data()), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_camera_check_set_camera(cc, 0, kH, Kc.data(), nullptr, I.data()), BIMPROJ_E_OUT_OF_RANGE);
  // A first good run, then bad runs that must leave its results.
  ASSERT_EQ(bimproj_camera_check_run(cc, img.data(), kW, kH, 0, I.data(), nullptr), BIMPROJ_OK)
      << bimproj_camera_check_last_error(cc);
  EXPECT_EQ(bimproj_camera_check_run(cc, nullptr, kW, kH, 0, I.data(), nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), 0, 0, 0, I.data(), nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_NE(std::string(bimproj_camera_check_last_error(cc)).find("empty"), std::string::npos);
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), kW / 2, kH, 0, I.data(), nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), kW, kH, kW - 1, I.data(), nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  auto Tn = I;
  Tn[3] = NAN;
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), kW, kH, 0, Tn.data(), nullptr), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_camera_check_run(cc, img.data(), kW, kH, 0, nullptr, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  size_t count = 0;
  EXPECT_EQ(bimproj_camera_check_count(cc, &count), BIMPROJ_OK);
  EXPECT_EQ(count, 1u);
  EXPECT_EQ(bimproj_camera_check_outline_get(cc, 1, nullptr, nullptr, nullptr, nullptr, nullptr), BIMPROJ_E_NOT_FOUND);
  // Settings.
  EXPECT_EQ(bimproj_camera_check_set_param(cc, "search_px", NAN), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_camera_check_set_param(cc, "search_px", 0.0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_camera_check_set_param(cc, "no_such", 1.0), BIMPROJ_E_NOT_FOUND);
  double v = 0;
  ASSERT_EQ(bimproj_camera_check_get_param(cc, "max_error_mm", &v), BIMPROJ_OK);
  EXPECT_EQ(v, 2.0);
  EXPECT_STREQ(bimproj_check_outcome_str(BIMPROJ_CHECK_NOT_IN_VIEW), "not_in_view");
  EXPECT_EQ(bimproj_check_outcome_str(42), nullptr);
  bimproj_camera_check_free(cc);
  bimproj_camera_check_free(nullptr);
}

}  // namespace
