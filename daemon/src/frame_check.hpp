// SPDX-License-Identifier: Apache-2.0
// The daemon's side of the closed-loop camera check (libcore bimproj_camera_check_*,
// docs/camera-check.md, issue #9 item 5): the outlines the renderer got for the goal being
// served, one check camera image and the T_bim_projector of the lit frame it shows in; out
// comes a layout_check_t per outline. Pure computation on what it is handed, so it can run on
// the worker thread; the loop owns everything else.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include <bimproj/layout_check_t.hpp>

#include "backends.hpp"
#include "bimproj/bimproj.h"

namespace bimprojd {

/// One outline exactly as given to bimproj_renderer_add_outline, with its item's GUID.
struct CheckOutline {
  uint32_t item = 0;  ///< index in plan_t.items (the renderer's item id)
  std::string guid;
  double normal[3] = {0, 0, 1};
  std::vector<double> xyz;      ///< vertices, bim [m]
  std::vector<uint32_t> rings;  ///< ring starts
};

class FrameCheck {
 public:
  FrameCheck() = default;
  ~FrameCheck();
  FrameCheck(const FrameCheck&) = delete;
  FrameCheck& operator=(const FrameCheck&) = delete;

  /// The checker with its verdict limit [mm] and search half-length [px]. False with a message.
  /// `max_correction_mm` / `_deg`: libcore's limits on a refinement (larger ones are refused).
  bool open(double max_error_mm, double search_px, double max_correction_mm, double max_correction_deg,
            std::string* error);
  /// Checks `cam` (its K, distortion and mount) of a frame rendered at `T_bim_projector`
  /// for the outlines of the items not in `hidden`. `C` (may be null = none) is the projector
  /// correction the frame was rendered with (refinement.hpp): the frame's projector sits at
  /// T_bim_projector but the camera where the uncorrected one put it, T_bim_projector * C^-1 *
  /// T_projector_camera. Fills every field of `out` it knows (results, refinement, metrics);
  /// the caller sets the ids and times. False with a message when the check could not run (no
  /// calibration, nothing to check, a bad input).
  bool run(const CameraFrame& cam, const double T_bim_projector[16], const double* C,
           const std::vector<CheckOutline>& outlines, const std::set<uint32_t>& hidden, bimproj::layout_check_t* out,
           std::string* error);
  /// The last run's refined T_bim_projector in full precision (valid when out->refined).
  const double* refined_T() const { return refined_T_; }

 private:
  bool fail(bimproj_status st, const std::string& what, std::string* error) const;
  // The steps of run().
  bool load(const CameraFrame& cam, const double* C, const std::vector<CheckOutline>& outlines,
            const std::set<uint32_t>& hidden, bimproj::layout_check_t* out, std::string* error);
  bool read_outlines(bimproj::layout_check_t* out, std::string* error);
  void read_refinement(const double T[16], bimproj::layout_check_t* out);
  bimproj_camera_check* cc_ = nullptr;
  double max_error_mm_ = 2.0;
  double refined_T_[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

}  // namespace bimprojd
