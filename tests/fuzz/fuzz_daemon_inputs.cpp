// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for everything bimprojd takes from the network (DESIGN.md §7.4):
// the pre-decode wire checks, the generated decoders behind them, the range checks and
// command authentication. Input: one selector byte (which channel), then the LCM bytes.
// Run with -malloc_limit_mb so that a length field that makes a decoder allocate what it
// says (the bug the wire checks exist for) is reported as a crash.
#include <bimproj/camera_frame_t.hpp>
#include <bimproj/command_t.hpp>
#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <bimproj/plan_t.hpp>
#include <bimproj/site_map_t.hpp>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "auth.hpp"
#include "validate.hpp"
#include "wire_check.hpp"

using namespace bimprojd;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t sel = data[0] % 6;
  const uint8_t* p = data + 1;
  const size_t n = size - 1;
  static const InputLimits limits;
  std::string why;
  switch (sel) {
    case 0: {
      bimproj::lidar_scan_t m{};
      if (checked_decode(check_lidar_scan, p, n, limits, &m, &why)) {
        std::vector<float> pts;
        std::vector<int32_t> t;
        size_t dropped = 0;
        finite_scan_points(m, &pts, &t, &dropped, &why);
      }
      break;
    }
    case 1: {
      bimproj::odometry_t m{};
      double T[16];
      if (checked_decode(check_odometry, p, n, limits, &m, &why)) odometry_pose(m, T, &why);
      break;
    }
    case 2: {
      bimproj::site_map_t m{};
      bimproj_site_map* map = nullptr;
      if (checked_decode(check_site_map, p, n, limits, &m, &why) && build_site_map(m, &map, &why))
        bimproj_site_map_free(map);
      break;
    }
    case 3: {
      auto m = std::make_unique<bimproj::plan_t>();
      if (checked_decode(check_plan, p, n, limits, m.get(), &why)) validate_plan(*m, &why);
      break;
    }
    case 4: {
      static KeyStore keys = [] {
        KeyStore k;
        k.add("ops", std::vector<uint8_t>(32, 0x5a));
        return k;
      }();
      static CommandAuthenticator auth(&keys, 5.0, 1024);
      bimproj::command_t m{};
      // The signer's own time as "now", so the MAC, window and nonce paths all run.
      if (checked_decode(check_command, p, n, limits, &m, &why)) auth.verify(m, m.auth_utime, &why);
      break;
    }
    case 5: {  // the lcm camera's input; its value checks need an LCM handle, the walk and decoder do not
      bimproj::camera_frame_t m{};
      checked_decode(check_camera_frame, p, n, limits, &m, &why);
      break;
    }
  }
  return 0;
}
