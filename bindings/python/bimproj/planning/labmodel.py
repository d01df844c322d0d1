# SPDX-License-Identifier: Apache-2.0
"""The paper's lab experiment (paper §4.1) as a real IFC4 model, generated so that it can be varied.

A rectangular room (interior ``width`` x ``depth`` x ``height``) closed by four extruded IfcWalls
of real thickness, a floor slab and a ceiling slab; a door (south wall) and a window (west wall)
in IfcOpeningElements (IfcRelVoidsElement + IfcRelFillsElement); two sockets (IfcOutlet) flush on
the north wall and one grille (IfcAirTerminal) flush on the east wall — two perpendicular walls —
each a small box whose back face lies exactly on the wall's inner face. A work schedule holds a
summary task (no dates of its own) nesting the layout task on ``task_date`` (sockets assigned by
IfcRelAssignsToProduct, the grille by IfcRelAssignsToProcess, so both links are exercised) and a
ceiling task on the next day.

The room's interior corner (x=0, y=0, z=0 of the floor) sits at ``origin`` in the bim frame; a
large origin (e.g. 500000 m) proves that nothing downstream assumes a model near (0, 0, 0).
:func:`generate_lab` returns the analytic ground truth beside the file.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import io
import os
import uuid
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

_NS = uuid.UUID("6f1c3a52-8d1e-4c7a-9a53-2b7f0c1d9e41")


@dataclass(frozen=True)
class LabParams:
    """Dimensions in metres, bim frame (x east, y north, z up)."""

    width: float = 6.0  #: interior extent along x [m]
    depth: float = 5.0  #: interior extent along y [m]
    height: float = 3.0  #: floor to ceiling [m]
    wall_thickness: float = 0.2  #: [m]
    slab_thickness: float = 0.2  #: floor and ceiling slabs [m]
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: interior floor corner in bim [m] (site placement)
    door_x: float = 1.0  #: door's left jamb, from the west wall, south wall [m]
    door_size: tuple[float, float] = (0.9, 2.1)  #: width, height [m]
    window_y: float = 1.5  #: window's south jamb, west wall [m]
    window_sill: float = 0.9  #: [m]
    window_size: tuple[float, float] = (1.2, 1.2)  #: width, height [m]
    sockets_x: tuple[float, float] = (2.0, 3.0)  #: socket centres along the north wall [m]
    socket_z: float = 0.3  #: socket centre height [m]
    socket_size: tuple[float, float, float] = (0.086, 0.086, 0.04)  #: width, height, depth from the wall [m]
    grille_y: float = 2.5  #: grille centre along the east wall [m]
    grille_z: float = 2.2  #: grille centre height [m]
    grille_size: tuple[float, float, float] = (0.6, 0.3, 0.03)  #: width, height, depth [m]
    task_date: dt.date = dt.date(2026, 12, 14)  #: the layout task's day
    task_name: str = "Layout sockets and grille"
    #: optional, in the layout task too: a 0.6 x 0.6 x 0.06 m ceiling light (IfcLightFixture) under the
    #: ceiling, centred at (x, y) [m] — a target only a tilted projector serves from close by
    ceiling_light: tuple[float, float] | None = None
    #: optional, in the layout task too: a partition to build (IfcWall), the box (x0, y0, x1, y1, top)
    #: from the floor up to ``top`` [m]; reaching a wall face or the ceiling, it is laid out there too
    partition: tuple[float, float, float, float, float] | None = None
    #: the file's length unit (every other field stays in metres): "METRE", "MILLIMETRE" or "INCH",
    #: the units authoring tools write, so unit handling is tested without a third-party model
    length_unit: str = "METRE"
    #: PredefinedType of the floor and the ceiling slab: ("BASESLAB", "ROOF") is how authoring tools
    #: write a one-storey building whose ceiling is the roof (the floor must still be the base slab)
    slab_types: tuple[str, str] = ("FLOOR", "FLOOR")
    #: optional, in the layout task too: 0.6 x 0.6 x 0.05 m ceiling diffusers (IfcAirTerminal,
    #: DIFFUSER) hanging from the ceiling, centred at each (x, y) [m]
    ceiling_diffusers: tuple[tuple[float, float], ...] = ()
    #: optional, in the layout task too: 1.0 x 0.6 x 0.1 m radiators (IfcSpaceHeater) on brackets,
    #: (wall, centre along the wall from its west/south end, gap to the wall face) [-, m, m], 0.15 m
    #: above the floor: a layout base found across a real gap (the planner's standoff pass)
    heaters: tuple[tuple[str, float, float], ...] = ()


#: metres per unit of each length unit the generator can write
LENGTH_UNITS = {"METRE": 1.0, "MILLIMETRE": 0.001, "INCH": 0.0254}


@dataclass(frozen=True)
class Box:
    """Axis-aligned box in the bim frame [m]."""

    min: npt.NDArray[np.float64]
    max: npt.NDArray[np.float64]


@dataclass(frozen=True)
class Plane:
    """``normal . p = offset`` in the bim frame; ``normal`` points into the room."""

    normal: npt.NDArray[np.float64]
    offset: float


@dataclass(frozen=True)
class LabObject:
    name: str
    guid: str
    ifc_class: str
    box: Box
    wall: str  #: the host wall's key in LabTruth.walls
    wall_guid: str
    base_plane: Plane  #: the wall's inner face, on which its outline lies


@dataclass(frozen=True)
class LabTruth:
    params: LabParams
    origin: npt.NDArray[np.float64]
    walls: dict[str, tuple[str, Box, Plane]]  #: "south"/"north"/"west"/"east" -> guid, box, inner face
    floor: tuple[str, Box, Plane]  #: slab guid, box, its top face (normal +z)
    ceiling: tuple[str, Box, Plane]  #: slab guid, box, its bottom face (normal -z)
    door: tuple[str, Box]
    window: tuple[str, Box]
    objects: list[LabObject]
    schedule_guid: str
    task_guid: str
    ceiling_task_guid: str
    guids: dict[str, str] = field(default_factory=dict)  #: name -> GUID of every generated element


def _guid(name: str) -> str:
    import ifcopenshell.guid

    return str(ifcopenshell.guid.compress(uuid.uuid5(_NS, "bimproj-lab/" + name).hex))


class _Builder:
    def __init__(self, p: LabParams) -> None:
        import ifcopenshell.api.context
        import ifcopenshell.api.project
        import ifcopenshell.api.unit

        self.p = p
        if p.length_unit not in LENGTH_UNITS:
            raise ValueError(f"length_unit {p.length_unit!r}: one of {', '.join(LENGTH_UNITS)}")
        self.k = 1.0 / LENGTH_UNITS[p.length_unit]  # file units per metre
        self.f = ifcopenshell.api.project.create_file(version="IFC4")
        f = self.f
        self.owner = None
        self.project = self.entity("IfcProject", "Project", "bimproj lab")
        if p.length_unit == "INCH":
            length = ifcopenshell.api.unit.add_conversion_based_unit(f, name="inch")
        else:
            length = f.createIfcSIUnit(None, "LENGTHUNIT", "MILLI" if p.length_unit == "MILLIMETRE" else None,
                                       "METRE")
        units = [length,
                 f.createIfcSIUnit(None, "AREAUNIT", None, "SQUARE_METRE"),
                 f.createIfcSIUnit(None, "VOLUMEUNIT", None, "CUBIC_METRE"),
                 f.createIfcSIUnit(None, "PLANEANGLEUNIT", None, "RADIAN")]
        ifcopenshell.api.unit.assign_unit(f, units=units)
        model = ifcopenshell.api.context.add_context(f, context_type="Model")
        self.body = ifcopenshell.api.context.add_context(
            f, context_type="Model", context_identifier="Body", target_view="MODEL_VIEW", parent=model)
        self.site = self.entity("IfcSite", "Site", "Site")
        self.building = self.entity("IfcBuilding", "Building", "Lab building")
        self.storey = self.entity("IfcBuildingStorey", "Storey", "Lab floor")
        self.storey.Elevation = 0.0
        import ifcopenshell.api.aggregate as agg

        agg.assign_object(f, products=[self.site], relating_object=self.project)
        agg.assign_object(f, products=[self.building], relating_object=self.site)
        agg.assign_object(f, products=[self.storey], relating_object=self.building)
        self.site.ObjectPlacement = self.placement(None, p.origin)
        self.building.ObjectPlacement = self.placement(self.site.ObjectPlacement, (0.0, 0.0, 0.0))
        self.storey.ObjectPlacement = self.placement(self.building.ObjectPlacement, (0.0, 0.0, 0.0))
        self.guids: dict[str, str] = {}

    def entity(self, cls: str, key: str, name: str, predefined: str | None = None) -> Any:
        import ifcopenshell.api.root

        e = ifcopenshell.api.root.create_entity(self.f, ifc_class=cls, name=name, predefined_type=predefined)
        e.GlobalId = _guid(key)
        return e

    def placement(self, rel_to: Any, xyz: tuple[float, float, float] | npt.NDArray[np.float64]) -> Any:
        f = self.f
        axis = f.createIfcAxis2Placement3D(f.createIfcCartesianPoint([float(v) * self.k for v in xyz]), None, None)
        return f.createIfcLocalPlacement(rel_to, axis)

    def box_rep(self, size: npt.NDArray[np.float64]) -> Any:
        """Body: a box [0, size] in the element's local frame (rectangle profile, extruded +z)."""
        f = self.f
        size = np.asarray(size, float) * self.k
        pos2 = f.createIfcAxis2Placement2D(f.createIfcCartesianPoint([float(size[0]) / 2, float(size[1]) / 2]), None)
        prof = f.createIfcRectangleProfileDef("AREA", None, pos2, float(size[0]), float(size[1]))
        pos3 = f.createIfcAxis2Placement3D(f.createIfcCartesianPoint([0.0, 0.0, 0.0]), None, None)
        solid = f.createIfcExtrudedAreaSolid(prof, pos3, f.createIfcDirection([0.0, 0.0, 1.0]), float(size[2]))
        rep = f.createIfcShapeRepresentation(self.body, "Body", "SweptSolid", [solid])
        return f.createIfcProductDefinitionShape(None, None, [rep])

    def box_element(self, cls: str, key: str, name: str, lo: Any, hi: Any, predefined: str | None = None,
                    rel_to: Any = None, rel_origin: Any = None, contained: bool = True) -> tuple[Any, Box]:
        """An element whose body is the box [lo, hi] (room coordinates, relative to the interior corner)."""
        import ifcopenshell.api.spatial

        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        e = self.entity(cls, key, name, predefined)
        base = rel_to if rel_to is not None else self.storey.ObjectPlacement
        local = lo - (np.asarray(rel_origin, float) if rel_origin is not None else 0.0)
        e.ObjectPlacement = self.placement(base, local)
        e.Representation = self.box_rep(hi - lo)
        if contained:
            ifcopenshell.api.spatial.assign_container(self.f, products=[e], relating_structure=self.storey)
        self.guids[key] = str(e.GlobalId)
        o = np.asarray(self.p.origin, float)
        return e, Box(o + lo, o + hi)


