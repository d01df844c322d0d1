# SPDX-License-Identifier: Apache-2.0
"""Sim worlds from IFC, through the planner's own import: load_model (tessellation cache) and
build_site_map — so planner, daemon and simulator share one model.

The as-built mesh is every tessellated element except glass (IfcWindow: LiDAR and light pass)
and the products being laid out (the scenario's ``date``/``guids`` selection: they are not
installed yet). The site map is exactly what the planner publishes. Deviations (world.py) then
act on elements by GUID, IFC name or role:

- ``wall-north`` / ``wall-south`` / ``wall-east`` / ``wall-west``: the IfcWall whose centre lies
  farthest that way from the walls' common centre (x east, y north);
- ``door-1``, ``window-1``, ``column-1``, ... : IfcDoor / IfcWindow / IfcColumn in order of x, then y
  of their centre (``door`` alone when there is exactly one).
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
from bimproj import Label

from .world import Element, Item, World, newell_normal

F = np.ndarray

GLASS_CLASSES = ("IfcWindow",)
BASE_LABELS = (Label.WALL, Label.FLOOR, Label.CEILING, Label.SLAB, Label.COLUMN, Label.COVERING)
COS_10 = math.cos(math.radians(10.0))
GENERATED = ("lab", "hall", "symmetric", "corridor", "stacked", "mirrored")


class WorldError(ValueError):
    """A model or a reference in the scenario that does not fit the model; str() is one line."""


# ----------------------------------------------------------------------------- generated models

def generate(kind: str, out_dir: Path, params: dict[str, Any] | None = None) -> Path:
    """Write a generated IFC model (``out_dir/model.ifc``) and return its path.

    ``lab`` is the planner's own :func:`labmodel.generate_lab` (``params``: LabParams fields);
    the others are rooms built the same way (rooms.py). The file is rewritten on every run
    (IfcOpenShell gives relationships fresh GUIDs), so it is loaded without the cache.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "model.ifc"
    if kind == "lab":
        from bimproj.planning import labmodel

        p = labmodel.LabParams(**lab_params(params or {}))
        try:
            labmodel.generate_lab(path, p)
        except ValueError as e:
            raise WorldError(f"model.params: {e}") from None
    elif kind in GENERATED:
        from . import rooms

        rooms.write(kind, path)
    else:
        raise WorldError(f"model.generate: unknown model '{kind}' (known: {', '.join(GENERATED)})")
    return path


def lab_params(params: dict[str, Any]) -> dict[str, Any]:
    """LabParams keyword arguments from scenario values (lists become tuples, dates parsed)."""
    from bimproj.planning import labmodel

    known = {f.name: f for f in fields(labmodel.LabParams)}
    out: dict[str, Any] = {}
    for k, v in params.items():
        if k not in known:
            raise WorldError(f"model.params: unknown key {k} (known: {', '.join(known)})")
        if k == "task_date":
            v = v if isinstance(v, dt.date) else dt.date.fromisoformat(str(v))
        elif isinstance(v, list):
            v = tuple(float(x) for x in v)
        elif k != "task_name":
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise WorldError(f"model.params.{k}: expected a finite number, got {v!r}")
            v = float(v)
        out[k] = v
    return out


# ----------------------------------------------------------------------------- loading

def from_ifc(path: Path, name: str, cache_dir: Path | None, day: dt.date | None = None,
             guids: Sequence[str] = ()) -> World:
    """The world of an IFC file: site map and as-built mesh from the planner's import, and the
    layout items of ``day`` / ``guids`` (their true outlines on their base surfaces)."""
    from bimproj.planning import PlanningError, load_model
    from bimproj.planning.sitemap_build import build_site_map

    try:
        model = load_model(path, cache_dir=cache_dir)
    except PlanningError as err:
        raise WorldError(f"model: {err}") from None
    if not model.elements:
        raise WorldError(f"model: {path.name} has no element with geometry")
    selected: list[Any] = []
    if day is not None or guids:
        from bimproj.planning import schedule

        try:
            sel = schedule.read_schedule(model.file).select(day, guids=list(guids))
        except PlanningError as err:
            raise WorldError(f"{'date' if day is not None else 'guids'}: {err}") from None
        selected = [model.element(p.guid) for p in sel.products if p.guid in model]
        missing = [p.guid for p in sel.products if p.guid not in model]
        if missing:
            raise WorldError(f"guids: {', '.join(missing)} have no geometry to lay out")
    build = build_site_map(model)
    sel_ids = {e.guid for e in selected}
    elements = [Element(e.guid, e.ifc_class, np.asarray(e.vertices, float).copy(), e.triangles.astype(np.int64))
                for e in model.elements if e.guid not in sel_ids and e.ifc_class not in GLASS_CLASSES]
    sm = build.site_map
    floors = [s for s in sm if s.label == Label.FLOOR]
    if floors:
        floor_z = float(min(s.vertices[:, 2].max() for s in floors))
        fl = np.concatenate([s.vertices for s in floors])
        lo, hi = fl[:, :2].min(0), fl[:, :2].max(0)
    else:
        lo3, hi3 = model.bounds()
        floor_z, lo, hi = float(lo3[2]), lo3[:2], hi3[:2]
    w = World(name, sm, elements, [], floor_z=floor_z, interior_min=lo + 0.8, interior_max=hi - 0.8)
    w.model_path = path
    w.element_names = {e.guid: e.name for e in model.elements}
    w.element_classes = {e.guid: e.ifc_class for e in model.elements}
    walls = [e for e in model.elements if e.ifc_class.startswith("IfcWall")]
    centre = (np.mean([e.vertices.mean(0) for e in walls], axis=0) if walls else
              0.5 * (model.bounds()[0] + model.bounds()[1]))
    w.inward = _inward_normals(sm, centre)
    w.roles = _roles(model, centre)
    for e in selected:
        w.items.extend(items_of(e, sm, centre=centre))
    w.selected = [e.guid for e in selected]
    return w


