// SPDX-License-Identifier: Apache-2.0
#include "wire_check.hpp"

#include <bimproj/camera_frame_t.hpp>
#include <bimproj/command_t.hpp>
#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <bimproj/plan_t.hpp>
#include <bimproj/site_map_t.hpp>

#include "config.hpp"

namespace bimprojd {
namespace {

// Minimal sizes of encoded nested structs, so a hostile count of struct elements is
// refused before the walk instead of by exhausting the buffer one element at a time.
constexpr size_t kMinString = 5;                                    // int32 length + NUL
constexpr size_t kMinSurface = 2 * kMinString + 1 + 4 * 8 + 4 + 4;  // surface_t
constexpr size_t kMinGoal = 2 * kMinString + 6 * 8 + 4;             // goal_t
constexpr size_t kMinOutline = kMinString + 4 * 8 + 4 + 4;          // outline_t
constexpr size_t kMinMark = 1 + 7 * 8 + kMinString;                 // mark_t
constexpr size_t kMinItem = 3 * kMinString + 4 + 4;                 // layout_item_t
constexpr size_t kPose = 7 * 8;                                     // pose3d_t
constexpr size_t kMinZoneRegion = 4 * kMinString + 8 + 4;           // zone_region_t
// A plan's work zone: regions (spaces of its goals) and the vertices of each grown hull.
constexpr int64_t kMaxZoneRegions = 1000, kMaxZoneVertices = 10000;

class Reader {
 public:
  Reader(const void* data, size_t size) : p_(static_cast<const uint8_t*>(data)), n_(data ? size : 0) {}

  bool fail(const std::string& what) {
    if (err_.empty()) err_ = what;
    return false;
  }
  bool ok() const { return err_.empty(); }
  const std::string& error() const { return err_; }
  size_t remaining() const { return n_ - pos_; }

  bool skip(size_t bytes, const char* field) {
    if (!ok()) return false;
    if (bytes > remaining()) return fail(std::string(field) + ": truncated");
    pos_ += bytes;
    return true;
  }
  bool i32(int32_t* v, const char* field) {
    if (!ok()) return false;
    if (remaining() < 4) return fail(std::string(field) + ": truncated");
    const uint8_t* b = p_ + pos_;
    *v = static_cast<int32_t>((uint32_t(b[0]) << 24) | (uint32_t(b[1]) << 16) | (uint32_t(b[2]) << 8) | uint32_t(b[3]));
    pos_ += 4;
    return true;
  }
  bool i64(int64_t* v, const char* field) {
    if (!ok()) return false;
    if (remaining() < 8) return fail(std::string(field) + ": truncated");
    uint64_t u = 0;
    for (int i = 0; i < 8; ++i) u = (u << 8) | p_[pos_ + i];
    *v = static_cast<int64_t>(u);
    pos_ += 8;
    return true;
  }
  bool fingerprint(int64_t expected, const char* type) {
    int64_t h = 0;
    if (ok() && remaining() < 8) return fail(std::string("not a ") + type + ": shorter than its fingerprint");
    if (!i64(&h, "fingerprint")) return fail(std::string("not a ") + type + ": shorter than its fingerprint");
    if (h != expected) return fail(std::string("not a ") + type + ": fingerprint mismatch");
    return true;
  }
  // A count field: >= 0, <= max, and `count * min_elem_bytes` must fit in what is left.
  bool count(int32_t* v, const char* field, int64_t max, size_t min_elem_bytes) {
    if (!i32(v, field)) return false;
    if (*v < 0) return fail(std::string(field) + " = " + std::to_string(*v) + " is negative");
    if (*v > max)
      return fail(std::string(field) + " = " + std::to_string(*v) + " exceeds the limit " + std::to_string(max));
    if (min_elem_bytes && static_cast<size_t>(*v) > remaining() / min_elem_bytes)
      return fail(std::string(field) + " = " + std::to_string(*v) + " needs more bytes than the message has");
    return true;
  }
  // `count` elements of `elem_bytes` each (count already range-checked).
  bool array(int32_t count, size_t elem_bytes, const char* field) {
    if (!ok()) return false;
    if (static_cast<size_t>(count) > remaining() / elem_bytes) return fail(std::string(field) + ": truncated");
    pos_ += static_cast<size_t>(count) * elem_bytes;
    return true;
  }
  bool string(const char* field, int64_t max_len) {
    int32_t len = 0;
    if (!i32(&len, field)) return false;
    // The length counts the NUL; 0 would make the generated decoder copy (size_t)-1 bytes.
    if (len < 1) return fail(std::string(field) + ": bad string length " + std::to_string(len));
    if (len - 1 > max_len)
      return fail(std::string(field) + ": string of " + std::to_string(len - 1) + " bytes exceeds the limit " +
                  std::to_string(max_len));
    if (static_cast<size_t>(len) > remaining()) return fail(std::string(field) + ": truncated");
    if (p_[pos_ + len - 1] != 0) return fail(std::string(field) + ": string not NUL-terminated");
    pos_ += static_cast<size_t>(len);
    return true;
  }
  bool strings(int32_t count, const char* field, int64_t max_len) {
    for (int32_t i = 0; i < count && ok(); ++i) string(field, max_len);
    return ok();
  }
  bool end(const char* type) {
    if (!ok()) return false;
    if (pos_ != n_) return fail(std::string(type) + ": " + std::to_string(n_ - pos_) + " trailing bytes");
    return true;
  }

