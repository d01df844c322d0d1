// SPDX-License-Identifier: Apache-2.0
// C API of re-localisation: argument checks, copies in and out, error text on the handle;
// the algorithm lives in perception/relocalization.cpp.
#include <cmath>
#include <string>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "capi/site_map_handle.hpp"
#include "geometry/transform.hpp"
#include "perception/relocalization.hpp"

// The internal verdicts are passed out as the header's values: a drifting copy does not compile.
static_assert(bimproj::kRelocOk == int{BIMPROJ_RELOC_OK} &&
                  bimproj::kRelocDegenerate == int{BIMPROJ_RELOC_DEGENERATE} &&
                  bimproj::kRelocPoorFit == int{BIMPROJ_RELOC_POOR_FIT} &&
                  bimproj::kRelocNoData == int{BIMPROJ_RELOC_NO_DATA},
              "RelocOutcome drifted from bimproj_reloc_outcome");

struct bimproj_relocalizer : bimproj::HandleBase {
  bimproj::RelocalizationSettings settings;
  bimproj::SurfaceIndex index;
  bool ran = false;
  bimproj::RelocalizationResult result;
};

using bimproj::guarded;

namespace {

bimproj_status need_run(bimproj_relocalizer* h) {
  if (h->ran) return BIMPROJ_OK;
  return h->fail(BIMPROJ_E_STATE, "no re-localisation has run yet");
}

}  // namespace

extern "C" {

const char* bimproj_reloc_outcome_str(int outcome) {
  switch (outcome) {
    case BIMPROJ_RELOC_OK: return "ok";
    case BIMPROJ_RELOC_DEGENERATE: return "degenerate";
    case BIMPROJ_RELOC_POOR_FIT: return "poor_fit";
    case BIMPROJ_RELOC_NO_DATA: return "no_data";
    default: return nullptr;
  }
}

bimproj_status bimproj_relocalizer_new(bimproj_relocalizer** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    *out = new bimproj_relocalizer();
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
  return BIMPROJ_OK;
}

void bimproj_relocalizer_free(bimproj_relocalizer* rl) { delete rl; }

const char* bimproj_relocalizer_last_error(const bimproj_relocalizer* rl) {
  return rl ? rl->last_error.c_str() : "relocalizer handle is NULL";
}

bimproj_status bimproj_relocalizer_set_param(bimproj_relocalizer* rl, const char* name, double value) {
  if (!rl) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(rl, [&] {
    if (!name) return rl->fail(BIMPROJ_E_INVALID_ARGUMENT, "setting name is NULL");
    return rl->done(bimproj::set_setting(rl->settings.table(), name, value));
  });
}

bimproj_status bimproj_relocalizer_get_param(const bimproj_relocalizer* crl, const char* name, double* value) {
  if (!crl || !value) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);  // last_error is the only thing touched
  return guarded(rl, [&] {
    if (!name) return rl->fail(BIMPROJ_E_INVALID_ARGUMENT, "setting name is NULL");
    return rl->done(bimproj::get_setting(rl->settings.table(), name, value));
  });
}