def generate_lab(path: str | os.PathLike[str] | None = None, params: LabParams | None = None) -> tuple[Any, LabTruth]:
    """Build the lab model; write it to ``path`` if given. Returns (ifcopenshell.file, LabTruth)."""
    import ifcopenshell.api.feature as feat
    import ifcopenshell.api.type as typ

    p = params or LabParams()
    if min(p.width, p.depth, p.height, p.wall_thickness, p.slab_thickness) <= 0:
        raise ValueError("lab dimensions must be positive")
    b = _Builder(p)
    f = b.f
    W, D, H, t, s = p.width, p.depth, p.height, p.wall_thickness, p.slab_thickness
    o = np.asarray(p.origin, float)

    def plane(n: list[float], point_room: list[float]) -> Plane:
        nn = np.asarray(n, float)
        return Plane(nn, float(nn @ (o + np.asarray(point_room, float))))

    walls: dict[str, tuple[str, Box, Plane]] = {}
    wall_ents: dict[str, Any] = {}
    specs: dict[str, tuple[Any, Any, list[float], list[float]]] = {  # key: (lo, hi, inner-face normal, a point on the inner face)
        "south": ((-t, -t, 0), (W + t, 0, H), [0, 1, 0], [0, 0, 0]),
        "north": ((-t, D, 0), (W + t, D + t, H), [0, -1, 0], [0, D, 0]),
        "west": ((-t, 0, 0), (0, D, H), [1, 0, 0], [0, 0, 0]),
        "east": ((W, 0, 0), (W + t, D, H), [-1, 0, 0], [W, 0, 0]),
    }
    for k, (lo, hi, n, pt) in specs.items():
        e, box = b.box_element("IfcWall", f"wall-{k}", f"Wall {k}", lo, hi, predefined="SOLIDWALL")
        wall_ents[k] = e
        walls[k] = (str(e.GlobalId), box, plane(n, pt))
    fl, flbox = b.box_element("IfcSlab", "floor", "Floor slab", (-t, -t, -s), (W + t, D + t, 0),
                              predefined=p.slab_types[0])
    ce, cebox = b.box_element("IfcSlab", "ceiling", "Ceiling slab", (-t, -t, H), (W + t, D + t, H + s),
                              predefined=p.slab_types[1])

    def hosted(kind: str, key: str, wall: str, lo: list[float], hi: list[float], panel_lo: list[float],
               panel_hi: list[float]) -> tuple[str, Box]:
        wall_e = wall_ents[wall]
        opening, _ = b.box_element("IfcOpeningElement", f"{key}-opening", f"{key} opening", lo, hi,
                                   predefined="OPENING", contained=False)
        feat.add_feature(f, feature=opening, element=wall_e)
        el, box = b.box_element(kind, key, key.capitalize(), panel_lo, panel_hi,
                                predefined="DOOR" if kind == "IfcDoor" else "WINDOW")
        el.OverallWidth, el.OverallHeight = (v * b.k for v in (p.door_size if kind == "IfcDoor" else p.window_size))
        feat.add_filling(f, opening=opening, element=el)
        return str(el.GlobalId), box

    e = 0.05  # openings reach past both wall faces so the boolean cut is clean
    dw, dh = p.door_size
    door = hosted("IfcDoor", "door", "south", [p.door_x, -t - e, 0], [p.door_x + dw, e, dh],
                  [p.door_x, -t / 2 - 0.02, 0], [p.door_x + dw, -t / 2 + 0.02, dh])
    ww, wh = p.window_size
    window = hosted("IfcWindow", "window", "west", [-t - e, p.window_y, p.window_sill],
                    [e, p.window_y + ww, p.window_sill + wh],
                    [-t / 2 - 0.01, p.window_y, p.window_sill], [-t / 2 + 0.01, p.window_y + ww, p.window_sill + wh])

    outlet_type = b.entity("IfcOutletType", "socket-type", "Socket 2-pole", "POWEROUTLET")
    grille_type = b.entity("IfcAirTerminalType", "grille-type", "Grille 600x300", "GRILLE")
    objects: list[LabObject] = []
    obj_ents: list[Any] = []
    sw, sh, sd = p.socket_size
    for i, x in enumerate(p.sockets_x):
        name = f"Socket {i + 1}"
        el, box = b.box_element("IfcOutlet", f"socket-{i + 1}", name, (x - sw / 2, D - sd, p.socket_z - sh / 2),
                                (x + sw / 2, D, p.socket_z + sh / 2), predefined="POWEROUTLET")
        objects.append(LabObject(name, str(el.GlobalId), "IfcOutlet", box, "north", walls["north"][0], walls["north"][2]))
        obj_ents.append(el)
    gw, gh, gd = p.grille_size
    el, box = b.box_element("IfcAirTerminal", "grille", "Grille", (W - gd, p.grille_y - gw / 2, p.grille_z - gh / 2),
                            (W, p.grille_y + gw / 2, p.grille_z + gh / 2), predefined="GRILLE")
    objects.append(LabObject("Grille", str(el.GlobalId), "IfcAirTerminal", box, "east", walls["east"][0], walls["east"][2]))
    obj_ents.append(el)
    extra: list[Any] = []  # optional task items; not in LabTruth.objects (wall-mounted, scored as such)
    if p.ceiling_light is not None:
        lx, ly = p.ceiling_light
        el, _ = b.box_element("IfcLightFixture", "ceiling-light", "Ceiling light", (lx - 0.3, ly - 0.3, H - 0.06),
                              (lx + 0.3, ly + 0.3, H), predefined="DIRECTIONSOURCE")
        extra.append(el)
    if p.partition is not None:
        x0, y0, x1, y1, top = p.partition
        if not (x1 > x0 and y1 > y0 and 0 < top <= H):
            raise ValueError("partition: expected x0 < x1, y0 < y1 and 0 < top <= height")
        el, _ = b.box_element("IfcWall", "partition", "Partition", (x0, y0, 0.0), (x1, y1, top), predefined="PARTITIONING")
        extra.append(el)
    for i, (dx, dy) in enumerate(p.ceiling_diffusers):
        el, _ = b.box_element("IfcAirTerminal", f"diffuser-{i + 1}", f"Diffuser {i + 1}", (dx - 0.3, dy - 0.3, H - 0.05),
                              (dx + 0.3, dy + 0.3, H), predefined="DIFFUSER")
        extra.append(el)
    for i, (wall, along, gap) in enumerate(p.heaters):
        # (lo, hi) of a 1.0 m wide, 0.6 m high, 0.1 m deep body, `gap` off the wall's inner face
        lo_hi = {"north": ((along - 0.5, D - gap - 0.1), (along + 0.5, D - gap)),
                 "south": ((along - 0.5, gap), (along + 0.5, gap + 0.1)),
                 "west": ((gap, along - 0.5), (gap + 0.1, along + 0.5)),
                 "east": ((W - gap - 0.1, along - 0.5), (W - gap, along + 0.5))}
        if wall not in lo_hi or not 0 <= gap < 0.5:
            raise ValueError("heaters: (north|south|west|east, along, gap) with 0 <= gap < 0.5 m")
        (x0, y0), (x1, y1) = lo_hi[wall]
        el, _ = b.box_element("IfcSpaceHeater", f"heater-{i + 1}", f"Radiator {i + 1}", (x0, y0, 0.15), (x1, y1, 0.75),
                              predefined="RADIATOR")
        extra.append(el)
    typ.assign_type(f, related_objects=obj_ents[:2], relating_type=outlet_type, should_map_representations=False)
    typ.assign_type(f, related_objects=[obj_ents[2]], relating_type=grille_type, should_map_representations=False)

    # ifcopenshell.api.sequence prints a note about an optional dependency on import: keep stdout clean.
    with contextlib.redirect_stdout(io.StringIO()):
        import ifcopenshell.api.sequence as seq
    ws = seq.add_work_schedule(f, name="Fit-out schedule")
    ws.GlobalId = _guid("schedule")
    summary = seq.add_task(f, work_schedule=ws, name="Fit-out", identification="F")
    summary.GlobalId = _guid("task-summary")
    task = seq.add_task(f, parent_task=summary, name=p.task_name, identification="F.1")
    task.GlobalId = _guid("task-layout")
    d0 = p.task_date
    tt = seq.add_task_time(f, task=task)
    # set as IfcDateTime strings: edit_task_time would shift naive times by the local time zone
    tt.ScheduleStart = f"{d0.isoformat()}T08:00:00"
    tt.ScheduleFinish = f"{d0.isoformat()}T16:00:00"
    for el in obj_ents[:2] + extra:
        seq.assign_product(f, relating_product=el, related_object=task)
    seq.assign_process(f, relating_process=task, related_object=obj_ents[2])
    d1 = d0 + dt.timedelta(days=1)
    ctask = seq.add_task(f, parent_task=summary, name="Install ceiling", identification="F.2")
    ctask.GlobalId = _guid("task-ceiling")
    ctt = seq.add_task_time(f, task=ctask)
    # EarlyStart/EarlyFinish only: the fallback when Schedule* dates are absent
    ctt.EarlyStart = f"{d1.isoformat()}T08:00:00"
    ctt.EarlyFinish = f"{d1.isoformat()}T16:00:00"
    seq.assign_product(f, relating_product=ce, related_object=ctask)

    truth = LabTruth(
        params=p, origin=o, walls=walls,
        floor=(str(fl.GlobalId), flbox, plane([0, 0, 1], [0, 0, 0])),
        ceiling=(str(ce.GlobalId), cebox, plane([0, 0, -1], [0, 0, H])),
        door=door, window=window, objects=objects,
        schedule_guid=str(ws.GlobalId), task_guid=str(task.GlobalId), ceiling_task_guid=str(ctask.GlobalId),
        guids=dict(b.guids),
    )
    if path is not None:
        f.write(str(path))
    return f, truth