 private:
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
  std::string err_;
};

bool finish(Reader& r, const char* type, std::string* why) {
  r.end(type);
  if (!r.ok()) {
    *why = r.error();
    return false;
  }
  return true;
}

bool size_cap(size_t size, int64_t max, const char* type, std::string* why) {
  if (size > static_cast<uint64_t>(max)) {
    *why = std::string(type) + " of " + std::to_string(size) + " bytes exceeds the limit " + std::to_string(max);
    return false;
  }
  return true;
}

void polygon(Reader& r, const InputLimits& L, const char* vname, const char* rname) {
  int32_t nv = 0, nr = 0;
  if (r.count(&nv, vname, L.max_polygon_vertices, 24)) r.array(nv, 24, vname);
  if (r.count(&nr, rname, L.max_polygon_vertices, 4)) r.array(nr, 4, rname);
}

void surface(Reader& r, const InputLimits& L) {
  r.string("surface.guid", L.max_string_bytes);
  r.string("surface.ifc_class", L.max_string_bytes);
  r.skip(1 + 4 * 8, "surface.label/normal/offset");
  polygon(r, L, "surface.num_vertices", "surface.num_rings");
}

void mesh(Reader& r, const InputLimits& L, int32_t num_elements) {
  int32_t nv = 0, nt = 0, ne = 0;
  if (r.count(&nv, "mesh.num_vertices", 3 * L.max_mesh_triangles, 24)) r.array(nv, 24, "mesh.vertices");
  if (r.count(&nt, "mesh.num_triangles", L.max_mesh_triangles, 12)) r.array(nt, 12, "mesh.triangles");
  if (r.count(&ne, "mesh.num_triangle_element", L.max_mesh_triangles, 4)) {
    if (ne != 0 && ne != nt) r.fail("mesh.num_triangle_element must be 0 or num_triangles");
    r.array(ne, 4, "mesh.triangle_element");
  }
  (void)num_elements;
}

void goal(Reader& r, const InputLimits& L) {
  r.string("goal.id", L.max_string_bytes);
  r.skip(4 * 8, "goal.x/y/yaw/score");
  int32_t n = 0;
  if (r.count(&n, "goal.num_items", L.max_plan_items, kMinString)) r.strings(n, "goal.item_guids", L.max_string_bytes);
  r.string("goal.storey_guid", L.max_string_bytes);
  r.skip(8, "goal.floor_z");
  r.skip(8, "goal.pitch");
}

void item(Reader& r, const InputLimits& L) {
  r.string("item.guid", L.max_string_bytes);
  r.string("item.name", L.max_string_bytes);
  r.string("item.ifc_class", L.max_string_bytes);
  int32_t no = 0, nm = 0;
  if (r.count(&no, "item.num_outlines", 64, kMinOutline)) {
    for (int32_t i = 0; i < no && r.ok(); ++i) {
      r.string("outline.base_guid", L.max_string_bytes);
      r.skip(4 * 8, "outline.normal/offset");
      polygon(r, L, "outline.num_vertices", "outline.num_rings");
    }
  }
  if (r.count(&nm, "item.num_marks", 1024, kMinMark)) {
    for (int32_t i = 0; i < nm && r.ok(); ++i) {
      r.skip(1 + 7 * 8, "mark.kind/position/direction/size");
      r.string("mark.text", L.max_string_bytes);
    }
  }
}

}  // namespace

InputLimits limits_from_config(const Config& c) {
  InputLimits l;
  l.max_scan_points = c.max_scan_points;
  l.max_site_map_bytes = c.max_site_map_bytes;
  l.max_site_surfaces = c.max_site_surfaces;
  l.max_mesh_triangles = c.max_mesh_triangles;
  l.max_plan_bytes = c.max_plan_bytes;
  l.max_plan_goals = c.max_plan_goals;
  l.max_plan_items = c.max_plan_items;
  l.max_camera_bytes = c.max_camera_bytes;
  return l;
}

bool check_lidar_scan(const void* data, size_t size, const InputLimits& L, std::string* why) {
  Reader r(data, size);
  r.fingerprint(bimproj::lidar_scan_t::getHash(), "lidar_scan_t");
  r.skip(16, "utime/seq");
  r.string("frame", L.max_string_bytes);
  r.string("sensor", L.max_string_bytes);
  int32_t n = 0, ni = 0, nr = 0, nt = 0;
  if (r.count(&n, "num_points", L.max_scan_points, 12)) r.array(n, 12, "points");
  // Optional channels: 0 (absent) or one value per point.
  if (r.count(&ni, "num_intensity", L.max_scan_points, 4) && ni != 0 && ni != n)
    r.fail("num_intensity must be 0 or num_points");
  r.array(ni, 4, "intensity");
  if (r.count(&nr, "num_ring", L.max_scan_points, 2) && nr != 0 && nr != n) r.fail("num_ring must be 0 or num_points");
  r.array(nr, 2, "ring");
  if (r.count(&nt, "num_time", L.max_scan_points, 4) && nt != 0 && nt != n) r.fail("num_time must be 0 or num_points");
  r.array(nt, 4, "time_offset_us");
  return finish(r, "lidar_scan_t", why);
}

bool check_odometry(const void* data, size_t size, const InputLimits& L, std::string* why) {
  Reader r(data, size);
  r.fingerprint(bimproj::odometry_t::getHash(), "odometry_t");
  r.skip(8, "utime");
  r.string("frame", 64);
  r.string("child_frame", 64);
  r.skip(kPose + 6 * 8 + 72 * 8, "pose/velocities/covariances");
  return finish(r, "odometry_t", why);
}

bool check_camera_frame(const void* data, size_t size, const InputLimits& L, std::string* why) {
  Reader r(data, size);
  r.fingerprint(bimproj::camera_frame_t::getHash(), "camera_frame_t");
  r.skip(8 + 8 + 4 + 4 + 9 * 8 + 5 * 8 + kPose + 1, "utime..encoding");
  int32_t n = 0;
  if (r.count(&n, "num_bytes", L.max_camera_bytes, 1)) r.array(n, 1, "data");
  return finish(r, "camera_frame_t", why);
}

bool check_site_map(const void* data, size_t size, const InputLimits& L, std::string* why) {
  if (!size_cap(size, L.max_site_map_bytes, "site_map_t", why)) return false;
  Reader r(data, size);
  r.fingerprint(bimproj::site_map_t::getHash(), "site_map_t");
  r.skip(8, "utime");
  r.string("site_id", L.max_string_bytes);
  r.string("source", L.max_string_bytes);
  int32_t ns = 0, ne = 0;
  if (r.count(&ns, "num_surfaces", L.max_site_surfaces, kMinSurface))
    for (int32_t i = 0; i < ns && r.ok(); ++i) surface(r, L);
  if (r.count(&ne, "num_elements", L.max_mesh_triangles, kMinString))
    r.strings(ne, "element_guids", L.max_string_bytes);
  mesh(r, L, ne);
  return finish(r, "site_map_t", why);
}

bool check_plan(const void* data, size_t size, const InputLimits& L, std::string* why) {
  if (!size_cap(size, L.max_plan_bytes, "plan_t", why)) return false;
  Reader r(data, size);
  r.fingerprint(bimproj::plan_t::getHash(), "plan_t");
  r.skip(8, "utime");
  r.string("plan_id", L.max_string_bytes);
  r.string("site_id", L.max_string_bytes);
  r.string("date", 64);
  int32_t ng = 0, ni = 0;
  if (r.count(&ng, "num_goals", L.max_plan_goals, kMinGoal))
    for (int32_t i = 0; i < ng && r.ok(); ++i) goal(r, L);
  if (r.count(&ni, "num_items", L.max_plan_items, kMinItem))
    for (int32_t i = 0; i < ni && r.ok(); ++i) item(r, L);
  r.skip(8, "zone_margin");
  int32_t nz = 0;
  if (r.count(&nz, "num_zone", kMaxZoneRegions, kMinZoneRegion))
    for (int32_t i = 0; i < nz && r.ok(); ++i) {
      r.string("zone.kind", 64);
      r.string("zone.guid", L.max_string_bytes);
      r.string("zone.name", L.max_string_bytes);
      r.string("zone.storey_guid", L.max_string_bytes);
      r.skip(8, "zone.floor_z");
      int32_t nv = 0;
      if (r.count(&nv, "zone.num_vertices", kMaxZoneVertices, 16)) r.array(nv, 16, "zone.xy");
    }
  return finish(r, "plan_t", why);
}

bool check_command(const void* data, size_t size, const InputLimits& L, std::string* why) {
  if (!size_cap(size, L.max_command_bytes, "command_t", why)) return false;
  Reader r(data, size);
  r.fingerprint(bimproj::command_t::getHash(), "command_t");
  r.skip(8, "utime");
  r.string("verb", 64);
  int32_t na = 0;
  if (r.count(&na, "num_args", L.max_command_args, kMinString)) r.strings(na, "args", 1024);
  r.string("goal_id", L.max_string_bytes);
  r.string("key_id", 256);
  r.skip(16 + 32, "auth_utime/nonce/mac");
  return finish(r, "command_t", why);
}

}  // namespace bimprojd
