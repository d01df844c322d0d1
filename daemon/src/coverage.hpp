// SPDX-License-Identifier: Apache-2.0
// The coverage rule made visible (DESIGN.md §4.3): what the local map has against what
// align.auto_* wants, for STATUS, ALIGNMENT and the log, so an operator sees why the robot waits.
#pragma once

#include <cstdint>
#include <string>

#include <bimproj/coverage_t.hpp>

#include "config.hpp"
#include "localizer.hpp"

namespace bimprojd {

/// The wire form of a check at message time `utime` (0 = never checked: all zero).
bimproj::coverage_t coverage_to_wire(const Coverage& c, const Config& cfg, int64_t utime);

/// One log line: "walls 2/3 (>= 1.0 m^2, 4.2 m^2), widest pair 12/30 deg, floor yes, fill 40%/off: <missing>".
std::string coverage_summary(const Coverage& c, const Config& cfg);

}  // namespace bimprojd
