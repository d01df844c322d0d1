# SPDX-License-Identifier: Apache-2.0
"""Site map for localisation (DESIGN.md §3.5): the planar surfaces of the structural elements.

Per element: triangles are grouped by coplanarity (normal within ``normal_tol_deg``, every vertex
within ``plane_tol`` of the group's plane), split into edge-connected components, and each
component's boundary (directed edges with no opposite twin, after splitting edges at T-junction
vertices) is chained into rings: the counter-clockwise ring of largest area (seen along the
outward normal) is the outer boundary, clockwise rings inside it are holes — a window leaves a hole
in its wall's face, a door a notch. Faces below ``min_area`` are dropped so slivers (reveals of
thin elements, chamfers) do not pollute the alignment.

Labels: walls -> WALL (vertical faces); slabs and coverings -> FLOOR for an upward face at a
storey's floor level, CEILING for a downward face with room below it, else SLAB/COVERING;
doors -> DOOR; windows -> WINDOW; columns -> COLUMN. Anything else is OTHER.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..errors import GeometryError
from ..sitemap import Label, SiteMap
from .ifcmodel import Element, IfcModel, Progress, class_is

#: IFC class -> kind of surface it provides. Subtypes are included (IfcWallStandardCase is an IfcWall).
STRUCTURAL_CLASSES: dict[str, str] = {
    "IfcWall": "wall",
    "IfcCurtainWall": "wall",
    "IfcSlab": "slab",
    "IfcRoof": "slab",
    "IfcCovering": "covering",
    "IfcColumn": "column",
    "IfcDoor": "door",
    "IfcWindow": "window",
}


@dataclass(frozen=True)
class SiteMapSettings:
    min_area: float = 0.2  #: smallest face kept [m^2]
    normal_tol_deg: float = 1.0  #: coplanar triangles' normals agree within this [deg]
    plane_tol: float = 0.005  #: coplanar triangles' vertices lie within this of the plane [m]
    weld_tol: float = 1e-5  #: vertices closer than this are one [m]
    horizontal_tol_deg: float = 10.0  #: a face is horizontal/vertical within this [deg]
    floor_level_tol: float = 0.3  #: an upward slab face this close to a storey elevation is a floor [m]
    min_room_height: float = 1.8  #: a downward face this far above a storey floor is a ceiling [m]
    classes: tuple[tuple[str, str], ...] = tuple(STRUCTURAL_CLASSES.items())  #: (IFC class, kind)
    keep_other: bool = False  #: keep faces labelled OTHER (e.g. wall tops, hidden against slabs)
    drop_hidden: bool = True  #: drop faces no sensor can see (see hidden_faces)
    hidden_offset: float = 0.01  #: probe points this far in front of a face [m]
    hidden_fraction: float = 0.9  #: a face is hidden when at least this share of its probes is
    hidden_grid: int = 7  #: probes: up to hidden_grid x hidden_grid points over the face


@dataclass(frozen=True)
class SurfaceRecord:
    """One extracted face, as added to the site map."""

    guid: str
    ifc_class: str
    label: Label
    normal: npt.NDArray[np.float64]  #: outward unit normal, bim
    offset: float  #: normal . p = offset [m]
    area: float  #: outer ring minus holes [m^2]
    rings: tuple[npt.NDArray[np.float64], ...]  #: outer ring (CCW about normal), then holes, (K, 3) bim [m]


@dataclass
class SiteMapBuild:
    site_map: SiteMap
    surfaces: list[SurfaceRecord]
    elements: list[Element]  #: the structural elements whose triangles form the mesh
    rejected: list[tuple[str, str]] = field(default_factory=list)  #: (guid, reason) of faces the map refused
    hidden: list[tuple[str, str]] = field(default_factory=list)  #: (guid, why) of faces dropped as hidden

    def labels(self) -> dict[str, int]:
        out: dict[str, int] = defaultdict(int)
        for s in self.surfaces:
            out[s.label.name.lower()] += 1
        return dict(out)


# --------------------------------------------------------------------------------------------
# Geometry


def _weld(v: npt.NDArray[np.float64], t: npt.NDArray[np.uint32], tol: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    # quantise relative to the element's own corner: absolute coordinates can be ~1e6 m
    base = v.min(axis=0)
    key = np.round((v - base) / tol).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return v[first], inv.reshape(-1)[t.astype(np.int64)]


def _plane_groups(v: npt.NDArray[np.float64], t: npt.NDArray[np.int64], s: SiteMapSettings) -> list[tuple[npt.NDArray[np.float64], float, npt.NDArray[np.int64]]]:
    """Greedy coplanar grouping, largest triangles first. Returns (normal, offset, triangle ids)."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    cr = np.cross(b - a, c - a)
    area2 = np.linalg.norm(cr, axis=1)
    ok = area2 > 1e-12
    n = np.zeros_like(cr)
    n[ok] = cr[ok] / area2[ok, None]
    unassigned = ok.copy()
    cos_tol = math.cos(math.radians(s.normal_tol_deg))
    order = np.argsort(-area2)
    groups = []
    for seed in order:
        if not unassigned[seed]:
            continue
        ns = n[seed]
        ds = float(ns @ a[seed])
        cand = unassigned & (n @ ns >= cos_tol)
        idx = np.nonzero(cand)[0]
        dist = np.max(np.abs(np.stack([a[idx] @ ns, b[idx] @ ns, c[idx] @ ns], axis=1) - ds), axis=1)
        idx = idx[dist <= s.plane_tol]
        unassigned[idx] = False
        w = area2[idx]
        nm = (n[idx] * w[:, None]).sum(axis=0)
        nm /= np.linalg.norm(nm)
        cent = (a[idx] + b[idx] + c[idx]) / 3.0
        off = float(((cent @ nm) * w).sum() / w.sum())
        groups.append((nm, off, idx))
    return groups


