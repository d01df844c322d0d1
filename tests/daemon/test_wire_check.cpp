// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include <bimproj/command_t.hpp>
#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <bimproj/plan_t.hpp>
#include <bimproj/site_map_t.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include "validate.hpp"
#include "wire_check.hpp"

using namespace bimprojd;

namespace {

template <class M>
std::vector<uint8_t> enc(const M& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

void put_be32(std::vector<uint8_t>& b, size_t at, int32_t v) {
  const uint32_t u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(u >> (24 - 8 * i));
}

bimproj::lidar_scan_t scan(int n) {
  bimproj::lidar_scan_t s{};
  s.utime = 100;
  s.seq = 7;
  s.frame = "lidar";
  s.sensor = "os1-32";
  s.num_points = n;
  s.points.assign(n, std::vector<float>{1.f, 2.f, 3.f});
  s.num_intensity = s.num_ring = s.num_time = 0;
  return s;
}

// Offset of lidar_scan_t.num_points in its encoding: hash, utime, seq, two strings.
size_t num_points_offset(const bimproj::lidar_scan_t& s) {
  return 8 + 16 + 4 + s.frame.size() + 1 + 4 + s.sensor.size() + 1;
}

const InputLimits kLimits;

}  // namespace

TEST(WireCheck, AcceptsWellFormedScanAndDecodes) {
  const auto s = scan(100);
  const auto b = enc(s);
  std::string why;
  EXPECT_TRUE(check_lidar_scan(b.data(), b.size(), kLimits, &why)) << why;
  bimproj::lidar_scan_t out{};
  ASSERT_TRUE(checked_decode(check_lidar_scan, b.data(), b.size(), kLimits, &out, &why)) << why;
  EXPECT_EQ(out.num_points, 100);
  EXPECT_EQ(out.sensor, "os1-32");
}

TEST(WireCheck, HostileCountRejectedWithoutAllocating) {
  auto s = scan(4);
  auto b = enc(s);
  put_be32(b, num_points_offset(s), 1'000'000'000);
  std::string why;
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "num_points = 1000000000 exceeds the limit 262144");
  // Within the limit but far beyond what the buffer holds.
  put_be32(b, num_points_offset(s), 200'000);
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "num_points = 200000 needs more bytes than the message has");
  put_be32(b, num_points_offset(s), -1);
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "num_points = -1 is negative");
}

TEST(WireCheck, StringAndShapeErrors) {
  const auto s = scan(2);
  std::string why;
  auto b = enc(s);
  put_be32(b, 24, 0);  // frame length 0: the generated decoder would copy (size_t)-1 bytes
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "frame: bad string length 0");
  b = enc(s);
  b[24 + 4 + s.frame.size()] = 'x';  // overwrite the NUL
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "frame: string not NUL-terminated");

  auto bad = scan(3);
  bad.num_ring = 2;
  bad.ring = {1, 2};
  b = enc(bad);
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "num_ring must be 0 or num_points");

  b = enc(s);
  b.push_back(0);
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "lidar_scan_t: 1 trailing bytes");
  b.resize(b.size() - 3);
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "num_time: truncated");
  EXPECT_FALSE(check_lidar_scan(b.data(), 3, kLimits, &why));
  EXPECT_EQ(why, "not a lidar_scan_t: shorter than its fingerprint");
  EXPECT_FALSE(check_lidar_scan(nullptr, 100, kLimits, &why));

  // Right bytes, wrong channel: the fingerprint says so.
  bimproj::odometry_t o{};
  o.frame = "map";
  o.child_frame = "base";
  b = enc(o);
  EXPECT_TRUE(check_odometry(b.data(), b.size(), kLimits, &why)) << why;
  EXPECT_FALSE(check_lidar_scan(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "not a lidar_scan_t: fingerprint mismatch");
}

