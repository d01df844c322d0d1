# A 30 m corridor: degenerate along its axis; the re-localisation must report it.
name: corridor
model: {generate: corridor}
date: 2026-12-14
robot: {start: {x: 2.0, y: 1.2, yaw_deg: 0.0}}
lidar: {profile: os1-128, columns: 2048, rate_hz: 10}
odometry: {scale_error: 0.02, yaw_drift_deg_per_m: 0.3}
seed: 6
time_limit_s: 900
# Issue 8's whole-loop targets for now (the lead re-measures). If the stand sees no end wall or
# door jamb, the re-localisation is degenerate along the axis and must be refused (projector dark):
# then the goal never re-localises and this check FAILS, as it should; the scenario then needs a
# goal that sees the end of the corridor, or an expectation of refusal, not looser numbers.
# Measured with bimprojd b5f4354 (lockstep, seed as above): FAILS as expected: every attempt of both goals is
# refused as degenerate (rotation about the corridor axis); the estimates were within 0.4 mm.
thresholds:
  relocalization:
    dist_mean_m: {max: 0.002}
    dist_max_m: {max: 0.005}
    projector_err_mm_max: {max: 2.0}
