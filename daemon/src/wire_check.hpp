// SPDX-License-Identifier: Apache-2.0
// Pre-decode checks of untrusted LCM buffers (DESIGN.md §5).
//
// LCM's generated C++ decoders resize vectors to whatever a length field says before
// looking at the buffer, and turn a zero string length into a (size_t)-1 copy. So every
// buffer is first walked here, field by field as in lcmtypes/*.lcm, without allocating:
// each count must be >= 0, within its limit, and covered by the bytes that remain; each
// string must have a length >= 1 ending in NUL; the buffer must end exactly where the
// message does. Only then does the generated decoder run, and it can allocate at most a
// small multiple of the buffer size. Values (NaN, ranges) are checked after decoding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace bimprojd {

struct Config;

/// Bounds on what one message may contain. Defaults match Config's defaults.
struct InputLimits {
  int64_t max_scan_points = 262144;        ///< lidar_scan_t.num_points
  int64_t max_site_map_bytes = 64 << 20;   ///< encoded site_map_t [bytes]
  int64_t max_site_surfaces = 100000;      ///< site_map_t.num_surfaces
  int64_t max_polygon_vertices = 1 << 16;  ///< per surface / outline
  int64_t max_mesh_triangles = 4 << 20;    ///< mesh_t.num_triangles (vertices: 3x this)
  int64_t max_plan_bytes = 16 << 20;       ///< encoded plan_t [bytes]
  int64_t max_plan_goals = 1000;
  int64_t max_plan_items = 10000;
  int64_t max_string_bytes = 4096;    ///< any one string field, without its NUL
  int64_t max_command_bytes = 16384;  ///< encoded command_t [bytes]
  int64_t max_command_args = 32;
  int64_t max_camera_bytes = 64 << 20;  ///< camera_frame_t.num_bytes
};

InputLimits limits_from_config(const Config& c);

/// Each returns true when [data, data + size) is exactly one well-formed encoding of the
/// type (fingerprint included) within `limits`; otherwise false with a one-line reason.
bool check_lidar_scan(const void* data, size_t size, const InputLimits& limits, std::string* why);
bool check_odometry(const void* data, size_t size, const InputLimits& limits, std::string* why);
bool check_site_map(const void* data, size_t size, const InputLimits& limits, std::string* why);
bool check_plan(const void* data, size_t size, const InputLimits& limits, std::string* why);
bool check_command(const void* data, size_t size, const InputLimits& limits, std::string* why);
bool check_camera_frame(const void* data, size_t size, const InputLimits& limits, std::string* why);

/// Runs the matching check_*, then the generated decoder, and insists it consumed the
/// whole buffer. `check` is one of the functions above.
template <class Msg>
bool checked_decode(bool (*check)(const void*, size_t, const InputLimits&, std::string*), const void* data, size_t size,
                    const InputLimits& limits, Msg* out, std::string* why) {
  if (!check(data, size, limits, why)) return false;
  if (size > static_cast<size_t>(INT32_MAX)) {
    *why = "message larger than 2 GiB";
    return false;
  }
  const int n = out->decode(data, 0, static_cast<int>(size));
  if (n != static_cast<int>(size)) {
    *why = "LCM decoder rejected the message";
    return false;
  }
  return true;
}

}  // namespace bimprojd
