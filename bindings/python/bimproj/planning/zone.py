# SPDX-License-Identifier: Apache-2.0
"""The plan's work zone (docs/plan.md "Work zone", DESIGN.md §4.3).

Where the robot is assumed to start: the IfcSpaces its goals stand in and its items are in, each
on the floor height of its goals, the footprint (xy convex hull of the space's geometry) grown by
``zone.margin``. A goal that stands in no space gives its storey's footprint instead (every element
of the storey), so a model without spaces still has a zone, only a coarser one. bimprojd discards
alignment hypotheses that put the robot outside every region (``align.zone = plan``), which is what
lets a plan on one storey of identical stacked storeys be served.

A convex hull over-approximates an L-shaped room: the zone is a prior that must never exclude
where the robot really is, so larger is the safe side.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .ifcmodel import IfcModel, Space

_GROW_SEGMENTS = 16  #: the margin's disc as a polygon (circumscribed, so the growth is at least `margin`)


def convex_hull(xy: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (N, 2) points; collinear points dropped."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(xy, float).reshape(-1, 2)})
    if len(pts) <= 2:
        return np.asarray(pts, float).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1], float)


def grown_hull(xy: npt.NDArray[np.float64], margin: float) -> npt.NDArray[np.float64]:
    """The convex hull of ``xy`` grown by at least ``margin`` (Minkowski sum with a circumscribed disc)."""
    pts = np.asarray(xy, float).reshape(-1, 2)
    if margin > 0:
        r = margin / math.cos(math.pi / _GROW_SEGMENTS)
        a = np.arange(_GROW_SEGMENTS) * (2 * math.pi / _GROW_SEGMENTS)
        disc = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        pts = (pts[:, None, :] + disc[None, :, :]).reshape(-1, 2)
    return convex_hull(pts)


def _inside(poly: npt.NDArray[np.float64], x: float, y: float) -> bool:
    inside = False
    n = len(poly)
    for i in range(n):
        (ax, ay), (bx, by) = poly[i], poly[i - 1]
        if (ay > y) != (by > y) and x < (bx - ax) * (y - ay) / (by - ay) + ax:
            inside = not inside
    return inside


def work_zone(model: IfcModel, goals: list[dict[str, Any]], items: list[dict[str, Any]], margin: float,
              spaces: Sequence[Space] | None = None) -> dict[str, Any]:
    """plan.json ``zone``: {``margin``, ``regions``: [{``kind`` (space | storey), ``guid``, ``name``,
    ``storey_guid``, ``storey``, ``floor_z``, ``goals``, ``polygon`` [[x, y], ...] (grown, CCW)}]}.
    ``spaces``: at least those of the goals' storeys, those in no storey and the items' own
    (IfcModel.spaces_of); None: every space of the model."""
    footprints: dict[str, npt.NDArray[np.float64]] = {}
    space_meta: dict[str, Any] = {}
    for sp in model.spaces if spaces is None else spaces:
        if len(sp.vertices) >= 3:
            footprints[sp.guid] = convex_hull(sp.vertices[:, :2])
            space_meta[sp.guid] = sp
    item_space = {}
    for it in items:
        if it["guid"] in model:
            e = model.element(it["guid"])
            if e.space_guid:
                item_space[it["guid"]] = e.space_guid
    # (kind, guid, floor_z rounded) -> region
    regions: dict[tuple[str, str, float], dict[str, Any]] = {}

    def add(kind: str, guid: str, name: str, storey_guid: str, storey: str, floor_z: float, goal_id: str,
            xy: npt.NDArray[np.float64]) -> None:
        key = (kind, guid, round(floor_z, 3))
        r = regions.get(key)
        if r is None:
            poly = grown_hull(xy, margin)
            r = regions[key] = {"kind": kind, "guid": guid, "name": name, "storey_guid": storey_guid, "storey": storey,
                                "floor_z": float(floor_z), "goals": [],
                                "polygon": [[float(x), float(y)] for x, y in poly]}
        if goal_id not in r["goals"]:
            r["goals"].append(goal_id)

    for g in goals:
        sg, fz = g.get("storey_guid") or "", float(g["floor_z"])
        mine: set[str] = set()
        for guid, fp in footprints.items():
            sp = space_meta[guid]
            if (not sg or sp.storey_guid == sg) and _inside(fp, float(g["x"]), float(g["y"])):
                mine.add(guid)
        for ig in g["items"]:
            s = item_space.get(ig)
            if s in footprints and (not sg or space_meta[s].storey_guid == sg):
                mine.add(s)
        for guid in sorted(mine):
            sp = space_meta[guid]
            add("space", guid, sp.name, sp.storey_guid, g.get("storey") or "", fz, g["id"], footprints[guid])
        if not any(_inside(footprints[s], float(g["x"]), float(g["y"])) for s in mine):
            # The goal stands in no space: its storey's footprint (every element on it), else the goal itself.
            pts = [e.vertices[:, :2] for e in model.elements if sg and e.storey_guid == sg and len(e.vertices)]
            xy = np.concatenate(pts) if pts else np.array([[float(g["x"]), float(g["y"])]])
            add("storey", sg, g.get("storey") or "", sg, g.get("storey") or "", fz, g["id"], xy)
    return {"margin": float(margin), "regions": list(regions.values())}
