# Far and oblique targets: a 16 x 10 m hall; a socket 6+ m away and a grille near a corner.
name: hall_far_oblique
model: {generate: hall}
date: 2026-12-14
robot:
  start: {x: 3.0, y: 2.0, yaw_deg: 0.0}
  stop_error: {position_m: 0.10, yaw_deg: 3.0}
lidar: {profile: os1-32, range_noise_m: 0.015, dropout: 0.01}
odometry: {scale_error: 0.015, yaw_drift_deg_per_m: 0.3}
seed: 2
time_limit_s: 900
# Issue 8's whole-loop targets for now (the lead re-measures). Hard here: 2 mm at the 6+ m socket
# needs the rotation within ~0.02 deg; if the hall cannot meet it, loosen it here with the measured
# figure and the reason, never silently.
# Measured with bimprojd b5f4354 (lockstep, seed as above): FAILS on g1: dist max 50.9 mm, mean 2.3 mm, from one
# ceiling plane of the static scan fitted 1.4 deg off (the same with the true pose: the plane fit,
# not the pose); its projector error is 0.14 mm. g2 passes (0.62 mm max, 0.13 mm projector).
thresholds:
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
