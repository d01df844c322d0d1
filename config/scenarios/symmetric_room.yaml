# SPDX-License-Identifier: Apache-2.0
# A bare rectangular room: geometrically 180-degree ambiguous; only the door breaks the symmetry.
name: symmetric_room
model: {generate: symmetric}
date: 2026-12-14
lidar: {profile: os1-64, columns: 1024, rate_hz: 10}
seed: 5
# The robot stands still until the daemon aligns (its first automatic attempt, ~5 s in); 120 s
# leave time for both stands.
time_limit_s: 120
# The door breaks the symmetry, and the aligner's verified evidence sees it: the turned hypothesis
# puts wall where the scan looked through the open door, so a claim is allowed, but it must be the
# right one (a wrong claim would put the layout on the wrong wall): no wrongly matched plane, the
# pose within 3 cm where the robot mapped; then issue 8's re-localisation targets, as in the lab.
# (Until the aligner weighed that evidence this room was refused, and the scenario required it.)
# Measured on the commit that landed these lines (lockstep, seed as above): PASS. Alignment
# accepted, 0 planes matched wrongly, 1.3 mm / 0.006 deg where the robot mapped (S 15.4 vs the
# turned hypothesis's 14.8); two stands: dist max 0.34 / 0.21 mm, projector error at the items
# 0.17 / 0.21 mm; IoU 99.5 % (socket), 99.9 % (grille).
thresholds:
  alignment:
    matched_wrong: {max: 0}
    pose_err_m: {max: 0.03}
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
  # The light itself, judged by the camera (docs/DESIGN.md targets: IoU >= 95 %, outline <= 2 mm):
  # a scenario whose alignment and re-localisation pass can still light a clipped outline.
  # `make scenarios` on the commit that landed these lines: socket 99.5 %, grille 99.8-99.98 % over two runs, outline within 0.80 mm.
  projection:
    iou: {min: 0.95}
    max_outline_err_mm: {max: 2.0}
