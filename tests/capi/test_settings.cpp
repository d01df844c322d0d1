// SPDX-License-Identifier: Apache-2.0
// bimproj_settings_describe: each component's table is the one its setter validates against.
#include <gtest/gtest.h>

#include <bimproj/bimproj.h>

#include <cmath>
#include <string>

namespace {

struct Row {
  const char* name = nullptr;
  int type = -1;
  double def = 0, min = 0, max = 0;
  const char* unit = nullptr;
  const char* doc = nullptr;
};

Row row(int component, size_t i) {
  Row r;
  EXPECT_EQ(bimproj_settings_describe(component, i, &r.name, &r.type, &r.def, &r.min, &r.max, &r.unit, &r.doc),
            BIMPROJ_OK);
  return r;
}

bool find(int component, const std::string& name, Row* out) {
  size_t n = 0;
  if (bimproj_settings_count(component, &n) != BIMPROJ_OK) return false;
  for (size_t i = 0; i < n; ++i)
    if ((*out = row(component, i)).name == name) return true;
  return false;
}

}  // namespace

TEST(Settings, DescribeArguments) {
  size_t n = 0;
  EXPECT_EQ(bimproj_settings_count(6, &n), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_settings_count(-1, &n), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_settings_count(BIMPROJ_SETTINGS_ALIGNMENT, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_settings_count(BIMPROJ_SETTINGS_ALIGNMENT, &n), BIMPROJ_OK);
  EXPECT_EQ(bimproj_settings_describe(BIMPROJ_SETTINGS_ALIGNMENT, n, nullptr, nullptr, nullptr, nullptr, nullptr,
                                      nullptr, nullptr),
            BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_settings_describe(BIMPROJ_SETTINGS_ALIGNMENT, 0, nullptr, nullptr, nullptr, nullptr, nullptr,
                                      nullptr, nullptr),
            BIMPROJ_OK);  // every output may be NULL
  size_t planning = 0;
  ASSERT_EQ(bimproj_settings_count(BIMPROJ_SETTINGS_PLANNING, &planning), BIMPROJ_OK);
  EXPECT_EQ(planning, bimproj_plan_settings_count());
}

// A new handle holds each table default, accepts each bound and refuses just past it.
TEST(Settings, AlignmentSetterUsesTheTable) {
  bimproj_alignment* al = nullptr;
  ASSERT_EQ(bimproj_alignment_new(&al), BIMPROJ_OK);
  size_t n = 0;
  ASSERT_EQ(bimproj_settings_count(BIMPROJ_SETTINGS_ALIGNMENT, &n), BIMPROJ_OK);
  ASSERT_GE(n, 31u);
  for (size_t i = 0; i < n; ++i) {
    const Row r = row(BIMPROJ_SETTINGS_ALIGNMENT, i);
    SCOPED_TRACE(r.name);
    EXPECT_TRUE(r.doc && *r.doc);
    double v = -1;
    ASSERT_EQ(bimproj_alignment_get_param(al, r.name, &v), BIMPROJ_OK);
    EXPECT_EQ(v, r.def);
    EXPECT_EQ(bimproj_alignment_set_param(al, r.name, r.max), BIMPROJ_OK);
    EXPECT_EQ(bimproj_alignment_set_param(al, r.name, r.max + std::max(1.0, std::fabs(r.max)) * 1e-3),
              BIMPROJ_E_OUT_OF_RANGE);
    EXPECT_EQ(bimproj_alignment_set_param(al, r.name, r.min), BIMPROJ_OK);
    EXPECT_EQ(bimproj_alignment_set_param(al, r.name, r.def), BIMPROJ_OK);
  }
  bimproj_alignment_free(al);
}

TEST(Settings, PlanningCountsAreIntegers) {
  Row r;
  ASSERT_TRUE(find(BIMPROJ_SETTINGS_PLANNING, "los_points", &r));
  EXPECT_EQ(r.type, BIMPROJ_SETTING_INTEGER);
  EXPECT_EQ(r.def, 16);
  ASSERT_TRUE(find(BIMPROJ_SETTINGS_PLANNING, "floor_z", &r));
  EXPECT_EQ(r.type, BIMPROJ_SETTING_OPTIONAL);
  EXPECT_TRUE(std::isnan(r.def));
  bimproj_plan_settings* st = nullptr;
  ASSERT_EQ(bimproj_plan_settings_new(&st), BIMPROJ_OK);
  EXPECT_EQ(bimproj_plan_settings_set(st, "los_points", 16.5), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_NE(std::string(bimproj_plan_settings_last_error(st)).find("whole number"), std::string::npos);
  double v = 0;
  ASSERT_EQ(bimproj_plan_settings_get(st, "los_points", &v), BIMPROJ_OK);
  EXPECT_EQ(v, 16);  // a failed set changes nothing
  EXPECT_EQ(bimproj_plan_settings_set(st, "los_points", 17), BIMPROJ_OK);
  EXPECT_EQ(bimproj_plan_settings_set(st, "max_samples", 1000.5), BIMPROJ_E_OUT_OF_RANGE);
  bimproj_plan_settings_free(st);
}
