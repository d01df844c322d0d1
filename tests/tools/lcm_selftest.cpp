// SPDX-License-Identifier: Apache-2.0
// Test helper for the wire contract, built on the Debian LCM C++ library.
//
//   bimproj-lcm-selftest encode DIR          write one sample of every type to DIR/<type>.bin
//   bimproj-lcm-selftest reencode IN OUT     decode IN/<type>.bin, re-encode into OUT/<type>.bin
//   bimproj-lcm-selftest publish URL N       publish every sample N times on SELFTEST_<type>
//
// Byte-identical re-encoding on the other side proves both decoders read every field alike.
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "bimproj/alignment_t.hpp"
#include "bimproj/relocalization_t.hpp"
#include "bimproj/surface_residual_t.hpp"
#include "bimproj/camera_frame_t.hpp"
#include "bimproj/command_ack_t.hpp"
#include "bimproj/command_t.hpp"
#include "bimproj/lidar_scan_t.hpp"
#include "bimproj/nav_goal_t.hpp"
#include "bimproj/odometry_t.hpp"
#include "bimproj/plan_t.hpp"
#include "bimproj/projector_frame_t.hpp"
#include "bimproj/site_map_t.hpp"
#include "bimproj/run_goal_t.hpp"
#include "bimproj/run_summary_t.hpp"
#include "bimproj/status_t.hpp"
#include "bimproj/layout_check_t.hpp"
#include "bimproj/layout_check_item_t.hpp"
#include "bimproj/coverage_t.hpp"
#include "bimproj/zone_region_t.hpp"