def _inward_normals(sm: Any, centre: F) -> dict[str, F]:
    """Per element, the unit normal of its largest face that looks towards ``centre`` (into the room)."""
    best: dict[str, tuple[float, F]] = {}
    for s in sm:
        ring = s.vertices[: (s.ring_start[1] if len(s.ring_start) > 1 else len(s.vertices))]
        c = ring.mean(0)
        if s.normal @ (centre - c) <= 0:
            continue
        area = _area3(ring)
        if s.guid not in best or area > best[s.guid][0]:
            best[s.guid] = (area, np.asarray(s.normal, float))
    return {g: n for g, (_, n) in best.items()}


def _area3(ring: F) -> float:
    return 0.5 * float(np.linalg.norm(sum(np.cross(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring)))))


def _roles(model: Any, centre: F) -> dict[str, str]:
    roles: dict[str, str] = {}
    dirs = {"east": (0, 1), "west": (0, -1), "north": (1, 1), "south": (1, -1)}
    walls = [e for e in model.elements if e.ifc_class.startswith("IfcWall")]
    for d, (axis, sign) in dirs.items():
        cands = []
        for e in walls:
            off = e.vertices.mean(0)[:2] - centre[:2]
            if sign * off[axis] > abs(off[1 - axis]):  # that direction dominates
                cands.append((sign * off[axis], e.guid))
        if len(cands) == 1:
            roles[f"wall-{d}"] = cands[0][1]
        elif cands:
            roles[f"wall-{d}"] = ""  # ambiguous: refuse, never pick one silently
    for cls, key in (("IfcDoor", "door"), ("IfcWindow", "window"), ("IfcColumn", "column")):
        els = sorted((e for e in model.elements if e.ifc_class.startswith(cls)),
                     key=lambda e: (round(float(e.vertices.mean(0)[0]), 3), round(float(e.vertices.mean(0)[1]), 3)))
        for k, e in enumerate(els):
            roles[f"{key}-{k + 1}"] = e.guid
        if len(els) == 1:
            roles[key] = els[0].guid
    return roles


def resolve(world: World, ref: dict[str, Any], where: str) -> str:
    """The element GUID a deviation names by ``guid``, ``name`` or ``role``; WorldError if none."""
    if "guid" in ref:
        g = ref["guid"]
        if g not in {e.guid for e in world.elements} and g not in world.element_names:
            raise WorldError(f"{where}: no element with GUID {g} in the model")
        return str(g)
    if "name" in ref:
        hits = [g for g, n in world.element_names.items() if n == ref["name"]]
        if len(hits) != 1:
            raise WorldError(f"{where}: name {ref['name']!r} matches {len(hits)} elements (need exactly one)")
        return hits[0]
    role = ref["role"]
    g = world.roles.get(role)
    if g is None:
        raise WorldError(f"{where}: unknown role '{role}' (known: {', '.join(sorted(k for k, v in world.roles.items() if v))})")
    if not g:
        raise WorldError(f"{where}: role '{role}' is ambiguous in this model: give a guid")
    return g


# ----------------------------------------------------------------------------- layout items

def _outer_ring(s: Any) -> F:
    return np.asarray(s.vertices[: (s.ring_start[1] if len(s.ring_start) > 1 else len(s.vertices))], float)


