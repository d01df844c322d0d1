// SPDX-License-Identifier: Apache-2.0
// C API of the closed-loop camera check: argument checks, copies in and out, error text on the
// handle; the algorithm lives in check/camera_check.cpp.
#include <string>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "check/camera_check.hpp"
#include "geometry/tolerances.hpp"
#include "geometry/transform.hpp"

// The internal outcomes are passed out as the header's values: a drifting copy does not compile.
static_assert(bimproj::check::kCheckPassed == int{BIMPROJ_CHECK_PASSED} &&
                  bimproj::check::kCheckFailed == int{BIMPROJ_CHECK_FAILED} &&
                  bimproj::check::kCheckNotFound == int{BIMPROJ_CHECK_NOT_FOUND} &&
                  bimproj::check::kCheckNotInView == int{BIMPROJ_CHECK_NOT_IN_VIEW},
              "CheckOutcome drifted from bimproj_check_outcome");

struct bimproj_camera_check : bimproj::HandleBase {
  bimproj::check::CameraCheckSettings settings;
  bool has_camera = false;
  bimproj::check::CameraModel camera;
  std::vector<bimproj::check::CheckOutline> outlines;
  bool ran = false;
  bimproj::check::CameraCheckResult result;
};

using bimproj::guarded;

namespace {

bimproj_status need_run(bimproj_camera_check* h) {
  if (h->ran) return BIMPROJ_OK;
  return h->fail(BIMPROJ_E_STATE, "no check has run since the camera or the outlines last changed");
}

bimproj_status need_outline(bimproj_camera_check* h, size_t i) {
  if (auto s = need_run(h)) return s;
  if (i >= h->result.outlines.size())
    return h->fail(BIMPROJ_E_NOT_FOUND, "no outline " + std::to_string(i) + " (the check has " +
                                            std::to_string(h->result.outlines.size()) + ")");
  return BIMPROJ_OK;
}

}  // namespace