def _components(tris: npt.NDArray[np.int64]) -> list[npt.NDArray[np.int64]]:
    """Edge-connected components (indices into ``tris``)."""
    parent = list(range(len(tris)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    edge_owner: dict[tuple[int, int], int] = {}
    for k, (p, q, r) in enumerate(tris.tolist()):
        for e in ((p, q), (q, r), (r, p)):
            key = (e[0], e[1]) if e[0] < e[1] else (e[1], e[0])
            o = edge_owner.setdefault(key, k)
            if o != k:
                ra, rb = find(o), find(k)
                if ra != rb:
                    parent[ra] = rb
    comps: dict[int, list[int]] = defaultdict(list)
    for k in range(len(tris)):
        comps[find(k)].append(k)
    return [np.asarray(c, dtype=np.int64) for c in comps.values()]


def _boundary_loops(p2: npt.NDArray[np.float64], tris: npt.NDArray[np.int64], tol: float) -> list[list[int]]:
    """Boundary rings of a planar triangle set (2-D coordinates ``p2``), as vertex index lists."""
    count: dict[tuple[int, int], int] = defaultdict(int)
    for p, q, r in tris.tolist():
        for e in ((p, q), (q, r), (r, p)):
            count[e] += 1
    edges = []
    for (p, q), k in count.items():
        opp = count.get((q, p), 0)
        edges.extend([(p, q)] * max(0, k - opp))
    # T-junctions: a boundary vertex lying inside another boundary edge splits it, so the two
    # halves can cancel against the finer edges of the neighbouring triangles.
    verts = sorted({i for e in edges for i in e})
    if verts:
        vp = p2[verts]
        split: list[tuple[int, int]] = []
        for p, q in edges:
            d = p2[q] - p2[p]
            L2 = float(d @ d)
            if L2 <= 0:
                continue
            rel = vp - p2[p]
            tpar = rel @ d / L2
            perp = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]) / math.sqrt(L2)
            inside = (tpar > 1e-9) & (tpar < 1 - 1e-9) & (perp <= tol)
            if inside.any():
                ids = [verts[i] for i in np.nonzero(inside)[0]]
                ids.sort(key=lambda i: float((p2[i] - p2[p]) @ d))
                chain = [p] + ids + [q]
                split.extend(zip(chain[:-1], chain[1:], strict=True))
            else:
                split.append((p, q))
        c2: dict[tuple[int, int], int] = defaultdict(int)
        for e in split:
            c2[e] += 1
        edges = []
        for (p, q), k in c2.items():
            opp = c2.get((q, p), 0)
            edges.extend([(p, q)] * max(0, k - opp))
    out: dict[int, list[int]] = defaultdict(list)
    for p, q in edges:
        out[p].append(q)
    loops = []
    while out:
        start = next(iter(out))
        loop = [start]
        cur = start
        for _ in range(len(edges) + 1):
            nxts = out.get(cur)
            if not nxts:
                break
            nxt = nxts.pop()
            if not nxts:
                del out[cur]
            if nxt == start:
                break
            loop.append(nxt)
            cur = nxt
        if len(loop) >= 3:
            loops.append(loop)
    return loops


