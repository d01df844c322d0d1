# SPDX-License-Identifier: Apache-2.0
# As-built deviation: the north wall (the sockets' base) stands 4 cm further into the room than designed.
name: lab_moved_wall
model: {generate: lab}
date: 2026-12-14
robot: {start: {x: 2.0, y: 1.5, yaw_deg: 35.0}}
deviations:
  - {type: wall_moved, role: wall-north, offset_m: 0.04}
seed: 4
time_limit_s: 600
# Issue 8's whole-loop targets for now (the lead re-measures). Distances are against the AS-BUILT
# surfaces, so the moved wall counts where it really stands; it must not pull the pose (the daemon
# flags it in its surface residuals, shown in the report's re-localisation table).
# Measured on the commit that landed these lines (lockstep, seed as above): PASS. The
# north wall is flagged (+38-41 mm); pose 0.42 / 0.25 mm, projector error 0.34 / 0.56 mm, dist
# max 3.33 / 0.40 mm at the two stands.
thresholds:
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
