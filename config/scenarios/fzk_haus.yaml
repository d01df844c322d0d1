# SPDX-License-Identifier: Apache-2.0
# A real model from an authoring tool (ArchiCAD 20), not generated: KIT's FZK-Haus
# (AC20-FZK-Haus.ifc, two storeys, 13 walls, 11 windows, 5 doors). Not in the repository: set
# BIMPROJ_IFC_DIR to the folder that holds it (`make scenarios` skips this file otherwise).
# The day's items are the windows of the ground floor's living room (south strip, x 0.3-11.7 m,
# y 0.3-4.0 m): EG-Fenster-4 and -5 in the south wall, -9 in the east wall and -7 in the west
# wall, each set in the middle of its 0.3 m outer wall. They are not built yet (the sim leaves
# them out of the as-built mesh), so each is laid out as its rough opening on the wall's inner
# face around the opening (docs/plan.md "Objects in openings"). The robot starts in that room.
# As built: every wall up to 2 cm from where it is drawn, two people standing about.
name: fzk_haus
model: {ifc: "${BIMPROJ_IFC_DIR}/AC20-FZK-Haus.ifc"}
guids: [25nJxEpYf8LRDJNkMUVO0m, 3BFcylCsX74PQAoRAe5fNv, 2EQh_jhP1B_A_AMuSJc5E0, 0B1RwEzzP3CfME5NR$Vqh5]
robot:
  start: {x: 9.5, y: 2.0, yaw_deg: 160.0}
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
      - {center: [4.0, 2.8], size: [0.45, 0.35, 1.75]}
      - {center: [10.5, 3.4], size: [0.4, 0.3, 1.65], yaw_deg: 30}
seed: 1
time_scale: 1.0
time_limit_s: 400
# Targets (issue 12's for a shipped scenario: claimed, no plane on a wrong surface, within 3 cm
# where the robot mapped; re-localisation and light at the as-built tolerance, as rooms3_living).
thresholds:
  alignment:
    accepted: {min: 1}
    map_centre_err_m: {max: 0.03}
    matched_wrong: {max: 0}
  relocalization:
    dist_mean_m: {max: 0.012}
    dist_max_m: {max: 0.025}
    projector_err_mm_max: {max: 25.0}
  projection:
    iou: {min: 0.95}
    max_outline_err_mm: {max: 25.0}
