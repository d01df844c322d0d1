# A bare rectangular room: geometrically 180-degree ambiguous; only the door breaks the symmetry.
name: symmetric_room
model: {generate: symmetric}
date: 2026-12-14
lidar: {profile: os1-64, columns: 1024, rate_hz: 10}
seed: 5
# The robot stands still until the daemon aligns, so nothing changes after the first attempts:
# 120 s is ~20 automatic attempts (align.auto_retry_s 5 s), every one of them must stay unclaimed.
time_limit_s: 120
# No re-localisation thresholds: this room must never align (every attempt ambiguous), so the robot
# is never sent to a goal and no RELOCALIZATION can come; a relocalization threshold here could
# only fail. What passes is that no alignment was accepted (a wrong claim would put the layout on
# the wrong wall).
# Measured on the commit that landed these lines (lockstep, seed as above): FAILS: the
# daemon accepted an alignment (right by the truth, 2.1 mm where the robot mapped), which this
# scenario says must never be claimed; the aligner's ambiguity rule (issue 12), not re-localisation.
# Re-localisation at both stands: 0.17 / 0.24 mm at the items.
thresholds:
  alignment:
    accepted: {max: 0}
