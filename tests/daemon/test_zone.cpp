// SPDX-License-Identifier: Apache-2.0
// The work-zone prior of an attempt (daemon/src/zone.cpp): the operator's hint arguments, the
// zone built from the plan and the hint, and the hull growth. The aligner's use of it is tested
// in tests/unit/test_perception.cpp (AlignmentZone) and with the real daemon in
// tests/python/_align_rig.py.
#include <gtest/gtest.h>

#include <cmath>

#include "zone.hpp"

using namespace bimprojd;

namespace {

bimproj::plan_t plan_with_zone() {
  bimproj::plan_t p{};
  p.plan_id = "p";
  p.site_id = "s";
  p.zone_margin = 1.0;
  bimproj::zone_region_t z{};
  z.kind = "space";
  z.guid = "SPACE-GUID";
  z.name = "Kitchen";
  z.storey_guid = "ST";
  z.floor_z = 3.2;
  z.xy = {{0, 0}, {4, 0}, {4, 3}, {0, 3}};
  z.num_vertices = 4;
  p.zone = {z};
  p.num_zone = 1;
  return p;
}

bool inside(const std::vector<double>& xy, double x, double y) {
  bool in = false;
  const size_t n = xy.size() / 2;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const double ax = xy[2 * i], ay = xy[2 * i + 1], bx = xy[2 * j], by = xy[2 * j + 1];
    if ((ay > y) != (by > y) && x < (bx - ax) * (y - ay) / (by - ay) + ax) in = !in;
  }
  return in;
}

const double kPose[16] = {0, -1, 0, 5, 1, 0, 0, 6, 0, 0, 1, 0.4, 0, 0, 0, 1};  // yaw 90 deg at (5, 6, 0.4)

}  // namespace

TEST(AlignHint, ParsesAndRefusesInOneLine) {
  AlignHint h;
  std::string why;
  ASSERT_TRUE(parse_align_hint({}, &h, &why));
  EXPECT_FALSE(h.set);
  ASSERT_TRUE(parse_align_hint({"near=1.5,-2", "radius=0.5"}, &h, &why)) << why;
  EXPECT_TRUE(h.set && h.at_point && !h.has_yaw);
  EXPECT_DOUBLE_EQ(h.x, 1.5);
  EXPECT_DOUBLE_EQ(h.y, -2);
  EXPECT_DOUBLE_EQ(h.radius, 0.5);
  ASSERT_TRUE(parse_align_hint({"near=1,2,90"}, &h, &why)) << why;
  EXPECT_TRUE(h.has_yaw);
  EXPECT_NEAR(h.yaw, M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(h.radius, 2.0);  // the default
  ASSERT_TRUE(parse_align_hint({"near=Kitchen"}, &h, &why)) << why;
  EXPECT_FALSE(h.at_point);
  EXPECT_EQ(h.region, "Kitchen");
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"near="},
                                              {"near=1,x"},
                                              {"near=1,2,3,4"},
                                              {"radius=2"},
                                              {"near=a", "radius=-1"},
                                              {"near=a", "radius=nan"},
                                              {"nearby=a"},
                                              {"Kitchen"}}) {
    std::string w;
    AlignHint keep;
    keep.near = "untouched";
    EXPECT_FALSE(parse_align_hint(bad, &keep, &w)) << bad[0];
    EXPECT_FALSE(w.empty());
    EXPECT_EQ(w.find('\n'), std::string::npos);
    EXPECT_EQ(keep.near, "untouched");  // bad input changes nothing
  }
}

