# SPDX-License-Identifier: Apache-2.0
# Three identical rooms stacked (an apartment block, a hotel): 6 x 5 x 3 m each, a door south and
# a window west in every storey, 0.2 m slabs between them; the socket and the grille are laid out
# on the middle storey, where the robot starts. Inside, every storey looks the same: only the
# height tells them apart, and the odometry map's height is unknown (random map frame).
name: stacked_storeys
model: {generate: stacked}
date: 2026-12-14
robot:
  start: {x: 3.5, y: 2.0, yaw_deg: 20.0, z: 3.2}
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01}
odometry: {rate_hz: 50, scale_error: 0.01, yaw_drift_deg_per_m: 0.2}
seed: 3
daemon:
  config: {projector.line_width_mm: 8}
time_scale: 1.0
time_limit_s: 300
# The plan's items are all on the middle storey, so its work zone (docs/plan.md "Work zone": the
# room's IfcSpace grown by zone.margin, on that storey's floor) holds the robot's start; with
# align.zone = plan (the default) the daemon discards the hypotheses on the other storeys before
# the ambiguity decision, and must claim the right one and light the layout. issue 12's targets:
# matched ratio >= 95 %, error where the robot mapped <= 3 cm, no plane on a wrong surface, and
# the whole-loop re-localisation targets of lab.yaml at every goal. stacked_storeys_site.yaml
# keeps the whole-building search, which must still refuse to claim.
# Measured on the commit that landed these lines (lockstep, seed as above, shared 2-core VM):
# PASS. Automatic attempt #1 at 5.1 s sim time aligned on the middle storey; 8 of 8 planes
# matched, error where the robot mapped 1.7 mm, pose 1.4 mm; two stands (the plan keeps every
# outline in the frame over the robot's stopping error, docs/plan.md): dist max 0.51 / 0.32 mm,
# projector error 0.63 / 0.29 mm; IoU socket 98.2 %, grille 99.8 % (`make scenarios`; other runs:
# dist max 0.51 / 1.38 mm, IoU 98.3 / 99.6 % and 97.9 / 99.6 %). Before that rule one stand
# served both, the socket 0.9 deg inside the frame's edge, and the real stop clipped it (49 %).
thresholds:
  alignment:
    accepted: {min: 1}
    ratio: {min: 0.95}
    map_centre_err_m: {max: 0.03}
    matched_wrong: {max: 0}
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
  projection:
    iou: {min: 0.95}
    max_outline_err_mm: {max: 2.0}
