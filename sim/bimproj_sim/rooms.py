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
    x0: float = 0.0  # where its interior corner is along x in a house of several units [m]
    space: bool = False  # an IfcSpace fills it (what the plan's work zone is made from)
    layout: bool = True  # its objects are in the layout task (one unit of a house holds the day's work)


def mirrored(r: Room, name: str, x0: float, *, layout: bool) -> Room:
    """``r`` reflected across a vertical plane along y (west and east swap; positions along the
    south and north walls count from the other end): the twin unit of a semi-detached house."""
    def u(wall: str, u0: float, width: float) -> tuple[str, float]:
        w = {"west": "east", "east": "west"}.get(wall, wall)
        return w, (r.width - u0 - width if wall in ("south", "north") else u0)

    holes = tuple(Hole(h.kind, *u(h.wall, h.u, h.width), h.width, h.sill, h.height) for h in r.holes)
    objs = tuple(Obj(o.ifc_class, o.name, *u(o.wall, o.u, 0.0), o.z, o.size) for o in r.objects)
    cols = tuple((r.width - cx, cy, sx, sy) for cx, cy, sx, sy in r.columns)
    return Room(name, r.width, r.depth, r.height, holes, cols, objs, r.wall_thickness, r.slab_thickness, r.storeys,
                r.object_storey, x0, r.space, layout)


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

# A semi-detached house: two units of 6 x 5 x 2.7 m, each the other's mirror image across the
# party wall (two 0.2 m leaves), each with its entrance door south, a window in its outer gable
# and one north, an IfcSpace and the same socket and grille. The day's layout is in the east unit
# only. Seen from inside, a unit is its twin reflected — no rigid motion maps one onto the other
# except through where the openings are, so it is the plan's work zone (the east unit's space)
# and the openings that must tell them apart.
_UNIT = Room("unit-w", 6.0, 5.0, 2.7, holes=(Hole("door", "south", 1.0, 1.0, 0.0, 2.1),
                                             Hole("window", "west", 1.5, 1.2, 0.9, 1.2),
                                             Hole("window", "north", 3.5, 1.2, 0.9, 1.2)),
             objects=(Obj("IfcOutlet", "Socket", "north", 2.0, 0.3, SOCKET),
                      Obj("IfcAirTerminal", "Grille", "east", 2.5, 2.2, GRILLE)),
             space=True, layout=False)
HOUSES = {"mirrored": (_UNIT, mirrored(_UNIT, "unit-e", 6.0 + 2 * 0.2, layout=True))}


def write(kind: str, path: Path) -> None:
    """Write room or house ``kind`` (a key of ROOMS or HOUSES) as IFC4 to ``path``."""
    import ifcopenshell.api.aggregate as agg
    from bimproj.planning import labmodel

    units = HOUSES.get(kind) or (ROOMS[kind],)
    r = units[0]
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
        for u in units:
            objs += _storey(b, u, f"{u.name}-s{level}" if u.storeys > 1 else u.name, level)
    b.storey = first_storey
    _schedule(f, objs)
    f.write(str(path))


def _storey(b: Any, r: Room, n: str, level: int) -> list[Any]:
    """One storey's room in ``b.storey``; returns its layout objects (those of ``r.object_storey``)."""
    import ifcopenshell.api.aggregate as agg
    import ifcopenshell.api.feature as feat

    f = b.f
    W, D, H, t, s = r.width, r.depth, r.height, r.wall_thickness, r.slab_thickness

    def box_element(cls: str, key: str, name: str, lo: Any, hi: Any, **kw: Any) -> tuple[Any, Any]:
        """b.box_element with the unit's corner at (x0, 0) of the storey."""
        return b.box_element(cls, key, name, (lo[0] + r.x0, *lo[1:]), (hi[0] + r.x0, *hi[1:]), **kw)

    spans = {"south": ((-t, -t, 0), (W + t, 0, H)), "north": ((-t, D, 0), (W + t, D + t, H)),
             "west": ((-t, 0, 0), (0, D, H)), "east": ((W, 0, 0), (W + t, D, H))}
    walls = {k: box_element("IfcWall", f"{n}-wall-{k}", f"Wall {k}", lo, hi, predefined="SOLIDWALL")[0]
             for k, (lo, hi) in spans.items()}
    if level == 0:
        box_element("IfcSlab", f"{n}-floor", "Floor slab", (-t, -t, -s), (W + t, D + t, 0), predefined="FLOOR")
    box_element("IfcSlab", f"{n}-ceiling", "Ceiling slab" if level + 1 < r.storeys or r.storeys == 1 else "Roof slab",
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
        opening, _ = box_element("IfcOpeningElement", f"{key}-opening", f"{key} opening", lo, hi,
                                   predefined="OPENING", contained=False)
        feat.add_feature(f, feature=opening, element=walls[h.wall])
        half = 0.02 if h.kind == "door" else 0.01
        plo, phi = across(h.wall, h.u, h.u + h.width, t / 2 - half, t / 2 + half, h.sill, h.sill + h.height)
        cls = "IfcDoor" if h.kind == "door" else "IfcWindow"
        el, _ = box_element(cls, key, f"{h.kind.capitalize()} {k + 1}", plo, phi,
                              predefined="DOOR" if h.kind == "door" else "WINDOW")
        el.OverallWidth, el.OverallHeight = h.width, h.height
        feat.add_filling(f, opening=opening, element=el)
    for k, (cx, cy, sx, sy) in enumerate(r.columns):
        box_element("IfcColumn", f"{n}-column-{k + 1}", f"Column {k + 1}", (cx - sx / 2, cy - sy / 2, 0),
                      (cx + sx / 2, cy + sy / 2, H), predefined="COLUMN")
    objs: list[Any] = []
    for k, o in enumerate(r.objects):
        w, hh, dep = o.size
        lo, hi = across(o.wall, o.u - w / 2, o.u + w / 2, -dep, 0.0, o.z - hh / 2, o.z + hh / 2)
        el, _ = box_element(o.ifc_class, f"{n}-object-{k + 1}", o.name, lo, hi,
                              predefined="POWEROUTLET" if o.ifc_class == "IfcOutlet" else "GRILLE")
        if level == r.object_storey and r.layout:
            objs.append(el)
    if r.space:
        space, _ = box_element("IfcSpace", f"{n}-space", f"Unit {n}", (0, 0, 0), (W, D, H), predefined="INTERNAL",
                               contained=False)
        agg.assign_object(f, products=[space], relating_object=b.storey)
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