TEST(WireCheck, SiteMapPlanCommandLimits) {
  InputLimits small;
  small.max_site_surfaces = 1;
  bimproj::site_map_t m{};
  m.site_id = "s1";
  m.num_surfaces = 2;
  m.surfaces.resize(2);
  for (auto& s : m.surfaces) {
    s.guid = "g";
    s.num_vertices = 3;
    s.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    s.num_rings = 1;
    s.ring_start = {0};
  }
  m.num_elements = 0;
  auto b = enc(m);
  std::string why;
  EXPECT_TRUE(check_site_map(b.data(), b.size(), kLimits, &why)) << why;
  EXPECT_FALSE(check_site_map(b.data(), b.size(), small, &why));
  EXPECT_EQ(why, "num_surfaces = 2 exceeds the limit 1");
  small = kLimits;
  small.max_site_map_bytes = 100;
  EXPECT_FALSE(check_site_map(b.data(), b.size(), small, &why));
  EXPECT_NE(why.find("exceeds the limit 100"), std::string::npos) << why;

  bimproj::plan_t p{};
  p.plan_id = "p";
  p.site_id = "s1";
  p.num_goals = 1;
  p.goals.resize(1);
  p.goals[0].id = "g1";
  p.goals[0].num_items = 0;
  b = enc(p);
  EXPECT_TRUE(check_plan(b.data(), b.size(), kLimits, &why)) << why;

  bimproj::command_t c{};
  c.verb = "goto";
  c.num_args = 40;
  c.args.assign(40, "x");
  b = enc(c);
  EXPECT_FALSE(check_command(b.data(), b.size(), kLimits, &why));
  EXPECT_EQ(why, "num_args = 40 exceeds the limit 32");
}

TEST(Validate, NonFinitePointsDroppedAndAllNanRefused) {
  auto s = scan(4);
  s.points[1][0] = NAN;
  s.points[3][2] = INFINITY;
  std::vector<float> pts;
  std::vector<int32_t> t;
  size_t dropped = 0;
  std::string why;
  ASSERT_TRUE(finite_scan_points(s, &pts, &t, &dropped, &why)) << why;
  EXPECT_EQ(pts.size(), 6u);
  EXPECT_EQ(dropped, 2u);
  for (auto& p : s.points) p[1] = NAN;
  EXPECT_FALSE(finite_scan_points(s, &pts, &t, &dropped, &why));
  EXPECT_EQ(why, "no finite points");
  EXPECT_EQ(pts.size(), 6u);  // untouched on failure
}

TEST(Validate, OdometryAndPlan) {
  bimproj::odometry_t o{};
  o.frame = "map";
  o.child_frame = "base";
  std::memset(o.pose.position, 0, sizeof o.pose.position);
  const double q[4] = {1, 0, 0, 0};
  std::memcpy(o.pose.orientation, q, sizeof q);
  std::memset(o.linear_velocity, 0, sizeof o.linear_velocity);
  std::memset(o.angular_velocity, 0, sizeof o.angular_velocity);
  double T[16];
  std::string why;
  EXPECT_TRUE(odometry_pose(o, T, &why)) << why;
  o.pose.orientation[0] = 0.5;
  EXPECT_FALSE(odometry_pose(o, T, &why));
  EXPECT_EQ(why, "orientation is not a unit quaternion");
  o.pose.orientation[0] = 1;
  o.linear_velocity[2] = NAN;
  EXPECT_FALSE(odometry_pose(o, T, &why));
  o.linear_velocity[2] = 0;
  o.child_frame = "lidar";
  EXPECT_FALSE(odometry_pose(o, T, &why));
  EXPECT_EQ(why, "frames must be map -> base");
  o.child_frame = "base";
  // Finite but absurd, and NaN where only a consumer would notice: refused.
  o.pose.position[0] = 1e308;
  EXPECT_FALSE(odometry_pose(o, T, &why));
  EXPECT_EQ(why, "position beyond 100 km of the map origin");
  o.pose.position[0] = 99999;
  EXPECT_TRUE(odometry_pose(o, T, &why)) << why;
  o.linear_velocity[0] = 150;
  EXPECT_FALSE(odometry_pose(o, T, &why));
  EXPECT_EQ(why, "linear velocity above 100 m/s");
  o.linear_velocity[0] = 0;
  o.angular_velocity[2] = -1e9;
  EXPECT_FALSE(odometry_pose(o, T, &why));
  o.angular_velocity[2] = 0;
  o.pose_covariance[7] = NAN;
  EXPECT_FALSE(odometry_pose(o, T, &why));
  EXPECT_EQ(why, "non-finite covariance");
  o.pose_covariance[7] = 0;
  o.twist_covariance[35] = INFINITY;
  EXPECT_FALSE(odometry_pose(o, T, &why));
  o.twist_covariance[35] = 0;
  EXPECT_TRUE(odometry_pose(o, T, &why)) << why;

  bimproj::plan_t p{};
  p.plan_id = "p1";
  p.site_id = "s1";
  p.num_goals = 2;
  p.goals.resize(2);
  p.goals[0].id = p.goals[1].id = "g1";
  EXPECT_FALSE(validate_plan(p, &why));
  EXPECT_EQ(why, "goal 1: duplicate id 'g1'");
  p.goals[1].id = "g2";
  p.goals[1].yaw = NAN;
  EXPECT_FALSE(validate_plan(p, &why));
  p.goals[1].yaw = 0;
  EXPECT_TRUE(validate_plan(p, &why)) << why;
  p.plan_id = "bad id with spaces";
  EXPECT_FALSE(validate_plan(p, &why));
}

