// SPDX-License-Identifier: Apache-2.0
// The daemon's hardware edges, each a small interface with the back ends chosen by
// config (a daemon that is boring to operate): display, GPIO, camera.
// Every back end exposes an fd (or -1) for the one poll() loop.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace lcm {
class LCM;
}

namespace bimprojd {

struct Config;

/// One projector frame: `gray` is width*height bytes; ignored (black) when !lit.
struct Frame {
  bool lit = false;
  int64_t utime = 0;  ///< pose time the frame was rendered for [us]
  std::string goal_id;
  double T_bim_projector[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::vector<uint8_t> gray;
};

class Display {
 public:
  virtual ~Display() = default;
  virtual const char* name() const = 0;
  virtual int fd() const { return -1; }  ///< page-flip events (kms); -1 = none
  /// Handles what fd() reported (kms: a completed flip, then the frame queued behind it).
  virtual bool on_readable(std::string* error) { return true; }
  /// Shows `frame` now (black unless frame.lit). False with a message on failure. Only
  /// the newest frame counts: one queued behind a pending flip is replaced, never kept.
  virtual bool show(const Frame& frame, std::string* error) = 0;
};

/// Publishes every frame as projector_frame_t (PNG) on PROJECTOR_FRAME: what the sim's
/// camera model and the process tests look at. A black frame when not lit.
std::unique_ptr<Display> make_offscreen_display(const Config& c, lcm::LCM* lcm);

/// DRM/KMS full screen on display.device / display.connector / display.mode, drawn through
/// GBM + EGL (GLES 2) and page-flipped on vblank; fd() is the DRM fd for the flip events.
/// The daemon's gray8 frame (rendered and read back by the layout renderer on its own
/// context) is uploaded as a texture: what is lit is byte for byte the frame published and
/// checked. nullptr with a message naming what is missing (node, KMS, connector, mode, EGL).
/// Only in a build with BIMPROJD_HAVE_KMS (backend_built("display", "kms")).
std::unique_ptr<Display> make_kms_display(const Config& c, std::string* error);

/// The projector's power and blank outputs and the interlock input.
class Gpio {
 public:
  virtual ~Gpio() = default;
  virtual const char* name() const = 0;
  virtual int fd() const { return -1; }  ///< interlock edge events; -1 = none
  /// Reads pending interlock events; false with a message on failure.
  virtual bool on_readable(std::string* error) { return true; }
  virtual bool interlock_clear() const = 0;
  /// Drives the outputs: power on/off, and blank (shutter closed) unless `lit`.
  virtual bool set_outputs(bool power_on, bool lit, std::string* error) = 0;
};

/// "none": no hardware (sim, tests). The interlock reads clear because there is none;
/// a deployment with a projector uses gpiod, whose config requires an interlock line.
std::unique_ptr<Gpio> make_none_gpio();

/// libgpiod 1.6: outputs requested with dark defaults (power off, blank asserted) so the
/// lines go dark the moment they are ours; interlock as a both-edges event line.
/// nullptr with a message when the chip or a line cannot be had.
std::unique_ptr<Gpio> make_gpiod_gpio(const Config& c, std::string* error);

/// One image of the check camera, as the closed-loop check consumes it.
struct CameraFrame {
  int64_t utime = 0;                          ///< exposure time [us] (CLOCK_REALTIME, like the robot's utimes)
  int64_t seq = 0;                            ///< the source's frame counter
  int width = 0, height = 0;                  ///< [px]
  std::vector<uint8_t> gray;                  ///< width*height bytes, 8-bit luma, top row first
  bool has_intrinsics = false;                ///< K and distortion are the camera's calibration
  double K[9] = {0, 0, 0, 0, 0, 0, 0, 0, 1};  ///< row-major intrinsics [px]
  double distortion[5] = {0, 0, 0, 0, 0};     ///< k1 k2 p1 p2 k3 (OpenCV)
  bool has_T_projector_camera = false;        ///< the mount below is known
  double T_projector_camera[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

/// The check camera on the projector head: none, v4l2 (the real one), lcm (CAMERA_FRAME
/// from the sim). Every back end keeps its newest frame; older ones are dropped.
class Camera {
 public:
  virtual ~Camera() = default;
  virtual const char* name() const = 0;
  virtual int fd() const { return -1; }  ///< frame ready (v4l2); -1 = none (lcm arrives on the LCM fd)
  /// Takes what fd() reported. False with a message on a capture failure.
  virtual bool on_readable(std::string* error) { return true; }
  /// The newest frame, or nullptr before the first; borrowed until the next call on this camera.
  const CameraFrame* latest() const { return frames_ ? &latest_ : nullptr; }
  int64_t frames() const { return frames_; }  ///< frames taken since start

 protected:
  CameraFrame latest_;
  int64_t frames_ = 0;
};
std::unique_ptr<Camera> make_none_camera();

/// V4L2 mmap streaming capture of camera.device in camera.format at camera.width x height
/// and camera.frame_rate_hz; intrinsics/mount from config where given. nullptr with a message
/// for a missing node, a node that is not a V4L2 capture device, or a format, size or rate
/// the driver does not offer. Only with BIMPROJD_HAVE_V4L2.
std::unique_ptr<Camera> make_v4l2_camera(const Config& c, std::string* error);

/// Where a back end hands untrusted input it refused: (channel, reason), e.g. into STATUS.
using RejectFn = std::function<void(const std::string& channel, const std::string& why)>;

/// CAMERA_FRAME on `lcm` (the sim's camera), size-checked before decoding like every network
/// input (DESIGN.md §5); a bad message goes to `reject` and leaves the latest frame as it was.
std::unique_ptr<Camera> make_lcm_camera(const Config& c, lcm::LCM* lcm, RejectFn reject);

/// Back ends by config; nullptr with a message for one that is not built or fails.
std::unique_ptr<Display> make_display(const Config& c, lcm::LCM* lcm, std::string* error);
std::unique_ptr<Gpio> make_gpio(const Config& c, std::string* error);
/// `lcm` and `reject` serve camera.backend = lcm (may be null/empty for the others).
std::unique_ptr<Camera> make_camera(const Config& c, lcm::LCM* lcm, RejectFn reject, std::string* error);

}  // namespace bimprojd
