// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: a PLAN message the way bimprojd takes it (daemon_inputs.cpp on_plan and what uses
// the plan afterwards), without a running daemon: the pre-decode wire check and the generated
// decoder (checked_decode, check_plan), the range checks (validate_plan), then what applying
// the plan does with it: the work zone of an alignment attempt from the plan's zone regions and
// an operator's `align near=... radius=...` hint (parse_align_hint, build_align_zone) handed to
// the real localizer's aligner (PerceptionLocalizer::set_zone, align), and every goal's items
// loaded into the layout renderer (LayoutRenderer::set_goal_items, EGL offscreen).
//
// Input: one byte L, then L bytes of align-command arguments separated by '\n' (the signed
// command's args, already authenticated when they reach the zone code), then the LCM bytes.
// A validated plan must never make a libcore call report BIMPROJ_E_INTERNAL (a caught
// exception or a broken invariant): that is reported as a crash.
#include <bimproj/plan_t.hpp>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "config.hpp"
#include "layout.hpp"
#include "localizer.hpp"
#include "validate.hpp"
#include "wire_check.hpp"
#include "zone.hpp"

using namespace bimprojd;

namespace {

const Config& config() {
  static const Config c = [] {
    Config k;
    // A small frame: the target loads items, it does not measure rendering.
    k.display_width = 64;
    k.display_height = 48;
    k.projector_fx_fy_cx_cy = {50, 50, 32, 24};
    return k;
  }();
  return c;
}

LayoutRenderer& renderer() {
  static LayoutRenderer* r = [] {
    auto* x = new LayoutRenderer;
    std::string e;
    if (!x->open(config(), &e)) {
      // Without EGL the apply half cannot run; a target that silently skipped it would report
      // coverage it does not have.
      std::fprintf(stderr, "fuzz_plan: %s\n", e.c_str());
      std::abort();
    }
    return x;
  }();
  return *r;
}

bool internal_error(const std::string& e) {
  return e.find(bimproj_status_str(BIMPROJ_E_INTERNAL)) != std::string::npos;
}

std::vector<std::string> split_args(const uint8_t* p, size_t n) {
  std::vector<std::string> out;
  std::string cur;
  for (size_t i = 0; i < n; ++i) {
    if (p[i] == '\n') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(static_cast<char>(p[i]));
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const size_t hint_len = data[0];
  if (size < 1 + hint_len) return 0;
  const std::vector<std::string> args = split_args(data + 1, hint_len);
  const uint8_t* p = data + 1 + hint_len;
  const size_t n = size - 1 - hint_len;
  static const InputLimits limits = limits_from_config(config());
  static std::unique_ptr<Localizer> loc = make_localizer(config());

  auto plan = std::make_unique<bimproj::plan_t>();
  std::string why;
  if (!checked_decode(check_plan, p, n, limits, plan.get(), &why)) return 0;
  if (!validate_plan(*plan, &why)) return 0;

  // The work zone of an `align` attempt with this plan (daemon_commands.cpp cmd_align, daemon_jobs.cpp
  // start_alignment).
  AlignHint hint;
  if (parse_align_hint(args, &hint, &why)) {
    const double T_map_base[16] = {1, 0, 0, 0.5, 0, 1, 0, 0.5, 0, 0, 1, 0, 0, 0, 0, 1};
    AlignZone zone;
    if (build_align_zone(true, plan.get(), hint, config().align_hint_yaw_tolerance_rad, true, T_map_base, &zone,
                         &why)) {
      loc->set_zone(zone);
      // An empty local map: the attempt ends at the zone or at "no planes", never in libcore's guts.
      const AlignmentResult r = loc->align();
      if (internal_error(r.message)) {
        std::fprintf(stderr, "fuzz_plan: align: %s\n", r.message.c_str());
        __builtin_trap();
      }
      loc->set_zone(AlignZone{});
    }
  }

  // Each goal's layout as the daemon loads it before the first frame (daemon_outputs.cpp frame_for_current_pose).
  for (size_t g = 0; g < plan->goals.size() && g < 8; ++g) {
    size_t items = 0;
    std::vector<CheckOutline> outlines;
    std::string e;
    if (!renderer().set_goal_items(*plan, plan->goals[g].id, &items, &e, &outlines) && internal_error(e)) {
      std::fprintf(stderr, "fuzz_plan: goal %s: %s\n", plan->goals[g].id.c_str(), e.c_str());
      __builtin_trap();
    }
  }
  return 0;
}
