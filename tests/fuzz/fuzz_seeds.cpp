// SPDX-License-Identifier: Apache-2.0
// Writes a seed corpus for fuzz_daemon_inputs: one valid message per channel (selector
// byte + LCM encoding), so the fuzzer starts past the fingerprint checks.
#include <bimproj/camera_frame_t.hpp>
#include <bimproj/command_t.hpp>
#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <bimproj/plan_t.hpp>
#include <bimproj/site_map_t.hpp>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "auth.hpp"

namespace {

template <class M>
bool write(const std::string& dir, const char* name, uint8_t sel, const M& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()) + 1);
  b[0] = sel;
  m.encode(b.data() + 1, 0, static_cast<int>(b.size() - 1));
  FILE* f = std::fopen((dir + "/" + name).c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(b.data(), 1, b.size(), f) == b.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: bimprojd_fuzz_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  bimproj::lidar_scan_t s{};
  s.seq = 1;
  s.frame = "lidar";
  s.sensor = "os1-32";
  s.points = {{1, 2, 3}, {4, 5, 6}};
  s.num_points = 2;
  s.time_offset_us = {0, 10};
  s.num_time = 2;
  bimproj::odometry_t o{};
  o.frame = "map";
  o.child_frame = "base";
  o.pose.orientation[0] = 1;
  bimproj::site_map_t m{};
  m.site_id = "lab-1";
  m.surfaces.resize(1);
  m.num_surfaces = 1;
  auto& w = m.surfaces[0];
  w.guid = "W1";
  w.label = 1;
  w.vertices = {{0, 0, 0}, {0, 5, 0}, {0, 5, 3}, {0, 0, 3}};
  w.num_vertices = 4;
  w.ring_start = {0};
  w.num_rings = 1;
  m.mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.mesh.num_vertices = 3;
  m.mesh.triangles = {{0, 1, 2}};
  m.mesh.num_triangles = 1;
  bimproj::plan_t p{};
  p.plan_id = "p1";
  p.site_id = "lab-1";
  p.goals.resize(1);
  p.goals[0].id = "g1";
  p.goals[0].item_guids = {"socket-1"};
  p.goals[0].num_items = 1;
  p.num_goals = 1;
  p.items.resize(1);
  p.items[0].guid = "socket-1";
  p.items[0].outlines.resize(1);
  p.items[0].outlines[0].vertices = {{0, 1, 1}, {0, 1.1, 1}, {0, 1.1, 1.1}};
  p.items[0].outlines[0].num_vertices = 3;
  p.items[0].num_outlines = 1;
  p.items[0].marks.resize(1);
  p.items[0].marks[0].text = "S1";
  p.items[0].num_marks = 1;
  p.num_items = 1;
  bimproj::command_t c{};
  c.verb = "goto";
  c.args = {"a=b"};
  c.num_args = 1;
  c.goal_id = "g1";
  c.key_id = "ops";
  c.auth_utime = 1700000000000000;
  c.nonce = 42;
  const auto mac = bimprojd::hmac_sha256(std::vector<uint8_t>(32, 0x5a), bimprojd::canonical_command_bytes(c));
  std::memcpy(c.mac, mac.data(), 32);
  bimproj::camera_frame_t f{};
  f.width = 4;
  f.height = 2;
  f.K[0] = f.K[4] = 400;
  f.K[8] = 1;
  f.T_projector_camera.orientation[0] = 1;
  f.encoding = bimproj::camera_frame_t::ENCODING_GRAY8;
  f.data.assign(8, 0x40);
  f.num_bytes = 8;
  const bool ok = write(dir, "lidar", 0, s) && write(dir, "odometry", 1, o) && write(dir, "site_map", 2, m) &&
                  write(dir, "plan", 3, p) && write(dir, "command", 4, c) && write(dir, "camera_frame", 5, f);
  if (!ok) std::perror("bimprojd_fuzz_seeds");
  return ok ? 0 : 1;
}
