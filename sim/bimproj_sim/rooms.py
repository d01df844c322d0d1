# SPDX-License-Identifier: Apache-2.0
"""The harder scenario rooms as real IFC4 models, built the way labmodel.generate_lab builds the lab
(the same builder: extruded boxes, openings voiding walls and filled by doors/windows, a work
schedule whose one task on TASK_DATE is assigned the layout objects), so they go through the
planner's import like any IFC file.

Room frame as in the lab: interior corner at the origin, x east, y north; the south and north
walls run over the corners. Positions along a wall (``u``) are x for south/north, y for west/east.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

TASK_DATE = dt.date(2026, 12, 14)


@dataclass(frozen=True)
class Hole:
    kind: str  # "door" | "window"
    wall: str  # "south" | "north" | "west" | "east"
    u: float  # start along the wall [m]
    width: float
    sill: float  # 0 for doors [m]
    height: float


@dataclass(frozen=True)
class Obj:
    ifc_class: str  # IfcOutlet | IfcAirTerminal
    name: str
    wall: str
    u: float  # centre along the wall [m]
    z: float  # centre height [m]
    size: tuple[float, float, float]  # width, height, depth from the wall [m]


@dataclass(frozen=True)
class Room:
    name: str
    width: float  # x [m]
    depth: float  # y [m]
    height: float
    holes: tuple[Hole, ...] = ()
    columns: tuple[tuple[float, float, float, float], ...] = ()  # x, y, sx, sy
    objects: tuple[Obj, ...] = field(default_factory=tuple)
    wall_thickness: float = 0.2
    slab_thickness: float = 0.2
    storeys: int = 1  # identical storeys stacked, one slab between each two
    object_storey: int = 0  # the storey (0 = lowest) whose copy of `objects` is laid out


SOCKET = (0.086, 0.086, 0.04)
GRILLE = (0.6, 0.3, 0.03)

ROOMS = {
    # Far (6-8 m) and oblique targets: a 16 x 10 x 4 m hall with two columns.
    "hall": Room("hall", 16.0, 10.0, 4.0, holes=(Hole("door", "west", 4.0, 1.5, 0.0, 2.4),),
                 columns=((5.0, 5.0, 0.5, 0.5), (11.0, 5.0, 0.5, 0.5)),
                 objects=(Obj("IfcOutlet", "Far socket", "east", 5.0, 0.45, SOCKET),
                          Obj("IfcAirTerminal", "Oblique grille", "north", 14.5, 3.0, GRILLE),
                          Obj("IfcOutlet", "Oblique socket", "north", 12.0, 0.45, SOCKET))),
    # A bare rectangle: 180-degree ambiguous without semantics; only the door breaks it.
    "symmetric": Room("sym", 7.0, 5.0, 3.0, holes=(Hole("door", "west", 2.0, 1.0, 0.0, 2.1),),
                      objects=(Obj("IfcOutlet", "Socket", "east", 2.5, 0.45, SOCKET),
                               Obj("IfcAirTerminal", "Grille", "north", 3.5, 2.2, GRILLE))),
    # Three identical rooms stacked (an apartment block, a hotel): only the height tells the storeys
    # apart, and the map's height is unknown at the start. The layout is on the middle storey.
    "stacked": Room("stack", 6.0, 5.0, 3.0, holes=(Hole("door", "south", 1.0, 0.9, 0.0, 2.1),
                                                    Hole("window", "west", 1.5, 1.2, 0.9, 1.2)),
                    objects=(Obj("IfcOutlet", "Socket", "north", 2.5, 0.3, SOCKET),
                             Obj("IfcAirTerminal", "Grille", "east", 2.5, 2.2, GRILLE)),
                    storeys=3, object_storey=1),
    # Degenerate along its axis except for the doors and the end walls.
    "corridor": Room("corridor", 30.0, 2.4, 2.8, holes=(Hole("door", "north", 6.0, 1.0, 0.0, 2.1),
                                                         Hole("door", "north", 18.0, 1.0, 0.0, 2.1)),
                     objects=(Obj("IfcOutlet", "Socket", "south", 12.0, 0.45, SOCKET),
                              Obj("IfcAirTerminal", "Grille", "north", 12.5, 2.2, GRILLE))),
}


def write(kind: str, path: Path) -> None:
    """Write room ``kind`` (a key of ROOMS) as IFC4 to ``path``."""
    import ifcopenshell.api.aggregate as agg
    from bimproj.planning import labmodel

    r = ROOMS[kind]
    b = labmodel._Builder(labmodel.LabParams(width=r.width, depth=r.depth, height=r.height))
    f = b.f
    objs: list[Any] = []
    first_storey = b.storey
    for level in range(r.storeys):
        if level:
            # Each storey its own IfcBuildingStorey at its elevation (the spatial structure a real
            # model has); the slab between two storeys is the lower one's ceiling slab only.
            z = level * (r.height + r.slab_thickness)
            st = b.entity("IfcBuildingStorey", f"storey-{level}", f"Level {level}")
            st.Elevation = z
            agg.assign_object(f, products=[st], relating_object=b.building)
            st.ObjectPlacement = b.placement(b.building.ObjectPlacement, (0.0, 0.0, z))
            b.storey = st
        objs += _storey(b, r, f"{r.name}-s{level}" if r.storeys > 1 else r.name, level)
    b.storey = first_storey
    _schedule(f, objs)
    f.write(str(path))


def _storey(b: Any, r: Room, n: str, level: int) -> list[Any]:
    """One storey's room in ``b.storey``; returns its layout objects (those of ``r.object_storey``)."""
    import ifcopenshell.api.feature as feat

    f = b.f
    W, D, H, t, s = r.width, r.depth, r.height, r.wall_thickness, r.slab_thickness
    spans = {"south": ((-t, -t, 0), (W + t, 0, H)), "north": ((-t, D, 0), (W + t, D + t, H)),
             "west": ((-t, 0, 0), (0, D, H)), "east": ((W, 0, 0), (W + t, D, H))}
    walls = {k: b.box_element("IfcWall", f"{n}-wall-{k}", f"Wall {k}", lo, hi, predefined="SOLIDWALL")[0]
             for k, (lo, hi) in spans.items()}
    if level == 0:
        b.box_element("IfcSlab", f"{n}-floor", "Floor slab", (-t, -t, -s), (W + t, D + t, 0), predefined="FLOOR")
    b.box_element("IfcSlab", f"{n}-ceiling", "Ceiling slab" if level + 1 < r.storeys or r.storeys == 1 else "Roof slab",
                  (-t, -t, H), (W + t, D + t, H + s), predefined="FLOOR")

    def across(wall: str, u0: float, u1: float, d0: float, d1: float, z0: float, z1: float) -> tuple[list[float], list[float]]:
        """A box spanning [u0, u1] along the wall and [d0, d1] across it (0 = inner face, + into the wall)."""
        if wall == "south":
            return [u0, -d1, z0], [u1, -d0, z1]
        if wall == "north":
            return [u0, D + d0, z0], [u1, D + d1, z1]
        if wall == "west":
            return [-d1, u0, z0], [-d0, u1, z1]
        return [W + d0, u0, z0], [W + d1, u1, z1]

    e = 0.05  # openings reach past both wall faces so the boolean cut is clean
    for k, h in enumerate(r.holes):
        key = f"{n}-{h.kind}-{k + 1}"
        lo, hi = across(h.wall, h.u, h.u + h.width, -e, t + e, h.sill, h.sill + h.height)
        opening, _ = b.box_element("IfcOpeningElement", f"{key}-opening", f"{key} opening", lo, hi,
                                   predefined="OPENING", contained=False)
        feat.add_feature(f, feature=opening, element=walls[h.wall])
        half = 0.02 if h.kind == "door" else 0.01
        plo, phi = across(h.wall, h.u, h.u + h.width, t / 2 - half, t / 2 + half, h.sill, h.sill + h.height)
        cls = "IfcDoor" if h.kind == "door" else "IfcWindow"
        el, _ = b.box_element(cls, key, f"{h.kind.capitalize()} {k + 1}", plo, phi,
                              predefined="DOOR" if h.kind == "door" else "WINDOW")
        el.OverallWidth, el.OverallHeight = h.width, h.height
        feat.add_filling(f, opening=opening, element=el)
    for k, (cx, cy, sx, sy) in enumerate(r.columns):
        b.box_element("IfcColumn", f"{n}-column-{k + 1}", f"Column {k + 1}", (cx - sx / 2, cy - sy / 2, 0),
                      (cx + sx / 2, cy + sy / 2, H), predefined="COLUMN")
    objs: list[Any] = []
    for k, o in enumerate(r.objects):
        w, hh, dep = o.size
        lo, hi = across(o.wall, o.u - w / 2, o.u + w / 2, -dep, 0.0, o.z - hh / 2, o.z + hh / 2)
        el, _ = b.box_element(o.ifc_class, f"{n}-object-{k + 1}", o.name, lo, hi,
                              predefined="POWEROUTLET" if o.ifc_class == "IfcOutlet" else "GRILLE")
        if level == r.object_storey:
            objs.append(el)
    return objs


def _schedule(f: Any, objs: list[Any]) -> None:
    """The work schedule: one task on TASK_DATE, assigned the layout objects."""
    with contextlib.redirect_stdout(io.StringIO()):  # ifcopenshell.api.sequence prints on import
        import ifcopenshell.api.sequence as seq
    ws = seq.add_work_schedule(f, name="Fit-out schedule")
    task = seq.add_task(f, work_schedule=ws, name="Layout", identification="L.1")
    tt = seq.add_task_time(f, task=task)
    tt.ScheduleStart = f"{TASK_DATE.isoformat()}T08:00:00"
    tt.ScheduleFinish = f"{TASK_DATE.isoformat()}T16:00:00"
    for el in objs:
        seq.assign_product(f, relating_product=el, related_object=task)
