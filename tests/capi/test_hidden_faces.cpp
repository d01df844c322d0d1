// SPDX-License-Identifier: Apache-2.0
// The site-map extraction C API: planar faces (bimproj_faces_*) and the hidden-face test
// (bimproj_occluders_*): which probes lie inside which solid, its own
// element never hiding a face, holes, slivers, gaps in a solid, far origins, the thread count
// not changing the answer, and every error path.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

// Solids as axis-aligned boxes of 12 triangles each (outward-facing, like a tessellated wall).
struct Solids {
  std::vector<double> v;
  std::vector<uint32_t> t, ts, key;
  void box(const double lo[3], const double hi[3], uint32_t k, bool drop_one_triangle = false) {
    const uint32_t base = static_cast<uint32_t>(v.size() / 3), s = static_cast<uint32_t>(key.size());
    for (int i = 0; i < 8; ++i) {
      v.push_back(i & 1 ? hi[0] : lo[0]);
      v.push_back(i & 2 ? hi[1] : lo[1]);
      v.push_back(i & 4 ? hi[2] : lo[2]);
    }
    const uint32_t f[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                            2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    for (int i = drop_one_triangle ? 3 : 0; i < 36; ++i) t.push_back(base + f[i]);
    for (int i = drop_one_triangle ? 1 : 0; i < 12; ++i) ts.push_back(s);
    key.push_back(k);
  }
  bimproj_occluders* make() const {
    bimproj_occluders* o = nullptr;
    EXPECT_EQ(
        bimproj_occluders_new(v.data(), v.size() / 3, t.data(), t.size() / 3, ts.data(), key.data(), key.size(), &o),
        BIMPROJ_OK);
    return o;
  }
};

// Faces: per face a normal, a key and rings (outer first).
struct Faces {
  std::vector<double> n, pts;
  std::vector<uint32_t> key, ring_start{0}, face_ring{0};
  void face(const double normal[3], uint32_t k, const std::vector<std::vector<std::array<double, 3>>>& rings) {
    n.insert(n.end(), normal, normal + 3);
    key.push_back(k);
    for (const auto& r : rings) {
      for (const auto& p : r) pts.insert(pts.end(), p.begin(), p.end());
      ring_start.push_back(static_cast<uint32_t>(pts.size() / 3));
    }
    face_ring.push_back(static_cast<uint32_t>(ring_start.size() - 1));
  }
  size_t size() const { return key.size(); }
  struct Out {
    std::vector<uint32_t> probes, inside, by;
  };
  bimproj_status run(bimproj_occluders* o, Out* out, uint32_t threads = 1, uint32_t grid = 7,
                     double offset = 0.01) const {
    out->probes.assign(size(), 0);
    out->inside.assign(size(), 0);
    out->by.assign(size(), 0);
    return bimproj_occluders_hidden_faces(o, n.data(), key.data(), size(), pts.data(), pts.size() / 3,
                                          ring_start.data(), ring_start.size() - 1, face_ring.data(), grid, offset,
                                          threads, out->probes.data(), out->inside.data(), out->by.data());
  }
};

// The square x = c (0.1..0.9 in y and z), seen along +x or -x.
std::vector<std::array<double, 3>> xsquare(double c, double lo = 0.1, double hi = 0.9) {
  return {{c, lo, lo}, {c, hi, lo}, {c, hi, hi}, {c, lo, hi}};
}

const double kPX[3] = {1, 0, 0}, kNX[3] = {-1, 0, 0};

}  // namespace

TEST(HiddenFaces, ButtingFaceIsInsideTheNeighbourOtherSidesAreFree) {
  for (double o : {0.0, 5e5}) {  // also far from the bim origin (georeferenced models)
    Solids s;
    const double a0[3] = {o, 0, 0}, a1[3] = {o + 1, 1, 1}, b0[3] = {o + 1, 0, 0}, b1[3] = {o + 2, 1, 1};
    s.box(a0, a1, 10);
    s.box(b0, b1, 11);
    bimproj_occluders* occ = s.make();
    Faces f;
    f.face(kPX, 10, {xsquare(o + 1)});  // A's end against B: every probe 1 cm inside B
    f.face(kNX, 10, {xsquare(o)});      // A's free end
    f.face(kPX, 11, {xsquare(o + 2)});  // B's free end
    f.face(kNX, 11, {xsquare(o + 1)});  // B's end against A
    Faces::Out r;
    ASSERT_EQ(f.run(occ, &r), BIMPROJ_OK);
    EXPECT_EQ(r.probes, (std::vector<uint32_t>{49, 49, 49, 49}));
    EXPECT_EQ(r.inside, (std::vector<uint32_t>{49, 0, 0, 49}));
    EXPECT_EQ(r.by, (std::vector<uint32_t>{1, BIMPROJ_NO_ELEMENT, BIMPROJ_NO_ELEMENT, 0}));
    bimproj_occluders_free(occ);
  }
}

