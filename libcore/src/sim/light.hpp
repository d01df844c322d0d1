// SPDX-License-Identifier: Apache-2.0
// What a camera on the projector head sees of the projected light. For each camera pixel a ray
// goes to the true surface; the hit point is looked up in the projector image through the TRUE
// projector pose and intrinsics (the pose the daemon only estimates). OpenCV pinhole conventions:
// x right, y down, z forward; pixel (u, v) integer coordinates are pixel centres.
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "sim/bvh.hpp"

namespace bimproj::sim {

struct Pinhole {
  int width = 0, height = 0;                        ///< [px]
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< intrinsics [px]
  double distortion[5] = {0, 0, 0, 0, 0};           ///< k1, k2, p1, p2, k3 (OpenCV)
};

/// Largest supersampling factor n (n x n rays per camera pixel): a guard on the cost of a frame,
/// 256 rays a pixel (the messages spell the value).
constexpr int kMaxSupersample = 16;

struct LightSettings {
  int supersample = 3;       ///< n x n rays per camera pixel, averaged (a pixel integrates area) [1]
  double ambient = 0.05;     ///< camera value of an unlit surface [0, 1]
  bool shadows = true;       ///< a point the projector cannot see stays dark (camera and projector are apart)
  double shadow_tol = 2e-3;  ///< a shadow ray may stop this short of the point and still light it [m]
};

struct LightOutputs {
  float* image = nullptr;          ///< required: width*height values in [0, 1], row-major
  double* hit_points = nullptr;    ///< optional: width*height*3, world hit at the pixel centre (NaN: none) [m]
  uint32_t* elements = nullptr;    ///< optional: width*height element index at the pixel centre
  double* projector_uv = nullptr;  ///< optional: width*height*2 projector pixel of that hit (NaN: outside/shadow)
};

Error pinhole_validate(const Pinhole& p, bool allow_distortion);

/// Projector pixel of a point in the projector frame (with lens distortion). False when behind.
bool project_point(const Pinhole& p, const Eigen::Vector3d& x_projector, Eigen::Vector2d* uv);

/// The ideal normalised coordinates (x/z, y/z) whose ray the lens sends to pixel (u, v): the
/// inverse of project_point by Newton's method. False where it does not converge or the model
/// folds over (no unique ray).
bool unproject_pixel(const Pinhole& p, double u, double v, Eigen::Vector2d* xy);

/// Every pixel corner of `p` has a unique ray (what a camera with distortion needs), else an error.
Error pinhole_check_invertible(const Pinhole& p);

/// Renders the camera view; the camera may have lens distortion too (its rays come from the
/// exact inverse at every pixel corner, bilinear inside a pixel, where the lens model is smooth;
/// the geometry outputs use the exact ray of the pixel centre). `projector_image` is gray8,
/// projector.width*height bytes, row-major.
Error render_light(const TriangleBvh& bvh, const Eigen::Isometry3d& T_world_projector, const Pinhole& projector,
                   const uint8_t* projector_image, const Eigen::Isometry3d& T_projector_camera, const Pinhole& camera,
                   const LightSettings& settings, const LightOutputs& out);

}  // namespace bimproj::sim
