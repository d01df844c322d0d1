// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the bimprojd.conf parser (daemon/src/config.cpp), from a buffer through
// parse_config, the function load_config reads every file with, and the --safe-state subset.
// Besides "no crash, no sanitizer finding", it checks the parser's contract:
//  - a refusal has a one-line message and leaves the caller's Config untouched;
//  - what the full parser accepts the --safe-state parser accepts too, with the same values for
//    the keys it reads (it reads a subset of the same lines with the same checks);
//  - an accepted text parses again to the same result (no hidden state between calls).
#include <cstddef>
#include <cstdint>
#include <string>

#include "config.hpp"

namespace {

bool same_safe_state(const bimprojd::Config& a, const bimprojd::Config& b) {
  return a.lcm_url == b.lcm_url && a.lcm_robot_id == b.lcm_robot_id && a.lcm_allow_network == b.lcm_allow_network &&
         a.display == b.display && a.display_device == b.display_device && a.display_connector == b.display_connector &&
         a.display_mode == b.display_mode && a.display_width == b.display_width &&
         a.display_height == b.display_height && a.gpio == b.gpio && a.gpio_chip == b.gpio_chip &&
         a.gpio_power_line == b.gpio_power_line && a.gpio_blank_line == b.gpio_blank_line &&
         a.gpio_interlock_line == b.gpio_interlock_line && a.gpio_power_active_low == b.gpio_power_active_low &&
         a.gpio_blank_active_low == b.gpio_blank_active_low &&
         a.gpio_interlock_active_low == b.gpio_interlock_active_low;
}

bool refusal_ok(bool ok, const std::string& error, const bimprojd::Config& out, const std::string& marker) {
  if (ok) return error.empty();
  // The sentinel value survives a refusal; the message is one non-empty line.
  return out.lcm_url == marker && !error.empty() && error.find('\n') == std::string::npos;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string marker = "memq://untouched";
  bimprojd::Config full, safe;
  full.lcm_url = safe.lcm_url = marker;
  std::string e_full, e_safe;
  const bool ok_full = bimprojd::parse_config(text, &full, &e_full);
  const bool ok_safe = bimprojd::parse_safe_state_config(text, &safe, &e_safe);
  if (!refusal_ok(ok_full, e_full, full, marker) || !refusal_ok(ok_safe, e_safe, safe, marker)) __builtin_trap();
  if (ok_full) {
    if (!ok_safe || !same_safe_state(full, safe)) __builtin_trap();
    bimprojd::Config again;
    std::string e;
    if (!bimprojd::parse_config(text, &again, &e) || !same_safe_state(full, again) ||
        again.reloc_voxel_m != full.reloc_voxel_m || again.T_base_lidar_xyzrpy != full.T_base_lidar_xyzrpy)
      __builtin_trap();
  }
  return 0;
}
