# SPDX-License-Identifier: Apache-2.0
# The semi-detached house of mirrored_house.yaml (sim/bimproj_sim/rooms.py HOUSES["mirrored"])
# with the work-zone prior off (align.zone = site, the paper's whole-building search) and a
# short-range LiDAR (3 m, as explore_from_wall.yaml; map.max_range_m tells the daemon). With the
# full-range LiDAR of mirrored_house.yaml the whole-site search is not ambiguous at all (measured:
# aligned right at 5.1 s, attempt 1); at 3 m the robot sees too little of the openings, and every
# attempt from the start is ambiguous between the east unit turned 180 degrees and the west unit.
# Active disambiguation (disambiguate.enable, daemon/README.md "Disambiguation") drives the robot,
# in MAPPING with the projector dark, to a viewpoint in the free space it saw where the hypotheses
# predict different LiDAR ranges, maps there and attempts again; the aligner's verified evidence
# then has to claim the right unit, or nothing.
name: mirrored_house_site
model: {generate: mirrored}
date: 2026-12-14
robot:
  start: {x: 10.6, y: 2.8, yaw_deg: 160.0}
  max_speed: 0.6
  max_yaw_rate_deg: 60
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
  sway: {amplitude_deg: 0.3, amplitude_m: 0.003, frequency_hz: 1.2}
lidar: {profile: os1-32, columns: 1024, rate_hz: 10, range_noise_m: 0.015, dropout: 0.01, range_max_m: 3.0}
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
daemon:
  config: {align.zone: site, map.max_range_m: 3.0, disambiguate.enable: 1}
time_limit_s: 300
time_scale: 1.0
# Targets: the alignment claimed in the right unit (no plane matched to a wrong surface, within
# 3 cm where the robot mapped) — a wrong claim is the failure that puts a layout on the wrong wall.
# Re-localisation (figures below measured when the bounds were 5 / 10 mm and 10 mm; now those of
# mirrored_house.yaml, see thresholds): the projector bound was
# 10 mm, not that file's 6: with a 3 m LiDAR the static scan sees fewer surfaces and the walls are
# up to 2 cm off their drawn place; runs of the same seed measured 6.35 and 7.81 mm (below).
# Measured on this 2-core VM (lockstep, seed 2), with disambiguate.enable 0: attempts #1-#3
# ambiguous (runner-up contradicted by only 0.48 / 0.40 / 0.40 m^2 more than the best), then #4 at
# 60.1 s CLAIMED, standing still, the east unit turned 180 degrees (yaw error 179.8 deg, 4 planes
# matched wrongly, projector error 5.4 / 6.0 m at the stands): the margin grew from sway and
# as-built noise, not from anything newly seen. With it (the file as shipped): attempt #1
# ambiguous at 15.1 s (2 hypotheses: the robot at bim (8.20, 2.20) yaw -20 deg in the east unit,
# at (4.20, 2.80) yaw 160 deg outside the plan's spaces); NAV_GOAL disambiguate-1 1 m away; #2 at
# 20.1 s aligned in the east unit: 0 planes matched wrongly, 5.1 mm where the robot mapped, yaw
# error 0.07 deg; stands: dist mean 3.1 / 2.5 mm (max 5.5 / 4.9), projector error 6.35 / 4.47 mm
# (on the final commit; an earlier run of the same seed and alignment had 3.0 / 4.8 / 6.03 mm at
# the second stand); IoU socket 92.1 %, grille 98.7 %. PASS. Again after the merge onto the split
# daemon (same seed, same two attempts, 0 wrong, 5.1 mm): projector error 7.81 / 6.49 mm, IoU
# socket 91.0 %, grille 96.5 %. Seed 3: the coverage rule never held
# (2 of 3 walls in 3 m) in 300 s, so no attempt and nothing claimed; explore.enable would be the
# pairing for that start, not measured here. An earlier version of the unit (min_separation 3 %) found no
# viewpoint and drove nowhere; it then held back the standing-still wrong claim and every one
# after it: 24 attempts in 300 s, all ambiguous, 8 of them claims refused ("not claimed after
# ambiguity"), nothing accepted.
# Issue 12 fix (this file with disambiguate.enable 0, seed 2, lockstep): the aligner now keeps
# as many hypotheses again by matched wall area, and the true pose (robot at bim (10.60, 2.80) yaw
# 161 deg) is among those kept from attempt #1 on (before, it ranked below the max_hypotheses cut by
# S); the claim guard (align.claim_guard, on by default) held back 16 claims made standing still,
# the aligner's best being the east unit turned 180 degrees: 24 attempts, all ambiguous, none
# accepted in 300 s, the log naming the hypotheses that remain.
thresholds:
  alignment:
    accepted: {min: 1}
    map_centre_err_m: {max: 0.03}
    matched_wrong: {max: 0}
  # Re-localisation and light: mirrored_house.yaml's as-built bounds (the same walls, jittered up
  # to 2 cm: over seeds 1-5 the room as built is up to 15 mm from its drawing, seed 4, which
  # failed the 10 mm projector bound this file had). Over seeds 2, 4, 5 on this branch: 7.1 / 5.5,
  # 23.8 / 25.6 and 20.5 / 17.5 mm; seed 4 is over the bound by 0.6 mm at g2, where the walls in
  # the 3 m view are 24.8 mm from their drawing as built (its pose error 25.6 mm): left over it,
  # not widened to fit.
  relocalization:
    dist_mean_m: {max: 0.012}
    dist_max_m: {max: 0.025}
    projector_err_mm_max: {max: 25.0}