namespace {

bimproj::pose3d_t pose(double k) {
  bimproj::pose3d_t p;
  p.position[0] = 1.5 * k;
  p.position[1] = -2.25 * k;
  p.position[2] = 0.125;
  p.orientation[0] = 0.5;
  p.orientation[1] = 0.5;
  p.orientation[2] = -0.5;
  p.orientation[3] = 0.5;
  return p;
}

bimproj::lidar_scan_t scan() {
  bimproj::lidar_scan_t s;
  s.utime = 1700000000123456;
  s.seq = 42;
  s.frame = "lidar";
  s.sensor = "os1-32";
  s.num_points = 3;
  s.points = {{1.0f, 2.0f, 3.0f}, {-1.5f, 0.25f, 9.75f}, {1e3f, -1e-3f, 0.0f}};
  s.num_intensity = 3;
  s.intensity = {0.0f, 100.5f, 7.0f};
  s.num_ring = 3;
  s.ring = {0, 15, 31};
  s.num_time = 3;
  s.time_offset_us = {0, 50000, 99999};
  return s;
}

bimproj::odometry_t odometry() {
  bimproj::odometry_t o;
  o.utime = 1700000000200000;
  o.frame = "map";
  o.child_frame = "base";
  o.pose = pose(1);
  for (int i = 0; i < 3; ++i) {
    o.linear_velocity[i] = 0.1 * (i + 1);
    o.angular_velocity[i] = -0.01 * (i + 1);
  }
  for (int i = 0; i < 36; ++i) {
    o.pose_covariance[i] = i * 1e-4;
    o.twist_covariance[i] = i * 1e-5;
  }
  return o;
}

bimproj::surface_t surface(const std::string& guid) {
  bimproj::surface_t s;
  s.guid = guid;
  s.ifc_class = "IfcWall";
  s.label = bimproj::surface_t::LABEL_WALL;
  s.normal[0] = 1;
  s.normal[1] = 0;
  s.normal[2] = 0;
  s.offset = 512345.25;
  s.num_vertices = 4;
  s.vertices = {{512345.25, 10, 0}, {512345.25, 15, 0}, {512345.25, 15, 3}, {512345.25, 10, 3}};
  s.num_rings = 1;
  s.ring_start = {0};
  return s;
}

bimproj::site_map_t site_map() {
  bimproj::site_map_t m;
  m.utime = 17;
  m.site_id = "0123456789abcdef";
  m.source = "lab.ifc";
  m.num_surfaces = 2;
  m.surfaces = {surface("2O2Fr$t4X7Zf8NOew3FLOH"), surface("3vB2YO$MX4xv5uCqZZG05x")};
  m.num_elements = 2;
  m.element_guids = {"2O2Fr$t4X7Zf8NOew3FLOH", "3vB2YO$MX4xv5uCqZZG05x"};
  m.mesh.num_vertices = 3;
  m.mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.mesh.num_triangles = 1;
  m.mesh.triangles = {{0, 1, 2}};
  m.mesh.num_triangle_element = 1;
  m.mesh.triangle_element = {1};
  return m;
}

bimproj::plan_t plan() {
  bimproj::plan_t p;
  p.utime = 18;
  p.plan_id = "fedcba9876543210";
  p.site_id = "0123456789abcdef";
  p.date = "2026-12-13";
  bimproj::goal_t g;
  g.id = "g1";
  g.x = 2.5;
  g.y = 1.75;
  g.yaw = 1.5707963267948966;
  g.score = 0.3125;
  g.num_items = 2;
  g.item_guids = {"socket-1", "grille-1"};
  g.storey_guid = "273g3wqLzDtfYIl7qqkgcO";
  g.floor_z = 2.7;
  g.pitch = -0.25;
  p.num_goals = 1;
  p.goals = {g};
  bimproj::layout_item_t it;
  it.guid = "socket-1";
  it.name = "Socket A";
  it.ifc_class = "IfcOutlet";
  bimproj::outline_t o;
  o.base_guid = "2O2Fr$t4X7Zf8NOew3FLOH";
  o.normal[0] = 0;
  o.normal[1] = -1;
  o.normal[2] = 0;
  o.offset = -4.0;
  o.num_vertices = 4;
  o.vertices = {{1, 4, 0.3}, {1.1, 4, 0.3}, {1.1, 4, 0.4}, {1, 4, 0.4}};
  o.num_rings = 1;
  o.ring_start = {0};
  it.num_outlines = 1;
  it.outlines = {o};
  bimproj::mark_t mk;
  mk.kind = bimproj::mark_t::KIND_CROSS;
  mk.position[0] = 1.05;
  mk.position[1] = 4;
  mk.position[2] = 0.35;
  mk.direction[0] = 1;
  mk.direction[1] = 0;
  mk.direction[2] = 0;
  mk.size = 0.05;
  mk.text = "";
  bimproj::mark_t lab = mk;
  lab.kind = bimproj::mark_t::KIND_LABEL;
  lab.text = "Socket A \xc3\xa9";  // UTF-8 survives
  it.num_marks = 2;
  it.marks = {mk, lab};
  p.num_items = 1;
  p.items = {it};
  p.zone_margin = 1.0;
  bimproj::zone_region_t z;
  z.kind = "space";
  z.guid = "3KqJ1bW1n9vP0A2zXx7yQe";
  z.name = "Room 1";
  z.storey_guid = "273g3wqLzDtfYIl7qqkgcO";
  z.floor_z = 2.7;
  z.num_vertices = 3;
  z.xy = {{-1.0, -1.0}, {7.0, -1.0}, {7.0, 6.0}};
  p.num_zone = 1;
  p.zone = {z};
  return p;
}

bimproj::coverage_t coverage0() {
  bimproj::coverage_t c;
  c.utime = 27;
  c.ready = 0;
  c.missing = "1 of 3 wall planes of >= 1.0 m^2 (align.auto_min_walls)";
  c.walls = 1;
  c.walls_wanted = 3;
  c.min_wall_area_m2 = 1.0;
  c.wall_area_m2 = 9.5;
  c.max_angle_deg = 0.0;
  c.max_angle_wanted_deg = 30.0;
  c.floor = 1;
  c.wall_fill = 0.625;
  c.wall_fill_wanted = 0.0;
  c.map_points = 12345;
  return c;
}

bimproj::nav_goal_t nav_goal() {
  bimproj::nav_goal_t g;
  g.utime = 19;
  g.goal_id = "g1";
  g.cancel = 0;
  g.pose = pose(2);
  g.position_tolerance = 0.1;
  g.yaw_tolerance = 0.05;
  g.pitch_tolerance = 0.0125;
  return g;
}

bimproj::command_t command() {
  bimproj::command_t c;
  c.utime = 20;
  c.verb = "goto";
  c.num_args = 2;
  c.args = {"speed=0.5", "mode=safe"};
  c.goal_id = "g1";
  c.key_id = "site-key-1";
  c.auth_utime = 21;
  c.nonce = -1234567890123;
  for (int i = 0; i < 32; ++i) c.mac[i] = int8_t(i * 7 - 100);
  return c;
}

bimproj::status_t status() {
  bimproj::status_t s;
  s.utime = 22;
  s.state = bimproj::status_t::STATE_PROJECTING;
  s.state_name = "projecting";
  s.site_id = "0123456789abcdef";
  s.plan_id = "fedcba9876543210";
  s.goal_id = "g1";
  s.pose_valid = 1;
  s.T_bim_base = pose(3);
  s.T_bim_map = pose(4);
  s.alignment_score = 17.6;
  s.alignment_runner_up = 9.2;
  s.planes_detected = 19;
  s.planes_matched = 18;
  s.reloc_ok = 1;
  s.reloc_rmse = 0.0021;
  s.reloc_inlier_ratio = 0.93;
  s.projector_lit = 1;
  s.interlock_clear = 1;
  s.msgs_received = 123456789;
  s.msgs_dropped = 3;
  s.msgs_rejected = 2;
  s.cmds_rejected_auth = 1;
  s.last_error = "none";
  s.check_worst_error_mm = 1.25;
  s.coverage = coverage0();
  s.scans_shed = 77;
  return s;
}

bimproj::projector_frame_t projector_frame() {
  bimproj::projector_frame_t f;
  f.utime = 23;
  f.seq = 5;
  f.goal_id = "g1";
  f.lit = 1;
  f.width = 4;
  f.height = 2;
  f.T_bim_projector = pose(5);
  for (int i = 0; i < 9; ++i) f.K[i] = i == 8 ? 1.0 : 100.0 + i;
  for (int i = 0; i < 5; ++i) f.distortion[i] = 0.01 * i;
  f.encoding = bimproj::projector_frame_t::ENCODING_GRAY8;
  f.num_bytes = 8;
  f.data = {0, 255, 128, 7, 0, 0, 1, 2};
  return f;
}

bimproj::camera_frame_t camera_frame() {
  bimproj::camera_frame_t f;
  f.utime = 24;
  f.seq = 6;
  f.width = 2;
  f.height = 1;
  for (int i = 0; i < 9; ++i) f.K[i] = i == 8 ? 1.0 : 600.0 + i;
  for (int i = 0; i < 5; ++i) f.distortion[i] = -0.02 * i;
  f.T_projector_camera = pose(6);
  f.encoding = bimproj::camera_frame_t::ENCODING_RGB8;
  f.num_bytes = 6;
  f.data = {1, 2, 3, 4, 5, 6};
  return f;
}

bimproj::alignment_t alignment() {
  bimproj::alignment_t a{};
  a.utime = 25;
  a.attempt = 2;
  a.trigger = bimproj::alignment_t::TRIGGER_AUTO;
  a.site_id = "0123456789abcdef";
  a.outcome = bimproj::alignment_t::OUTCOME_AMBIGUOUS;
  a.reason = "runner-up hypothesis scores 7.2 against 7.8";
  a.accepted = 0;
  a.has_best = 1;
  a.T_bim_map = pose(7);
  a.score = 7.8;
  a.n_geom = 6;
  a.n_sem = 3;
  a.has_runner_up = 1;
  a.T_bim_map_runner_up = pose(8);
  a.runner_up_score = 7.2;
  a.hypotheses = 40;
  a.map_points = 123456;
  a.segment_time = 0.125;
  a.align_time = 0.0025;
  bimproj::map_plane_t p{};
  p.centroid[0] = 1;
  p.centroid[1] = 2;
  p.centroid[2] = 1.4;
  p.normal[0] = 0;
  p.normal[1] = -1;
  p.normal[2] = 0;
  p.offset = -2;
  p.orientation = bimproj::map_plane_t::ORIENTATION_VERTICAL;
  p.label = 1;
  p.num_inliers = 4321;
  p.rms = 0.019;
  p.area = 14.5;
  p.num_hull = 3;
  p.hull = {{0, 2, 0}, {5, 2, 0}, {5, 2, 2.8}};
  bimproj::plane_opening_t o{};
  o.type = bimproj::plane_opening_t::TYPE_DOOR;
  o.corner_min[0] = 1;
  o.corner_min[1] = 2;
  o.corner_min[2] = 0;
  o.corner_max[0] = 1.9;
  o.corner_max[1] = 2;
  o.corner_max[2] = 2.1;
  o.width = 0.9;
  o.height = 2.1;
  o.sill = 0.01;
  p.num_openings = 1;
  p.openings = {o};
  bimproj::map_plane_t f{};
  f.normal[2] = 1;
  f.orientation = bimproj::map_plane_t::ORIENTATION_HORIZONTAL;
  f.label = 2;
  f.num_inliers = 9;
  f.num_hull = 0;
  f.num_openings = 0;
  a.num_planes = 2;
  a.planes = {p, f};
  bimproj::plane_match_t m{};
  m.plane_index = 0;
  m.surface_index = 17;
  m.surface_guid = "2O2Fr$t4X7Zf8NOew3FLOH";
  m.surface_label = 1;
  m.distance = 0.012;
  m.angle = 0.004;
  m.semantic = 1;
  a.num_matches = 1;
  a.matches = {m};
  a.planes_detected = 2;
  a.planes_matched = 1;
  a.matched_ratio = 0.5;
  a.distance_mean = 0.012;
  a.distance_rmse = 0.012;
  a.distance_max = 0.012;
  a.normal_error_mean = 0.004;
  a.normal_error_rmse = 0.004;
  a.normal_error_max = 0.004;
  a.coverage = coverage0();
  a.coverage.ready = 1;
  a.coverage.missing = "";
  a.zone = "plan zone (1 region, margin 1.0 m)";
  a.zone_discarded = 12;
  return a;
}

bimproj::relocalization_t relocalization() {
  bimproj::relocalization_t r{};
  r.utime = 31;
  r.attempt = 3;
  r.site_id = "0123456789abcdef";
  r.goal_id = "g2";
  r.outcome = bimproj::relocalization_t::OUTCOME_DEGENERATE;
  r.reason = "the scan does not constrain translation along (1.00, 0.00, 0.00)";
  r.accepted = 0;
  r.has_estimate = 1;
  r.T_bim_base_prior = pose(9);
  r.T_bim_base = pose(10);
  r.T_bim_projector = pose(11);
  r.T_bim_map = pose(12);
  for (int i = 0; i < 36; ++i) r.covariance[i] = i % 7 == 0 ? 1e-6 * (i + 1) : 0.0;
  for (int i = 0; i < 6; ++i) r.eigenvalues[i] = 0.001 + 0.1 * i;
  r.num_degenerate = 1;
  r.degenerate_directions = {{1, 0, 0}};
  r.degenerate_kinds = {0};
  r.sweeps = 3;
  r.points_in = 97000;
  r.points_used = 21000;
  r.inliers = 90000;
  r.inlier_ratio = 0.93;
  r.rms = 0.011;
  r.iterations = 21;
  r.collect_time = 0.35;
  r.register_time = 0.009;
  r.planes_time = 0.05;
  bimproj::surface_residual_t x{};
  x.surface_index = 17;
  x.surface_guid = "2O2Fr$t4X7Zf8NOew3FLOH";
  x.surface_label = 1;
  x.num_points = 16619;
  x.mean = 0.0499;
  x.rms = 0.051;
  x.flagged = 1;
  r.num_surfaces = 1;
  r.surfaces = {x};
  const bimproj::alignment_t a = alignment();
  r.num_planes = a.num_planes;
  r.planes = a.planes;
  r.num_matches = a.num_matches;
  r.matches = a.matches;
  r.planes_detected = 2;
  r.planes_matched = 1;
  r.matched_ratio = 0.5;
  r.distance_mean = 0.0004;
  r.distance_rmse = 0.0004;
  r.distance_max = 0.0004;
  r.normal_error_mean = 0.001;
  r.normal_error_rmse = 0.001;
  r.normal_error_max = 0.001;
  return r;
}

template <class T>
std::vector<uint8_t> encode(const T& msg) {
  std::vector<uint8_t> buf(size_t(msg.getEncodedSize()));
  if (msg.encode(buf.data(), 0, int(buf.size())) != int(buf.size())) throw std::runtime_error("encode failed");
  return buf;
}

struct Codec {
  std::function<std::vector<uint8_t>()> sample;
  std::function<bool(const std::vector<uint8_t>&, std::vector<uint8_t>*)> reencode;
};

template <class T>
Codec codec(T (*make)()) {
  return {[make] { return encode(make()); },
          [](const std::vector<uint8_t>& in, std::vector<uint8_t>* out) {
            T msg;
            if (msg.decode(in.data(), 0, int(in.size())) != int(in.size())) return false;
            *out = encode(msg);
            return true;
          }};
}

bimproj::surface_t surface0() { return surface("2O2Fr$t4X7Zf8NOew3FLOH"); }
bimproj::pose3d_t pose0() { return pose(1); }
bimproj::mesh_t mesh0() { return site_map().mesh; }
bimproj::goal_t goal0() { return plan().goals[0]; }
bimproj::layout_item_t item0() { return plan().items[0]; }
bimproj::outline_t outline0() { return plan().items[0].outlines[0]; }
bimproj::mark_t mark0() { return plan().items[0].marks[1]; }
bimproj::map_plane_t map_plane0() { return alignment().planes[0]; }
bimproj::command_ack_t command_ack() {
  bimproj::command_ack_t a;
  a.utime = 60;
  a.nonce = -1234567890123;
  a.verb = "goto";
  a.goal_id = "g1";
  a.result = bimproj::command_ack_t::RESULT_REFUSED;
  a.reason = "not aligned to the BIM yet";
  a.state_name = "MAPPING";
  a.run_id = 0;
  return a;
}

bimproj::run_summary_t run_summary() {
  bimproj::run_summary_t r;
  r.utime = 70;
  r.run_id = 987654321;
  r.plan_id = "fedcba9876543210";
  r.site_id = "0123456789abcdef";
  r.outcome = bimproj::run_summary_t::OUTCOME_PARTIAL;
  r.reason = "";
  r.start_utime = 61;
  r.aligned_utime = 62;
  bimproj::run_goal_t a;
  a.goal_id = "g1";
  a.outcome = bimproj::run_goal_t::OUTCOME_PROJECTED;
  a.reason = "";
  a.attempts = 1;
  a.goto_utime = 63;
  a.arrival_utime = 64;
  a.relocalized_utime = 65;
  a.lit_utime = 66;
  a.done_utime = 67;
  a.arrival_to_light_s = 0.42;
  a.compute_s = 0.081;
  a.relocalize_s = 0.05;
  a.render_s = 0.031;
  a.lit_s = 3.0;
  a.reloc_rms = 0.0031;
  a.reloc_inlier_ratio = 0.91;
  a.reloc_planes_matched = 7;
  a.reloc_planes_detected = 8;
  a.reloc_distance_mean = 0.0012;
  a.reloc_distance_max = 0.004;
  bimproj::run_goal_t b{};
  b.goal_id = "g2";
  b.outcome = bimproj::run_goal_t::OUTCOME_FAILED;
  b.reason = "re-localisation degenerate: corridor";
  b.attempts = 2;
  b.goto_utime = 68;
  r.goals_projected = 1;
  r.num_goals = 2;
  r.goals = {a, b};
  return r;
}
bimproj::run_goal_t run_goal0() { return run_summary().goals[0]; }

bimproj::layout_check_t layout_check() {
  bimproj::layout_check_t c{};
  c.utime = 80;
  c.camera_seq = 9;
  c.frame_utime = 79;
  c.site_id = "0123456789abcdef";
  c.plan_id = "fedcba9876543210";
  c.goal_id = "g1";
  c.T_bim_projector = pose(6);
  c.threshold_mm = 2.0;
  c.passed = 1;
  c.failed = 1;
  c.not_found = 1;
  c.worst_error_mm = 6.75;
  c.items_blanked = 1;
  c.refined = 1;
  c.observable = 0;
  c.refine_reason = "1 direction unconstrained";
  c.T_bim_projector_refined = pose(7);
  c.correction_m = 0.005;
  c.correction_deg = 0.2;
  c.num_unconstrained = 1;
  c.unconstrained = {{0.0, 0.0, 1.0, 0.0, 0.0, 0.0}};
  c.rms_before_mm = 4.5;
  c.rms_after_mm = 0.25;
  c.check_time = 0.0031;
  bimproj::layout_check_item_t a{};
  a.item_index = 0;
  a.guid = "socket-1";
  a.outline_index = 0;
  a.outcome = bimproj::layout_check_item_t::OUTCOME_FAILED;
  a.reason = "max error 6.75 mm > 2 mm";
  a.measured = 1;
  a.offset_mm[0] = 5.0;
  a.offset_mm[1] = -0.5;
  a.axis_u[0] = 1;
  a.axis_v[2] = 1;
  a.rotation_deg = 0.2;
  a.max_error_mm = 6.75;
  a.rms_mm = 5.1;
  a.samples_used = 80;
  a.blanked = 1;
  bimproj::layout_check_item_t b{};
  b.item_index = 1;
  b.guid = "grille-1";
  b.outline_index = 0;
  b.outcome = bimproj::layout_check_item_t::OUTCOME_PASSED;
  b.reason = "";
  b.measured = 1;
  b.max_error_mm = 1.1;
  b.rms_mm = 0.4;
  b.samples_used = 60;
  bimproj::layout_check_item_t d{};
  d.item_index = 2;
  d.guid = "socket-2";
  d.outline_index = 1;
  d.outcome = bimproj::layout_check_item_t::OUTCOME_NOT_FOUND;
  d.reason = "light found at 2 of 40 samples";
  c.num_items = 3;
  c.items = {a, b, d};
  return c;
}
bimproj::layout_check_item_t layout_check_item0() { return layout_check().items[0]; }

bimproj::plane_match_t plane_match0() { return alignment().matches[0]; }
bimproj::zone_region_t zone_region0() { return plan().zone[0]; }
bimproj::plane_opening_t plane_opening0() { return alignment().planes[0].openings[0]; }
bimproj::surface_residual_t surface_residual0() { return relocalization().surfaces[0]; }

const std::map<std::string, Codec>& codecs() {
  static const std::map<std::string, Codec> c = {
      {"pose3d_t", codec(&pose0)},
      {"lidar_scan_t", codec(&scan)},
      {"odometry_t", codec(&odometry)},
      {"surface_t", codec(&surface0)},
      {"mesh_t", codec(&mesh0)},
      {"site_map_t", codec(&site_map)},
      {"mark_t", codec(&mark0)},
      {"outline_t", codec(&outline0)},
      {"layout_item_t", codec(&item0)},
      {"goal_t", codec(&goal0)},
      {"plan_t", codec(&plan)},
      {"nav_goal_t", codec(&nav_goal)},
      {"command_t", codec(&command)},
      {"status_t", codec(&status)},
      {"projector_frame_t", codec(&projector_frame)},
      {"camera_frame_t", codec(&camera_frame)},
      {"alignment_t", codec(&alignment)},
      {"map_plane_t", codec(&map_plane0)},
      {"plane_match_t", codec(&plane_match0)},
      {"plane_opening_t", codec(&plane_opening0)},
      {"relocalization_t", codec(&relocalization)},
      {"surface_residual_t", codec(&surface_residual0)},
      {"command_ack_t", codec(&command_ack)},
      {"run_summary_t", codec(&run_summary)},
      {"run_goal_t", codec(&run_goal0)},
      {"layout_check_t", codec(&layout_check)},
      {"layout_check_item_t", codec(&layout_check_item0)},
      {"coverage_t", codec(&coverage0)},
      {"zone_region_t", codec(&zone_region0)},
  };
  return c;
}

bool read_file(const std::string& p, std::vector<uint8_t>* out) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return false;
  out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return true;
}

