# The lab as a real site: twelve boxes of material on the floor, the door left open.
name: lab_cluttered
model: {generate: lab}
date: 2026-12-14
robot: {start: {x: 1.5, y: 3.0, yaw_deg: 0.0}}
lidar: {profile: os1-32, range_noise_m: 0.02, dropout: 0.02}
deviations:
  - {type: clutter, count: 12}
  - {type: door, role: door, state: open}
seed: 3
time_limit_s: 900
# Issue 8's whole-loop targets for now (the lead re-measures): clutter is not in the BIM, so its
# planes must stay unmatched and out of the fit (known-truth target with 20 % clutter: 3 mm pose).
# Measured with bimprojd b5f4354 (lockstep, seed as above): FAILS before re-localisation: the sim finds no
# collision-free path to g1 through the boxes ("nav goal g1: no collision-free path"), so g1 never
# re-localises. The scenario's clutter or goal needs changing, not the thresholds.
thresholds:
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
