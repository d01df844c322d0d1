# SPDX-License-Identifier: Apache-2.0
# A real model from an authoring tool (BlenderBIM), not generated: the bim2sim project's
# "3rooms" house (3rooms_Heater_AirTerminal_Table_with_SB.ifc, one storey, four IfcSpaces, a
# table, a chair and a couch modelled as IfcFurniture). Not in the repository: set
# BIMPROJ_IFC_DIR to the folder that holds it (`make scenarios` skips this file otherwise).
# The day's items are everything on the living room's (Wohnen) surfaces: its two radiators
# (IfcSpaceHeater, 5 cm off their walls) and its two ceiling diffusers (IfcAirTerminal); the
# robot starts in that room. As built: every wall up to 2 cm from where it is drawn, two people
# standing about.
name: rooms3_living
model: {ifc: "${BIMPROJ_IFC_DIR}/3rooms_Heater_AirTerminal_Table_with_SB.ifc"}
guids: [2bfINoemf2vxN17pbBQfsT, 3LYi6Zlcv6Wv7Ipyw76Jtd, 26yw1XLq1A0OFiSR53gzFT, 1pDfDFFYv7W9vRiQ5XqJBQ]
robot:
  start: {x: 1.0, y: 5.0, yaw_deg: 20.0}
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
      - {center: [3.8, 8.5], size: [0.45, 0.35, 1.75]}
      - {center: [-1.5, 1.2], size: [0.4, 0.3, 1.65], yaw_deg: 30}
seed: 1
time_scale: 1.0
time_limit_s: 400
# Targets. The alignment: claimed, no plane on a wrong surface, within 3 cm where the robot mapped.
# Re-localisation and the light at this room's as-built tolerance: with every wall up to 2 cm off
# its drawn place the static scan fits the walls as built, and the few walls that fix the
# living room along one axis move every stand's pose by up to their offset; without the
# deviations (same seed, file copy) the projector was within 1.24 mm at every stand, IoU 99.7-100 %,
# outlines within 3.1 mm. Measured on the commit that landed these lines (lockstep, seed as above):
# ok. Aligned at 5.1 s, 15 planes claimed, 0 wrong, 1.60 cm where mapped; four stands, planes
# within 4.0-7.9 mm on average (17.9 mm worst) of the real walls, projector error 15.3-18.6 mm (max
# 19.1 mm); IoU radiators 97.8-99.2 %, diffusers 96.7-97.0 %, outlines within 18.5 mm (`make
# scenarios`, after the branch merges of that day). The re-localisation flags wall
# 1DMORw$_j3nfLCxtT8o9pH (the bathroom's) as 83 mm off at two stands, also without the deviations:
# a false as-built flag on this model, not yet explained.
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
