// SPDX-License-Identifier: Apache-2.0
// Named numeric settings: the C API sets and reads them by name, so settings can grow
// without changing a struct across the ABI. A component's table (its settings struct's table())
// is the one home of each setting's name, range, type and unit; the default is the struct's
// member initialiser, read from a default-constructed struct. bimproj_settings_describe
// (capi/settings_capi.cpp) publishes the same tables, so the daemon's config parser, Python and
// the tests read them instead of copying numbers (issue #15 point 4).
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
  double min, max;        ///< inclusive range
  bool integer;           ///< must be a whole number
  const char* unit = "";  ///< "m", "rad", "m^2", ... ; "" = a count, a ratio or a flag
  const char* doc = "";   ///< one line: what the setting decides
};

/// What bimproj_settings_describe reports of one setting (every string static).
struct SettingInfo {
  const char* name;
  int type;  ///< bimproj_setting_type
  double default_value, min, max;
  const char* unit;
  const char* doc;
};

/// The description of a settings struct's table, defaults read from a default-constructed one.
template <class Settings>
std::vector<SettingInfo> describe_table() {
  Settings s;
  std::vector<SettingInfo> out;
  for (const auto& e : s.table()) out.push_back({e.name, e.integer ? 1 : 0, *e.value, e.min, e.max, e.unit, e.doc});
  return out;
}

inline Error set_setting(const std::vector<SettingEntry>& table, const char* name, double v) {
  for (const auto& e : table) {
    if (std::strcmp(e.name, name) != 0) continue;
    if (!std::isfinite(v)) return make_error(BIMPROJ_E_NOT_FINITE, std::string("setting ") + name + " must be finite");
    if (v < e.min || v > e.max)
      return make_error(BIMPROJ_E_OUT_OF_RANGE, std::string("setting ") + name + " = " + std::to_string(v) +
                                                    " outside [" + std::to_string(e.min) + ", " +
                                                    std::to_string(e.max) + "]");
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
