// SPDX-License-Identifier: Apache-2.0
// Closed-loop camera check: time of one check (detection, per-outline fit, pose refinement) on a
// camera frame of the sim's size (1280x720) showing 6 outlines on a wall, lit with a 5 mm /
// 0.2 deg projector error. The frame is made once by the real renderer and the sim's light model
// (C API only); median over repetitions.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

constexpr int kW = 1280, kH = 720;
constexpr double kWallY = 2.5;

void mat_mul(const double* A, const double* B, double* C) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += A[4 * r + k] * B[4 * k + c];
      C[4 * r + c] = s;
    }
}

int fail(const char* what) {
  std::printf("{\"error\": \"%s\"}\n", what);
  return 0;
}

}  // namespace

int main() {
  const double Kp[9] = {1100, 0, (kW - 1) / 2.0, 0, 1100, (kH - 1) / 2.0, 0, 0, 1};
  const double Kc[9] = {920, 0, (kW - 1) / 2.0, 0, 920, (kH - 1) / 2.0, 0, 0, 1};
  const double T_bel[16] = {1, 0, 0, 0.2, 0, 0, 1, 0, 0, -1, 0, 0.1, 0, 0, 0, 1};
  // 0.2 deg about x and 5 mm along x of the projector frame.
  const double a = 0.2 * M_PI / 180;
  const double D[16] = {1, 0, 0, 0.005, 0, std::cos(a), -std::sin(a), 0, 0, std::sin(a), std::cos(a), 0, 0, 0, 0, 1};
  double T_true[16], T_true_inv[16], T_cam[16], T_pc_light[16];
  mat_mul(T_bel, D, T_true);
  const double T_pc[16] = {1, 0, 0, 0.06, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  mat_mul(T_bel, T_pc, T_cam);
  bimproj_transform_inverse(T_true, T_true_inv);
  mat_mul(T_true_inv, T_cam, T_pc_light);

  bimproj_renderer* r = nullptr;
  bimproj_renderer_new(&r);
  if (bimproj_renderer_open(r, kW, kH, Kp, nullptr) != BIMPROJ_OK) return fail("no EGL/GLES 3 renderer");
  bimproj_renderer_set_line_width_mm(r, 5.0);
  bimproj_camera_check* cc = nullptr;
  bimproj_camera_check_new(&cc);
  bimproj_camera_check_set_camera(cc, kW, kH, Kc, nullptr, T_pc);
  const double n[3] = {0, -1, 0};
  const double items[6][4] = {{-1.0, 0.45, 0.3, 0.2}, {0.0, 0.5, 0.25, 0.25},  {1.0, 0.4, 0.3, 0.2},
                              {-1.0, -0.5, 0.2, 0.3}, {0.05, -0.45, 0.3, 0.2}, {1.0, -0.5, 0.25, 0.2}};
  for (uint32_t i = 0; i < 6; ++i) {
    const double x = items[i][0], z = items[i][1], w = items[i][2] / 2, h = items[i][3] / 2;
    const double v[12] = {x - w, kWallY, z - h, x + w, kWallY, z - h, x + w, kWallY, z + h, x - w, kWallY, z + h};
    bimproj_renderer_add_outline(r, i, n, v, 4, nullptr, 0);
    bimproj_camera_check_add_outline(cc, i, "bench", n, v, 4, nullptr, 0);
  }
  std::vector<uint8_t> frame(static_cast<size_t>(kW) * kH);
  bimproj_renderer_render(r, T_bel);
  bimproj_renderer_read_gray8(r, frame.data(), frame.size());
  const double wall[12] = {-5, kWallY, -3, 5, kWallY, -3, 5, kWallY, 3, -5, kWallY, 3};
  const uint32_t tri[6] = {0, 1, 2, 0, 2, 3};
  bimproj_raycaster* rc = nullptr;
  bimproj_raycaster_new(wall, 4, tri, 2, nullptr, &rc);
  bimproj_light* light = nullptr;
  bimproj_light_new(&light);
  bimproj_light_set_projector(light, kW, kH, Kp, nullptr);
  bimproj_light_set_camera(light, kW, kH, Kc, T_pc_light);
  std::vector<float> img(frame.size());
  if (bimproj_light_render(light, rc, T_true, frame.data(), frame.size(), img.data(), nullptr, nullptr, nullptr) !=
      BIMPROJ_OK)
    return fail("light model failed");
  std::vector<uint8_t> cam(img.size());
  for (size_t i = 0; i < img.size(); ++i)
    cam[i] = static_cast<uint8_t>(std::lround(std::clamp(img[i], 0.f, 1.f) * 255));

  constexpr int reps = 30;
  std::vector<double> ms;
  double m[BIMPROJ_CHECK_METRIC_COUNT] = {0};
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    if (bimproj_camera_check_run(cc, cam.data(), kW, kH, 0, T_bel, nullptr) != BIMPROJ_OK) return fail("check failed");
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  bimproj_camera_check_metrics(cc, m, BIMPROJ_CHECK_METRIC_COUNT, nullptr);
  std::sort(ms.begin(), ms.end());
  std::printf("{\"camera\": [%d, %d], \"outlines\": 6, \"repetitions\": %d, \"median_ms\": %.3f, \"p90_ms\": %.3f,\n",
              kW, kH, reps, ms[ms.size() / 2], ms[ms.size() * 9 / 10]);
  std::printf(" \"samples_used\": %.0f, \"failed\": %.0f, \"correction_mm\": %.2f, \"rms_after_mm\": %.3f}\n",
              m[BIMPROJ_CHECK_METRIC_SAMPLES_USED], m[BIMPROJ_CHECK_METRIC_FAILED],
              1e3 * m[BIMPROJ_CHECK_METRIC_CORRECTION_M], m[BIMPROJ_CHECK_METRIC_RMS_AFTER]);
  bimproj_light_free(light);
  bimproj_raycaster_free(rc);
  bimproj_camera_check_free(cc);
  bimproj_renderer_free(r);
  return 0;
}
