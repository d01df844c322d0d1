// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the C API entry points of libbimproj (include/bimproj/bimproj.h) that take
// caller buffers — point and index arrays with their counts, byte images with width, height and
// stride, strings, output buffers with a capacity — driven with fuzzed counts and contents. The
// header's promise (its first paragraph) is that any such input gets a status, never a crash:
// each buffer here is heap-allocated at exactly the size its count states, so a read or write
// past it is an AddressSanitizer finding. Besides that the target checks the contract of what
// comes back: only statuses the header defines, never BIMPROJ_E_INTERNAL (a caught exception),
// a failing call leaves an output buffer untouched and an accepted transform is finite.
//
// The capi/ translation units (the argument checks), the site map and the geometry they use
// are compiled into this target with clang's sanitizers and coverage; the algorithms behind
// them come from the build's own libbimproj_core.a (tests/fuzz/CMakeLists.txt).
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

[[noreturn]] void finding(const char* what, int st) {
  std::fprintf(stderr, "fuzz_capi: %s: status %d (%s)\n", what, st, bimproj_status_str(st));
  __builtin_trap();
}

// Every call goes through here: a status outside the header's list, or E_INTERNAL, is a bug.
bimproj_status ck(const char* what, bimproj_status st) {
  if (st < BIMPROJ_OK || st > BIMPROJ_E_INTERNAL || st == BIMPROJ_E_INTERNAL) finding(what, st);
  return st;
}

// A heap buffer of exactly n elements (n = 0: a real zero-size allocation, never a stray pointer).
template <class T>
struct Buf {
  explicit Buf(size_t n) : n(n), p(new T[n ? n : 1]()) {}
  T* get() { return p.get(); }
  size_t n;
  std::unique_ptr<T[]> p;
};

