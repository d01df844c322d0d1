# SPDX-License-Identifier: Apache-2.0
# Partition lines on slabs (e.g. construction_scheduling_task.ifc, "Wall #1" on 2010-09-21):
#   bimproj plan MODEL.ifc --date 2010-09-21 --out DIR --config config/examples/floor-layout.yaml
# The defaults serve floor lines of a few metres by pitching the body nose down (up to 20 deg,
# docs/plan.md "Tilt") at up to 80 deg of floor incidence. Long lines need more: the projector
# tilted down on its mount, grazing incidence up to 85 deg (a line on the floor stays a line), the
# slab as the only base (the wall's mitred ends also touch its neighbours) and a wider region
# (a 5 m line fits a 90 deg FOV only from >= 2.5 m).
robot:
  projector_mount: {xyz: [0.15, 0.0, 0.55], yaw_deg: 0.0, pitch_up_deg: -30.0}
bases:
  candidate_classes: [IfcSlab, IfcCovering]
search:
  max_incidence_deg: 85.0
  region_margin: 4.0
