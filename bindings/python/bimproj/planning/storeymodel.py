# SPDX-License-Identifier: Apache-2.0
"""A multi-storey building as a real IFC4 model, generated so that its floors can be varied.

``storeys`` identical rooms stacked one above the other (interior ``width`` x ``depth``, clear
height ``height``), each closed by four IfcWalls, with an IfcSpace filling it, a socket
(IfcOutlet) on its north wall, a grille (IfcAirTerminal) on its east wall and a ceiling light
(IfcLightFixture) under its ceiling. Storey ``i``'s floor slab (top at its finished floor) is
contained in storey ``i``; the top storey is covered by a ROOF slab. Variations, each a case the
planner's floor rules must get right (docs/plan.md "Floors"):

- ``ground_slab=False``: no slab under the ground storey (as many exports do): its floor is the
  bottom of its IfcSpace, which lies ``storey_offset`` above the storey's elevation;
- ``suspended_ceiling``: an IfcCovering CEILING panel hung ``plenum`` below each slab above,
  the light under it — a horizontal, upward face that is not a floor;
- ``floor_covering``: an IfcCovering FLOORING screed on each slab: the robot stands on its top;
- ``items_in_space``: items contained in their IfcSpace (which the storey aggregates) instead of
  the storey itself.

:func:`generate_storeys` returns the analytic floors and the items of each storey beside the file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from .labmodel import LabParams, _Builder, _guid


@dataclass(frozen=True)
class StoreyParams:
    """Dimensions in metres, bim frame (x east, y north, z up)."""

    storeys: int = 2
    width: float = 7.0  #: interior extent along x [m]
    depth: float = 6.0  #: interior extent along y [m]
    height: float = 2.8  #: finished floor to slab soffit [m]
    wall_thickness: float = 0.2  #: [m]
    slab_thickness: float = 0.2  #: [m]
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: ground storey's interior corner [m]
    storey_offset: float = 0.0  #: finished floor above the storey elevation [m]
    ground_slab: bool = True
    suspended_ceiling: bool = False
    plenum: float = 0.05  #: gap between a suspended ceiling panel and the slab above [m]
    ceiling_panel: float = 0.02  #: panel thickness [m]
    floor_covering: float = 0.0  #: screed thickness on each slab (0 = none) [m]
    items_in_space: bool = False
    name: str = "stacked"  #: GUID namespace: two models with the same name share GUIDs

    @property
    def pitch(self) -> float:
        """Floor-to-floor height [m]."""
        return self.height + self.slab_thickness + self.floor_covering


@dataclass(frozen=True)
class StoreyTruth:
    params: StoreyParams
    storey_guids: list[str]  #: bottom up
    elevations: list[float]  #: storey elevations, bim [m]
    floors: list[float]  #: the floor each storey's items are laid out from, bim [m]
    floor_sources: list[str]  #: "slab", "covering", "space" per storey
    items: list[dict[str, str]]  #: per storey: "socket", "grille", "light" -> GUID
    guids: dict[str, str] = field(default_factory=dict)  #: key -> GUID of every generated element


def generate_storeys(path: str | os.PathLike[str] | None = None,
                     params: StoreyParams | None = None) -> tuple[Any, StoreyTruth]:
    """Build the model; write it to ``path`` if given. Returns (ifcopenshell.file, StoreyTruth)."""
    import ifcopenshell.api.aggregate as agg
    import ifcopenshell.api.spatial as spatial

    p = params or StoreyParams()
    if p.storeys < 1 or min(p.width, p.depth, p.height, p.wall_thickness, p.slab_thickness) <= 0:
        raise ValueError("storey model dimensions must be positive")
    b = _Builder(LabParams(origin=p.origin))  # one project, site, building and its first storey (origin only)
    f = b.f
    W, D, H, t, s, c = p.width, p.depth, p.height, p.wall_thickness, p.slab_thickness, p.floor_covering
    ns = p.name
    storeys = [b.storey]
    b.storey.Name = "Storey 0"
    b.storey.GlobalId = _guid(f"{ns}/storey-0")
    for i in range(1, p.storeys):
        st = b.entity("IfcBuildingStorey", f"{ns}/storey-{i}", f"Storey {i}")
        agg.assign_object(f, products=[st], relating_object=b.building)
        storeys.append(st)
    elevations, floors, sources, items = [], [], [], []
    for i, st in enumerate(storeys):
        ffl = i * p.pitch  # finished floor level, room coordinates
        elev = ffl - p.storey_offset
        st.Elevation = elev
        st.ObjectPlacement = b.placement(b.building.ObjectPlacement, (0.0, 0.0, elev))
        b.storey = st  # box_element places and contains in b.storey
        rel = (0.0, 0.0, elev)

        def box(cls: str, key: str, name: str, lo: Any, hi: Any, predefined: str | None = None,
                contained: bool = True, _rel: Any = rel) -> Any:
            e, _ = b.box_element(cls, f"{ns}/{key}", name, lo, hi, predefined=predefined, rel_origin=_rel,
                                 contained=contained)
            return e

        for k, (lo, hi) in {
            "south": ((-t, -t, ffl), (W + t, 0, ffl + H)), "north": ((-t, D, ffl), (W + t, D + t, ffl + H)),
            "west": ((-t, 0, ffl), (0, D, ffl + H)), "east": ((W, 0, ffl), (W + t, D, ffl + H)),
        }.items():
            box("IfcWall", f"wall-{k}-{i}", f"Wall {k} {i}", lo, hi, predefined="SOLIDWALL")
        if i > 0 or p.ground_slab:
            box("IfcSlab", f"slab-{i}", f"Floor slab {i}", (-t, -t, ffl - c - s), (W + t, D + t, ffl - c),
                predefined="FLOOR")
            if c > 0:
                box("IfcCovering", f"screed-{i}", f"Screed {i}", (0, 0, ffl - c), (W, D, ffl), predefined="FLOORING")
            floors.append(ffl + p.origin[2])
            sources.append("covering" if c > 0 else "slab")
        else:
            floors.append(ffl + p.origin[2])
            sources.append("space")
        elevations.append(elev + p.origin[2])
        if i == p.storeys - 1:
            box("IfcSlab", "roof", "Roof slab", (-t, -t, ffl + H), (W + t, D + t, ffl + H + s), predefined="ROOF")
        soffit = ffl + H
        if p.suspended_ceiling:
            top = soffit - p.plenum
            box("IfcCovering", f"ceiling-{i}", f"Suspended ceiling {i}", (0, 0, top - p.ceiling_panel), (W, D, top),
                predefined="CEILING")
            soffit = top - p.ceiling_panel
        space = box("IfcSpace", f"space-{i}", f"Room {i}", (0, 0, ffl), (W, D, ffl + H), predefined="INTERNAL",
                    contained=False)
        agg.assign_object(f, products=[space], relating_object=st)
        its = {
            "socket": box("IfcOutlet", f"socket-{i}", f"Socket {i}", (W / 2 - 0.043, D - 0.04, ffl + 0.257),
                          (W / 2 + 0.043, D, ffl + 0.343), predefined="POWEROUTLET"),
            "grille": box("IfcAirTerminal", f"grille-{i}", f"Grille {i}", (W - 0.03, D / 2 - 0.3, ffl + 2.05),
                          (W, D / 2 + 0.3, ffl + 2.35), predefined="GRILLE"),
            "light": box("IfcLightFixture", f"light-{i}", f"Light {i}", (W / 2 - 0.3, D / 2 - 0.3, soffit - 0.06),
                         (W / 2 + 0.3, D / 2 + 0.3, soffit), predefined="DIRECTIONSOURCE"),
        }
        if p.items_in_space:
            for e in its.values():
                spatial.unassign_container(f, products=[e])
                spatial.assign_container(f, products=[e], relating_structure=space)
        items.append({k: str(e.GlobalId) for k, e in its.items()})
    truth = StoreyTruth(p, [str(x.GlobalId) for x in storeys], elevations, floors, sources, items, dict(b.guids))
    if path is not None:
        f.write(str(path))
    return f, truth


__all__ = ["StoreyParams", "StoreyTruth", "generate_storeys"]