struct In {
  FuzzedDataProvider& f;
  // Mostly small grid values, so that geometry gets past the degenerate checks; sometimes any
  // double (NaN, infinities, huge, denormal) to reach the finiteness and range checks.
  double num() {
    const uint8_t mode = f.ConsumeIntegral<uint8_t>();
    if (mode < 200) return f.ConsumeIntegralInRange<int16_t>(-512, 512) / 16.0;
    if (mode < 230) return f.ConsumeFloatingPoint<double>();
    double d;
    const uint64_t bits = f.ConsumeIntegral<uint64_t>();
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
  size_t count(size_t max) { return f.ConsumeIntegralInRange<size_t>(0, max); }
  Buf<double> doubles(size_t n) {
    Buf<double> b(n);
    for (size_t i = 0; i < n; ++i) b.get()[i] = num();
    return b;
  }
  Buf<float> floats(size_t n) {
    Buf<float> b(n);
    for (size_t i = 0; i < n; ++i) b.get()[i] = static_cast<float>(num());
    return b;
  }
  // Indices mostly in [0, range], sometimes anything.
  Buf<uint32_t> indices(size_t n, size_t range) {
    Buf<uint32_t> b(n);
    for (size_t i = 0; i < n; ++i)
      b.get()[i] = f.ConsumeBool() ? f.ConsumeIntegral<uint32_t>()
                                   : f.ConsumeIntegralInRange<uint32_t>(0, static_cast<uint32_t>(range));
    return b;
  }
  std::string text(size_t max) { return f.ConsumeRandomLengthString(max); }
  // A rigid transform most of the time (from x y z r p y), else 16 fuzzed numbers.
  void transform(double T[16]) {
    if (f.ConsumeBool()) {
      const double xyz[3] = {num(), num(), num()}, rpy[3] = {num(), num(), num()};
      if (bimproj_transform_from_xyz_rpy(xyz, rpy, T) == BIMPROJ_OK) return;
    }
    for (int i = 0; i < 16; ++i) T[i] = num();
  }
  // A pointer that is NULL now and then: a NULL buffer with a non-zero count must be refused.
  template <class T>
  T* maybe_null(Buf<T>& b) {
    return f.ConsumeIntegral<uint8_t>() < 8 ? nullptr : b.get();
  }
};

void transform_apply(In& in) {
  double T[16];
  in.transform(T);
  const size_t n = in.count(64);
  auto p = in.doubles(3 * n);
  Buf<double> out(3 * n);
  for (size_t i = 0; i < 3 * n; ++i) out.get()[i] = -7.25;
  const bool in_place = in.f.ConsumeBool();
  double* dst = in_place ? p.get() : out.get();
  // Inputs far from overflow: a rigid transform of them must come out finite.
  const bool moderate_in = [&] {
    for (size_t i = 0; i < 3 * n; ++i)
      if (!(std::fabs(p.get()[i]) < 1e150)) return false;
    for (int i = 0; i < 16; ++i)
      if (!(std::fabs(T[i]) < 1e150)) return false;
    return true;
  }();
  const bimproj_status st = ck("transform_apply", bimproj_transform_apply(T, in.maybe_null(p), n, dst));
  if (st == BIMPROJ_OK && moderate_in)
    for (size_t i = 0; i < 3 * n; ++i)
      if (!std::isfinite(dst[i])) finding("transform_apply: non-finite output", st);
  if (st != BIMPROJ_OK && !in_place)
    for (size_t i = 0; i < 3 * n; ++i)
      if (out.get()[i] != -7.25) finding("transform_apply: wrote output on failure", st);
  double t[3], q[4], T2[16];
  if (ck("to_quaternion", bimproj_transform_to_quaternion(T, t, q)) == BIMPROJ_OK)
    ck("from_quaternion", bimproj_transform_from_quaternion(t, q, T2));
  double inv[16], d[2];
  ck("inverse", bimproj_transform_inverse(T, inv));
  ck("distance", bimproj_transform_distance(T, T, &d[0], &d[1]));
}

void site_map(In& in) {
  bimproj_site_map* m = nullptr;
  if (ck("site_map_new", bimproj_site_map_new(&m)) != BIMPROJ_OK) return;
  const size_t ns = in.count(4);
  for (size_t s = 0; s < ns; ++s) {
    const std::string guid = in.text(48), cls = in.text(24);
    const int label = in.f.ConsumeIntegralInRange<int>(-2, BIMPROJ_LABEL_COUNT + 1);
    const size_t nv = in.count(48), nr = in.count(4);
    auto v = in.doubles(3 * nv);
    auto r = in.indices(nr, nv);
    size_t idx = 0;
    ck("site_map_add_surface",
       bimproj_site_map_add_surface(m, in.f.ConsumeBool() ? guid.c_str() : nullptr, cls.c_str(), label,
                                    in.maybe_null(v), nv, in.maybe_null(r), nr, in.num(), &idx));
  }
  const size_t nv = in.count(32), nt = in.count(32), ne = in.count(4);
  auto v = in.doubles(3 * nv);
  auto t = in.indices(3 * nt, nv);
  auto te = in.indices(nt, ne);
  std::vector<std::string> guids(ne);
  std::vector<const char*> gp(ne);
  for (size_t i = 0; i < ne; ++i) guids[i] = in.text(16), gp[i] = guids[i].c_str();
  ck("site_map_set_mesh",
     bimproj_site_map_set_mesh(m, in.maybe_null(v), nv, in.maybe_null(t), nt, in.f.ConsumeBool() ? te.get() : nullptr,
                               ne ? gp.data() : nullptr, ne));
  // Output buffers with a caller capacity: exactly cap bytes, whatever cap is.
  const size_t cap = in.count(80);
  Buf<char> id(cap);
  const bimproj_status st = ck("site_map_id", bimproj_site_map_id(m, cap ? id.get() : nullptr, cap));
  if (st == BIMPROJ_OK && std::memchr(id.get(), '\0', cap) == nullptr) finding("site_map_id: no NUL within cap", st);
  size_t count = 0;
  ck("surface_count", bimproj_site_map_surface_count(m, &count));
  for (size_t i = 0; i <= count; ++i) {
    const double* pv = nullptr;
    const uint32_t* pr = nullptr;
    size_t n = 0, k = 0;
    if (ck("surface_polygon", bimproj_site_map_surface_polygon(m, i, &pv, &n, &pr, &k)) == BIMPROJ_OK && n && k) {
      volatile double sink = pv[3 * n - 1] + pr[k - 1];  // the returned views are as long as they say
      (void)sink;
    }
  }
  double lo[3], hi[3], p[3] = {in.num(), in.num(), in.num()}, dist = 0;
  size_t idx = 0;
  ck("bounds", bimproj_site_map_bounds(m, lo, hi));
  ck("nearest_surface", bimproj_site_map_nearest_surface(m, p, in.f.ConsumeIntegral<uint32_t>(), &idx, &dist));
  const std::string src = in.text(64);
  ck("set_source", bimproj_site_map_set_source(m, src.c_str()));
  bimproj_site_map_free(m);
}

void strings(In& in) {
  const std::string name = in.text(40), text = in.text(40);
  const double value = in.num();
  double got = 0;
  int label = -1;
  ck("label_parse", bimproj_label_parse(text.c_str(), &label));
  bimproj_plan_settings* ps = nullptr;
  if (bimproj_plan_settings_new(&ps) == BIMPROJ_OK) {
    if (ck("plan_settings_set", bimproj_plan_settings_set(ps, name.c_str(), value)) == BIMPROJ_OK &&
        ck("plan_settings_get", bimproj_plan_settings_get(ps, name.c_str(), &got)) != BIMPROJ_OK)
      finding("plan_settings: set but cannot get", 0);
    bimproj_plan_settings_free(ps);
  }
  bimproj_local_map* lm = nullptr;
  if (bimproj_local_map_new(&lm) == BIMPROJ_OK) {
    ck("local_map_set_param", bimproj_local_map_set_param(lm, name.c_str(), value));
    ck("local_map_get_param", bimproj_local_map_get_param(lm, name.c_str(), &got));
    bimproj_local_map_free(lm);
  }
  bimproj_plane_set* pl = nullptr;
  if (bimproj_plane_set_new(&pl) == BIMPROJ_OK) {
    ck("plane_set_set_param", bimproj_plane_set_set_param(pl, name.c_str(), value));
    bimproj_plane_set_free(pl);
  }
  bimproj_alignment* al = nullptr;
  if (bimproj_alignment_new(&al) == BIMPROJ_OK) {
    ck("alignment_set_param", bimproj_alignment_set_param(al, name.c_str(), value));
    bimproj_alignment_free(al);
  }
  bimproj_relocalizer* rl = nullptr;
  if (bimproj_relocalizer_new(&rl) == BIMPROJ_OK) {
    ck("relocalizer_set_param", bimproj_relocalizer_set_param(rl, name.c_str(), value));
    bimproj_relocalizer_free(rl);
  }
  bimproj_camera_check* cc = nullptr;
  if (bimproj_camera_check_new(&cc) == BIMPROJ_OK) {
    ck("camera_check_set_param", bimproj_camera_check_set_param(cc, name.c_str(), value));
    bimproj_camera_check_free(cc);
  }
  bimproj_lidar* li = nullptr;
  if (ck("lidar_new", bimproj_lidar_new(text.c_str(), &li)) == BIMPROJ_OK) bimproj_lidar_free(li);
}

void plan_settings(In& in) {
  bimproj_plan_settings* ps = nullptr;
  if (bimproj_plan_settings_new(&ps) != BIMPROJ_OK) return;
  const size_t n = in.count(32);
  auto xy = in.doubles(2 * n);
  if (ck("set_footprint", bimproj_plan_settings_set_footprint(ps, in.maybe_null(xy), n)) == BIMPROJ_OK) {
    const double* back = nullptr;
    size_t m = 0;
    ck("get_footprint", bimproj_plan_settings_get_footprint(ps, &back, &m));
    if (m && back) {
      volatile double sink = back[2 * m - 1];
      (void)sink;
    }
  }
  double T[16];
  in.transform(T);
  ck("set_T_base_projector", bimproj_plan_settings_set_T_base_projector(ps, T));
  ck("set_fov", bimproj_plan_settings_set_fov(ps, in.num(), in.num()));
  ck("set_intrinsics",
     bimproj_plan_settings_set_intrinsics(ps, in.num(), in.num(), in.num(), in.num(), in.num(), in.num()));
  bimproj_plan_settings_free(ps);
}

void alignment(In& in) {
  bimproj_alignment* al = nullptr;
  if (bimproj_alignment_new(&al) != BIMPROJ_OK) return;
  const size_t nz = in.count(4);
  for (size_t z = 0; z < nz; ++z) {
    const size_t n = in.count(32);
    auto xy = in.doubles(2 * n);
    ck("zone_add",
       bimproj_alignment_zone_add(al, in.f.ConsumeIntegralInRange<int>(-1, 3), in.num(), in.maybe_null(xy), n));
  }
  ck("zone_yaw", bimproj_alignment_zone_yaw(al, in.num(), in.num()));
  const double robot[3] = {in.num(), in.num(), in.num()};
  ck("set_robot", bimproj_alignment_set_robot(al, robot, in.num()));
  const size_t cap = in.count(40);
  Buf<double> out(cap);
  size_t count = 0;
  ck("alignment_metrics", bimproj_alignment_metrics(al, cap ? out.get() : nullptr, cap, &count));
  bimproj_alignment_free(al);
}

void plane_set(In& in) {
  bimproj_plane_set* ps = nullptr;
  if (bimproj_plane_set_new(&ps) != BIMPROJ_OK) return;
  const size_t np = in.count(4);
  for (size_t k = 0; k < np; ++k) {
    const double c[3] = {in.num(), in.num(), in.num()}, nrm[3] = {in.num(), in.num(), in.num()};
    const size_t nh = in.count(24);
    auto hull = in.doubles(3 * nh);
    size_t idx = 0;
    ck("plane_set_add", bimproj_plane_set_add(ps, c, nrm, in.f.ConsumeIntegralInRange<int>(-1, BIMPROJ_LABEL_COUNT),
                                              in.maybe_null(hull), nh, in.f.ConsumeIntegral<uint32_t>(), &idx));
  }
  size_t count = 0;
  ck("plane_set_count", bimproj_plane_set_count(ps, &count));
  for (size_t i = 0; i <= count; ++i) {
    const double* v = nullptr;
    size_t n = 0;
    if (ck("plane_set_hull", bimproj_plane_set_hull(ps, i, &v, &n)) == BIMPROJ_OK && n) {
      volatile double sink = v[3 * n - 1];
      (void)sink;
    }
  }
  // Segmentation of a small cloud: the buffers, not the algorithm's speed, are what is fuzzed.
  const size_t n = in.count(192);
  auto pts = in.floats(3 * n);
  auto dirs = in.floats(3 * n);
  ck("plane_set_segment",
     bimproj_plane_set_segment(ps, in.maybe_null(pts), in.f.ConsumeBool() ? dirs.get() : nullptr, n));
  bimproj_plane_set_free(ps);
}

void local_map(In& in) {
  bimproj_local_map* lm = nullptr;
  if (bimproj_local_map_new(&lm) != BIMPROJ_OK) return;
  double T[16];
  in.transform(T);
  ck("set_extrinsics", bimproj_local_map_set_extrinsics(lm, T));
  const size_t sweeps = in.count(3);
  for (size_t s = 0; s < sweeps; ++s) {
    in.transform(T);
    const int64_t ut = in.f.ConsumeIntegral<int64_t>();
    ck("add_odometry", bimproj_local_map_add_odometry(lm, ut, T));
    const size_t n = in.count(192);
    auto pts = in.floats(3 * n);
    auto toff = in.floats(n);
    ck("add_scan", bimproj_local_map_add_scan(lm, in.f.ConsumeIntegral<int64_t>(), in.maybe_null(pts), n,
                                              in.f.ConsumeBool() ? toff.get() : nullptr));
  }
  const float* p = nullptr;
  const float* d = nullptr;
  size_t n = 0;
  if (ck("local_map_points", bimproj_local_map_points(lm, &p, &d, &n)) == BIMPROJ_OK && n) {
    volatile float sink = p[3 * n - 1] + (d ? d[3 * n - 1] : 0.f);
    (void)sink;
  }
  const size_t cap = in.count(24);
  Buf<uint64_t> st(cap);
  size_t count = 0;
  ck("local_map_stats", bimproj_local_map_stats(lm, cap ? st.get() : nullptr, cap, &count));
  bimproj_local_map_free(lm);
}

void raycaster(In& in) {
  const size_t nv = in.count(24), nt = in.count(24);
  auto v = in.doubles(3 * nv);
  auto t = in.indices(3 * nt, nv);
  auto te = in.indices(nt, 4);
  bimproj_raycaster* rc = nullptr;
  if (ck("raycaster_new", bimproj_raycaster_new(in.maybe_null(v), nv, in.maybe_null(t), nt,
                                                in.f.ConsumeBool() ? te.get() : nullptr, &rc)) != BIMPROJ_OK)
    return;
  const size_t n = in.count(16);
  auto from = in.doubles(3 * n);
  auto to = in.doubles(3 * n);
  Buf<uint8_t> blocked(n);
  ck("segments_blocked",
     bimproj_raycaster_segments_blocked(rc, in.maybe_null(from), to.get(), n, in.num(), blocked.get()));
  const double o[3] = {in.num(), in.num(), in.num()};
  auto dirs = in.doubles(3 * n);
  Buf<double> tt(n), nrm(3 * n);
  Buf<uint32_t> tri(n), el(n);
  ck("raycaster_cast", bimproj_raycaster_cast(rc, o, in.maybe_null(dirs), n, in.num(), in.num(), tt.get(), tri.get(),
                                              el.get(), nrm.get()));
  bimproj_raycaster_free(rc);
}

void lidar(In& in) {
  bimproj_lidar* li = nullptr;
  if (bimproj_lidar_new("os1-32", &li) != BIMPROJ_OK) return;
  const size_t n = in.count(160);
  auto e = in.doubles(n);
  ck("set_beams", bimproj_lidar_set_beams(li, in.maybe_null(e), n));
  const size_t cap = in.count(160);
  Buf<double> out(cap);
  ck("beam_elevations", bimproj_lidar_beam_elevations(li, cap ? out.get() : nullptr, cap));
  ck("set_mode", bimproj_lidar_set_mode(li, in.f.ConsumeIntegralInRange<int>(-4, 5000), in.num()));
  ck("set_range_limits", bimproj_lidar_set_range_limits(li, in.num(), in.num()));
  bimproj_lidar_free(li);
}

void camera_check(In& in) {
  bimproj_camera_check* cc = nullptr;
  if (bimproj_camera_check_new(&cc) != BIMPROJ_OK) return;
  const int w = in.f.ConsumeIntegralInRange<int>(-1, 48), h = in.f.ConsumeIntegralInRange<int>(-1, 48);
  const double K[9] = {in.num() * 8, 0, w / 2.0, 0, in.num() * 8, h / 2.0, 0, 0, 1};
  const double dist[5] = {0, 0, 0, 0, 0};
  double T[16];
  in.transform(T);
  ck("set_camera", bimproj_camera_check_set_camera(cc, w, h, K, dist, T));
  const size_t no = in.count(3);
  for (size_t k = 0; k < no; ++k) {
    const std::string guid = in.text(16);
    const double nrm[3] = {in.num(), in.num(), in.num()};
    const size_t nv = in.count(16), nr = in.count(3);
    auto v = in.doubles(3 * nv);
    auto r = in.indices(nr, nv);
    ck("add_outline", bimproj_camera_check_add_outline(cc, in.f.ConsumeIntegral<uint32_t>(), guid.c_str(), nrm,
                                                       in.maybe_null(v), nv, in.maybe_null(r), nr));
  }
  // The image: width, height and stride are the caller's; the buffer is stride * height bytes.
  const int iw = in.f.ConsumeIntegralInRange<int>(-1, 48), ih = in.f.ConsumeIntegralInRange<int>(-1, 48);
  const size_t stride = in.f.ConsumeIntegralInRange<size_t>(0, 64);
  const size_t bytes = ih > 0 ? stride * static_cast<size_t>(ih) : 0;
  Buf<uint8_t> gray(bytes);
  for (size_t i = 0; i < bytes; ++i) gray.get()[i] = in.f.ConsumeIntegral<uint8_t>();
  double Tp[16];
  in.transform(Tp);
  size_t failed = 0;
  ck("camera_check_run", bimproj_camera_check_run(cc, in.maybe_null(gray), iw, ih, stride, Tp, &failed));
  const size_t cap = in.count(40);
  Buf<double> out(cap);
  size_t count = 0;
  ck("camera_check_metrics", bimproj_camera_check_metrics(cc, cap ? out.get() : nullptr, cap, &count));
  bimproj_camera_check_free(cc);
}

void meshes(In& in) {
  const size_t nv = in.count(24), nt = in.count(24), ns = in.count(4);
  auto v = in.doubles(3 * nv);
  auto t = in.indices(3 * nt, nv);
  auto solid = in.indices(nt, ns);
  auto key = in.indices(ns, 8);
  bimproj_occluders* occ = nullptr;
  if (ck("occluders_new", bimproj_occluders_new(in.maybe_null(v), nv, in.maybe_null(t), nt, in.maybe_null(solid),
                                                key.get(), ns, &occ)) == BIMPROJ_OK)
    bimproj_occluders_free(occ);
  // Face extraction over elements given by their vertex and triangle starts (ne + 1 each).
  const size_t ne = in.count(3);
  auto vs = in.indices(ne + 1, nv);
  auto ts = in.indices(ne + 1, nt);
  bimproj_faces* faces = nullptr;
  if (bimproj_faces_new(&faces) != BIMPROJ_OK) return;
  if (ck("faces_extract", bimproj_faces_extract(faces, in.maybe_null(v), nv, in.maybe_null(t), nt, vs.get(), ts.get(),
                                                ne, in.num(), in.num(), in.num(), in.num(), 1)) == BIMPROJ_OK) {
    size_t nf = 0, nr = 0, np = 0;
    const uint32_t *fe = nullptr, *frs = nullptr, *rs = nullptr;
    const double *fd = nullptr, *pts = nullptr;
    ck("faces_result", bimproj_faces_result(faces, &nf, &fe, &fd, &frs, &nr, &rs, &np, &pts));
  }
  bimproj_faces_free(faces);
}

void scene(In& in) {
  bimproj_scene* sc = nullptr;
  if (bimproj_scene_new(&sc) != BIMPROJ_OK) return;
  const size_t ne = in.count(3);
  for (size_t e = 0; e < ne; ++e) {
    const std::string guid = in.text(24), label = in.text(16);
    const size_t nv = in.count(24), nt = in.count(24);
    auto v = in.doubles(3 * nv);
    auto t = in.indices(3 * nt, nv);
    size_t idx = 0;
    ck("scene_add_element", bimproj_scene_add_element(sc, guid.c_str(), label.c_str(), in.f.ConsumeIntegral<uint32_t>(),
                                                      in.maybe_null(v), nv, in.maybe_null(t), nt, &idx));
  }
  // The stand area: triangles of 6 doubles each, read at exactly that size (a goal search over
  // fuzzed scenes is left out: one can take seconds, and the area's queries are tested in
  // tests/python/test_planning_stands.py).
  const size_t ns = in.count(16);
  auto xy = in.doubles(6 * ns);
  ck("scene_set_stand_area", bimproj_scene_set_stand_area(sc, in.maybe_null(xy), ns));
  size_t nst = 0;
  ck("scene_stand_area_size", bimproj_scene_stand_area_size(sc, &nst));
  size_t count = 0;
  ck("scene_element_count", bimproj_scene_element_count(sc, &count));
  for (size_t i = 0; i <= count; ++i) {
    const char *g = nullptr, *l = nullptr;
    uint32_t role = 0;
    if (ck("scene_element_get", bimproj_scene_element_get(sc, i, &g, &l, &role)) == BIMPROJ_OK && g && l) {
      volatile size_t sink = std::strlen(g) + std::strlen(l);
      (void)sink;
    }
  }
  bimproj_scene_free(sc);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider f(data, size);
  In in{f};
  switch (f.ConsumeIntegralInRange<int>(0, 11)) {
    case 0: transform_apply(in); break;
    case 1: site_map(in); break;
    case 2: strings(in); break;
    case 3: plan_settings(in); break;
    case 4: alignment(in); break;
    case 5: plane_set(in); break;
    case 6: local_map(in); break;
    case 7: raycaster(in); break;
    case 8: lidar(in); break;
    case 9: camera_check(in); break;
    case 10: meshes(in); break;
    case 11: scene(in); break;
  }
  return 0;
}
