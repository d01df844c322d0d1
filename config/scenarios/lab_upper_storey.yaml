# SPDX-License-Identifier: Apache-2.0
# The lab of lab.yaml one storey up: its floor at 6 m in the bim frame (an upper storey, or a model
# placed at its site elevation). The simulated base stands on the floor under its start
# (robot.start.z: the storey's floor height) and follows it, so its LiDAR sees the room; the
# daemon must find the map's height as well as its plan position. Everything else as lab.yaml.
name: lab_upper_storey
model:
  generate: lab
  params: {origin: [0.0, 0.0, 6.0]}
date: 2026-12-14
robot:
  start: {x: 2.0, y: 1.5, yaw_deg: 35.0, z: 6.0}
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01}
odometry: {rate_hz: 50, scale_error: 0.01, yaw_drift_deg_per_m: 0.2}
seed: 1
# bimprojd draws outlines 8 mm wide on the surface here, not the 3 mm of st-1080p: the camera
# (D435 colour, 1280x720, fx 920) sees 3-4.4 mm per pixel on the items 2.8-4 m away, and a 3 mm line
# breaks up into dashes in its image, so no outline is seen closed (measured IoU 7 % for a
# socket). The sim scores each outline at its stroke centre line, so the width is not an error.
daemon:
  config: {projector.line_width_mm: 8}
time_limit_s: 600
time_scale: 1.0
# Pass/fail of the run (report.json `thresholds`, sim/README.md "Thresholds"): issue 8's whole-loop
# targets (DESIGN.md §6, the paper had 0.48 / 1.49 cm). Every plan goal must re-localise and every
# attempt the daemon accepts must meet them. The standing sway (0.3 deg) moves the items' true
# projector points by centimetres within one scan (report: true_motion_mm_max): the daemon must
# take it out with the per-sweep odometry and hold T_bim_base at the message's own time.
# Measured on the commit that landed these lines (lockstep, seed as above): PASS. Alignment
# 1.9 mm / 0.0001 deg where the robot mapped; two stands: dist max 1.92 / 0.62 mm, pose 0.39 /
# 0.30 mm, projector error at the items 0.83 / 0.18 mm.
thresholds:
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
  # The light itself, judged by the camera (docs/DESIGN.md targets: IoU >= 95 %, outline <= 2 mm):
  # a scenario whose alignment and re-localisation pass can still light a clipped outline.
  # `make scenarios` on the commit that landed these lines: sockets 98.8-99.0 %, grille 99.5-99.6 % over two runs, outline within 1.04 mm.
  projection:
    iou: {min: 0.95}
    max_outline_err_mm: {max: 2.0}
