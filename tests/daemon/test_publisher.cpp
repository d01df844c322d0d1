// SPDX-License-Identifier: Apache-2.0
// bimprojd's message builders (daemon/src/publisher.*): what ALIGNMENT, RELOCALIZATION, NAV_GOAL
// and COMMAND_ACK carry for a given result, and what Publisher sends on which channel.
#include "publisher.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "bimproj/bimproj.h"
#include "config.hpp"

using namespace bimprojd;

namespace {

void xyz_yaw(double x, double y, double z, double yaw, double T[16]) {
  const double xyz[3] = {x, y, z}, rpy[3] = {0, 0, yaw};
  ASSERT_EQ(bimproj_transform_from_xyz_rpy(xyz, rpy, T), BIMPROJ_OK);
}

}  // namespace

TEST(Publisher, AlignmentCarriesTable1AndIdentityWithoutAHypothesis) {
  AlignmentResult r;
  r.outcome = kAlignAmbiguous;
  r.message = std::string(1500, 'x');
  r.has_best = true;
  xyz_yaw(1.5, -2, 0.25, 0.3, r.T_bim_map);
  r.has_runner_up = false;
  xyz_yaw(9, 9, 9, 1, r.T_bim_map_runner_up);  // not sent: there is no runner-up
  r.planes_detected = 19;
  r.planes_matched = 17;
  r.matched_ratio = 17.0 / 19;
  r.distance_mean = 0.125;
  r.normal_max = 0.01;
  MapPlane p;
  p.hull = {0, 0, 0, 1, 0, 0, 1, 1, 0, 7};  // 3 whole vertices; the stray value is not a vertex
  p.num_inliers = uint64_t(1) << 40;        // clamped to the wire's int32
  r.planes.push_back(p);
  r.matches.push_back(PlaneMatch{});
  r.matches.back().semantic = true;
  AlignmentContext c;
  c.utime = 42;
  c.attempt = 3;
  c.trigger = bimproj::alignment_t::TRIGGER_AUTO;
  c.site_id = "lab";
  c.zone = std::string(400, 'z');
  const bimproj::alignment_t m = alignment_message(r, c, Config{});
  EXPECT_EQ(m.utime, 42);
  EXPECT_EQ(m.attempt, 3);
  EXPECT_EQ(int(m.trigger),
            int(bimproj::alignment_t::TRIGGER_AUTO));  // int: the LCM constants have no definition to bind to
  EXPECT_EQ(int(m.outcome), int(bimproj::alignment_t::OUTCOME_AMBIGUOUS));
  EXPECT_EQ(m.accepted, 0);
  EXPECT_EQ(m.reason.size(), 1000u);
  EXPECT_EQ(m.zone.size(), 300u);
  EXPECT_EQ(m.has_best, 1);
  EXPECT_DOUBLE_EQ(m.T_bim_map.position[0], 1.5);
  EXPECT_DOUBLE_EQ(m.T_bim_map.position[1], -2);
  EXPECT_EQ(m.has_runner_up, 0);
  EXPECT_DOUBLE_EQ(m.T_bim_map_runner_up.position[0], 0);
  EXPECT_DOUBLE_EQ(m.T_bim_map_runner_up.orientation[0], 1);
  EXPECT_EQ(m.planes_detected, 19);
  EXPECT_EQ(m.planes_matched, 17);
  EXPECT_DOUBLE_EQ(m.distance_mean, 0.125);
  EXPECT_DOUBLE_EQ(m.normal_error_max, 0.01);
  ASSERT_EQ(m.num_planes, 1);
  EXPECT_EQ(m.planes[0].num_hull, 3);
  EXPECT_EQ(m.planes[0].num_inliers, INT32_MAX);
  ASSERT_EQ(m.num_matches, 1);
  EXPECT_EQ(m.matches[0].semantic, 1);
}