extern "C" {

const char* bimproj_check_outcome_str(int outcome) {
  switch (outcome) {
    case BIMPROJ_CHECK_PASSED: return "passed";
    case BIMPROJ_CHECK_FAILED: return "failed";
    case BIMPROJ_CHECK_NOT_FOUND: return "not_found";
    case BIMPROJ_CHECK_NOT_IN_VIEW: return "not_in_view";
    default: return nullptr;
  }
}

bimproj_status bimproj_camera_check_new(bimproj_camera_check** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    *out = new bimproj_camera_check();
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
  return BIMPROJ_OK;
}

void bimproj_camera_check_free(bimproj_camera_check* cc) { delete cc; }

const char* bimproj_camera_check_last_error(const bimproj_camera_check* cc) {
  return cc ? cc->last_error.c_str() : "camera check handle is NULL";
}

bimproj_status bimproj_camera_check_set_param(bimproj_camera_check* cc, const char* name, double value) {
  if (!cc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(cc, [&] {
    if (!name) return cc->fail(BIMPROJ_E_INVALID_ARGUMENT, "setting name is NULL");
    return cc->done(bimproj::set_setting(cc->settings.table(), name, value));
  });
}

bimproj_status bimproj_camera_check_get_param(const bimproj_camera_check* ccc, const char* name, double* value) {
  if (!ccc || !value) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);  // last_error is the only thing touched
  return guarded(cc, [&] {
    if (!name) return cc->fail(BIMPROJ_E_INVALID_ARGUMENT, "setting name is NULL");
    return cc->done(bimproj::get_setting(cc->settings.table(), name, value));
  });
}

bimproj_status bimproj_camera_check_set_camera(bimproj_camera_check* cc, int width, int height, const double K[9],
                                               const double dist[5], const double T_projector_camera[16]) {
  if (!cc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(cc, [&] {
    bimproj::check::CameraModel cam;
    if (auto e = bimproj::check::camera_from_arrays(width, height, K, dist, T_projector_camera, &cam))
      return cc->fail(e);
    cc->camera = cam;
    cc->has_camera = true;
    cc->ran = false;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_camera_check_clear_outlines(bimproj_camera_check* cc) {
  if (!cc) return BIMPROJ_E_INVALID_ARGUMENT;
  cc->outlines.clear();
  cc->ran = false;
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_add_outline(bimproj_camera_check* cc, uint32_t item, const char* guid,
                                                const double normal[3], const double* vertices, size_t num_vertices,
                                                const uint32_t* ring_start, size_t num_rings) {
  if (!cc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(cc, [&] {
    bimproj::check::CheckOutline o;
    if (auto e = bimproj::check::make_outline(item, guid, normal, vertices, num_vertices, ring_start, num_rings, &o))
      return cc->fail(e.status, "outline of item " + std::to_string(item) + ": " + e.message);
    for (const auto& x : cc->outlines) o.index += x.item == item;
    cc->outlines.push_back(std::move(o));
    cc->ran = false;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_camera_check_run(bimproj_camera_check* cc, const uint8_t* gray, int width, int height,
                                        size_t stride, const double T_bim_projector[16], size_t* num_failed) {
  if (!cc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(cc, [&] {
    if (!cc->has_camera) return cc->fail(BIMPROJ_E_STATE, "no camera set (bimproj_camera_check_set_camera)");
    if (cc->outlines.empty()) return cc->fail(BIMPROJ_E_STATE, "no outlines added (bimproj_camera_check_add_outline)");
    if (!T_bim_projector) return cc->fail(BIMPROJ_E_INVALID_ARGUMENT, "T_bim_projector is NULL");
    Eigen::Isometry3d T;
    if (auto e = bimproj::transform_from_array(T_bim_projector, bimproj::kRigidTol, &T))
      return cc->fail(e.status, "T_bim_projector: " + e.message);
    bimproj::check::CameraCheckResult r;
    if (auto e = bimproj::check::check_frame(cc->camera, cc->outlines, gray, width, height,
                                             stride == 0 ? static_cast<size_t>(width > 0 ? width : 0) : stride, T,
                                             cc->settings, &r))
      return cc->fail(e);
    cc->result = std::move(r);
    cc->ran = true;
    if (num_failed) *num_failed = cc->result.failed + cc->result.not_found;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_camera_check_count(const bimproj_camera_check* ccc, size_t* count) {
  if (!ccc || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_run(cc)) return s;
  *count = cc->result.outlines.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_outline_get(const bimproj_camera_check* ccc, size_t i, uint32_t* item,
                                                size_t* outline, int* outcome, const char** guid, const char** reason) {
  if (!ccc) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_outline(cc, i)) return s;
  const auto& o = cc->result.outlines[i];
  if (item) *item = o.item;
  if (outline) *outline = o.index;
  if (outcome) *outcome = o.outcome;
  if (guid) *guid = o.guid.c_str();
  if (reason) *reason = o.reason.c_str();
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_outline_offset(const bimproj_camera_check* ccc, size_t i, double offset_mm[2],
                                                   double* rotation_deg, double* max_error_mm, double* rms_mm) {
  if (!ccc) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_outline(cc, i)) return s;
  const auto& o = cc->result.outlines[i];
  if (o.outcome != BIMPROJ_CHECK_PASSED && o.outcome != BIMPROJ_CHECK_FAILED)
    return cc->fail(BIMPROJ_E_STATE, "outline " + std::to_string(i) + " was not measured: " + o.reason);
  if (offset_mm) offset_mm[0] = o.offset_mm[0], offset_mm[1] = o.offset_mm[1];
  if (rotation_deg) *rotation_deg = o.rotation_deg;
  if (max_error_mm) *max_error_mm = o.max_error_mm;
  if (rms_mm) *rms_mm = o.rms_mm;
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_outline_axes(const bimproj_camera_check* ccc, size_t i, double axis_u[3],
                                                 double axis_v[3]) {
  if (!ccc) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_outline(cc, i)) return s;
  const auto& o = cc->result.outlines[i];
  for (int a = 0; a < 3; ++a) {
    if (axis_u) axis_u[a] = o.axis_u[a];
    if (axis_v) axis_v[a] = o.axis_v[a];
  }
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_outline_samples(const bimproj_camera_check* ccc, size_t i, size_t* samples,
                                                    size_t* in_view, size_t* found, size_t* used) {
  if (!ccc) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_outline(cc, i)) return s;
  const auto& o = cc->result.outlines[i];
  if (samples) *samples = o.samples;
  if (in_view) *in_view = o.in_view;
  if (found) *found = o.found;
  if (used) *used = o.used;
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_outline_refined(const bimproj_camera_check* ccc, size_t i, double* max_error_mm,
                                                    double* rms_mm) {
  if (!ccc) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_outline(cc, i)) return s;
  const auto& o = cc->result.outlines[i];
  if (!cc->result.refined) return cc->fail(BIMPROJ_E_STATE, "no refined pose: " + cc->result.refine_reason);
  if (o.refined_max_mm < 0)
    return cc->fail(BIMPROJ_E_STATE,
                    "outline " + std::to_string(i) + " was not measured, so the refinement predicts nothing for it");
  if (max_error_mm) *max_error_mm = o.refined_max_mm;
  if (rms_mm) *rms_mm = o.refined_rms_mm;
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_refined(const bimproj_camera_check* ccc, double T_bim_projector[16],
                                            int* observable, const char** reason) {
  if (!ccc) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_run(cc)) return s;
  const auto& r = cc->result;
  if (reason) *reason = r.refine_reason.c_str();
  if (observable) *observable = r.observable ? 1 : 0;
  if (!r.refined) return cc->fail(BIMPROJ_E_STATE, "no refined pose: " + r.refine_reason);
  if (T_bim_projector) bimproj::transform_to_array(r.T_bim_projector, T_bim_projector);
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_unconstrained_count(const bimproj_camera_check* ccc, size_t* count) {
  if (!ccc || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_run(cc)) return s;
  *count = cc->result.unconstrained.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_unconstrained_get(const bimproj_camera_check* ccc, size_t i, double twist[6],
                                                      double* std_mm) {
  if (!ccc) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_run(cc)) return s;
  if (i >= cc->result.unconstrained.size()) return cc->fail(BIMPROJ_E_NOT_FOUND, "no such unconstrained direction");
  const auto& u = cc->result.unconstrained[i];
  if (twist)
    for (int k = 0; k < 6; ++k) twist[k] = u.twist[k];
  if (std_mm) *std_mm = u.std_mm;
  return BIMPROJ_OK;
}

bimproj_status bimproj_camera_check_metrics(const bimproj_camera_check* ccc, double* out, size_t cap, size_t* count) {
  if (!ccc || (!out && cap > 0)) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* cc = const_cast<bimproj_camera_check*>(ccc);
  if (auto s = need_run(cc)) return s;
  const auto& r = cc->result;
  const double m[BIMPROJ_CHECK_METRIC_COUNT] = {static_cast<double>(r.passed),
                                                static_cast<double>(r.failed),
                                                static_cast<double>(r.not_found),
                                                r.worst_error_mm,
                                                r.rms_before_mm,
                                                r.rms_after_mm,
                                                r.correction_m,
                                                r.correction_deg,
                                                static_cast<double>(r.samples_used),
                                                r.lever_arm_m,
                                                r.time_s,
                                                r.refined ? r.worst_after_mm : 0.0};
  for (size_t i = 0; i < cap && i < BIMPROJ_CHECK_METRIC_COUNT; ++i) out[i] = m[i];
  if (count) *count = BIMPROJ_CHECK_METRIC_COUNT;
  return BIMPROJ_OK;
}

}  // extern "C"
