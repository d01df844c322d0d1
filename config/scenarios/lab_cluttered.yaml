# SPDX-License-Identifier: Apache-2.0
# The lab as a real site: eight stacks of material on the floor, along the walls and in the
# room but off the robot's way to its stand, and the door left open.
name: lab_cluttered
model: {generate: lab}
date: 2026-12-14
robot: {start: {x: 1.5, y: 3.0, yaw_deg: 0.0}}
lidar: {profile: os1-32, range_noise_m: 0.02, dropout: 0.02}
deviations:
  - type: clutter
    boxes:
      - {center: [0.6, 4.4], size: [0.8, 0.6, 1.0]}
      - {center: [2.0, 4.5], size: [0.9, 0.6, 1.2], yaw_deg: 5}
      - {center: [3.5, 4.5], size: [0.8, 0.6, 0.8]}
      - {center: [5.4, 4.0], size: [0.6, 0.9, 1.1]}
      - {center: [5.5, 2.6], size: [0.5, 0.8, 0.6], yaw_deg: 20}
      - {center: [0.5, 1.2], size: [0.6, 0.8, 0.9]}
      - {center: [1.2, 1.9], size: [0.7, 0.7, 1.2], yaw_deg: 35}
      - {center: [4.4, 2.0], size: [0.6, 0.6, 0.7], yaw_deg: 60}
  - {type: door, role: door, state: open}
seed: 3
time_limit_s: 900
# Clutter is not in the BIM, so its planes must stay unmatched and out of the fit. The random
# twelve boxes of earlier revisions blocked every path to g1; these are placed by hand (the one at
# (4.4, 2.0) stood at (3.2, 3.3) until the planner's stand for the sockets moved onto it with the
# body pitch of issue 11). The stack at (2.0, 4.5) hides Socket 1 from every stand: no light
# reaches it (IoU 0), which is what a real site does; the thresholds are the re-localisation's.
# Measured on the commit that landed these lines (lockstep, seed as above, `make scenarios`):
# PASS. Two stands: dist max 1.49 / 0.50 mm, pose 1.01 / 0.55 mm, projector error 1.60 /
# 0.48 mm; IoU Socket 2 95.7 %, Grille 99.7 %, Socket 1 0 % (hidden).
thresholds:
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
