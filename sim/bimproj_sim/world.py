# SPDX-License-Identifier: Apache-2.0
"""The simulated world: the BIM site map (as designed) and the as-built triangle mesh the sensors see.

Worlds come from an IFC model through the planner's import (ifcworld.py; generated rooms in
rooms.py) or from a planner-made site-map file. As-built deviations (a wall moved, a wall
missing, clutter, a door open or closed) change only the mesh the sensors see, never the site
map the daemon is given.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from bimproj import Label, SiteMap

F = np.ndarray


@dataclass
class Item:
    """A projection object: its outline on its base surface (bim frame)."""

    guid: str
    name: str
    ifc_class: str
    base_guid: str
    outline: F  # (N, 3) outer ring on the base plane, bim [m]
    normal: F  # base plane unit normal (into the room)


@dataclass
class Element:
    guid: str
    ifc_class: str
    vertices: F  # (V, 3)
    triangles: F  # (T, 3)


@dataclass
class World:
    """Designed surfaces + as-built mesh, both in the bim frame."""

    name: str
    site_map: SiteMap
    elements: list[Element]  # as-built geometry (after deviations)
    items: list[Item]
    floor_z: float = 0.0
    interior_min: F = field(default_factory=lambda: np.zeros(2))  # free floor area (for starts, clutter)
    interior_max: F = field(default_factory=lambda: np.ones(2))
    true_offsets: dict[str, F] = field(default_factory=dict)  # GUID -> as-built displacement [m]
    removed: set[str] = field(default_factory=set)
    deviations: list[dict[str, Any]] = field(default_factory=list)
    model_path: Any = None  # the IFC file the world was built from (None: a site-map file)
    element_names: dict[str, str] = field(default_factory=dict)  # GUID -> IFC Name (every element, also unmeshed)
    element_classes: dict[str, str] = field(default_factory=dict)
    inward: dict[str, F] = field(default_factory=dict)  # GUID -> unit normal of its face towards the room
    roles: dict[str, str] = field(default_factory=dict)  # "wall-north", "door-1", ... -> GUID ("" = ambiguous)
    selected: list[str] = field(default_factory=list)  # GUIDs laid out in this run (not in the mesh)

    def mesh_arrays(self) -> tuple[F, F, F, list[str]]:
        vs, ts, te, guids = [], [], [], []
        base = 0
        for k, e in enumerate(self.elements):
            vs.append(e.vertices)
            ts.append(e.triangles + base)
            te.append(np.full(len(e.triangles), k, dtype=np.uint32))
            guids.append(e.guid)
            base += len(e.vertices)
        return (np.concatenate(vs), np.concatenate(ts).astype(np.uint32), np.concatenate(te), guids)

    def element_index(self, guid: str) -> int:
        for k, e in enumerate(self.elements):
            if e.guid == guid:
                return k
        raise KeyError(guid)

    def true_outline(self, item: Item) -> F:
        """The item's outline where it really is: on the as-built base surface."""
        return item.outline + self.true_offsets.get(item.base_guid, np.zeros(3))

    def true_plane(self, surface: Any) -> tuple[F, float]:
        """Where a site-map surface really is: (unit normal, offset) after the as-built deviations.
        Takes the surface, not its GUID: one element (a column) has several surfaces."""
        if isinstance(surface, str):
            surface = self.site_map.find(surface)
        off = self.true_offsets.get(surface.guid, np.zeros(3))
        return surface.normal, float(surface.offset + surface.normal @ off)


# ----------------------------------------------------------------------------- geometry helpers

_BOX_FACES = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                       [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])


def box_mesh(lo: Sequence[float], hi: Sequence[float], yaw: float = 0.0, centre: Sequence[float] | None = None) -> tuple[F, F]:
    """12-triangle box; with ``yaw`` it is rotated about z around ``centre`` (default its middle)."""
    a, b = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[b[0] if i & 1 else a[0], b[1] if i & 2 else a[1], b[2] if i & 4 else a[2]] for i in range(8)])
    if yaw:
        c = 0.5 * (a + b) if centre is None else np.asarray(centre, float)
        R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
        v = (v - c) @ R.T + c
    return v, _BOX_FACES.copy()


def newell_normal(ring: F) -> F:
    n = np.zeros(3)
    for i in range(len(ring)):
        a, b = ring[i], ring[(i + 1) % len(ring)]
        n += [(a[1] - b[1]) * (a[2] + b[2]), (a[2] - b[2]) * (a[0] + b[0]), (a[0] - b[0]) * (a[1] + b[1])]
    return n / np.linalg.norm(n)


