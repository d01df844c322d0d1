// SPDX-License-Identifier: Apache-2.0
#include "log.hpp"

#include <time.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <string>

namespace bimprojd {

void logf(const char* level, const char* fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  // Log lines carry text from the bus (verbs, key ids, goal and site ids): a newline there would
  // start a new journal line with a priority prefix of the sender's choosing ("\n<0>..."), so
  // every control byte is written as \xNN and one call is always exactly one line.
  std::string out;
  out.reserve(std::strlen(msg) + 16);
  for (const char* p = msg; *p; ++p) {
    const unsigned char ch = static_cast<unsigned char>(*p);
    if (ch < 0x20 || ch == 0x7f) {
      char esc[5];
      std::snprintf(esc, sizeof esc, "\\x%02x", ch);
      out += esc;
    } else {
      out += static_cast<char>(ch);
    }
  }
  std::fprintf(stderr, "%sbimprojd: %s\n", level, out.c_str());
}

int64_t mono_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

int64_t wall_us() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

}  // namespace bimprojd
