// SPDX-License-Identifier: Apache-2.0
// Golden dump of plane segmentation (issue 15): runs segment_planes on fixed synthetic clouds
// and prints every output field at full precision (%a: exact bits), so a refactor of the
// segmenter can be checked byte for byte against the output of the code before it:
//   segmentation_golden > before.txt; (refactor, rebuild); segmentation_golden | diff before.txt -
// Not a ctest: the exact bits depend on compiler and flags, a reference file would not travel.
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../bench/bench_perception_common.hpp"
#include "../unit/perception_synth.hpp"
#include "perception/plane_segmentation.hpp"

using namespace bimproj;

namespace {

struct Fnv {
  uint64_t h = 1469598103934665603ULL;
  void bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  void v3(const Eigen::Vector3d& v) { bytes(v.data(), sizeof(double) * 3); }
};

void vec(const char* name, const Eigen::Vector3d& v) { std::printf(" %s=(%a %a %a)", name, v.x(), v.y(), v.z()); }

void run(const std::string& name, const std::vector<float>& pts, const std::vector<float>* view,
         const PlaneSegmentationSettings& s) {
  std::vector<DetectedPlane> planes;
  std::vector<std::vector<uint32_t>> inliers;
  SegmentationStats st;
  const Error e = segment_planes(pts.data(), view ? view->data() : nullptr, pts.size() / 3, s, &planes, &inliers, &st);
  std::printf("case %s points=%zu status=%d message=\"%s\"\n", name.c_str(), pts.size() / 3, int(e.status),
              e.message.c_str());
  if (e) return;
  std::printf(" stats in=%zu non_finite=%zu assigned=%zu voxels=%zu regions=%zu slivers=%zu planes=%zu\n", st.points_in,
              st.points_non_finite, st.points_assigned, st.voxels, st.regions, st.slivers_dropped, planes.size());
  for (size_t k = 0; k < planes.size(); ++k) {
    const DetectedPlane& p = planes[k];
    std::printf(" plane %zu", k);
    vec("c", p.centroid);
    vec("n", p.normal);
    std::printf(" d=%a", p.offset);
    vec("u", p.axis_u);
    vec("v", p.axis_v);
    std::printf(" area=%a inliers=%zu rms=%a orient=%d label=%d mask=%u support_cell=%a\n", p.area, p.num_inliers,
                p.rms, p.orientation, p.label, p.opening_mask, p.support_cell);
    std::printf("  hull");
    for (const auto& h : p.hull) vec("", h);
    std::printf("\n");
    Fnv sh;
    for (const auto& q : p.support) sh.v3(q);
    Fnv ih;
    ih.bytes(inliers[k].data(), inliers[k].size() * sizeof(uint32_t));
    std::printf("  support=%zu hash=%016" PRIx64 " idx=%zu hash=%016" PRIx64 "\n", p.support.size(), sh.h,
                inliers[k].size(), ih.h);
    for (const auto& o : p.openings)
      std::printf("  opening type=%d uv_min=(%a %a) uv_max=(%a %a) w=%a h=%a sill=%a\n", o.type, o.uv_min.x(),
                  o.uv_min.y(), o.uv_max.x(), o.uv_max.y(), o.width, o.height, o.sill);
  }
}

// Point -> sensor directions towards one sensor position.
std::vector<float> view_from(const std::vector<float>& pts, const Eigen::Vector3d& sensor) {
  std::vector<float> v(pts.size());
  for (size_t i = 0; i < pts.size() / 3; ++i) {
    const Eigen::Vector3d d = (sensor - Eigen::Vector3d(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2])).normalized();
    v[3 * i] = float(d.x()), v[3 * i + 1] = float(d.y()), v[3 * i + 2] = float(d.z());
  }
  return v;
}

// A wall at y = 0 (normal +y) with a door opening whose leaf is set 4 cm back into its frame,
// the jambs and head as 4 cm reveal strips, a floor, a ceiling and a box: the corner-sliver case.
void recessed_door(SiteMap* site, double r = 0.04) {
  const double x0 = 2.0, x1 = 2.9, h = 2.1, H = 2.6;
  synth::add_poly(site, "wall", BIMPROJ_LABEL_WALL, {{0, 0, 0}, {6, 0, 0}, {6, 0, H}, {0, 0, H}},
                  {{{x0, 0, 0}, {x1, 0, 0}, {x1, 0, h}, {x0, 0, h}}}, {0, 1, 0});
  synth::add_poly(site, "leaf", BIMPROJ_LABEL_OTHER, {{x0, -r, 0}, {x1, -r, 0}, {x1, -r, h}, {x0, -r, h}}, {},
                  {0, 1, 0});
  synth::add_poly(site, "jamb0", BIMPROJ_LABEL_OTHER, {{x0, -r, 0}, {x0, 0, 0}, {x0, 0, h}, {x0, -r, h}}, {},
                  {1, 0, 0});
  synth::add_poly(site, "jamb1", BIMPROJ_LABEL_OTHER, {{x1, -r, 0}, {x1, 0, 0}, {x1, 0, h}, {x1, -r, h}}, {},
                  {-1, 0, 0});
  synth::add_poly(site, "head", BIMPROJ_LABEL_OTHER, {{x0, -r, h}, {x1, -r, h}, {x1, 0, h}, {x0, 0, h}}, {},
                  {0, 0, -1});
  synth::add_poly(site, "floor", BIMPROJ_LABEL_FLOOR, {{0, 0, 0}, {6, 0, 0}, {6, 5, 0}, {0, 5, 0}}, {}, {0, 0, 1});
  synth::add_poly(site, "ceil", BIMPROJ_LABEL_CEILING, {{0, 0, H}, {6, 0, H}, {6, 5, H}, {0, 5, H}}, {}, {0, 0, -1});
  synth::add_poly(site, "wall2", BIMPROJ_LABEL_WALL, {{0, 0, 0}, {0, 5, 0}, {0, 5, H}, {0, 0, H}}, {}, {1, 0, 0});
  // A table top and one side: a horizontal OTHER plane and a small vertical face.
  synth::add_poly(site, "table", BIMPROJ_LABEL_OTHER, {{3.5, 2, 0.75}, {5, 2, 0.75}, {5, 3, 0.75}, {3.5, 3, 0.75}}, {},
                  {0, 0, 1});
  synth::add_poly(site, "tside", BIMPROJ_LABEL_OTHER, {{3.5, 2, 0}, {5, 2, 0}, {5, 2, 0.75}, {3.5, 2, 0.75}}, {},
                  {0, -1, 0});
}

}  // namespace

