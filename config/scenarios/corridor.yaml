# A 30 m corridor: degenerate along its axis; the re-localisation must report it.
name: corridor
model: {generate: corridor}
date: 2026-12-14
robot: {start: {x: 2.0, y: 1.2, yaw_deg: 0.0}}
lidar: {profile: os1-128, columns: 2048, rate_hz: 10}
odometry: {scale_error: 0.02, yaw_drift_deg_per_m: 0.3}
seed: 6
time_limit_s: 900
# The stands see no end wall or door jamb: nothing fixes the position along the axis, so every
# re-localisation must be refused as degenerate and the projector stay dark (a pose along a
# featureless corridor is a guess). Measured on the commit that landed these lines: FAILS before
# re-localisation — planned with the sim's own projector (1280x720, 10 deg up), one of the two
# objects is "occluded" and the plan is refused, so there are no goals. (With the shipped
# projector both stands were planned, and both re-localisations were refused as degenerate along
# the axis (1, 0, 0) at an earlier commit of this session.)
thresholds:
  relocalization:
    refused: degenerate
