# SPDX-License-Identifier: Apache-2.0
# The lab (lab.yaml) with a 0.6 x 0.6 m ceiling light in the layout task beside the sockets and the
# grille (labmodel LabParams.ceiling_light): a target on the ceiling, 3 m up, that the planner
# serves by pitching the robot's body at the stand (docs/plan.md "Tilt"); the LiDAR and the
# projector pitch with it, the odometry reports the pitch, the daemon re-localises the pitched
# stand on its static scan and renders at that T_bim_projector. The light's IoU on the ceiling is
# scored like every item (report.json `projection`).
name: lab_ceiling_light
model:
  generate: lab
  params: {ceiling_light: [3.0, 2.5]}
date: 2026-12-14
robot:
  start: {x: 2.0, y: 1.5, yaw_deg: 35.0}
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01}
odometry: {rate_hz: 50, scale_error: 0.01, yaw_drift_deg_per_m: 0.2}
seed: 1
daemon:
  config: {projector.line_width_mm: 8}
time_limit_s: 600
time_scale: 1.0
# Measured on the commit that landed these lines (lockstep, seed as above; the shared 2-core VM):
# PASS. The planner's two stands pitch +10 deg (the sockets, nose down) and -20 deg (the light and
# the grille, nose up); re-localisation dist max 0.51 / 0.90 mm, projector error at the items 0.54 /
# 0.28 mm; the light's IoU on the ceiling 99.8 / 99.9 %, worst outline error 0.66 / 0.87 mm.
thresholds:
  projection:
    iou: {min: 0.95}
    max_outline_err_mm: {max: 2.0}
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
