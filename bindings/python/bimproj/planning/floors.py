# SPDX-License-Identifier: Apache-2.0
"""Which floor the robot stands on to lay out an item: one per storey, from the model's own structure.

A building has as many floors as storeys (and sometimes more: split levels), so the floor is
found per item, not per plan (docs/plan.md "Floors"):

1. The item's storey is its spatial container (IfcRelContainedInSpatialStructure, through an
   IfcSpace or an opening it fills); an item in no storey goes to the storey whose elevation
   range holds the middle of its height.
2. Its floor is the walkable surface below it: the top of an IfcSlab (not a ROOF slab) or of an
   IfcCovering FLOORING, under the point where the robot will stand (``probe_offset`` into the
   room from a wall item's wall, else under the item), between ``storey_tolerance`` below its
   storey's elevation and the same distance below the next storey's — so never the slab or the
   suspended ceiling of another storey, never a ceiling covering or a roof. Of the surfaces
   found, the lowest is the floor and a surface laid on it (within ``stack_gap`` above: a floor
   covering on the slab, a screed) replaces it; a surface higher up in the storey (a landing, a
   platform) is never the floor: it stands above another walkable one.
3. With no such surface (no ground slab modelled), the bottom of the IfcSpace the item is in:
   its container, else the storey's space whose footprint holds the probe point and whose
   height range overlaps the item's.
4. Else the storey's elevation.

Models without storeys: the highest walkable surface below the item, else the bottom of its
space. With none of these, there is no floor and the item is not planned (reason ``no_floor``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .ifcmodel import Element, IfcModel, Space, Storey

F64 = npt.NDArray[np.float64]

#: Faces up to this tilt count as walkable (slab tops; a ramp steeper than this is not a floor).
WALKABLE_TILT_DEG = 10.0
_COS_WALKABLE = math.cos(math.radians(WALKABLE_TILT_DEG))
#: An item resting on the floor has its bottom on the surface: this much above still counts [m].
_ON_SURFACE = 0.02
#: A floor's faces may lie this much below its height (and above it, beyond stack_gap) and still be
#: walked on: tessellation rounding, a slab top a few mm uneven [m].
_STAND_BELOW = 0.02
#: Heights interpolated over a triangle stay within its corners' to far better than this [m].
_Z_MARGIN = 1e-6


@dataclass(frozen=True)
class FloorSettings:
    """planner.yaml ``floors``. Lengths in metres."""

    storey_tolerance: float = 0.3  #: a storey's floor may lie this far below its elevation [m]
    stack_gap: float = 0.2  #: a walkable surface this close above the floor is laid on it [m]
    probe_offset: float = 0.3  #: a wall item's floor is looked for this far into the room [m]


@dataclass(frozen=True)
class Floor:
    """The floor an item is laid out from."""

    z: float  #: bim [m]
    source: str  #: "slab", "covering", "space", "storey" or "config" (search.floor_z)
    guid: str  #: the slab, covering or space it is the top/bottom of ("" for storey, config)
    storey_guid: str  #: the item's storey ("" when the model has none)
    storey: str  #: its name

    def as_json(self) -> dict[str, object]:
        return {"z": self.z, "source": self.source, "guid": self.guid, "storey_guid": self.storey_guid,
                "storey": self.storey}


@dataclass
class _Surfaces:
    """The up- or down-facing triangles of one mesh, for point-under queries."""

    guid: str
    source: str
    lo: F64  #: xy bounds of the triangles
    hi: F64
    a: F64  #: (T, 3) corners
    b: F64
    c: F64

    @staticmethod
    def of(guid: str, source: str, v: F64, t: npt.NDArray[np.uint32], up: bool) -> _Surfaces | None:
        a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
        n = np.cross(b - a, c - a)
        ln = np.linalg.norm(n, axis=1)
        nz = np.divide(n[:, 2], ln, out=np.zeros(len(ln)), where=ln > 0)
        keep = nz >= _COS_WALKABLE if up else nz <= -_COS_WALKABLE
        if not keep.any():
            return None
        a, b, c = a[keep], b[keep], c[keep]
        pts = np.concatenate([a, b, c])[:, :2]
        return _Surfaces(guid, source, pts.min(axis=0), pts.max(axis=0), a, b, c)

    def z_at(self, x: float, y: float) -> F64:
        """Heights of the faces over (x, y) (empty when none is)."""
        if not (self.lo[0] - 1e-9 <= x <= self.hi[0] + 1e-9 and self.lo[1] - 1e-9 <= y <= self.hi[1] + 1e-9):
            return np.zeros(0)
        a, b, c = self.a, self.b, self.c
        v0, v1 = b[:, :2] - a[:, :2], c[:, :2] - a[:, :2]
        p = np.array([x, y]) - a[:, :2]
        den = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
        ok = np.abs(den) > 1e-12
        den = np.where(ok, den, 1.0)
        u = (p[:, 0] * v1[:, 1] - p[:, 1] * v1[:, 0]) / den
        w = (v0[:, 0] * p[:, 1] - v0[:, 1] * p[:, 0]) / den
        eps = 1e-9
        inside = ok & (u >= -eps) & (w >= -eps) & (u + w <= 1 + eps)
        return (a[:, 2] + u * (b[:, 2] - a[:, 2]) + w * (c[:, 2] - a[:, 2]))[inside]


def walkable_source(e: Element, is_a: Callable[[str, str], bool]) -> str | None:
    """"slab" or "covering" when ``e`` may be walked on, else None (roofs, ceilings, claddings, ...)."""
    pt = (e.predefined_type or "").upper()
    if is_a(e.ifc_class, "IfcSlab"):
        return None if pt == "ROOF" else "slab"
    if is_a(e.ifc_class, "IfcCovering"):
        return "covering" if pt == "FLOORING" else None
    return None


class FloorIndex:
    """The walkable surfaces, spaces and storeys of a model, to find each item's floor."""

    def __init__(self, model: IfcModel, is_a: Callable[[str, str], bool], settings: FloorSettings | None = None,
                 spaces: Sequence[Space] | None = None) -> None:
        """``spaces``: the IfcSpaces that the queries may use (IfcModel.spaces_of their storeys);
        None: every space of the model. :meth:`storey_of` needs none of them."""
        self.s = settings or FloorSettings()
        self.storeys: list[Storey] = sorted(model.storeys, key=lambda st: st.elevation)
        self._storey = {st.guid: st for st in self.storeys}
        # The walkable elements and the spaces with their height ranges; their faces are sorted
        # out (_Surfaces.of) only when a query's height band reaches them: a plan asks for the
        # floors of a few storeys, and building every face of the bench's 125-storey tower took
        # longer than the queries themselves.
        self._walk: list[tuple[Element, str, float, float]] = []
        for e in model.elements:
            src = walkable_source(e, is_a)
            if src is not None and len(e.vertices):
                self._walk.append((e, src, float(e.vertices[:, 2].min()), float(e.vertices[:, 2].max())))
        self._walk_surf: dict[int, _Surfaces | None] = {}
        self.use_spaces(model.spaces if spaces is None else spaces)

    def use_spaces(self, spaces: Sequence[Space]) -> None:
        """The spaces that :meth:`floor` looks in from now on: those of the storeys it is asked
        about and those in no storey must be among them (the rest are never a floor there)."""
        self._spaces: list[tuple[Space, float, float]] = [
            (sp, float(sp.vertices[:, 2].min()), float(sp.vertices[:, 2].max())) for sp in spaces if len(sp.vertices)]
        self._space_surf: dict[int, _Surfaces | None] = {}
        self._space_by_guid = {sp.guid: i for i, (sp, *_rest) in enumerate(self._spaces)}

    def _walk_surfaces(self, i: int) -> _Surfaces | None:
        if i not in self._walk_surf:
            e, src, _, _ = self._walk[i]
            self._walk_surf[i] = _Surfaces.of(e.guid, src, e.vertices, e.triangles, up=True)
        return self._walk_surf[i]

    def _space_surfaces(self, i: int) -> _Surfaces | None:
        """The downward faces of space ``i``; None when it has none (such a space is no floor)."""
        if i not in self._space_surf:
            sp = self._spaces[i][0]
            self._space_surf[i] = _Surfaces.of(sp.guid, "space", sp.vertices, sp.triangles, up=False)
        return self._space_surf[i]

    def storey_of(self, e: Element) -> Storey | None:
        """The item's storey: its container, else the one whose elevation range holds its middle."""
        st = self._storey.get(e.storey_guid)
        if st is not None or not self.storeys:
            return st
        lo, hi = e.bounds
        zc = 0.5 * (float(lo[2]) + float(hi[2]))
        below = [s for s in self.storeys if s.elevation <= zc]
        return below[-1] if below else self.storeys[0]

    def _band(self, st: Storey) -> tuple[float, float]:
        tol = self.s.storey_tolerance
        above = [s.elevation for s in self.storeys if s.elevation > st.elevation + tol]
        return st.elevation - tol, (min(above) - tol if above else math.inf)

    def probe(self, e: Element, base_normals: Sequence[F64]) -> tuple[float, float]:
        """Where the robot will stand, roughly: into the room from a wall item's wall, else under it."""
        lo, hi = e.bounds
        c = 0.5 * (lo + hi)
        for n in base_normals:
            h = np.array([float(n[0]), float(n[1])])
            if np.linalg.norm(h) >= 0.7:  # a wall (or a steep face): its room lies along the normal
                h /= np.linalg.norm(h)
                return float(c[0] + self.s.probe_offset * h[0]), float(c[1] + self.s.probe_offset * h[1])
        return float(c[0]), float(c[1])

    def floor(self, e: Element, base_normals: Sequence[F64]) -> Floor | None:
        """The floor under item ``e`` (rules in the module docstring), or None when there is none."""
        st = self.storey_of(e)
        sg, sn = (st.guid, st.name) if st is not None else ("", "")
        lo, hi = e.bounds
        x, y = self.probe(e, base_normals)
        top = float(hi[2]) + _ON_SURFACE
        band = self._band(st) if st is not None else (-math.inf, math.inf)
        hi_z = min(band[1], top)
        # a face's heights lie within its corners': an element wholly outside the band has none
        # in it (the margin covers the interpolation's rounding)
        near = [i for i, (_, _, zlo, zhi) in enumerate(self._walk) if zhi >= band[0] - _Z_MARGIN and zlo <= hi_z + _Z_MARGIN]
        tops = sorted((float(z), s.guid, s.source) for i in near if (s := self._walk_surfaces(i)) is not None
                      for z in s.z_at(x, y) if band[0] <= z < band[1] and z <= top)
        if tops:
            if st is None:
                z, g, src = tops[-1]
            else:
                z, g, src = tops[0]
                for z2, g2, s2 in tops[1:]:  # climb what is laid on it
                    if z2 - z > self.s.stack_gap:
                        break
                    z, g, src = z2, g2, s2
            return Floor(z, src, g, sg, sn)
        sp = self._space_floor(e, x, y, st)
        if sp is not None:
            return Floor(sp[0], "space", sp[1], sg, sn)
        if st is not None:
            return Floor(st.elevation, "storey", "", sg, sn)
        return None

    def stand_area(self, fl: Floor, st: Storey | None) -> F64:
        """The faces of floor ``fl`` the robot may stand on, seen from above: (T, 3, 2) xy triangles.

        The walkable surfaces of its storey lying at the floor's height (up to ``stack_gap``
        above it: a covering laid on the slab) and the bottoms of the storey's spaces at that
        height, so that a stand outdoors (a window or a facade item is in view through the outer
        wall) or over a void is no stand. Empty (stand anywhere in the feasible region) for a
        floor that is no surface: the storey's elevation or ``search.floor_z``."""
        if fl.source not in ("slab", "covering", "space"):
            return np.zeros((0, 3, 2))
        lo, hi = fl.z - _STAND_BELOW, fl.z + self.s.stack_gap + _STAND_BELOW
        tris: list[F64] = []

        def take(s: _Surfaces | None) -> None:
            if s is None:
                return
            z = np.stack([s.a[:, 2], s.b[:, 2], s.c[:, 2]], axis=1)
            keep = ((z >= lo) & (z <= hi)).all(axis=1)
            if keep.any():
                tris.append(np.stack([s.a[keep, :2], s.b[keep, :2], s.c[keep, :2]], axis=1))

        for i, (_, _, zlo, zhi) in enumerate(self._walk):
            if zhi >= lo and zlo <= hi:
                take(self._walk_surfaces(i))
        for i, (sp, zlo, _) in enumerate(self._spaces):
            if st is not None and sp.storey_guid and sp.storey_guid != st.guid:
                continue
            if lo <= zlo <= hi:
                take(self._space_surfaces(i))
        return np.concatenate(tris) if tris else np.zeros((0, 3, 2))

    def _space_floor(self, e: Element, x: float, y: float, st: Storey | None) -> tuple[float, str] | None:
        lo, hi = e.bounds
        tol = 0.05  # items touch their room's boundary (a socket on the wall, a light on the ceiling)
        own = self._space_by_guid.get(e.space_guid)
        if own is not None and self._space_surfaces(own) is None:
            own = None  # a space with no downward face is no one's floor
        order = ([own] if own is not None else []) + [i for i in range(len(self._spaces)) if i != own]
        for i in order:
            sp, zmin, zmax = self._spaces[i]
            if i != own:
                if st is not None and sp.storey_guid and sp.storey_guid != st.guid:
                    continue
                if zmax < float(lo[2]) - tol or zmin > float(hi[2]) + tol:
                    continue
            surf = self._space_surfaces(i)
            if surf is None:
                continue
            zs = surf.z_at(x, y)
            if len(zs):
                return float(zs.min()), sp.guid
            if i == own:
                return zmin, sp.guid  # the probe left its room (a narrow one): its bottom all the same
        return None


__all__ = ["Floor", "FloorIndex", "FloorSettings", "walkable_source", "WALKABLE_TILT_DEG"]