int main() {
  PlaneSegmentationSettings s;
  {
    SiteMap site;
    synth::add_room(&site, synth::lab_room());
    const Eigen::Isometry3d T = synth::pose_xyz_yaw(3, -2, 0.1, 1.1) * synth::pose_xyz_yaw(-1250, 830, 0, 0);
    const auto pts = synth::sample(site, T, 400, 0.02, 7);
    run("lab_room_seed7", pts, nullptr, s);
    // The same with view directions, NaNs sprinkled in and another RANSAC seed.
    auto pn = pts;
    for (size_t i = 0; i < pn.size() / 3; i += 97) pn[3 * i + (i % 3)] = std::numeric_limits<float>::quiet_NaN();
    const Eigen::Vector3d sensor = T * synth::to_bim(synth::lab_room(), 3.0, 2.0, 1.2);
    const auto view = view_from(pn, sensor);
    PlaneSegmentationSettings s2 = s;
    s2.seed = 3;
    run("lab_room_seed7_view_nan", pn, &view, s2);
    // Caps and gates.
    PlaneSegmentationSettings s3 = s;
    s3.max_planes = 4;
    s3.min_area = 2.0;
    s3.voxel_size = 0.15;
    run("lab_room_seed7_capped", pts, nullptr, s3);
  }
  {
    SiteMap site;
    synth::add_room(&site, synth::lab_room());
    const Eigen::Isometry3d T = synth::pose_xyz_yaw(0, 0, 0, -0.3) * synth::pose_xyz_yaw(-1250, 830, 0, 0);
    run("lab_room_door_window_seed5", synth::sample(site, T, 400, 0.02, 5), nullptr, s);
  }
  {
    SiteMap site;
    synth::add_poly(&site, "wa", BIMPROJ_LABEL_WALL, {{0, 0, 0}, {3, 0, 0}, {3, 0, 2.5}, {0, 0, 2.5}}, {}, {0, 1, 0});
    synth::add_poly(&site, "wb", BIMPROJ_LABEL_WALL, {{4, 0, 0}, {7, 0, 0}, {7, 0, 2.5}, {4, 0, 2.5}}, {}, {0, 1, 0});
    synth::add_poly(&site, "fl", BIMPROJ_LABEL_FLOOR, {{0, 0, 0}, {7, 0, 0}, {7, 4, 0}, {0, 4, 0}}, {}, {0, 0, 1});
    run("coplanar_walls_seed11", synth::sample(site, Eigen::Isometry3d::Identity(), 400, 0.02, 11), nullptr, s);
  }
  {
    SiteMap site;
    recessed_door(&site);
    const auto pts = synth::sample(site, Eigen::Isometry3d::Identity(), 1500, 0.005, 13);
    run("recessed_door_seed13", pts, nullptr, s);
    const auto view = view_from(pts, {3.0, 3.0, 1.3});
    run("recessed_door_seed13_view", pts, &view, s);
  }
  // Deeper reveals, LiDAR-like noise: where the normal field blends the faces (slivers).
  for (double r : {0.03, 0.06, 0.09})
    for (uint32_t seed : {1u, 2u, 3u}) {
      SiteMap site;
      recessed_door(&site, r);
      const auto pts = synth::sample(site, synth::pose_xyz_yaw(0.3, -0.2, 0, 0.4), 400, 0.02, seed);
      run("recessed_door_r" + std::to_string(int(r * 100)) + "cm_seed" + std::to_string(seed), pts, nullptr, s);
    }
  {
    // Two storeys: floor / ceiling labels by height and floor_band.
    SiteMap site;
    for (int k = 0; k < 2; ++k) {
      synth::RoomSpec r = synth::lab_room();
      r.floor_z = 3.2 * k;
      r.prefix = "st" + std::to_string(k);
      synth::add_room(&site, r);
    }
    run("stacked_rooms_seed21", synth::sample(site, synth::pose_xyz_yaw(-1250, 830, 0, 0), 150, 0.02, 21), nullptr, s);
  }
  {
    // The bench's 1M-point building (3 x 3 rooms).
    SiteMap site;
    benchsynth::building(&site, 3, 3);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(-2000, -3000, 0);
    std::vector<float> pts = synth::sample(site, T, 1.0, 0.02, 1);
    pts = synth::sample(site, T, 1e6 / (pts.size() / 3.0), 0.02, 1);
    run("bench_building_3x3", pts, nullptr, s);
  }
  {
    // Bad input.
    std::vector<float> nan(30, std::numeric_limits<float>::quiet_NaN());
    run("all_nan", nan, nullptr, s);
    PlaneSegmentationSettings bad = s;
    bad.door_min_width = 3.0;
    run("bad_settings", std::vector<float>(30, 0.f), nullptr, bad);
    std::vector<float> far = {0, 0, 0, 1e6f, 0, 0};
    run("too_many_voxels", far, nullptr, s);
  }
  return 0;
}
