# SPDX-License-Identifier: Apache-2.0
# Three identical rooms stacked (an apartment block, a hotel): 6 x 5 x 3 m each, a door south and
# a window west in every storey, 0.2 m slabs between them; the socket and the grille are laid out
# on the middle storey, where the robot starts. Inside, every storey looks the same: only the
# height tells them apart, and the odometry map's height is unknown (random map frame).
# This variant searches the whole building (align.zone = site, the paper's "no initial guess"):
# the no-wrong-claim property, kept tested beside stacked_storeys.yaml, which uses the plan's zone.
name: stacked_storeys_site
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
  config: {projector.line_width_mm: 8, align.zone: site}
time_limit_s: 120
time_scale: 1.0
# What passes is that no alignment is claimed: every storey explains what the robot sees alike,
# and a wrong storey puts the layout 3.2 m off (measured before the aligner kept a hypothesis
# per storey height: claimed one storey too low, projector error 3.2 m at the items, IoU 0).
# Measured (seed as above): PASS, all 23 automatic attempts in 120 s refused as ambiguous
# ("the same place 3.20 m higher: identical storeys?"). With the plan's work zone
# (stacked_storeys.yaml) the same building is served.
thresholds:
  alignment:
    accepted: {max: 0}
