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
# drawn place no pose fits all the surfaces to the millimetre, and where the walls that fix an
# axis moved the same way the room as built is that far from its drawing: no registration to the
# BIM can see it. So the re-localisation and light targets are the as-built tolerance's (those of
# rooms3_living.yaml, same jitter), not lab.yaml's 2 mm. Measured over seeds 1-5 before the
# re-localisation took the pose between two opposite walls (issue 12; lockstep; seed 1 again on
# main at 3d489fa: the same figures):
# the room's shift as built (the translation that best fits the true offsets of the walls in the
# stand's view, each wall once) was 7.2 / 2.8 / 4.4 / 15.0 / 8.6 mm, the stands' projector error
# 19.8-20.8 (refused) and 17.7 / 2.7-3.7 / 3.8-8.5 / 19.8-20.3 / 11.9-12.5 mm: seed 4's walls
# across y (at y 0 and 5 m) moved 17.4 and 18.9 mm the same way. Seed 1's 17.7 mm was the
# re-localisation's: its walls across x are 19.0 and 16.6 mm outwards, it fitted one and flagged
# the other 35 mm off (and refused g1: "2 poses 31 mm apart"); it now takes the pose between
# them (docs/relocalization.md, "Two explanations"). After it (this branch, `make scenarios
# SEEDS="1 2 3 4 5"` through tools/run-scenarios.py, lockstep, load 20-36): PASS 5 of 5, 0
# confident wrong; projector error 11.1 / 9.4 mm (seed 1, g1 no longer refused, nothing
# flagged), 2.7 / 3.7, 8.5 / 3.8, 19.8 / 20.3 and 12.5 / 11.9 mm; IoU grille 91.2-99.8 %, socket
# 78.7 % (seed 4) to 96.3 %, outlines within 18.7 mm.
# The file's own seed 2 (earlier, `make scenarios`): aligned at 5.1 s in the east unit, 0 planes
# matched wrongly, 4.5 mm where the robot mapped; two stands: dist mean 1.39 / 1.75 mm (max 3.15 /
# 2.74), projector error 4.27 / 2.60 mm; IoU socket 92.4-94.2 %, grille 99.2-99.7 %.
thresholds:
  alignment:
    accepted: {min: 1}
    map_centre_err_m: {max: 0.03}
    matched_wrong: {max: 0}
  relocalization:
    dist_mean_m: {max: 0.012}
    dist_max_m: {max: 0.025}
    projector_err_mm_max: {max: 25.0}
  # The light itself, judged by the camera: 25 mm outlines as the projector bound; the socket is
  # small (IoU fell to 78.8 % at seed 4's 10.3 mm outline error), the grille larger.
  projection:
    iou: {min: 0.75}
    max_outline_err_mm: {max: 25.0}
