// SPDX-License-Identifier: Apache-2.0
// bimproj_settings_describe: the settings tables of every component, as their setters see them.
#include <bimproj/bimproj.h>

#include <new>
#include <vector>

#include "check/camera_check.hpp"
#include "perception/alignment.hpp"
#include "perception/local_map.hpp"
#include "perception/plane_segmentation.hpp"
#include "perception/relocalization.hpp"
#include "planning/settings.hpp"

namespace {

using bimproj::SettingInfo;

static_assert(BIMPROJ_SETTING_REAL == 0 && BIMPROJ_SETTING_INTEGER == 1 && BIMPROJ_SETTING_OPTIONAL == 2,
              "SettingInfo::type uses these values");

// Built once per component: the tables are fixed at build time, and their defaults are those
// of a default-constructed settings struct, which is what a new handle holds.
const std::vector<SettingInfo>* table_of(int component) {
  switch (component) {
    case BIMPROJ_SETTINGS_ALIGNMENT: {
      static const auto t = bimproj::describe_table<bimproj::AlignmentSettings>();
      return &t;
    }
    case BIMPROJ_SETTINGS_RELOCALIZATION: {
      static const auto t = bimproj::describe_table<bimproj::RelocalizationSettings>();
      return &t;
    }
    case BIMPROJ_SETTINGS_LOCAL_MAP: {
      static const auto t = bimproj::describe_table<bimproj::LocalMapSettings>();
      return &t;
    }
    case BIMPROJ_SETTINGS_SEGMENTATION: {
      static const auto t = bimproj::describe_table<bimproj::PlaneSegmentationSettings>();
      return &t;
    }
    case BIMPROJ_SETTINGS_CAMERA_CHECK: {
      static const auto t = bimproj::describe_table<bimproj::check::CameraCheckSettings>();
      return &t;
    }
    case BIMPROJ_SETTINGS_PLANNING: return &bimproj::planning::describe_settings();
    default: return nullptr;
  }
}

// The first call builds the table, which allocates: no exception crosses the C API.
const std::vector<SettingInfo>* table(int component, bimproj_status* st) {
  try {
    const auto* t = table_of(component);
    *st = t ? BIMPROJ_OK : BIMPROJ_E_INVALID_ARGUMENT;
    return t;
  } catch (const std::bad_alloc&) { *st = BIMPROJ_E_NO_MEMORY; } catch (...) {
    *st = BIMPROJ_E_INTERNAL;
  }
  return nullptr;
}

}  // namespace

extern "C" {

bimproj_status bimproj_settings_count(int component, size_t* count) {
  bimproj_status st = BIMPROJ_OK;
  const auto* t = table(component, &st);
  if (!t) return st;
  if (!count) return BIMPROJ_E_INVALID_ARGUMENT;
  *count = t->size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_settings_describe(int component, size_t index, const char** name, int* type,
                                         double* default_value, double* min, double* max, const char** unit,
                                         const char** doc) {
  bimproj_status st = BIMPROJ_OK;
  const auto* t = table(component, &st);
  if (!t) return st;
  if (index >= t->size()) return BIMPROJ_E_NOT_FOUND;
  const SettingInfo& e = (*t)[index];
  if (name) *name = e.name;
  if (type) *type = e.type;
  if (default_value) *default_value = e.default_value;
  if (min) *min = e.min;
  if (max) *max = e.max;
  if (unit) *unit = e.unit;
  if (doc) *doc = e.doc;
  return BIMPROJ_OK;
}

}  // extern "C"
