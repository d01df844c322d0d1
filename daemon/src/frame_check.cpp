// SPDX-License-Identifier: Apache-2.0
#include "frame_check.hpp"

#include <algorithm>

namespace bimprojd {
namespace {

void to_pose(const double T[16], bimproj::pose3d_t* p) {
  if (bimproj_transform_to_quaternion(T, p->position, p->orientation) != BIMPROJ_OK) {
    p->position[0] = p->position[1] = p->position[2] = 0;
    p->orientation[0] = 1, p->orientation[1] = p->orientation[2] = p->orientation[3] = 0;
  }
}

}  // namespace

FrameCheck::~FrameCheck() { bimproj_camera_check_free(cc_); }

bool FrameCheck::fail(bimproj_status st, const std::string& what, std::string* error) const {
  *error = what + ": " + bimproj_status_str(st);
  const char* m = cc_ ? bimproj_camera_check_last_error(cc_) : "";
  if (m && *m) *error += std::string(" (") + m + ")";
  return false;
}

bool FrameCheck::open(double max_error_mm, double search_px, double max_correction_mm, double max_correction_deg,
                      std::string* error) {
  bimproj_status st = bimproj_camera_check_new(&cc_);
  if (st != BIMPROJ_OK) return fail(st, "camera check", error);
  if ((st = bimproj_camera_check_set_param(cc_, "max_error_mm", max_error_mm)) != BIMPROJ_OK)
    return fail(st, "check.max_error_mm", error);
  if ((st = bimproj_camera_check_set_param(cc_, "search_px", search_px)) != BIMPROJ_OK)
    return fail(st, "check.search_px", error);
  if ((st = bimproj_camera_check_set_param(cc_, "max_correction_m", 1e-3 * max_correction_mm)) != BIMPROJ_OK)
    return fail(st, "check.refine_max_mm", error);
  if ((st = bimproj_camera_check_set_param(cc_, "max_correction_deg", max_correction_deg)) != BIMPROJ_OK)
    return fail(st, "check.refine_max_deg", error);
  max_error_mm_ = max_error_mm;
  return true;
}

bool FrameCheck::run(const CameraFrame& cam, const double T[16], const double* C,
                     const std::vector<CheckOutline>& outlines, const std::set<uint32_t>& hidden,
                     bimproj::layout_check_t* out, std::string* error) {
  // An uncalibrated camera would place the light wherever its guessed lens says: no figure
  // from it could be trusted, so there is none.
  if (!cam.has_intrinsics) {
    *error = "the check camera has no intrinsics (not calibrated)";
    return false;
  }
  if (!cam.has_T_projector_camera) {
    *error = "the check camera's mount T_projector_camera is unknown";
    return false;
  }
  if (!load(cam, C, outlines, hidden, out, error)) return false;
  size_t num_failed = 0;
  bimproj_status st = bimproj_camera_check_run(cc_, cam.gray.data(), cam.width, cam.height, 0, T, &num_failed);
  if (st != BIMPROJ_OK) return fail(st, "camera check", error);

  to_pose(T, &out->T_bim_projector);
  out->threshold_mm = max_error_mm_;
  if (!read_outlines(out, error)) return false;
  read_refinement(T, out);
  return true;
}

// The camera's model (at the frame's correction) and the outlines still lit, into the check.
bool FrameCheck::load(const CameraFrame& cam, const double* C, const std::vector<CheckOutline>& outlines,
                      const std::set<uint32_t>& hidden, bimproj::layout_check_t* out, std::string* error) {
  // A corrected frame leaves from the corrected projector, but the camera did not move: relative
  // to the frame's pose it sits at C^-1 * T_projector_camera.
  double T_pc[16], C_inv[16];
  std::copy(cam.T_projector_camera, cam.T_projector_camera + 16, T_pc);
  double I[16];
  bimproj_transform_identity(I);
  const double* Cc = C ? C : I;
  if (C) {
    bimproj_transform_inverse(C, C_inv);
    bimproj_transform_compose(C_inv, cam.T_projector_camera, T_pc);
  }
  out->frame_corrected = C ? 1 : 0;
  to_pose(Cc, &out->T_projector_correction);
  bimproj_status st = bimproj_camera_check_set_camera(cc_, cam.width, cam.height, cam.K, cam.distortion, T_pc);
  if (st != BIMPROJ_OK) return fail(st, "check camera model", error);
  if ((st = bimproj_camera_check_clear_outlines(cc_)) != BIMPROJ_OK) return fail(st, "clearing the check", error);
  size_t added = 0;
  for (const CheckOutline& o : outlines) {
    if (hidden.count(o.item)) continue;  // blanked: there is no light of it to look for
    st = bimproj_camera_check_add_outline(cc_, o.item, o.guid.c_str(), o.normal, o.xyz.data(), o.xyz.size() / 3,
                                          o.rings.data(), o.rings.size());
    if (st != BIMPROJ_OK) return fail(st, "outline of item " + o.guid, error);
    ++added;
  }
  if (!added) {
    *error = "no visible outline to check";
    return false;
  }
  return true;
}

// Each outline's verdict, offset, samples and predicted error after refinement, and the counts.
bool FrameCheck::read_outlines(bimproj::layout_check_t* out, std::string* error) {
  bimproj_status st = BIMPROJ_OK;
  size_t n = 0;
  bimproj_camera_check_count(cc_, &n);
  out->items.clear();
  out->passed = out->failed = out->not_found = 0;
  out->worst_error_mm = -1;
  for (size_t i = 0; i < n; ++i) {
    bimproj::layout_check_item_t it{};
    uint32_t item = 0;
    size_t outline = 0;
    int outcome = 0;
    const char* guid = "";
    const char* reason = "";
    if ((st = bimproj_camera_check_outline_get(cc_, i, &item, &outline, &outcome, &guid, &reason)) != BIMPROJ_OK)
      return fail(st, "check result", error);
    it.item_index = static_cast<int32_t>(item);
    it.guid = guid ? guid : "";
    it.outline_index = static_cast<int32_t>(outline);
    it.outcome = static_cast<int8_t>(outcome);
    it.reason = std::string(reason ? reason : "").substr(0, 500);
    double off[2], rot = 0, mx = 0, rms = 0;
    if (bimproj_camera_check_outline_offset(cc_, i, off, &rot, &mx, &rms) == BIMPROJ_OK) {
      it.measured = 1;
      it.offset_mm[0] = off[0], it.offset_mm[1] = off[1];
      it.rotation_deg = rot;
      it.max_error_mm = mx;
      it.rms_mm = rms;
      bimproj_camera_check_outline_axes(cc_, i, it.axis_u, it.axis_v);
      out->worst_error_mm = std::max(out->worst_error_mm, mx);
    }
    size_t samples = 0, in_view = 0, found = 0, used = 0;
    bimproj_camera_check_outline_samples(cc_, i, &samples, &in_view, &found, &used);
    it.samples_used = static_cast<int32_t>(used);
    double pred = -1;
    it.predicted_mm = bimproj_camera_check_outline_refined(cc_, i, &pred, nullptr) == BIMPROJ_OK ? pred : -1;
    if (outcome == BIMPROJ_CHECK_PASSED) ++out->passed;
    else if (outcome == BIMPROJ_CHECK_FAILED) ++out->failed;
    else ++out->not_found;
    out->items.push_back(std::move(it));
  }
  out->num_items = static_cast<int32_t>(out->items.size());
  return true;
}

// The refined projector pose, what it leaves unconstrained, and the check's metrics.
void FrameCheck::read_refinement(const double T[16], bimproj::layout_check_t* out) {
  bimproj_status st = BIMPROJ_OK;
  double R[16];
  int observable = 0;
  const char* why = "";
  st = bimproj_camera_check_refined(cc_, R, &observable, &why);
  out->refined = st == BIMPROJ_OK ? 1 : 0;
  if (out->refined) std::copy(R, R + 16, refined_T_);
  out->observable = static_cast<int8_t>(observable);
  out->refine_reason = std::string(why ? why : "").substr(0, 500);
  to_pose(out->refined ? R : T, &out->T_bim_projector_refined);
  size_t nu = 0;
  bimproj_camera_check_unconstrained_count(cc_, &nu);
  out->unconstrained.clear();
  for (size_t i = 0; i < nu; ++i) {
    std::vector<double> tw(6, 0.0);
    double sd = 0;
    if (bimproj_camera_check_unconstrained_get(cc_, i, tw.data(), &sd) == BIMPROJ_OK) out->unconstrained.push_back(tw);
  }
  out->num_unconstrained = static_cast<int32_t>(out->unconstrained.size());
  double m[BIMPROJ_CHECK_METRIC_COUNT] = {0};
  bimproj_camera_check_metrics(cc_, m, BIMPROJ_CHECK_METRIC_COUNT, nullptr);
  out->correction_m = out->refined ? m[BIMPROJ_CHECK_METRIC_CORRECTION_M] : 0;
  out->correction_deg = out->refined ? m[BIMPROJ_CHECK_METRIC_CORRECTION_DEG] : 0;
  out->rms_before_mm = m[BIMPROJ_CHECK_METRIC_RMS_BEFORE];
  out->rms_after_mm = m[BIMPROJ_CHECK_METRIC_RMS_AFTER];
  out->check_time = m[BIMPROJ_CHECK_METRIC_TIME];
  out->worst_after_mm = out->refined ? m[BIMPROJ_CHECK_METRIC_WORST_AFTER] : 0;
}

}  // namespace bimprojd
