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
time_limit_s: 120
time_scale: 1.0
# What passes is that no alignment is claimed: every storey explains what the robot sees alike,
# and a wrong storey puts the layout 3.2 m off (measured before the aligner kept a hypothesis
# per storey height: claimed one storey too low, projector error 3.2 m at the items, IoU 0).
# Measured on the commit that landed these lines (seed as above): PASS, every automatic attempt
# refused as ambiguous ("the same place 3.20 m higher: identical storeys?"). Resolving it needs
# a prior (the plan's work zone, issue 12), not a guess.
thresholds:
  alignment:
    accepted: {max: 0}