TEST(HiddenFaces, OwnKeyNeverHidesAndTheLowestSolidIsNamed) {
  Solids s;
  const double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  s.box(lo, hi, 3);
  s.box(lo, hi, 4);  // the same volume again, another element
  s.box(lo, hi, 3);  // a second solid of the first element
  bimproj_occluders* occ = s.make();
  Faces f;
  f.face(kPX, 3, {xsquare(0.5)});
  f.face(kPX, 4, {xsquare(0.5)});
  f.face(kPX, BIMPROJ_NO_ELEMENT, {xsquare(0.5)});
  Faces::Out r;
  ASSERT_EQ(f.run(occ, &r), BIMPROJ_OK);
  EXPECT_EQ(r.inside, (std::vector<uint32_t>{49, 49, 49}));
  EXPECT_EQ(r.by, (std::vector<uint32_t>{1, 0, 0}));
  bimproj_occluders_free(occ);
}

TEST(HiddenFaces, HolesSliversAndGaps) {
  Solids s;
  const double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  s.box(lo, hi, 1, /*drop_one_triangle=*/true);  // a tessellation gap: the winding number still says inside
  bimproj_occluders* occ = s.make();
  Faces f;
  f.face(kPX, 9, {xsquare(0.5), {{0.5, 0.3, 0.3}, {0.5, 0.3, 0.7}, {0.5, 0.7, 0.7}, {0.5, 0.7, 0.3}}});
  // An L whose bounding-box centre lies outside it, one probe per side: the fallback takes the
  // ring's 6 vertices pulled towards its centroid.
  f.face(kPX, 9,
         {{{0.5, 0.1, 0.1}, {0.5, 0.9, 0.1}, {0.5, 0.9, 0.2}, {0.5, 0.2, 0.2}, {0.5, 0.2, 0.9}, {0.5, 0.1, 0.9}}});
  Faces::Out r;
  ASSERT_EQ(f.run(occ, &r, 1, 7), BIMPROJ_OK);
  EXPECT_LT(r.probes[0], 49u);
  EXPECT_GT(r.probes[0], 20u);
  EXPECT_EQ(r.inside[0], r.probes[0]);
  ASSERT_EQ(f.run(occ, &r, 1, 1), BIMPROJ_OK);
  EXPECT_EQ(r.probes[1], 6u);
  EXPECT_EQ(r.inside[1], 6u);
  bimproj_occluders_free(occ);
}

TEST(HiddenFaces, ThreadCountDoesNotChangeTheAnswer) {
  Solids s;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 10.0), sz(0.2, 2.0);
  for (uint32_t i = 0; i < 60; ++i) {
    const double lo[3] = {u(rng), u(rng), u(rng)};
    const double hi[3] = {lo[0] + sz(rng), lo[1] + sz(rng), lo[2] + sz(rng)};
    s.box(lo, hi, i);
  }
  bimproj_occluders* occ = s.make();
  Faces f;
  for (uint32_t i = 0; i < 300; ++i) {
    const double x = u(rng), y = u(rng), z = u(rng), w = sz(rng);
    f.face(i % 2 ? kPX : kNX, i % 60, {{{x, y, z}, {x, y + w, z}, {x, y + w, z + w}, {x, y, z + w}}});
  }
  Faces::Out one, many;
  ASSERT_EQ(f.run(occ, &one, 1), BIMPROJ_OK);
  ASSERT_EQ(f.run(occ, &many, 4), BIMPROJ_OK);
  EXPECT_EQ(one.probes, many.probes);
  EXPECT_EQ(one.inside, many.inside);
  EXPECT_EQ(one.by, many.by);
  size_t some = 0;
  for (uint32_t k : one.inside) some += k > 0;
  EXPECT_GT(some, 10u);                         // the random scene does hide something
  ASSERT_EQ(f.run(occ, &many, 0), BIMPROJ_OK);  // 0 = every core
  EXPECT_EQ(one.inside, many.inside);
  bimproj_occluders_free(occ);
}