def from_site_map(sm: SiteMap, name: str) -> World:
    """A world from a planner-made site map: its mesh is the as-built geometry, no items known."""
    mesh = sm.mesh()
    if mesh.triangles.shape[0] == 0:
        raise ValueError("the site map has no mesh: the simulator needs triangles to cast rays against")
    tri = np.asarray(mesh.triangles)
    te = np.asarray(mesh.triangle_element) if mesh.triangle_element is not None else np.zeros(len(tri), np.uint32)
    guids = list(mesh.element_guids) or ["mesh"]
    verts = np.asarray(mesh.vertices)
    elements = []
    for k, g in enumerate(guids):
        sel = tri[te == k]
        if len(sel) == 0:
            continue
        used, inv = np.unique(sel.reshape(-1), return_inverse=True)
        elements.append(Element(g, "", verts[used].copy(), inv.reshape(-1, 3)))
    lo, hi = sm.bounds()
    floor = [s for s in sm if s.label in (Label.FLOOR, Label.SLAB) and s.normal[2] > 0.9]
    floor_z = float(min(s.vertices[:, 2].max() for s in floor)) if floor else float(lo[2])
    return World(name, sm, elements, [], floor_z=floor_z, interior_min=lo[:2] + 0.6, interior_max=hi[:2] - 0.6)


# ----------------------------------------------------------------------------- deviations

def apply_deviations(world: World, deviations: list[dict[str, Any]], rng: np.random.Generator,
                     keep_clear: list[F] | None = None) -> None:
    """Change the as-built mesh (never the site map). ``keep_clear``: xy points clutter avoids."""
    for d in deviations:
        kind = d["type"]
        if kind == "wall_moved":
            guid = d["guid"]
            n = world.inward.get(guid)
            if n is None:
                n = world.site_map.find(guid).normal
            off = np.asarray(n, float) * float(d["offset_m"])
            k = world.element_index(guid)
            world.elements[k].vertices = world.elements[k].vertices + off
            world.true_offsets[guid] = world.true_offsets.get(guid, np.zeros(3)) + off
        elif kind == "walls_jitter":
            # As built, no wall is quite where it was drawn: each one moved along its normal by a
            # random amount up to `few_cm_m`, `large_count` of them (at random) by `large_m`.
            walls = sorted({srf.guid for srf in world.site_map if srf.label == Label.WALL} &
                           {e.guid for e in world.elements})
            few = float(d.get("few_cm_m", 0.02))
            lo_l, hi_l = (float(v) for v in d.get("large_m", (0.05, 0.10)))
            n_large = min(int(d.get("large_count", 0)), len(walls))
            large = {int(k) for k in rng.choice(len(walls), size=n_large, replace=False)} if n_large else set()
            offsets: dict[str, float] = {}
            for k, guid in enumerate(walls):
                mag = rng.uniform(lo_l, hi_l) if k in large else rng.uniform(0.0, few)
                off_m = float(mag * rng.choice([-1.0, 1.0]))
                n = world.inward.get(guid)
                if n is None:
                    n = world.site_map.find(guid).normal
                off = np.asarray(n, float) * off_m
                e = world.elements[world.element_index(guid)]
                e.vertices = e.vertices + off
                world.true_offsets[guid] = world.true_offsets.get(guid, np.zeros(3)) + off
                offsets[guid] = round(off_m, 4)
            d = {**d, "offsets_m": offsets}
        elif kind == "wall_missing":
            k = world.element_index(d["guid"])
            world.removed.add(d["guid"])
            del world.elements[k]
        elif kind == "door":
            # Open: the leaf is out of the opening (its geometry removed); closed: as modelled.
            if d["state"] == "open":
                del world.elements[world.element_index(d["guid"])]
                world.removed.add(d["guid"])
        elif kind == "clutter":
            boxes = list(d.get("boxes", []))
            for _ in range(int(d.get("count", 0))):
                for _try in range(100):
                    size = rng.uniform([0.3, 0.3, 0.3], [0.9, 0.7, 1.2])
                    c = rng.uniform(world.interior_min + 0.3, world.interior_max - 0.3)
                    if keep_clear and min(float(np.linalg.norm(c - p)) for p in keep_clear) < 1.2:
                        continue
                    boxes.append({"center": [float(c[0]), float(c[1])], "size": size.tolist(),
                                  "yaw_deg": float(rng.uniform(0, 90))})
                    break
            for b in boxes:
                cx, cy = b["center"]
                sx, sy, sz = b["size"]
                z0 = world.floor_z
                v, t = box_mesh([cx - sx / 2, cy - sy / 2, z0], [cx + sx / 2, cy + sy / 2, z0 + sz],
                                yaw=math.radians(b.get("yaw_deg", 0.0)))
                world.elements.append(Element(f"clutter-{len(world.elements)}", "clutter", v, t))
            d = {**d, "boxes": boxes}
        world.deviations.append(d)
