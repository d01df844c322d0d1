// SPDX-License-Identifier: Apache-2.0
// camera.backend = lcm: the check camera as CAMERA_FRAME messages (the sim's camera model).
// The same Camera interface as v4l2; the frames arrive on the daemon's LCM fd, so this back
// end has none of its own. Network input: walked before decoding (wire_check), then every
// value checked, and a bad message never replaces a good frame (DESIGN.md §5).
#include <bimproj/camera_frame_t.hpp>
#include <bimproj/channels.hpp>
#include <cmath>
#include <cstring>
#include <lcm/lcm-cpp.hpp>

#include "backends.hpp"
#include "bimproj/bimproj.h"
#include "config.hpp"
#include "wire_check.hpp"

namespace bimprojd {
namespace {

bool finite_all(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

class LcmCamera final : public Camera {
 public:
  // `lcm` must outlive the camera (the daemon declares it first).
  LcmCamera(const Config& c, lcm::LCM* lcm, RejectFn reject)
      : lcm_(lcm), limits_(limits_from_config(c)), reject_(std::move(reject)) {
    // camera.T_projector_camera in the config is the daemon's own calibration of the mount and
    // replaces the one the message carries (the sim's truth): a test can so give the daemon a
    // belief about projector and camera that differs from the sim's.
    if (c.camera_T_projector_camera_known) {
      const auto& x = c.camera_T_projector_camera_xyzrpy;
      const double xyz[3] = {x[0], x[1], x[2]}, rpy[3] = {x[3], x[4], x[5]};
      mount_override_ = bimproj_transform_from_xyz_rpy(xyz, rpy, mount_) == BIMPROJ_OK;
    }
    sub_ = lcm->subscribe(bimproj::channels::for_robot(c.lcm_robot_id).CAMERA_FRAME, &LcmCamera::on_frame, this);
    sub_->setQueueCapacity(2);  // only the newest frame matters
  }
  ~LcmCamera() override { lcm_->unsubscribe(sub_); }
  const char* name() const override { return "lcm"; }

 private:
  void on_frame(const lcm::ReceiveBuffer* rb, const std::string& channel) {
    bimproj::camera_frame_t m{};
    std::string why;
    if (!checked_decode(check_camera_frame, rb->data, rb->data_size, limits_, &m, &why) || !take(m, &why)) {
      if (reject_) reject_(channel, why);
    }
  }

  bool take(const bimproj::camera_frame_t& m, std::string* why) {
    if (m.width < 1 || m.height < 1 || int64_t(m.width) * m.height > limits_.max_camera_bytes) {
      *why = "image size " + std::to_string(m.width) + "x" + std::to_string(m.height) + " out of range";
      return false;
    }
    const size_t px = size_t(m.width) * size_t(m.height);
    const bool gray8 = m.encoding == bimproj::camera_frame_t::ENCODING_GRAY8;
    const bool rgb8 = m.encoding == bimproj::camera_frame_t::ENCODING_RGB8;
    if (!gray8 && !rgb8) {
      *why = "encoding " + std::to_string(m.encoding) + " not accepted (GRAY8 or RGB8)";
      return false;
    }
    if (static_cast<size_t>(m.num_bytes) != px * (rgb8 ? 3 : 1)) {
      *why = "num_bytes " + std::to_string(m.num_bytes) + " does not match " + std::to_string(m.width) + "x" +
             std::to_string(m.height) + (rgb8 ? " RGB8" : " GRAY8");
      return false;
    }
    if (!finite_all(m.K, 9) || !finite_all(m.distortion, 5) || !finite_all(m.T_projector_camera.position, 3) ||
        !finite_all(m.T_projector_camera.orientation, 4)) {
      *why = "non-finite intrinsics, distortion or T_projector_camera";
      return false;
    }
    const double* q = m.T_projector_camera.orientation;
    const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::fabs(qn - 1) > 0.01) {
      *why = "T_projector_camera orientation is not a unit quaternion";
      return false;
    }
    double T[16];
    if (bimproj_transform_from_quaternion(m.T_projector_camera.position, q, T) != BIMPROJ_OK) {
      *why = "bad T_projector_camera";
      return false;
    }
    // Checked in full: only now does the frame replace the previous one.
    CameraFrame& f = latest_;
    f.utime = m.utime;
    f.seq = m.seq;
    f.width = m.width;
    f.height = m.height;
    f.gray.resize(px);
    if (gray8) {
      std::memcpy(f.gray.data(), m.data.data(), px);
    } else {
      // ITU-R BT.601 luma in integers, what a grey sensor behind the same optics would read.
      const uint8_t* s = m.data.data();
      for (size_t i = 0; i < px; ++i, s += 3)
        f.gray[i] = static_cast<uint8_t>((77 * s[0] + 150 * s[1] + 29 * s[2] + 128) >> 8);
    }
    // fx, fy > 0 is a calibration; the sim always sends one, a camera may not know its own.
    f.has_intrinsics = m.K[0] > 0 && m.K[4] > 0;
    std::memcpy(f.K, m.K, sizeof f.K);
    std::memcpy(f.distortion, m.distortion, sizeof f.distortion);
    f.has_T_projector_camera = true;
    std::memcpy(f.T_projector_camera, mount_override_ ? mount_ : T, sizeof T);
    ++frames_;
    return true;
  }

  lcm::LCM* lcm_;
  lcm::Subscription* sub_ = nullptr;
  bool mount_override_ = false;
  double mount_[16];
  InputLimits limits_;
  RejectFn reject_;
};

}  // namespace

std::unique_ptr<Camera> make_lcm_camera(const Config& c, lcm::LCM* lcm, RejectFn reject) {
  return std::make_unique<LcmCamera>(c, lcm, std::move(reject));
}

}  // namespace bimprojd