TEST(AlignZoneBuild, PlanZoneHintAndRobot) {
  const bimproj::plan_t plan = plan_with_zone();
  AlignZone z;
  std::string why;
  // align.zone = site, no hint: the whole site.
  ASSERT_TRUE(build_align_zone(false, &plan, AlignHint{}, 0.5, true, kPose, &z, &why));
  EXPECT_FALSE(z.active());
  EXPECT_EQ(z.text, "");
  // plan: its region on its floor; the robot from the odometry pose.
  ASSERT_TRUE(build_align_zone(true, &plan, AlignHint{}, 0.5, true, kPose, &z, &why)) << why;
  ASSERT_EQ(z.work.size(), 1u);
  EXPECT_DOUBLE_EQ(z.work[0].floor_z, 3.2);
  EXPECT_FALSE(z.work[0].any_floor);
  EXPECT_TRUE(z.has_robot);
  EXPECT_DOUBLE_EQ(z.robot_map[0], 5);
  EXPECT_DOUBLE_EQ(z.robot_map[2], 0.4);
  EXPECT_NEAR(z.robot_yaw_map, M_PI / 2, 1e-12);
  EXPECT_EQ(z.text, "plan zone (1 region, margin 1.0 m)");
  // A plan without zone, or none: the whole site.
  bimproj::plan_t bare = plan;
  bare.zone.clear();
  bare.num_zone = 0;
  ASSERT_TRUE(build_align_zone(true, &bare, AlignHint{}, 0.5, true, kPose, &z, &why));
  EXPECT_FALSE(z.active());
  ASSERT_TRUE(build_align_zone(true, nullptr, AlignHint{}, 0.5, true, kPose, &z, &why));
  EXPECT_FALSE(z.active());
  // Hints: a space by name, grown by the radius; a point with a heading.
  AlignHint h;
  ASSERT_TRUE(parse_align_hint({"near=Kitchen", "radius=0.5"}, &h, &why));
  ASSERT_TRUE(build_align_zone(true, &plan, h, 0.5, true, kPose, &z, &why)) << why;
  ASSERT_EQ(z.hint.size(), 1u);
  EXPECT_DOUBLE_EQ(z.hint[0].floor_z, 3.2);
  EXPECT_TRUE(inside(z.hint[0].xy, -0.45, 1.5));
  EXPECT_FALSE(inside(z.hint[0].xy, -0.6, 1.5));
  EXPECT_NE(z.text.find("hint near Kitchen radius 0.5 m"), std::string::npos) << z.text;
  ASSERT_TRUE(parse_align_hint({"near=SPACE-GUID"}, &h, &why));
  EXPECT_TRUE(build_align_zone(false, &plan, h, 0.5, true, kPose, &z, &why)) << why;  // hint alone, align.zone = site
  EXPECT_TRUE(z.work.empty());
  ASSERT_TRUE(parse_align_hint({"near=10,20,45", "radius=1"}, &h, &why));
  ASSERT_TRUE(build_align_zone(true, &plan, h, 0.3, true, kPose, &z, &why)) << why;
  EXPECT_TRUE(z.hint[0].any_floor);
  EXPECT_TRUE(inside(z.hint[0].xy, 10.99, 20));
  EXPECT_FALSE(inside(z.hint[0].xy, 11.2, 20));
  EXPECT_TRUE(z.has_yaw);
  EXPECT_NEAR(z.yaw, M_PI / 4, 1e-12);
  EXPECT_DOUBLE_EQ(z.yaw_tolerance, 0.3);
  // Refusals: an unknown space, no robot position yet.
  ASSERT_TRUE(parse_align_hint({"near=Bathroom"}, &h, &why));
  EXPECT_FALSE(build_align_zone(true, &plan, h, 0.5, true, kPose, &z, &why));
  EXPECT_NE(why.find("no space or storey"), std::string::npos) << why;
  EXPECT_FALSE(build_align_zone(true, &plan, AlignHint{}, 0.5, false, kPose, &z, &why));
  EXPECT_NE(why.find("no odometry"), std::string::npos) << why;
}

TEST(AlignZoneBuild, GrownHullIsConvexAndAtLeastTheMargin) {
  const std::vector<double> sq = {0, 0, 2, 0, 2, 1, 0, 1, 1, 0.5};
  const std::vector<double> h0 = grown_convex_hull(sq, 0);
  EXPECT_EQ(h0.size(), 8u);  // the inner point is dropped
  const std::vector<double> h = grown_convex_hull(sq, 0.5);
  for (const auto& [x, y] : {std::pair{-0.49, 0.5}, {2.49, 0.5}, {1.0, 1.49}, {-0.34, -0.34}})
    EXPECT_TRUE(inside(h, x, y));
  for (const auto& [x, y] : {std::pair{-0.6, 0.5}, {1.0, 1.6}, {-0.45, -0.45}}) EXPECT_FALSE(inside(h, x, y));
}
