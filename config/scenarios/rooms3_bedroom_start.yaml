# SPDX-License-Identifier: Apache-2.0
# The real model of rooms3_living.yaml (the bim2sim project's BlenderBIM "3rooms" house,
# 3rooms_Heater_AirTerminal_Table_with_SB.ifc; set BIMPROJ_IFC_DIR to the folder that holds it,
# `make scenarios` skips this file otherwise) and the same day's work, everything on the living
# room's (Wohnen) surfaces: its two radiators and two ceiling diffusers. But the robot was left
# in the bedroom (the room north of the living room, x 0-5 m, y 10-15 m), not where the work is:
# it must align there, then drive through the bedroom door, the hall and the hall's door into
# the living room (both doors open as built; the BIM draws them closed).
# The plan's work zone (the living room grown by zone.margin) does not reach the bedroom, so
# with the default align.zone = plan the true pose would be discarded: an operator who leaves
# the robot in another room says so with align.zone = site (the paper's whole-building search;
# `bimproj align --near SPACE` is the narrower hint).
# As built: every wall up to 2 cm from where it is drawn, an unmodelled bed, and three people
# (bedroom, hall, living room).
name: rooms3_bedroom_start
model: {ifc: "${BIMPROJ_IFC_DIR}/3rooms_Heater_AirTerminal_Table_with_SB.ifc"}
guids: [2bfINoemf2vxN17pbBQfsT, 3LYi6Zlcv6Wv7Ipyw76Jtd, 26yw1XLq1A0OFiSR53gzFT, 1pDfDFFYv7W9vRiQ5XqJBQ]
robot:
  start: {x: 2.4, y: 12.4, yaw_deg: 200.0}
  radius_m: 0.3
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01}
odometry: {rate_hz: 50, scale_error: 0.01, yaw_drift_deg_per_m: 0.2}
deviations:
  - {type: walls_jitter, few_cm_m: 0.02}
  - {type: door, guid: 2vFFkXttv1hx0Fz1sJQVz1, state: open}
  - {type: door, guid: "3WyG$Pp7D4bOi78IL9mIS5", state: open}
  - type: clutter
    boxes:
      - {center: [3.7, 13.6], size: [2.0, 1.6, 0.55]}
      - {center: [4.2, 11.0], size: [0.45, 0.35, 1.75]}
      - {center: [-1.9, 13.0], size: [0.4, 0.3, 1.65], yaw_deg: 30}
      - {center: [3.8, 8.5], size: [0.45, 0.35, 1.75]}
seed: 1
time_scale: 1.0
time_limit_s: 500
daemon:
  config: {align.zone: site}
# Targets, by the issue's rules: the alignment claimed, no plane on a wrong surface, within 3 cm
# where the robot mapped (the issue's matched ratio >= 95 % is of the planes on a BIM surface,
# report.json's matched / matchable, which no threshold key bounds: the bed and the people are
# planes on none). Re-localisation and the light: rooms3_living.yaml's as-built bounds (the same
# walls, jittered the same way; the few walls that fix the living room along one axis move every
# stand's pose by up to their offset). The robot radius is 0.3 m: at the default 0.35 the sim's
# occupancy grid (0.1 m cells, inflated by the radius) has no path through the 0.9 m doors.
# Measured (seed 1, lockstep, on main's library before the re-localisation change of this
# branch): PASS. Aligned at 5.1 s in the bedroom on attempt 1 of a whole-site search, 11 planes
# claimed, 11 matchable, 0 wrong, 1.12 cm where mapped, yaw 0.016 deg; the four stands reached at
# 28.5-60.4 s of sim time (872 s wall at load 20), planes within 3.7-7.6 mm on average (18.4 mm
# worst) of the real walls, projector error 15.9-19.7 mm; IoU radiators 97.7-99.3 %, diffusers
# 96.5-96.9 %, outlines within 18.8 mm. The open hall door's leaf (3WyG$Pp7D4bOi78IL9mIS5) is
# flagged 28 mm off (it is not there) and rooms3_living's false flag of wall 1DMORw... (80-83 mm)
# is back at the last two stands.
# On this branch (its re-localisation change; `make scenarios SEEDS=...` through
# tools/run-scenarios.py, lockstep, load 20-36, ~30 min wall a run): seed 1 PASS, the same
# alignment, projector error 15.9-19.4 mm, IoU 96.3-99.3 %; seed 3 PASS, aligned at 5.1 s on
# attempt 1, 11 of 11 matchable claimed, 0 wrong, 0.64 cm where mapped, projector error
# 10.5-13.5 mm, IoU 97.6-99.1 %, outlines within 14.6 mm; the last stand reached at 60.5 / 61.5 s.
# Seed 2 PASS (0.80 cm where mapped, projector 2.1-14.3 mm, IoU 97.6-99.7 %); seed 4 PASS (1.78
# cm, one stand refused once as poor_fit and re-localised at the next attempt, projector
# 17.3-19.9 mm, IoU 96.4-99.5 %, outlines within 20.0 mm); seed 5 PASS (0.76 cm, projector
# 9.7-20.1 mm, IoU 97.0-98.3 %, outlines within 21.2 mm; 138 s wall at load 2). Every seed
# aligned at 5.1 s on attempt 1 in the bedroom, 11 of 11 matchable planes claimed, 0 wrong.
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
