// SPDX-License-Identifier: Apache-2.0
// Closed-loop camera check (DESIGN.md §4.6, issue #9 item 5): after a layout frame is lit, find
// each outline's light in the check camera's image, measure on its surface how far it is from
// where the BIM puts it, and refine T_bim_projector from every outline's measurements.
//
// Stages, each a function of camera_check.cpp:
//   sample_outlines   — points along every ring edge, on the surface, with the in-plane edge normal
//   find_stripes      — per sample, a profile across the predicted line in the image (cv::remap);
//                       the lit stripe's centre to a fraction of a pixel
//   back_project      — the stripe centre's camera ray onto the outline's plane (cv::undistortPoints)
//   fit_outline       — offset (2-D) and rotation in the surface plane, robust to stray light
//   refine_pose       — Gauss-Newton over the projector's 6 DoF from every outline's residuals,
//                       with the directions the measurements do not constrain left alone
//
// What the camera can see: it back-projects with T_bim_camera = T_bim_projector ·
// T_projector_camera, so it measures the light against the camera's own idea of where the wall
// is. Errors between the projector and the camera (projector lens or mount, renderer, display)
// show in full. An error of the whole head (camera and projector together, e.g. the
// re-localisation's) shows only as the parallax over the projector-camera baseline — a fraction
// baseline / distance of it — and is re-localisation's to catch (docs/camera-check.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"
#include "perception/settings_table.hpp"

namespace bimproj::check {

/// The check camera: OpenCV pinhole + k1 k2 p1 p2 k3, mounted at T_projector_camera.
struct CameraModel {
  int width = 0, height = 0;                        ///< [px]
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< [px], pixel centres at integer coordinates
  double dist[5] = {0, 0, 0, 0, 0};                 ///< k1, k2, p1, p2, k3
  Eigen::Isometry3d T_projector_camera = Eigen::Isometry3d::Identity();
};

/// Checks size, K layout, finiteness and rigidity; fills `out` only on success.
Error camera_from_arrays(int width, int height, const double* K, const double* dist, const double* T_projector_camera,
                         CameraModel* out);

/// One outline of a plan item on one base surface, as the renderer gets it.
struct CheckOutline {
  uint32_t item = 0;  ///< caller's item id (the renderer's)
  size_t index = 0;   ///< this outline's number among the item's outlines
  std::string guid;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, bim
  double offset = 0;                                  ///< normal . p = offset [m], p in bim
  std::vector<Eigen::Vector3d> vertices;              ///< closed rings concatenated, bim [m]
  std::vector<uint32_t> ring_start;                   ///< first vertex of each ring (>= 1 ring)
};

/// Validates an outline (finite, unit-able normal, rings of >= 3 vertices, on one plane within
/// 1 mm, not collinear); fills `out` only on success.
Error make_outline(uint32_t item, const char* guid, const double* normal, const double* vertices, size_t num_vertices,
                   const uint32_t* ring_start, size_t num_rings, CheckOutline* out);

struct CameraCheckSettings {
  // Sampling and detection
  double sample_step = 0.01;        ///< outline samples this far apart on the surface [m]
  double corner_margin = 0.01;      ///< no samples this close to a vertex, where two lines meet [m]
  double search_px = 12;            ///< profile half-length across the expected line [px]
  double min_contrast = 20;         ///< stripe peak above the profile's median [grey levels]
  double min_found_fraction = 0.5;  ///< of the samples in view, found ones at least (else not found)
  double min_samples = 8;           ///< found samples of an outline at least
  double min_in_view = 0.5;         ///< share of an outline's samples in the image at least (else not in view)
  double outlier_mm = 1.0;          ///< smallest robust gate on a sample's residual from its outline's fit [mm]
  // Verdict
  double max_error_mm = 2.0;  ///< an outline whose worst point is farther fails [mm]
  // Refinement
  double refine = 1;  ///< 1: refine T_bim_projector from all found outlines
  double refine_min_samples = 30;
  double iterations = 8;              ///< Gauss-Newton steps at most
  double max_direction_std_mm = 1.0;  ///< a pose direction whose 1-sigma at the surfaces is larger is left alone [mm]
  double noise_floor_mm = 0.1;        ///< residual RMS assumed at least this for that sigma [mm]
  double max_correction_m = 0.1;      ///< larger refinements are refused (a wrong match, not a small error) [m]
  double max_correction_deg = 3.0;

  std::vector<SettingEntry> table();
};

enum CheckOutcome { kCheckPassed = 0, kCheckFailed = 1, kCheckNotFound = 2, kCheckNotInView = 3 };

struct OutlineCheck {
  uint32_t item = 0;
  size_t index = 0;  ///< the outline's number among its item's
  std::string guid;
  int outcome = kCheckNotFound;
  std::string reason;  ///< why not passed; "" when passed
  Eigen::Vector3d axis_u = Eigen::Vector3d::Zero(), axis_v = Eigen::Vector3d::Zero();  ///< surface basis, bim
  double offset_mm[2] = {0, 0};  ///< light minus expected along axis_u, axis_v [mm]
  double rotation_deg = 0;       ///< light vs expected about the normal (counter-clockwise seen against it) [deg]
  double max_error_mm = 0;       ///< worst sample's distance from the expected line [mm]
  double rms_mm = 0;             ///< RMS of those distances [mm]
  size_t samples = 0, in_view = 0, found = 0, used = 0;
  /// Predicted at the refined pose: its inliers' worst and RMS residual across the line once the
  /// projector is where the refinement says [mm]; -1 when not refined or not measured.
  double refined_max_mm = -1, refined_rms_mm = -1;
};

/// A direction of the projector pose the measurements do not pin down: (translation [m],
/// rotation [rad] about the projector centre, bim frame), unit in translation-plus-lever-arm
/// units, and the 1-sigma it would have at the surfaces.
struct UnconstrainedDirection {
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
  double std_mm = 0;
};

struct CameraCheckResult {
  std::vector<OutlineCheck> outlines;
  size_t passed = 0, failed = 0, not_found = 0;
  double worst_error_mm = 0;                                          ///< over found outlines
  bool refined = false;                                               ///< a refined pose was computed
  std::string refine_reason;                                          ///< why not, or what was left alone
  bool observable = false;                                            ///< every pose direction was constrained
  Eigen::Isometry3d T_bim_projector = Eigen::Isometry3d::Identity();  ///< refined (the input when not refined)
  std::vector<UnconstrainedDirection> unconstrained;
  double rms_before_mm = 0, rms_after_mm = 0;  ///< of the refinement's samples [mm]
  double worst_after_mm = 0;                   ///< their worst residual at the refined pose [mm]
  double correction_m = 0, correction_deg = 0;
  double lever_arm_m = 0;  ///< RMS projector-to-sample distance: rotation's scale in the observability test
  size_t samples_used = 0;
  double time_s = 0;
};

/// Runs the check on a gray8 image (`stride` bytes per row) lit from `T_bim_projector`.
/// Outline problems are results (not found, failed); only bad arguments are errors, and then
/// `out` is untouched.
Error check_frame(const CameraModel& cam, const std::vector<CheckOutline>& outlines, const uint8_t* gray, int width,
                  int height, size_t stride, const Eigen::Isometry3d& T_bim_projector, const CameraCheckSettings& s,
                  CameraCheckResult* out);

}  // namespace bimproj::check