def _plane_2d(s: Any, pts: F) -> tuple[F, F, F, F, F]:
    """``pts`` dropped onto surface ``s``'s plane, in its 2-D frame: (points 2-D, outer ring 2-D,
    origin, u, w) with p = origin + x u + y w."""
    n = np.asarray(s.normal, float)
    u = np.cross(np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0]), n)
    u /= np.linalg.norm(u)
    w2 = np.cross(n, u)
    ring = _outer_ring(s)
    o = ring.mean(0)
    return (np.stack([(pts - o) @ u, (pts - o) @ w2], -1), np.stack([(ring - o) @ u, (ring - o) @ w2], -1), o, u, w2)


def _item_on(e: Any, s: Any, v: F) -> Item:
    n, d = np.asarray(s.normal, float), float(s.offset)
    p2, _, o, u, w2 = _plane_2d(s, v - (v @ n - d)[:, None] * n)
    hull = _hull2(p2)
    outline = o + hull[:, :1] * u + hull[:, 1:] * w2
    outline = outline + (d - outline @ n)[:, None] * n  # exactly on the plane
    if newell_normal(outline) @ n < 0:
        outline = outline[::-1].copy()
    return Item(e.guid, e.name, e.ifc_class, s.guid, outline, n)


def opening_host(v: F, sm: Any, centre: F, tol: float = 0.003) -> Any:
    """The site-map surface around the opening the element with vertices ``v`` fills (a window or
    door in a wall), on the room side, or None.

    The element's centre lies behind the surface, in front of the nearest parallel surface of the
    same element facing the other way (so within the wall's thickness), and its projection onto
    the plane falls outside the surface but inside its outer ring's convex hull (a hole, or a
    notch at the wall's foot for a door). Of the wall's two faces the one looking towards
    ``centre`` (the building's walls' centre: the inside of an outer wall) is the room side.
    """
    from .scoring import points_in_polygon

    c = v.mean(0)
    for s in sm:
        if s.label not in BASE_LABELS:
            continue
        n, d = np.asarray(s.normal, float), float(s.offset)
        if c @ n - d > -tol or n @ (centre - c) <= 0:
            continue
        backs = [-float(t.offset) for t in sm if t.guid == s.guid and np.asarray(t.normal, float) @ n < -0.999
                 and -float(t.offset) < d]
        if not backs or c @ n < max(backs):
            continue
        p2, r2, *_ = _plane_2d(s, c[None, :])
        rings = [_plane_2d(s, np.asarray(s.vertices[a:b], float))[0]
                 for a, b in zip(s.ring_start, [*s.ring_start[1:], len(s.vertices)], strict=True)]
        if points_in_polygon(p2, rings)[0] or not points_in_polygon(p2, [_hull2(r2)])[0]:
            continue
        return s
    return None


def items_of(e: Any, sm: Any, tol: float = 0.003, centre: F | None = None) -> list[Item]:
    """The true outline of element ``e`` on each base surface it sits on (paper eq. 2).

    A base is a structural site-map surface whose plane the element touches (nearest vertex
    within ``tol``) from the front side (no vertex behind it) with the element's footprint
    centre inside the surface's outer ring. An element in an opening (:func:`opening_host`, given
    ``centre``) is laid out on the wall's face around it instead of on the opening's reveals
    (jambs, sill, soffit, and the floor under a door: the faces across the wall). The outline is the convex hull of every
    vertex projected onto the plane — the projected faces of a convex element merged.
    """
    from .scoring import points_in_polygon

    v = np.asarray(e.vertices, float)
    out: list[Item] = []
    host = opening_host(v, sm, centre, tol) if centre is not None else None
    if host is not None:
        out.append(_item_on(e, host, v))
    for s in sm:
        if s.label not in BASE_LABELS:
            continue
        n, d = np.asarray(s.normal, float), float(s.offset)
        if host is not None and abs(n @ np.asarray(host.normal, float)) < COS_10:
            continue  # across the host wall: a reveal of its opening, or the floor closing a door's opening
        h = v @ n - d
        if h.min() < -tol or h.min() > tol or h.max() <= tol:
            continue
        p2, r2, *_ = _plane_2d(s, v - h[:, None] * n)
        if not points_in_polygon(p2.mean(0, keepdims=True), [r2])[0]:
            continue
        out.append(_item_on(e, s, v))
    return out


def _hull2(p: F) -> F:
    """Convex hull (Andrew's monotone chain), counter-clockwise, no repeated point."""
    pts = sorted({(round(float(x), 9), round(float(y), 9)) for x, y in p})
    if len(pts) < 3:
        return np.asarray(pts, float)

    def cross(o: Any, a: Any, b: Any) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[Any] = []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    upper: list[Any] = []
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return np.asarray(lower[:-1] + upper[:-1], float)
