# SPDX-License-Identifier: Apache-2.0
# Defaults of `bimproj plan` (DESIGN.md §3, paper §3.1). A file given with --config is merged
# over this one key by key, so it only needs the keys it changes; an unknown key is an error.
# Units: metres, degrees (converted to radians for libbimproj), frames as named.

projector: st-1080p          # profile: projector/<name>.yaml beside this file, or a path to a .yaml

robot:
  # Unitree Go1-like quadruped: body 0.645 x 0.28 m, legs out to ~0.40 m wide; 0.7 x 0.4 m
  # rectangle centred on the base origin (base frame: x forward, y left, z up, on the floor).
  footprint: [[0.35, 0.20], [-0.35, 0.20], [-0.35, -0.20], [0.35, -0.20]]
  clearance: 0.05            # body band checked for collisions starts this far above the floor [m]
  height: 0.60               # ... and ends here (standing body + payload) [m]
  # Projector mount T_base_projector: lens 0.15 m ahead of the base origin, 0.55 m above the
  # floor, optical axis along base x pitched up 15 deg (OpenCV axes: x right, y down, z forward).
  projector_mount:
    xyz: [0.15, 0.0, 0.55]   # [m]
    yaw_deg: 0.0             # optical axis about base z, left positive
    pitch_up_deg: 15.0       # optical axis above the horizontal (with the body level)
  # The stand pose's body pitch [deg], chosen per goal (docs/plan.md "Tilt"): rotation of the body
  # about base y, positive = nose down (right-handed; REP-103). Unitree/Spot-class legged bases
  # pitch about +-20 deg standing; the projector and the LiDAR pitch with the body. [0, 0] = level.
  body_pitch_range_deg: [-20.0, 20.0]
  # How far off its goal the robot may stop and still count as arrived: bimprojd's
  # nav.position_tolerance_m and nav.yaw_tolerance_rad (2.9 deg; also the body pitch's). An
  # outline is "in view" only if it stays inside the projector's frame over that error, so a
  # real stop never clips an object the plan put at the border. Keep these >= the daemon's.
  stop_tolerance:
    position: 0.10           # [m]
    yaw_deg: 2.9             # heading and body pitch [deg]

bases:
  # Elements that may carry a projection (IFC class or any subtype).
  candidate_classes: [IfcWall, IfcCurtainWall, IfcSlab, IfcRoof, IfcCovering, IfcColumn, IfcBeam, IfcPlate]
  contact_tolerance: 0.003   # object-base gap still counted as contact [m]
  # When some objects touch nothing within contact_tolerance, the base search runs again with
  # this tolerance: equipment mounted with a standoff (radiators hang ~50 mm off the wall on
  # brackets). Bases then carry their gap in plan.json `distance`. null = no second pass.
  standoff_tolerance: 0.10
  coplanar_angle_deg: 1.0    # triangles within this angle form one face
  coplanar_distance: 0.002   # ... and within this distance of its plane [m]
  min_contact_area: 1.0e-6   # smallest outline area on a face [m^2]

obstacles:
  # Everything tessellated is physical (openings, spaces and the site are not tessellated);
  # these classes are additionally NOT obstacles for the robot body nor for the line of sight.
  ignore_classes: []

floors:
  # Each item is laid out from the floor of its own storey (docs/plan.md "Floors"): the top of a
  # slab or floor covering below it, else the bottom of its IfcSpace, else the storey elevation.
  storey_tolerance: 0.3      # a storey's floor may lie this far below its elevation; a surface this far
                             # below the next storey's elevation belongs to that storey [m]
  stack_gap: 0.2             # a walkable surface this close above the floor is laid on it (floor
                             # covering, screed): the robot stands on the upper one [m]
  probe_offset: 0.3          # a wall item's floor is looked for this far into the room [m]

marks:
  offset: 0.03               # label above / id below the outline [m]
  cross_size: 0.10           # centre-cross stroke length [m]
  text_height: 0.04          # label and id text height [m]

search:
  grid_resolution: 0.5       # sample spacing on the floor (paper: 0.5 m) [m]
  region_margin: 2.0         # objects' floor footprints grown by this (feasible region) [m]
  yaw_step_deg: 5.0
  max_samples: 100000
  floor_z: null              # floor height [m] for every goal; null = each item's own floor (floors)
  max_distance: null         # projector to target [m]; null = the projector profile's max_throw
  max_incidence_deg: 60.0    # angle between the line of sight and the base normal
  # The same for bases facing up (slab tops, floor coverings); null = max_incidence_deg. From a lens
  # ~0.5 m above the floor it stands on, any floor line longer than ~1 m is seen grazing.
  max_incidence_floor_deg: 80.0
  pitch_step_deg: 5.0        # body pitch candidates over robot.body_pitch_range_deg at most this apart
  los_end_margin: 0.02       # line-of-sight segments stop this short of the target [m]
  los_points: 16             # outline points checked for line of sight per object
  start: null                # [x, y] bim [m]: order goals by travel from here; null = set-cover order

zone:
  # The plan's work zone (docs/plan.md "Work zone", DESIGN.md §4.3): the spaces its goals stand
  # in and its items are in, per storey and floor height, each footprint (convex hull) grown by
  # `margin`; a goal in no space gives its storey's footprint. bimprojd (align.zone = plan)
  # discards alignment hypotheses that put the robot outside it. The robot must start inside.
  margin: 1.0                # [m]