bool write_file(const std::string& p, const std::vector<uint8_t>& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
  return bool(f);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "encode" && argc == 3) {
    for (const auto& [name, c] : codecs())
      if (!write_file(std::string(argv[2]) + "/" + name + ".bin", c.sample())) {
        std::perror(name.c_str());
        return 1;
      }
    return 0;
  }
  if (mode == "reencode" && argc == 4) {
    int failures = 0;
    for (const auto& [name, c] : codecs()) {
      std::vector<uint8_t> in, out;
      if (!read_file(std::string(argv[2]) + "/" + name + ".bin", &in)) {
        std::fprintf(stderr, "missing %s\n", name.c_str());
        ++failures;
        continue;
      }
      if (!c.reencode(in, &out)) {
        std::fprintf(stderr, "decode failed: %s\n", name.c_str());
        ++failures;
        continue;
      }
      write_file(std::string(argv[3]) + "/" + name + ".bin", out);
    }
    return failures ? 1 : 0;
  }
  if (mode == "publish" && argc == 4) {
    lcm::LCM lc(argv[2]);
    if (!lc.good()) {
      std::fprintf(stderr, "cannot open LCM at %s\n", argv[2]);
      return 1;
    }
    const int n = std::atoi(argv[3]);
    for (int k = 0; k < n; ++k) {
      for (const auto& [name, c] : codecs()) {
        const auto b = c.sample();
        if (lc.publish("SELFTEST_" + name, b.data(), unsigned(b.size())) != 0) {
          std::fprintf(stderr, "publish failed\n");
          return 1;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return 0;
  }
  std::fprintf(stderr, "usage: %s encode DIR | reencode IN OUT | publish URL N\n", argv[0]);
  return 2;
}