def _simplify(ring: npt.NDArray[np.float64], tol: float) -> npt.NDArray[np.float64]:
    """Drop vertices on a straight line between their neighbours (triangulation leaves many)."""
    pts = [ring[i] for i in range(len(ring))]
    changed = True
    while changed and len(pts) > 3:
        changed = False
        for i in range(len(pts)):
            a, b, c = pts[i - 1], pts[i], pts[(i + 1) % len(pts)]
            d = c - a
            L = float(np.hypot(d[0], d[1]))
            if L == 0 or abs((b[0] - a[0]) * d[1] - (b[1] - a[1]) * d[0]) / L <= tol:
                del pts[i]
                changed = True
                break
    return np.asarray(pts)


def _signed_area(r: npt.NDArray[np.float64]) -> float:
    x, y = r[:, 0], r[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _inside(pt: npt.NDArray[np.float64], ring: npt.NDArray[np.float64]) -> bool:
    x, y = pt
    inside = False
    n = len(ring)
    for i in range(n):
        x1, y1 = ring[i]
        x2, y2 = ring[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def planar_faces(e: Element, s: SiteMapSettings) -> list[tuple[npt.NDArray[np.float64], float, list[npt.NDArray[np.float64]], float]]:
    """The element's planar faces: (normal, offset, rings (K, 3) [outer, holes...], area)."""
    if len(e.triangles) == 0:
        return []
    v, t = _weld(e.vertices, e.triangles, s.weld_tol)
    origin = v.mean(axis=0)
    vl = v - origin  # local coordinates keep the 2-D work precise far from the bim origin
    faces = []
    for nrm, off_l, tri_ids in _plane_groups(vl, t, s):
        # in-plane basis (u, w) with u x w = n, so CCW in 2-D is CCW about the normal
        helper = np.array([0.0, 0.0, 1.0]) if abs(nrm[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        u = np.cross(helper, nrm)
        u /= np.linalg.norm(u)
        w = np.cross(nrm, u)
        p2 = np.stack([vl @ u, vl @ w], axis=1)
        for comp in _components(t[tri_ids]):
            tris = t[tri_ids][comp]
            tri_area = 0.5 * abs(float(sum(_signed_area(p2[tr]) for tr in tris)))
            if tri_area < s.min_area:
                continue
            loops = [_simplify(p2[lp], s.weld_tol * 10) for lp in _boundary_loops(p2, tris, s.weld_tol * 10)]
            loops = [lp for lp in loops if len(lp) >= 3]
            outers = [lp for lp in loops if _signed_area(lp) > 0]
            holes = [lp for lp in loops if _signed_area(lp) < 0]
            for outer in sorted(outers, key=_signed_area, reverse=True):
                mine = [h for h in holes if _inside(h.mean(axis=0), outer)]
                holes = [h for h in holes if not any(h is m for m in mine)]
                area = _signed_area(outer) + sum(_signed_area(h) for h in mine)
                if area < s.min_area:
                    continue
                rings3 = [origin + r[:, :1] * u + r[:, 1:2] * w + off_l * nrm for r in [outer, *mine]]
                faces.append((nrm, float(off_l + nrm @ origin), rings3, area))
    return faces


# --------------------------------------------------------------------------------------------
# Hidden faces
#
# A face is hidden — and left out of the map, since no LiDAR can ever return from it — when
#  (a) at least ``hidden_fraction`` of probe points placed ``hidden_offset`` in front of it
#      (along its outward normal) lie inside the volume of another structural element: a wall
#      end buried in or butting against the neighbouring wall, a slab edge inside a wall, the
#      part of a face coincident with another element's face (the probe is then just inside
#      the other element), a face lying inside another element; or
#  (b) it is a downward slab/covering face at or below the lowest storey's floor level
#      (+ ``floor_level_tol``): the underside of a ground slab rests on the ground.
# Inside-ness is the generalised winding number of the other element's triangles (robust to
# small gaps in tessellated solids); probes are a grid over the face's polygon, holes excluded.
# Doors and windows never hide other faces (their frames sit in openings, not in front of walls).


def _winding_number(q: npt.NDArray[np.float64], tri: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Generalised winding number of points ``q`` (Q, 3) w.r.t. triangles ``tri`` (T, 3, 3)."""
    a = tri[None, :, 0, :] - q[:, None, :]
    b = tri[None, :, 1, :] - q[:, None, :]
    c = tri[None, :, 2, :] - q[:, None, :]
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
    det = np.einsum("qtk,qtk->qt", a, np.cross(b, c))
    div = la * lb * lc + np.einsum("qtk,qtk->qt", a, b) * lc + np.einsum("qtk,qtk->qt", b, c) * la \
        + np.einsum("qtk,qtk->qt", c, a) * lb
    return np.abs(2.0 * np.arctan2(det, div).sum(axis=1) / (4.0 * math.pi))


def _face_probes(normal: npt.NDArray[np.float64], rings: list[npt.NDArray[np.float64]], n: int) -> npt.NDArray[np.float64]:
    """Up to n x n points inside the face polygon (outer ring minus holes), bim [m]."""
    o = rings[0].mean(axis=0)
    helper = np.array([0.0, 0.0, 1.0]) if abs(normal[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(helper, normal)
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    r2 = [np.stack([(r - o) @ u, (r - o) @ w], axis=1) for r in rings]
    lo, hi = r2[0].min(axis=0), r2[0].max(axis=0)
    ts = (np.arange(n) + 0.5) / n
    pts = []
    for x in lo[0] + ts * (hi[0] - lo[0]):
        for y in lo[1] + ts * (hi[1] - lo[1]):
            pt = np.array([x, y])
            if _inside(pt, r2[0]) and not any(_inside(pt, h) for h in r2[1:]):
                pts.append(pt)
    if not pts:  # thin sliver: the ring's vertices pulled towards its centroid
        c = r2[0].mean(axis=0)
        pts = list(c + 0.9 * (r2[0] - c))
    p2 = np.asarray(pts)
    return o + p2[:, :1] * u + p2[:, 1:2] * w


class _Occluders:
    """Structural elements as solids for the hidden-face test (local coordinates, AABB broad phase)."""

    def __init__(self, elements: Sequence[Element], origin: npt.NDArray[np.float64]) -> None:
        self.origin = origin
        self.items = []
        for e in elements:
            if len(e.triangles) == 0:
                continue
            v = e.vertices - origin
            self.items.append((e.guid, v.min(axis=0), v.max(axis=0), v[e.triangles.astype(np.int64)]))

    def hidden_share(self, guid: str, probes_bim: npt.NDArray[np.float64]) -> tuple[float, str]:
        q = probes_bim - self.origin
        inside = np.zeros(len(q), dtype=bool)
        by = ""
        for g, lo, hi, tri in self.items:
            if g == guid:
                continue
            cand = ~inside & np.all((q >= lo - 1e-9) & (q <= hi + 1e-9), axis=1)
            if not cand.any():
                continue
            hit = _winding_number(q[cand], tri) > 0.5
            if hit.any():
                idx = np.nonzero(cand)[0][hit]
                inside[idx] = True
                by = by or g
        return float(inside.mean()) if len(q) else 0.0, by


# --------------------------------------------------------------------------------------------
# Labels


def _kind(model_schema: str, ifc_class: str, classes: Sequence[tuple[str, str]]) -> str | None:
    for cls, kind in classes:
        if class_is(model_schema, ifc_class, cls):
            return kind
    return None


def label_face(kind: str, e: Element, normal: npt.NDArray[np.float64], z: float, storey_z: Sequence[float],
               s: SiteMapSettings) -> Label:
    """The semantic label of one face of an element of ``kind`` (see the module docstring)."""
    horiz = math.cos(math.radians(s.horizontal_tol_deg))
    vert = math.sin(math.radians(s.horizontal_tol_deg))
    up, down, vertical = normal[2] >= horiz, normal[2] <= -horiz, abs(normal[2]) <= vert
    if kind == "wall":
        return Label.WALL if vertical else Label.OTHER
    if kind == "door":
        return Label.DOOR
    if kind == "window":
        return Label.WINDOW
    if kind == "column":
        return Label.COLUMN
    if kind in ("slab", "covering"):
        fallback = Label.SLAB if kind == "slab" else Label.COVERING
        pt = e.predefined_type.upper()
        if up and kind == "covering" and pt not in ("FLOORING", ""):
            return fallback
        if down and kind == "covering" and pt not in ("CEILING", ""):
            return fallback
        if up and (not storey_z or min(abs(z - h) for h in storey_z) <= s.floor_level_tol):
            return Label.FLOOR
        if down and (not storey_z or any(z - h >= s.min_room_height for h in storey_z)):
            return Label.CEILING
        return fallback
    return Label.OTHER


def build_site_map(model: IfcModel, settings: SiteMapSettings | None = None, progress: bool | None = None) -> SiteMapBuild:
    """Extract every structural surface of ``model`` into a :class:`bimproj.SiteMap` with its mesh."""
    s = settings or SiteMapSettings()
    structural = [(e, k) for e in model.elements if (k := _kind(model.schema, e.ifc_class, s.classes)) is not None]
    storey_z = [st.elevation for st in model.storeys]
    m = SiteMap()
    m.source = f"{os.path.basename(str(model.path))} sha256:{model.sha256[:16]}"
    records: list[SurfaceRecord] = []
    rejected: list[tuple[str, str]] = []
    hidden: list[tuple[str, str]] = []
    solids = [e for e, k in structural if k in ("wall", "slab", "covering", "column")]
    occ = _Occluders(solids, solids[0].vertices.min(axis=0)) if solids else None
    ground_z = min(storey_z) + s.floor_level_tol if storey_z else None
    horiz = math.cos(math.radians(s.horizontal_tol_deg))
    bar = Progress("extracting surfaces", len(structural), progress)
    for i, (e, kind) in enumerate(structural):
        for nrm, off, rings, area in planar_faces(e, s):
            z = float(np.mean(rings[0][:, 2]))
            lab = label_face(kind, e, nrm, z, storey_z, s)
            if lab == Label.OTHER and not s.keep_other:
                continue
            if s.drop_hidden:
                if kind in ("slab", "covering") and ground_z is not None and nrm[2] <= -horiz and z <= ground_z:
                    hidden.append((e.guid, f"{lab.name.lower()} face at z={z:.3f} m rests on the ground"))
                    continue
                if occ is not None:
                    share, by = occ.hidden_share(e.guid, _face_probes(nrm, rings, s.hidden_grid) + s.hidden_offset * nrm)
                    if share >= s.hidden_fraction:
                        hidden.append((e.guid, f"{lab.name.lower()} face ({area:.2f} m^2) {share:.0%} inside or against {by}"))
                        continue
            verts = np.concatenate(rings)
            starts = [int(x) for x in np.cumsum([0] + [len(r) for r in rings[:-1]])]
            try:
                m.add_surface(e.guid, lab, verts, ifc_class=e.ifc_class, ring_start=starts,
                              plane_tol=max(0.01, 2 * s.plane_tol))
            except GeometryError as err:
                rejected.append((e.guid, str(err)))
                continue
            records.append(SurfaceRecord(e.guid, e.ifc_class, lab, nrm, off, area, tuple(rings)))
        bar.update(i + 1)
    bar.close()
    if structural:
        elems = [e for e, _ in structural]
        nv = np.cumsum([0] + [len(e.vertices) for e in elems])
        verts = np.concatenate([e.vertices for e in elems])
        tris = np.concatenate([e.triangles.astype(np.int64) + nv[k] for k, e in enumerate(elems)])
        tri_el = np.concatenate([np.full(len(e.triangles), k, dtype=np.uint32) for k, e in enumerate(elems)])
        m.set_mesh(verts, tris, tri_el, [e.guid for e in elems])
    return SiteMapBuild(m, records, [e for e, _ in structural], rejected, hidden)
