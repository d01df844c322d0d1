// SPDX-License-Identifier: Apache-2.0
// bimprojd's rule for applying the camera check's refinement (daemon/src/refinement.*): what is
// applied, what is refused and why, and that the correction puts the frame where the check said.
#include <gtest/gtest.h>

#include <cmath>

#include "bimproj/bimproj.h"
#include "refinement.hpp"

namespace {

using bimprojd::ProjectorCorrection;

bimproj::layout_check_item_t failed_item(int32_t index, double predicted_mm) {
  bimproj::layout_check_item_t it{};
  it.item_index = index;
  it.guid = "item-" + std::to_string(index);
  it.outcome = bimproj::layout_check_item_t::OUTCOME_FAILED;
  it.measured = 1;
  it.max_error_mm = 3.0;
  it.predicted_mm = predicted_mm;
  return it;
}

bimproj::layout_check_t check_with(double worst_after_mm) {
  bimproj::layout_check_t m{};
  m.refined = 1;
  m.observable = 0;
  m.correction_m = 0.005;
  m.correction_deg = 0.2;
  m.worst_after_mm = worst_after_mm;
  m.items = {failed_item(0, 0.4), failed_item(1, 1.6)};
  m.num_items = 2;
  m.failed = 2;
  return m;
}

TEST(ProjectorCorrection, AppliesAWellConditionedRefinementAndReshowsOnlyWhatItPredictsRight) {
  const auto d = ProjectorCorrection::decide(check_with(0.8), 2.0);
  EXPECT_TRUE(d.apply) << d.note;
  EXPECT_EQ(d.note.rfind("applied: 5.0 mm / 0.200 deg", 0), 0u) << d.note;
  EXPECT_NE(d.note.find("left as they were"), std::string::npos) << d.note;  // not all directions constrained
  // Item 1 would still be 1.6 mm off: more than half the 2 mm limit, so it is blanked, not re-shown.
  EXPECT_EQ(d.reshow, (std::set<uint32_t>{0}));
}

TEST(ProjectorCorrection, RefusesWhatIsNotWellConditionedAndSaysWhy) {
  auto m = check_with(0.8);
  m.refined = 0;
  m.refine_reason = "only 12 usable samples; the refinement needs 30";
  auto d = ProjectorCorrection::decide(m, 2.0);
  EXPECT_FALSE(d.apply);
  EXPECT_NE(d.note.find("only 12 usable samples"), std::string::npos) << d.note;
  // A pose that leaves a sample 1.3 mm off does not explain the light: not a pose error.
  d = ProjectorCorrection::decide(check_with(1.3), 2.0);
  EXPECT_FALSE(d.apply);
  EXPECT_NE(d.note.find("1.30 mm off"), std::string::npos) << d.note;
  EXPECT_TRUE(d.reshow.empty());
  // No failed item predicted within half the limit: nothing to draw again.
  m = check_with(0.9);
  m.items = {failed_item(0, 1.2), failed_item(1, -1)};
  d = ProjectorCorrection::decide(m, 2.0);
  EXPECT_FALSE(d.apply);
  EXPECT_NE(d.note.find("no failed item"), std::string::npos) << d.note;
}

TEST(ProjectorCorrection, TheCorrectionPutsTheFrameAtTheRefinedPoseWhateverTheHeadDoesAfter) {
  ProjectorCorrection c;
  EXPECT_EQ(c.phase(), ProjectorCorrection::Phase::kNone);
  const int64_t e0 = c.epoch();
  double T_frame[16], T_ref[16], T_head2[16];
  const double x0[3] = {2.0, 1.0, 1.2}, r0[3] = {-1.5, 0.1, 0.7};
  const double x1[3] = {2.004, 1.001, 1.2}, r1[3] = {-1.5, 0.1, 0.7035};
  bimproj_transform_from_xyz_rpy(x0, r0, T_frame);
  bimproj_transform_from_xyz_rpy(x1, r1, T_ref);
  c.apply(T_frame, T_ref);
  EXPECT_EQ(c.phase(), ProjectorCorrection::Phase::kApplied);
  EXPECT_GT(c.epoch(), e0);
  double back[16];
  bimproj_transform_compose(T_frame, c.C(), back);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(back[i], T_ref[i], 1e-12) << i;
  // The head sways on: the same correction, in the projector frame, moves with it.
  const double x2[3] = {2.01, 0.99, 1.21}, r2[3] = {-1.49, 0.1, 0.69};
  bimproj_transform_from_xyz_rpy(x2, r2, T_head2);
  double a[16], ang = 0, dist = 0, t0[16];
  bimproj_transform_compose(T_head2, c.C(), a);
  bimproj_transform_inverse(T_frame, t0);
  double rel_truth[16], rel[16], inv2[16];
  bimproj_transform_compose(t0, T_ref, rel_truth);
  bimproj_transform_inverse(T_head2, inv2);
  bimproj_transform_compose(inv2, a, rel);
  ASSERT_EQ(bimproj_transform_distance(rel, rel_truth, &ang, &dist), BIMPROJ_OK);
  EXPECT_LT(dist, 1e-12);
  EXPECT_LT(ang, 1e-9);
  c.verified();
  EXPECT_EQ(c.phase(), ProjectorCorrection::Phase::kDone);
  // The goal's items loaded again: no correction, and frames drawn with the old one are told apart.
  const int64_t e1 = c.epoch();
  c.reset();
  EXPECT_EQ(c.phase(), ProjectorCorrection::Phase::kNone);
  EXPECT_GT(c.epoch(), e1);
  double I[16];
  bimproj_transform_identity(I);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(c.C()[i], I[i]);
}

}  // namespace