TEST(Publisher, RelocalizationPutsTheProjectorOnTheEstimate) {
  RelocResult r;
  r.outcome = kRelocOk;
  r.has_estimate = true;
  xyz_yaw(2, 3, 0, M_PI / 2, r.T_bim_base);
  SurfaceResidual s;
  s.surface_guid = "wall-1";
  s.points = int64_t(1) << 33;
  s.flagged = true;
  r.surfaces.push_back(s);
  r.degenerate_directions.push_back({0, 0, 1});
  r.degenerate_kinds.push_back(1);
  double T_base_projector[16];
  xyz_yaw(1, 0, 0.5, 0, T_base_projector);
  RelocContext c;
  c.utime = 7;
  c.attempt = 2;
  c.goal_id = "g1";
  c.accepted = true;
  c.collect_s = 1.25;
  c.T_base_projector = T_base_projector;
  const bimproj::relocalization_t m = relocalization_message(r, c);
  // The projector 1 m ahead of a base at (2, 3) facing +y: at (2, 4, 0.5).
  EXPECT_NEAR(m.T_bim_projector.position[0], 2, 1e-12);
  EXPECT_NEAR(m.T_bim_projector.position[1], 4, 1e-12);
  EXPECT_NEAR(m.T_bim_projector.position[2], 0.5, 1e-12);
  EXPECT_EQ(m.accepted, 1);
  EXPECT_DOUBLE_EQ(m.collect_time, 1.25);
  ASSERT_EQ(m.num_surfaces, 1);
  EXPECT_EQ(m.surfaces[0].num_points, INT32_MAX);
  EXPECT_EQ(m.surfaces[0].flagged, 1);
  ASSERT_EQ(m.num_degenerate, 1);
  EXPECT_EQ(m.degenerate_kinds[0], 1);
  // Without an estimate every pose is the identity, not whatever the result held.
  r.has_estimate = false;
  const bimproj::relocalization_t n = relocalization_message(r, c);
  EXPECT_DOUBLE_EQ(n.T_bim_base.position[0], 0);
  EXPECT_NEAR(n.T_bim_projector.position[0], 1, 1e-12);
}

TEST(Publisher, NavGoalAndAck) {
  NavGoal g;
  g.utime = 5;
  g.goal_id = "g2";
  xyz_yaw(4, 5, 0.4, 0, g.T_map_goal);
  g.position_tolerance = 0.1;
  const bimproj::nav_goal_t m = nav_goal_message(g);
  EXPECT_EQ(m.goal_id, "g2");
  EXPECT_EQ(m.cancel, 0);
  EXPECT_DOUBLE_EQ(m.pose.position[0], 4);
  EXPECT_DOUBLE_EQ(m.position_tolerance, 0.1);
  EXPECT_DOUBLE_EQ(m.pitch_tolerance, 0);
  // A matrix that is not rigid goes out as the identity pose.
  double bad[16] = {2, 0, 0, 1, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  bimproj::pose3d_t p{};
  to_pose(bad, &p);
  EXPECT_DOUBLE_EQ(p.position[0], 0);
  EXPECT_DOUBLE_EQ(p.orientation[0], 1);

  bimproj::command_t cmd{};
  cmd.nonce = 99;
  cmd.verb = std::string(80, 'v');
  cmd.goal_id = "g2";
  const bimproj::command_ack_t a =
      ack_message(cmd, 11, bimproj::command_ack_t::RESULT_REFUSED, "busy", "NAVIGATING", 0);
  EXPECT_EQ(a.nonce, 99);
  EXPECT_EQ(a.verb.size(), 64u);
  EXPECT_EQ(a.reason, "busy");
  EXPECT_EQ(a.state_name, "NAVIGATING");
  EXPECT_EQ(a.utime, 11);
}

TEST(Publisher, SendsOnTheRobotsChannels) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  struct Sink {
    std::string channel;
    void on(const lcm::ReceiveBuffer*, const std::string& ch) { channel = ch; }
  } sink;
  lcm.subscribe(".*", &Sink::on, &sink);
  Publisher out(&lcm, bimproj::channels::for_robot("R1"));
  NavGoal g;
  g.cancel = true;
  out.nav_goal(g);
  ASSERT_GT(lcm.handleTimeout(1000), 0);
  EXPECT_EQ(sink.channel, "R1/BIMPROJ_NAV_GOAL");
  out.status(bimproj::status_t{});
  ASSERT_GT(lcm.handleTimeout(1000), 0);
  EXPECT_EQ(sink.channel, "R1/BIMPROJ_STATUS");
}
