// SPDX-License-Identifier: Apache-2.0
// Named numeric settings: the C API sets and reads them by name, so settings can grow
// without changing a struct across the ABI. Each entry has its documented range.
#pragma once

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace bimproj {

struct SettingEntry {
  const char* name;
  double* value;
  double min, max;   ///< inclusive range
  bool integer;      ///< must be a whole number
};

inline Error set_setting(const std::vector<SettingEntry>& table, const char* name, double v) {
  for (const auto& e : table) {
    if (std::strcmp(e.name, name) != 0) continue;
    if (!std::isfinite(v)) return make_error(BIMPROJ_E_NOT_FINITE, std::string("setting ") + name + " must be finite");
    if (v < e.min || v > e.max)
      return make_error(BIMPROJ_E_OUT_OF_RANGE, std::string("setting ") + name + " = " + std::to_string(v) +
                                                    " outside [" + std::to_string(e.min) + ", " + std::to_string(e.max) + "]");
    if (e.integer && v != std::floor(v))
      return make_error(BIMPROJ_E_OUT_OF_RANGE, std::string("setting ") + name + " must be a whole number");
    *e.value = v;
    return Error::ok();
  }
  return make_error(BIMPROJ_E_NOT_FOUND, std::string("unknown setting \"") + name + "\"");
}

inline Error get_setting(const std::vector<SettingEntry>& table, const char* name, double* v) {
  for (const auto& e : table)
    if (std::strcmp(e.name, name) == 0) {
      *v = *e.value;
      return Error::ok();
    }
  return make_error(BIMPROJ_E_NOT_FOUND, std::string("unknown setting \"") + name + "\"");
}

}  // namespace bimproj