bimproj_status bimproj_relocalizer_set_site_map(bimproj_relocalizer* rl, const bimproj_site_map* site) {
  if (!rl) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(rl, [&] {
    if (!site) return rl->fail(BIMPROJ_E_INVALID_ARGUMENT, "site map is NULL");
    rl->ran = false;
    bimproj::SurfaceIndex index;
    const bimproj::Error e = index.build(site->map, rl->settings.cell, rl->settings.max_gate);
    if (e) {
      rl->index = bimproj::SurfaceIndex();
      return rl->fail(e);
    }
    rl->index = std::move(index);
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_relocalizer_run(bimproj_relocalizer* rl, const float* points_base, size_t n,
                                       const double T_bim_base_prior[16], int* outcome) {
  if (!rl) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(rl, [&] {
    if (!T_bim_base_prior) return rl->fail(BIMPROJ_E_INVALID_ARGUMENT, "prior pose is NULL");
    if (!points_base && n > 0) return rl->fail(BIMPROJ_E_INVALID_ARGUMENT, "points are NULL");
    if (rl->index.empty()) return rl->fail(BIMPROJ_E_STATE, "no site map set (bimproj_relocalizer_set_site_map)");
    Eigen::Isometry3d prior;
    if (auto e = bimproj::transform_from_array(T_bim_base_prior, 1e-6, &prior)) return rl->fail(e);
    bimproj::RelocalizationResult r;
    if (auto e = bimproj::relocalize(rl->index, points_base, n, prior, rl->settings, &r)) return rl->fail(e);
    rl->result = std::move(r);
    rl->ran = true;
    if (outcome) *outcome = rl->result.outcome;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_relocalizer_verdict(const bimproj_relocalizer* crl, int* outcome, const char** reason) {
  if (!crl) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  if (outcome) *outcome = rl->result.outcome;
  if (reason) *reason = rl->result.reason.c_str();
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_transform(const bimproj_relocalizer* crl, double T_bim_base[16]) {
  if (!crl || !T_bim_base) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  if (rl->result.outcome != BIMPROJ_RELOC_OK)
    return rl->fail(BIMPROJ_E_STATE, "the last re-localisation did not pass its checks: " + rl->result.reason);
  bimproj::transform_to_array(rl->result.T_bim_base, T_bim_base);
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_estimate(const bimproj_relocalizer* crl, double T_bim_base[16]) {
  if (!crl || !T_bim_base) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  if (!rl->result.has_estimate) return rl->fail(BIMPROJ_E_STATE, "the last run has no estimate: " + rl->result.reason);
  bimproj::transform_to_array(rl->result.T_bim_base, T_bim_base);
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_covariance(const bimproj_relocalizer* crl, double cov[36], double eigenvalues[6]) {
  if (!crl || !cov) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) cov[6 * r + c] = rl->result.covariance(r, c);
  if (eigenvalues)
    for (int i = 0; i < 6; ++i) eigenvalues[i] = rl->result.eigenvalues[i];
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_degenerate_count(const bimproj_relocalizer* crl, size_t* count) {
  if (!crl || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  *count = rl->result.degenerate.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_degenerate_get(const bimproj_relocalizer* crl, size_t i, double direction[3],
                                                  int* kind) {
  if (!crl) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  if (i >= rl->result.degenerate.size()) return rl->fail(BIMPROJ_E_NOT_FOUND, "no such degenerate direction");
  const auto& d = rl->result.degenerate[i];
  if (direction)
    for (int a = 0; a < 3; ++a) direction[a] = d.direction[a];
  if (kind) *kind = d.kind;
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_metrics(const bimproj_relocalizer* crl, double* out, size_t cap, size_t* count) {
  if (!crl || (!out && cap > 0)) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  const auto& r = rl->result;
  const double m[BIMPROJ_RELOC_METRIC_COUNT] = {static_cast<double>(r.points_in),
                                                static_cast<double>(r.points_used),
                                                static_cast<double>(r.inliers),
                                                r.inlier_ratio,
                                                r.rms,
                                                static_cast<double>(r.iterations),
                                                r.time_s,
                                                r.prior_translation,
                                                r.prior_rotation,
                                                r.eigenvalues[0]};
  for (size_t i = 0; i < cap && i < BIMPROJ_RELOC_METRIC_COUNT; ++i) out[i] = m[i];
  if (count) *count = BIMPROJ_RELOC_METRIC_COUNT;
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_surface_count(const bimproj_relocalizer* crl, size_t* count) {
  if (!crl || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  *count = rl->result.surfaces.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_relocalizer_surface_get(const bimproj_relocalizer* crl, size_t i, size_t* surface_index,
                                               size_t* points, double* mean, double* rms, int* flagged) {
  if (!crl) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* rl = const_cast<bimproj_relocalizer*>(crl);
  if (auto s = need_run(rl)) return s;
  if (i >= rl->result.surfaces.size()) return rl->fail(BIMPROJ_E_NOT_FOUND, "no such surface residual");
  const auto& x = rl->result.surfaces[i];
  if (surface_index) *surface_index = x.surface_index;
  if (points) *points = x.points;
  if (mean) *mean = x.mean;
  if (rms) *rms = x.rms;
  if (flagged) *flagged = x.flagged ? 1 : 0;
  return BIMPROJ_OK;
}

}  // extern "C"
