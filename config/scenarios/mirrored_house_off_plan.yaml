# SPDX-License-Identifier: Apache-2.0
# A semi-detached house (sim/bimproj_sim/rooms.py HOUSES["mirrored"]): two 6 x 5 x 2.7 m units,
# each the other's mirror image across a double party wall, each with its IfcSpace; the day's
# socket and grille are in the east unit, where the robot starts. From inside, the west unit
# explains the walls as well as the east one does except where the openings are; the plan's work
# zone (the east unit's space grown by zone.margin) discards the hypotheses in the west unit.
# As built, off plan: every wall up to 3 cm from where it is drawn and two of them (both in the
# east unit, for this seed) 5-10 cm off, besides the furniture and people of mirrored_house.yaml.
name: mirrored_house_off_plan
model: {generate: mirrored}
date: 2026-12-14
robot:
  start: {x: 10.6, y: 2.8, yaw_deg: 160.0}
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01}
odometry: {rate_hz: 50, scale_error: 0.01, yaw_drift_deg_per_m: 0.2}
deviations:
  - {type: walls_jitter, few_cm_m: 0.03, large_count: 2, large_m: [0.05, 0.10]}
  - type: clutter
    boxes:
      - {center: [11.9, 4.3], size: [0.9, 0.5, 0.8]}
      - {center: [7.3, 4.4], size: [1.6, 0.6, 0.75], yaw_deg: 3}
      - {center: [11.6, 1.3], size: [0.45, 0.35, 1.75]}
      - {center: [8.0, 1.0], size: [0.4, 0.3, 1.65], yaw_deg: 30}
seed: 2
time_scale: 1.0
time_limit_s: 300
# Targets: no projection on a pose the walls cannot settle. With three of the four walls the
# robot sees 2-11 cm off the BIM in different directions, several poses centimetres apart each
# explain the scan with other surfaces off the drawing: the daemon must refuse the stand
# (poor_fit, "as-built ambiguous") rather than light the layout centimetres off, and must not
# match a plane to a wrong surface while aligning. Lighting the layout on the as-built surfaces
# instead is not built yet (issue 12's and 9's open item).
# Measured on the commit that landed these lines (lockstep, seed as above, `make scenarios`):
# PASS. Aligned in the east unit with 0 planes matched wrongly (5.3 cm off where the robot
# mapped: the walls it fitted are off too); all four re-localisations refused (poor_fit: 3 poses
# 77-79 mm apart, walls flagged -107, +75 and -24 mm), nothing lit.
thresholds:
  alignment:
    accepted: {min: 1}
    matched_wrong: {max: 0}
  relocalization:
    refused: poor_fit
