// SPDX-License-Identifier: Apache-2.0
// Layout renderer: a 1920x1080 frame with 50 items (outline with a hole, centre cross, label,
// element id) on the three visible walls and the ceiling of a room, offscreen on whatever EGL
// gives (llvmpipe here), read-back included. Median over repetitions, for the ideal lens and
// for a distorted one (per-vertex distortion, one pass; BIMPROJ_RENDER_DISTORT=remap: the remap pass). Target (issue
// #9): <= 10 ms median. "kms": the same frames shown through bimprojd's kms display back end (texture upload, draw,
// swap, page flip queued), timed the same way, plus the wait for the flip's vblank; skipped
// with the reason when the binary has no kms back end or there is no usable DRM device
// (BIMPROJ_BENCH_KMS_DEVICE, default /dev/dri/card0, on its first connected connector).
#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"
#ifdef BIMPROJD_HAVE_KMS
#include "backends.hpp"
#include "config.hpp"
#endif

namespace {

struct Result {
  double median_ms = 0, p90_ms = 0, render_only_ms = 0, vblank_wait_ms = 0, cpu_ms = 0;
  int rw = 0, rh = 0;
  std::string gl;
  size_t quads = 0;
  bool ok = false;
  std::string error;
};

// CPU time of the whole process (this thread and llvmpipe's rasteriser threads) [ms]: what a
// frame costs whatever else the machine runs, where wall time on a shared machine is not.
double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Shows one frame (timed with the render), then waits for it to reach the screen (not timed
// with it: that wait is the display's refresh, reported apart). Empty: offscreen only.
struct Present {
  std::function<bool(const std::vector<uint8_t>&, std::string*)> show;
  std::function<bool(std::string*)> wait;
};

Result run(const double dist[5], int reps, const Present& present = {}) {
  Result res;
  const int W = 1920, H = 1080;
  const double K[9] = {960, 0, 959.5, 0, 960, 539.5, 0, 0, 1};  // config/projector/st-1080p.yaml
  bimproj_renderer* r = nullptr;
  bimproj_renderer_new(&r);
  if (bimproj_renderer_open(r, W, H, K, dist) != BIMPROJ_OK) {
    res.error = bimproj_renderer_last_error(r);
    bimproj_renderer_free(r);
    return res;
  }
  // Room 6 x 5 x 2.7 m as the occluder (two triangles per face).
  const double X = 6, Y = 5, Z = 2.7;
  std::vector<double> v;
  for (int i = 0; i < 8; ++i) {
    v.push_back(i & 1 ? X : 0);
    v.push_back(i & 2 ? Y : 0);
    v.push_back(i & 4 ? Z : 0);
  }
  const uint32_t t[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                          2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  bimproj_renderer_set_occluder(r, v.data(), 8, t, 12);
  // Items: 17 on the far wall y = Y, 17 on the right wall x = X, 16 on the ceiling.
  for (uint32_t i = 0; i < 50; ++i) {
    double n[3], c[3], u[3];
    const int k = static_cast<int>(i % 17);
    if (i < 17) {
      n[0] = 0, n[1] = -1, n[2] = 0, u[0] = 1, u[1] = 0, u[2] = 0;
      c[0] = 1.0 + 0.3 * k, c[1] = Y, c[2] = 0.6 + 0.1 * (k % 5);
    } else if (i < 34) {
      n[0] = -1, n[1] = 0, n[2] = 0, u[0] = 0, u[1] = -1, u[2] = 0;
      c[0] = X, c[1] = 4.5 - 0.25 * k, c[2] = 1.0 + 0.1 * (k % 5);
    } else {
      n[0] = 0, n[1] = 0, n[2] = -1, u[0] = 1, u[1] = 0, u[2] = 0;
      c[0] = 2.5 + 0.2 * (k % 8), c[1] = 2.0 + 0.6 * (k / 8), c[2] = Z;
    }
    const double up[3] = {n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
    std::vector<double> ring;
    auto pt = [&](double a, double b) {
      for (int j = 0; j < 3; ++j) ring.push_back(c[j] + a * u[j] + b * up[j]);
    };
    pt(-0.08, -0.05), pt(0.08, -0.05), pt(0.08, 0.05), pt(-0.08, 0.05);  // outer
    pt(-0.02, -0.02), pt(-0.02, 0.02), pt(0.02, 0.02), pt(0.02, -0.02);  // hole
    const uint32_t rings[2] = {0, 4};
    bimproj_renderer_add_outline(r, i, n, ring.data(), 8, rings, 2);
    bimproj_renderer_add_mark(r, i, BIMPROJ_MARK_CROSS, c, u, n, 0.05, nullptr);
    double la[3], ia[3];
    for (int j = 0; j < 3; ++j) la[j] = c[j] + 0.07 * up[j], ia[j] = c[j] - 0.07 * up[j];
    bimproj_renderer_add_mark(r, i, BIMPROJ_MARK_LABEL, la, u, n, 0.02, ("Socket " + std::to_string(i)).c_str());
    bimproj_renderer_add_mark(r, i, BIMPROJ_MARK_ELEMENT_ID, ia, u, n, 0.015, "2O2Fr$t4X7Zf8NOew3FLOH");
  }
  size_t items = 0;
  bimproj_renderer_stats(r, &items, &res.quads);
  // Projector in the room looking at the corner, pitched up so the ceiling is in view.
  const double e[3] = {1.8, 1.5, 1.0}, f0[3] = {1.0, 1.0, 0.55};
  const double fn = std::sqrt(f0[0] * f0[0] + f0[1] * f0[1] + f0[2] * f0[2]);
  const double z[3] = {f0[0] / fn, f0[1] / fn, f0[2] / fn};
  double x[3] = {z[1], -z[0], 0};
  const double xn = std::hypot(x[0], x[1]);
  x[0] /= xn, x[1] /= xn;
  const double y[3] = {z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]};
  const double T[16] = {x[0], y[0], z[0], e[0], x[1], y[1], z[1], e[1], x[2], y[2], z[2], e[2], 0, 0, 0, 1};
  std::vector<uint8_t> img(static_cast<size_t>(W) * H);
  std::vector<double> full, only, waits, cpu;
  for (int i = 0; i < reps + 3; ++i) {
    const double c0 = process_cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    if (bimproj_renderer_render(r, T) != BIMPROJ_OK ||
        bimproj_renderer_read_gray8(r, img.data(), img.size()) != BIMPROJ_OK) {
      res.error = bimproj_renderer_last_error(r);
      bimproj_renderer_free(r);
      return res;
    }
    if (present.show && !present.show(img, &res.error)) {
      bimproj_renderer_free(r);
      return res;
    }
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = process_cpu_ms();
    if (present.wait && !present.wait(&res.error)) {
      bimproj_renderer_free(r);
      return res;
    }
    const auto t2 = std::chrono::steady_clock::now();
    if (i >= 3) {  // first frames upload
      full.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      waits.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
      cpu.push_back(c1 - c0);
    }
  }
  res.vblank_wait_ms = median(waits);
  size_t lit = 0;
  for (uint8_t g : img) lit += g > 0;
  if (lit < 5000) res.error = "frame nearly empty (" + std::to_string(lit) + " lit pixels): the scene is out of view";
  std::sort(full.begin(), full.end());
  res.median_ms = median(full);
  res.p90_ms = full[full.size() * 9 / 10];
  res.cpu_ms = median(cpu);
  const char* gl = nullptr;
  bimproj_renderer_info(r, nullptr, nullptr, &res.rw, &res.rh, &gl);
  res.gl = gl ? gl : "";
  res.ok = res.error.empty();
  bimproj_renderer_free(r);
  return res;
}

constexpr double kTargetMs = 10.0;  // issue #9: <= 10 ms median, read-back included

// Each path says whether its wall-clock median meets the target; on a shared machine that is a
// statement about this run, so the CPU time per frame is beside it.
void print(const char* name, const Result& r, bool last) {
  if (!r.error.empty() && r.median_ms == 0) {
    std::printf(" \"%s\": {\"error\": \"%s\"}%s\n", name, r.error.c_str(), last ? "" : ",");
    return;
  }
  std::printf(
      " \"%s\": {\"median_ms\": %.3f, \"p90_ms\": %.3f, \"cpu_median_ms\": %.3f, \"ideal_image\": [%d, %d], "
      "\"quads\": %zu, \"target_ms\": %.0f, \"meets_target\": %s, \"ok\": %s}%s\n",
      name, r.median_ms, r.p90_ms, r.cpu_ms, r.rw, r.rh, r.quads, kTargetMs,
      r.median_ms <= kTargetMs ? "true" : "false", r.ok ? "true" : "false", last ? "" : ",");
}

// The kms entry: timings, or {"skipped": why}.
void print_kms(int reps, const double dist[5]) {
#ifndef BIMPROJD_HAVE_KMS
  (void)reps, (void)dist;
  std::printf(
      " \"kms\": {\"skipped\": \"bimprojd built without the kms display back end (libdrm/gbm headers missing)\"}\n");
#else
  bimprojd::Config c;
  c.display = "kms";
  const char* dev = std::getenv("BIMPROJ_BENCH_KMS_DEVICE");
  c.display_device = dev && *dev ? dev : "/dev/dri/card0";
  c.display_width = 1920;
  c.display_height = 1080;
  std::string err;
  std::unique_ptr<bimprojd::Display> d = bimprojd::make_kms_display(c, &err);
  if (!d) {
    for (char& ch : err)
      if (ch == '"' || ch == '\\') ch = '\'';
    std::printf(" \"kms\": {\"skipped\": \"%s\"}\n", err.c_str());
    return;
  }
  bimprojd::Frame f;
  f.lit = true;
  Present p;
  p.show = [&](const std::vector<uint8_t>& img, std::string* e) {
    f.gray = img;
    return d->show(f, e);
  };
  p.wait = [&](std::string* e) {  // until the flip completed (the back end has nothing queued)
    pollfd q{d->fd(), POLLIN, 0};
    if (::poll(&q, 1, 1000) != 1) {
      *e = "kms: no page-flip event within 1 s";
      return false;
    }
    return d->on_readable(e);
  };
  const Result k = run(dist, reps, p);
  bimprojd::Frame black;
  d->show(black, &err);
  if (!k.error.empty() && k.median_ms == 0) {
    std::printf(" \"kms\": {\"error\": \"%s\"}\n", k.error.c_str());
    return;
  }
  std::printf(
      " \"kms\": {\"device\": \"%s\", \"median_ms\": %.3f, \"p90_ms\": %.3f, \"vblank_wait_median_ms\": %.3f, \"ok\": "
      "%s}\n",
      c.display_device.c_str(), k.median_ms, k.p90_ms, k.vblank_wait_ms, k.ok ? "true" : "false");
#endif
}

}  // namespace

int main(int argc, char** argv) {
  // Frames per lens (default 30): `bench_render 300` for a steadier median on a busy machine.
  const int reps = argc > 1 ? std::max(5, std::atoi(argv[1])) : 30;
  const double none[5] = {0, 0, 0, 0, 0};
  const double barrel[5] = {-0.05, 0.01, 0.0005, -0.0005, 0.0};
  const Result a = run(none, reps), b = run(barrel, reps);
  std::printf("{\"width\": 1920, \"height\": 1080, \"items\": 50, \"repetitions\": %d, \"target_ms\": %.0f,\n", reps,
              kTargetMs);
  std::printf(" \"gl_renderer\": \"%s\", \"includes_readback\": true,\n", a.gl.c_str());
  print("ideal_lens", a, false);
  print("distorted_lens", b, false);
  // Measured in the same run, so the load the two saw is about the same: the cost of the lens.
  if (a.median_ms > 0 && a.cpu_ms > 0)
    std::printf(" \"distorted_over_ideal\": {\"median\": %.3f, \"cpu_median\": %.3f},\n", b.median_ms / a.median_ms,
                b.cpu_ms / a.cpu_ms);
  print_kms(reps, none);
  std::printf("}\n");
  if (!a.ok || !b.ok) {
    std::fprintf(stderr, "bench_render: %s\n", (a.ok ? b.error : a.error).c_str());
    return 1;
  }
  return 0;
}
