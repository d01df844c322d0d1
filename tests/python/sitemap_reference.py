# SPDX-License-Identifier: Apache-2.0
"""The site-map extraction's per-face loops in numpy, as the planner ran them before they moved
into libbimproj: planar faces (bimproj_faces_extract) and the hidden-face rule (a)
(bimproj_occluders_hidden_faces). Kept only as the reference the native code is compared with
(test_planning_hidden_native.py): the same steps, the same thresholds, the same order.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from bimproj.planning.ifcmodel import Element
from bimproj.planning.sitemap_build import HiddenFace, SiteMapSettings
from bimproj.sitemap import NO_SOLID, HiddenFaces

# --------------------------------------------------------------------------------------------
# Planar faces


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
            # twice the signed area of every triangle at once (a Python loop over triangles was
            # a fifth of the extraction's time on a 1,000-element model)
            x, y = p2[tris, 0], p2[tris, 1]
            a2 = (x[:, 0] * y[:, 1] + x[:, 1] * y[:, 2] + x[:, 2] * y[:, 0]) \
                - (x[:, 1] * y[:, 0] + x[:, 2] * y[:, 1] + x[:, 0] * y[:, 2])
            tri_area = 0.25 * abs(float(a2.sum()))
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
# Hidden faces, rule (a)


def winding_number(q: npt.NDArray[np.float64], tri: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Generalised winding number of points ``q`` (Q, 3) w.r.t. triangles ``tri`` (T, 3, 3)."""
    a = tri[None, :, 0, :] - q[:, None, :]
    b = tri[None, :, 1, :] - q[:, None, :]
    c = tri[None, :, 2, :] - q[:, None, :]
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
    det = np.einsum("qtk,qtk->qt", a, np.cross(b, c))
    div = la * lb * lc + np.einsum("qtk,qtk->qt", a, b) * lc + np.einsum("qtk,qtk->qt", b, c) * la \
        + np.einsum("qtk,qtk->qt", c, a) * lb
    return np.abs(2.0 * np.arctan2(det, div).sum(axis=1) / (4.0 * math.pi))


def face_probes(normal: npt.NDArray[np.float64], rings: list[npt.NDArray[np.float64]], n: int) -> npt.NDArray[np.float64]:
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


class Occluders:
    """Structural elements as solids (local coordinates, AABB broad phase), in list order."""

    def __init__(self, elements: Sequence[Element], origin: npt.NDArray[np.float64]) -> None:
        self.origin = origin
        self.items = []
        for k, e in enumerate(elements):
            if len(e.triangles) == 0:
                continue
            v = e.vertices - origin
            self.items.append((k, e.guid, v.min(axis=0), v.max(axis=0), v[e.triangles.astype(np.int64)]))

    def hidden(self, guid: str, probes_bim: npt.NDArray[np.float64]) -> tuple[int, int, int]:
        """(probes, probes inside another solid, index of the first solid holding one or NO_SOLID)."""
        q = probes_bim - self.origin
        inside = np.zeros(len(q), dtype=bool)
        by = NO_SOLID
        for k, g, lo, hi, tri in self.items:
            if g == guid:
                continue
            cand = ~inside & np.all((q >= lo - 1e-9) & (q <= hi + 1e-9), axis=1)
            if not cand.any():
                continue
            hit = winding_number(q[cand], tri) > 0.5
            if hit.any():
                inside[np.nonzero(cand)[0][hit]] = True
                by = k if by == NO_SOLID else by
        return len(q), int(inside.sum()), by


def python_hidden_test(solids: Sequence[Element], faces: Sequence[HiddenFace], s: SiteMapSettings,
                       num_threads: int = 0) -> HiddenFaces:
    """sitemap_build.HiddenTest in numpy (``num_threads`` is ignored)."""
    occ = Occluders(solids, solids[0].vertices.min(axis=0))
    out = [occ.hidden(g, face_probes(nrm, rings, s.hidden_grid) + s.hidden_offset * nrm) for g, nrm, rings in faces]
    a = np.array(out, dtype=np.uint32).reshape(-1, 3)
    return HiddenFaces(a[:, 0].copy(), a[:, 1].copy(), a[:, 2].copy())
