# SPDX-License-Identifier: Apache-2.0
# A semi-detached house (sim/bimproj_sim/rooms.py HOUSES["mirrored"]): two 6 x 5 x 2.7 m units,
# each the other's mirror image across a double party wall, each with its IfcSpace; the day's
# socket and grille are in the east unit, where the robot starts. From inside, the west unit
# explains the walls as well as the east one does except where the openings are; the plan's work
# zone (the east unit's space grown by zone.margin) discards the hypotheses in the west unit.
# As built: every wall up to 2 cm from where it is drawn (walls_jitter), a sideboard, a table
# and two people standing about, none of them in the BIM.
name: mirrored_house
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
  - {type: walls_jitter, few_cm_m: 0.02}
  - type: clutter
    boxes:
      - {center: [11.9, 4.3], size: [0.9, 0.5, 0.8]}
      - {center: [7.3, 4.4], size: [1.6, 0.6, 0.75], yaw_deg: 3}
      - {center: [11.6, 1.3], size: [0.45, 0.35, 1.75]}
      - {center: [8.0, 1.0], size: [0.4, 0.3, 1.65], yaw_deg: 30}
seed: 2
time_scale: 1.0
time_limit_s: 300
# Targets: the alignment claimed, in the right unit (no plane matched to a wrong surface), within
# 3 cm where the robot mapped. The matched ratio is not a target here: the furniture, the people
# and the recessed door leaf are planes on no BIM surface. With every wall up to 2 cm off its
# drawn place no pose fits all the surfaces to the millimetre, so the re-localisation targets are
# the as-built tolerance's, not lab.yaml's 2 mm: planes within 5 mm on average (10 mm worst) of
# the real surfaces, the projector within 6 mm at the items.
# Measured on the commit that landed these lines (lockstep, seed as above, `make scenarios`):
# PASS. Aligned at 5.1 s in the east unit, 0 planes matched wrongly, 4.5 mm where the robot
# mapped; two stands: dist mean 1.39 / 1.75 mm (max 3.15 / 2.74), projector error 4.27 / 2.60 mm;
# IoU socket 92.4 %, grille 99.2 %.
thresholds:
  alignment:
    accepted: {min: 1}
    map_centre_err_m: {max: 0.03}
    matched_wrong: {max: 0}
  relocalization:
    dist_mean_m: {max: 0.005}
    dist_max_m: {max: 0.010}
    projector_err_mm_max: {max: 6.0}
  # The light itself, judged by the camera, at the as-built tolerance: `make scenarios` on the
  # commit that landed these lines measured socket 94.1 / 94.2 % (outline within 2.66 mm), grille 99.7 % in two runs.
  projection:
    iou: {min: 0.90}
    max_outline_err_mm: {max: 4.0}
