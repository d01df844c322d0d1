# SPDX-License-Identifier: Apache-2.0
# Far and oblique targets: a 16 x 10 m hall; a socket 6+ m away and a grille near a corner.
name: hall_far_oblique
model: {generate: hall}
date: 2026-12-14
robot:
  start: {x: 3.0, y: 2.0, yaw_deg: 0.0}
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
lidar: {profile: os1-32, range_noise_m: 0.015, dropout: 0.01}
odometry: {scale_error: 0.015, yaw_drift_deg_per_m: 0.3}
seed: 2
time_limit_s: 900
# Issue 8's whole-loop targets for now (the lead re-measures). Hard here: 2 mm at the 6+ m socket
# needs the rotation within ~0.02 deg; if the hall cannot meet it, loosen it here with the measured
# figure and the reason, never silently.
# Measured on the commit that landed these lines (lockstep, seed as above): PASS. Two
# stands: dist max 0.37 / 0.55 mm, pose 0.19 / 0.21 mm, projector error 0.62 / 0.22 mm.
thresholds:
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
  # The light itself, judged by the camera (docs/DESIGN.md targets: IoU >= 95 %, outline <= 2 mm):
  # a scenario whose alignment and re-localisation pass can still light a clipped outline.
  # `make scenarios` on the commit that landed these lines: 97.96 % / 99.57 % / 98.23 % (a second run: far socket 99.04 %), outline within 1.47 mm.
  projection:
    iou: {min: 0.95}
    max_outline_err_mm: {max: 2.0}
