// SPDX-License-Identifier: Apache-2.0
// bimprojd's journal lines and clocks, shared by every unit of the service (daemon*.cpp).
#pragma once

#include <cstdint>

namespace bimprojd {

/// One line per event on stderr with a syslog level prefix (SD_INFO, ...) that journald
/// understands. Control bytes in the text are written as \xNN: log lines carry text from the bus.
void logf(const char* level, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

/// CLOCK_MONOTONIC [us]: rate limits and durations.
int64_t mono_us();
/// CLOCK_REALTIME [us]: the command authenticator's replay window.
int64_t wall_us();

}  // namespace bimprojd