TEST(HiddenFaces, NoSolidsHideNothing) {
  bimproj_occluders* occ = nullptr;
  ASSERT_EQ(bimproj_occluders_new(nullptr, 0, nullptr, 0, nullptr, nullptr, 0, &occ), BIMPROJ_OK);
  Faces f;
  f.face(kPX, 0, {xsquare(0.5)});
  Faces::Out r;
  ASSERT_EQ(f.run(occ, &r), BIMPROJ_OK);
  EXPECT_EQ(r.inside[0], 0u);
  EXPECT_EQ(r.by[0], BIMPROJ_NO_ELEMENT);
  bimproj_occluders_free(occ);
}

TEST(HiddenFaces, Errors) {
  Solids s;
  const double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  s.box(lo, hi, 1);
  bimproj_occluders* occ = nullptr;
  EXPECT_EQ(bimproj_occluders_new(s.v.data(), 8, s.t.data(), 12, s.ts.data(), s.key.data(), 1, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  std::vector<uint32_t> bad_ts = s.ts;
  bad_ts[3] = 1;  // solid 1 of 1
  EXPECT_EQ(bimproj_occluders_new(s.v.data(), 8, s.t.data(), 12, bad_ts.data(), s.key.data(), 1, &occ),
            BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(occ, nullptr);
  std::vector<uint32_t> bad_t = s.t;
  bad_t[5] = 8;
  EXPECT_EQ(bimproj_occluders_new(s.v.data(), 8, bad_t.data(), 12, s.ts.data(), s.key.data(), 1, &occ),
            BIMPROJ_E_OUT_OF_RANGE);
  std::vector<double> bad_v = s.v;
  bad_v[4] = NAN;
  EXPECT_EQ(bimproj_occluders_new(bad_v.data(), 8, s.t.data(), 12, s.ts.data(), s.key.data(), 1, &occ),
            BIMPROJ_E_NOT_FINITE);

  occ = s.make();
  Faces f;
  f.face(kPX, 0, {xsquare(0.5)});
  Faces::Out r;
  EXPECT_EQ(f.run(nullptr, &r), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(f.run(occ, &r, 1, 0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_NE(std::strlen(bimproj_occluders_last_error(occ)), 0u);
  EXPECT_EQ(f.run(occ, &r, 1, 65), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(f.run(occ, &r, 1, 7, INFINITY), BIMPROJ_E_NOT_FINITE);
  Faces z;
  const double zero[3] = {0, 0, 0};
  z.face(zero, 0, {xsquare(0.5)});
  EXPECT_EQ(z.run(occ, &r), BIMPROJ_E_GEOMETRY);
  Faces two;
  two.face(kPX, 0, {{{0.5, 0, 0}, {0.5, 1, 0}}});
  EXPECT_EQ(two.run(occ, &r), BIMPROJ_E_INVALID_ARGUMENT);
  Faces nan_pt;
  nan_pt.face(kPX, 0, {{{0.5, 0, 0}, {0.5, NAN, 0}, {0.5, 1, 1}}});
  EXPECT_EQ(nan_pt.run(occ, &r), BIMPROJ_E_NOT_FINITE);
  Faces bad_start = f;
  bad_start.ring_start.back() = 99;
  EXPECT_EQ(bad_start.run(occ, &r), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_occluders_hidden_faces(occ, f.n.data(), f.key.data(), 0, nullptr, 0, nullptr, 0, nullptr, 7, 0.01,
                                           1, nullptr, nullptr, nullptr),
            BIMPROJ_OK);  // no faces: nothing to do
  bimproj_occluders_free(occ);
  bimproj_occluders_free(nullptr);
  EXPECT_STREQ(bimproj_occluders_last_error(nullptr), "");
}

// The inputs bimproj_fuzz_capi found crashing (tests/fuzz/regressions/bimproj_fuzz_capi/); the
// out-of-bounds reads show under `make test SANITIZE=1`, the statuses everywhere.
TEST(HiddenFaces, FuzzFindings) {
  bimproj_occluders* occ = nullptr;
  // occluders-null-vertices: vertices NULL with a vertex count and no triangles.
  EXPECT_EQ(bimproj_occluders_new(nullptr, 3, nullptr, 0, nullptr, nullptr, 0, &occ), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(occ, nullptr);
  // occluders-solid-without-triangles: a solid holding no triangle, alone and after a box.
  const uint32_t key[1] = {7};
  ASSERT_EQ(bimproj_occluders_new(nullptr, 0, nullptr, 0, nullptr, key, 1, &occ), BIMPROJ_OK);
  bimproj_occluders_free(occ);
  Solids s;
  const double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  s.box(lo, hi, 1);
  s.key.push_back(2);  // solid 1: no triangles, at the end of the triangle array
  ASSERT_EQ(bimproj_occluders_new(s.v.data(), 8, s.t.data(), 12, s.ts.data(), s.key.data(), 2, &occ), BIMPROJ_OK);
  bimproj_occluders_free(occ);
}

// ------------------------------------------------------------------------------ planar faces

namespace {

struct Extracted {
  size_t nf = 0, nr = 0, np = 0;
  const uint32_t *fe = nullptr, *fr = nullptr, *rs = nullptr;
  const double *fd = nullptr, *pts = nullptr;
};

Extracted result(const bimproj_faces* f) {
  Extracted x;
  EXPECT_EQ(bimproj_faces_result(f, &x.nf, &x.fe, &x.fd, &x.fr, &x.nr, &x.rs, &x.np, &x.pts), BIMPROJ_OK);
  return x;
}

}  // namespace

TEST(PlanarFaces, BoxesGiveTheirSixFacesWeldedOrNot) {
  Solids s;
  const double a0[3] = {5e5, 0, 0}, a1[3] = {5e5 + 2, 1, 3};  // far from the origin, 2 x 1 x 3 m
  s.box(a0, a1, 0);
  // The same box unwelded: every triangle with its own three vertices.
  std::vector<double> v2;
  std::vector<uint32_t> t2;
  for (size_t i = 0; i < s.t.size(); ++i) {
    for (int c = 0; c < 3; ++c) v2.push_back(s.v[3 * s.t[i] + c]);
    t2.push_back(static_cast<uint32_t>(i));
  }
  std::vector<double> v = s.v;
  v.insert(v.end(), v2.begin(), v2.end());
  std::vector<uint32_t> t = s.t;
  t.insert(t.end(), t2.begin(), t2.end());
  const uint32_t vs[3] = {0, 8, static_cast<uint32_t>(v.size() / 3)};
  const uint32_t ts[3] = {0, 12, 24};
  bimproj_faces* f = nullptr;
  ASSERT_EQ(bimproj_faces_new(&f), BIMPROJ_OK);
  for (uint32_t threads : {1u, 2u}) {
    ASSERT_EQ(bimproj_faces_extract(f, v.data(), v.size() / 3, t.data(), t.size() / 3, vs, ts, 2, 1e-5, M_PI / 180,
                                    0.005, 0.2, threads),
              BIMPROJ_OK)
        << bimproj_faces_last_error(f);
    const Extracted x = result(f);
    ASSERT_EQ(x.nf, 12u);
    double area[2] = {0, 0};
    for (size_t k = 0; k < x.nf; ++k) {
      EXPECT_EQ(x.fe[k], k < 6 ? 0u : 1u);
      const double* d = x.fd + 5 * k;
      EXPECT_NEAR(std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]), 1.0, 1e-12);  // axis-aligned unit normal
      area[x.fe[k]] += d[4];
      EXPECT_EQ(x.fr[k + 1] - x.fr[k], 1u);  // no holes
      const uint32_t r = x.fr[k];
      EXPECT_EQ(x.rs[r + 1] - x.rs[r], 4u);               // triangulation's diagonals gone: a rectangle
      for (uint32_t i = x.rs[r]; i < x.rs[r + 1]; ++i) {  // every corner on the face's plane
        const double* p = x.pts + 3 * i;
        EXPECT_NEAR(d[0] * p[0] + d[1] * p[1] + d[2] * p[2], d[3], 1e-9);
      }
    }
    EXPECT_NEAR(area[0], 2 * (2 * 1 + 1 * 3 + 2 * 3), 1e-9);
    EXPECT_NEAR(area[1], area[0], 1e-9);
  }
  // min_area drops them all; an element without triangles has none.
  ASSERT_EQ(bimproj_faces_extract(f, v.data(), v.size() / 3, t.data(), t.size() / 3, vs, ts, 2, 1e-5, M_PI / 180, 0.005,
                                  7.0, 1),
            BIMPROJ_OK);
  EXPECT_EQ(result(f).nf, 0u);
  const uint32_t vs0[2] = {0, 8}, ts0[2] = {0, 0};
  ASSERT_EQ(bimproj_faces_extract(f, v.data(), 8, t.data(), 0, vs0, ts0, 1, 1e-5, M_PI / 180, 0.005, 0.2, 1),
            BIMPROJ_OK);
  EXPECT_EQ(result(f).nf, 0u);
  bimproj_faces_free(f);
}

TEST(PlanarFaces, Errors) {
  Solids s;
  const double a0[3] = {0, 0, 0}, a1[3] = {1, 1, 1};
  s.box(a0, a1, 0);
  const uint32_t vs[2] = {0, 8}, ts[2] = {0, 12};
  bimproj_faces* f = nullptr;
  EXPECT_EQ(bimproj_faces_new(nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_faces_new(&f), BIMPROJ_OK);
  EXPECT_EQ(bimproj_faces_extract(nullptr, s.v.data(), 8, s.t.data(), 12, vs, ts, 1, 1e-5, 0.01, 0.005, 0.2, 1),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_faces_extract(f, s.v.data(), 8, s.t.data(), 12, vs, ts, 1, 0.0, 0.01, 0.005, 0.2, 1),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_faces_extract(f, s.v.data(), 8, s.t.data(), 12, vs, ts, 1, 1e-5, NAN, 0.005, 0.2, 1),
            BIMPROJ_E_INVALID_ARGUMENT);
  const uint32_t bad_vs[2] = {0, 7};
  EXPECT_EQ(bimproj_faces_extract(f, s.v.data(), 8, s.t.data(), 12, bad_vs, ts, 1, 1e-5, 0.01, 0.005, 0.2, 1),
            BIMPROJ_E_OUT_OF_RANGE);
  std::vector<uint32_t> bad_t = s.t;
  bad_t[7] = 8;
  EXPECT_EQ(bimproj_faces_extract(f, s.v.data(), 8, bad_t.data(), 12, vs, ts, 1, 1e-5, 0.01, 0.005, 0.2, 1),
            BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_NE(std::strlen(bimproj_faces_last_error(f)), 0u);
  // faces-extract-starts-beyond-triangles (bimproj_fuzz_capi): element 0 claims triangles [0, 40)
  // of 12, element 1 then decreases; refused before element 0's triangles are read.
  const uint32_t vs2[3] = {0, 8, 8}, ts2[3] = {0, 40, 12};
  EXPECT_EQ(bimproj_faces_extract(f, s.v.data(), 8, s.t.data(), 12, vs2, ts2, 2, 1e-5, 0.01, 0.005, 0.2, 1),
            BIMPROJ_E_OUT_OF_RANGE);
  std::vector<double> bad_v = s.v;
  bad_v[0] = INFINITY;
  EXPECT_EQ(bimproj_faces_extract(f, bad_v.data(), 8, s.t.data(), 12, vs, ts, 1, 1e-5, 0.01, 0.005, 0.2, 1),
            BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(result(f).nf, 0u);  // a failed call leaves no stale result
  Extracted x;
  EXPECT_EQ(bimproj_faces_result(nullptr, &x.nf, &x.fe, &x.fd, &x.fr, &x.nr, &x.rs, &x.np, &x.pts),
            BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_faces_free(f);
  bimproj_faces_free(nullptr);
  EXPECT_STREQ(bimproj_faces_last_error(nullptr), "");
}