TEST(Validate, SiteMapThroughLibcore) {
  bimproj::site_map_t m{};
  m.site_id = "lab-1";
  m.num_surfaces = 1;
  m.surfaces.resize(1);
  auto& s = m.surfaces[0];
  s.guid = "W1";
  s.label = 1;
  s.num_vertices = 4;
  s.vertices = {{0, 0, 0}, {0, 5, 0}, {0, 5, 3}, {0, 0, 3}};
  s.num_rings = 1;
  s.ring_start = {0};
  bimproj_site_map* map = nullptr;
  std::string why;
  ASSERT_TRUE(build_site_map(m, &map, &why)) << why;
  size_t n = 0;
  bimproj_site_map_surface_count(map, &n);
  EXPECT_EQ(n, 1u);
  bimproj_site_map_free(map);
  map = nullptr;
  s.vertices[2][0] = 1.0;  // not planar
  EXPECT_FALSE(build_site_map(m, &map, &why));
  EXPECT_EQ(why.rfind("surface 0: ", 0), 0u) << why;
  EXPECT_EQ(map, nullptr);
  s.vertices[2][0] = 0;
  s.label = 42;
  EXPECT_FALSE(build_site_map(m, &map, &why));
  EXPECT_EQ(why, "surface 0: label 42 out of range");
  s.label = 1;
  m.mesh.num_vertices = 1;
  m.mesh.vertices = {{0, 0, 0}};
  m.mesh.num_triangles = 1;
  m.mesh.triangles = {{0, 0, 5}};
  EXPECT_FALSE(build_site_map(m, &map, &why));
  EXPECT_EQ(why, "mesh: triangle vertex index out of range");
}

// The plan's work zone (appended to plan_t): a well-formed zone passes and decodes; a hostile
// vertex count is refused before the walk; validate_plan refuses bad regions in one line.
TEST(WireCheck, PlanZone) {
  bimproj::plan_t p{};
  p.plan_id = "p";
  p.site_id = "s";
  p.zone_margin = 1.0;
  bimproj::zone_region_t z{};
  z.kind = "space";
  z.guid = "G";
  z.name = "Room 1";
  z.floor_z = 3.2;
  z.xy = {{0, 0}, {4, 0}, {4, 3}};
  z.num_vertices = 3;
  p.zone = {z};
  p.num_zone = 1;
  auto b = enc(p);
  std::string why;
  bimproj::plan_t out{};
  ASSERT_TRUE(checked_decode(check_plan, b.data(), b.size(), kLimits, &out, &why)) << why;
  ASSERT_EQ(out.num_zone, 1);
  EXPECT_EQ(out.zone[0].name, "Room 1");
  EXPECT_TRUE(validate_plan(out, &why)) << why;
  // num_vertices is the int32 right before the 3 x 16 bytes of xy at the end.
  put_be32(b, b.size() - 3 * 16 - 4, 1 << 30);
  EXPECT_FALSE(check_plan(b.data(), b.size(), kLimits, &why));
  EXPECT_NE(why.find("zone.num_vertices"), std::string::npos) << why;
  for (int k = 0; k < 3; ++k) {
    bimproj::plan_t q = out;
    if (k == 0) q.zone[0].kind = "building";
    if (k == 1) q.zone[0].xy[1][0] = std::nan("");
    if (k == 2) q.zone_margin = -1;
    EXPECT_FALSE(validate_plan(q, &why)) << k;
    EXPECT_EQ(why.find('\n'), std::string::npos);
  }
}
