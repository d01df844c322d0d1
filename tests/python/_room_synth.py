# SPDX-License-Identifier: Apache-2.0
"""Synthetic rooms for the alignment process tests: a bimproj.SiteMap of a box room (walls
with door/window holes, floor, ceiling) built through the bindings, its site_map_t message,
and LiDAR sweeps sampled on its surfaces from a robot pose with range noise (seeded)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from bimproj import msgs
from bimproj.sitemap import Label, SiteMap

T = msgs.TYPES
F64 = npt.NDArray[np.float64]


@dataclass
class Hole:
    wall: int  # 0..3, counter-clockwise from the room's x axis
    u0: float  # along the wall from its start corner [m]
    width: float
    z0: float  # above the floor [m]
    height: float


@dataclass
class Room:
    origin: tuple[float, float] = (0.0, 0.0)  # bim [m]
    yaw: float = 0.0  # room x axis in bim [rad]
    length: float = 8.0
    width: float = 5.0
    height: float = 2.8
    floor_z: float = 0.0
    holes: list[Hole] = field(default_factory=list)
    prefix: str = "room"

    def to_bim(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (self.origin[0] + c * x - s * y, self.origin[1] + s * x + c * y, self.floor_z + z)


def lab_room() -> Room:
    """Asymmetric: a door in wall 0 and a window in wall 1, far from the bim origin."""
    return Room(origin=(1250.0, -830.0), yaw=0.3,
                holes=[Hole(0, 1.0, 0.9, 0.0, 2.1), Hole(1, 1.5, 1.2, 0.9, 1.1)], prefix="lab")


def newell(v: F64) -> F64:
    n = np.zeros(3)
    for i in range(len(v)):
        a, b = v[i], v[(i + 1) % len(v)]
        n += np.array([(a[1] - b[1]) * (a[2] + b[2]), (a[2] - b[2]) * (a[0] + b[0]), (a[0] - b[0]) * (a[1] + b[1])])
    return n / np.linalg.norm(n)


def _add(sm: SiteMap, guid: str, label: Label, ifc_class: str, outer: list[Any], holes: list[list[Any]],
         want: F64) -> None:
    o = np.array(outer, dtype=float)
    if newell(o) @ want < 0:
        o = o[::-1].copy()
    verts = [o] + [np.array(h, dtype=float) for h in holes]
    starts = np.cumsum([0] + [len(v) for v in verts[:-1]])
    sm.add_surface(guid, label, np.vstack(verts), ifc_class=ifc_class, ring_start=[int(s) for s in starts])


def site_map(rooms: list[Room]) -> SiteMap:
    """Walls face into the room, the floor up, the ceiling down (as the planner's site map)."""
    sm = SiteMap()
    sm.source = "synthetic.ifc"
    for r in rooms:
        corners = [(0.0, 0.0), (r.length, 0.0), (r.length, r.width), (0.0, r.width)]
        centre = np.array(r.to_bim(r.length / 2, r.width / 2, 0.0))
        for w in range(4):
            (ax, ay), (bx, by) = corners[w], corners[(w + 1) % 4]
            outer = [r.to_bim(ax, ay, 0), r.to_bim(bx, by, 0), r.to_bim(bx, by, r.height), r.to_bim(ax, ay, r.height)]
            d = np.array([bx - ax, by - ay]) / math.hypot(bx - ax, by - ay)
            holes = []
            for h in r.holes:
                if h.wall != w:
                    continue
                p0 = np.array([ax, ay]) + d * h.u0
                p1 = np.array([ax, ay]) + d * (h.u0 + h.width)
                holes.append([r.to_bim(*p0, h.z0), r.to_bim(*p1, h.z0), r.to_bim(*p1, h.z0 + h.height),
                              r.to_bim(*p0, h.z0 + h.height)])
            mid = np.array(r.to_bim((ax + bx) / 2, (ay + by) / 2, 0.0))
            inward = centre - mid
            inward[2] = 0
            _add(sm, f"{r.prefix}-wall{w}", Label.WALL, "IfcWall", outer, holes, inward / np.linalg.norm(inward))
        _add(sm, f"{r.prefix}-floor", Label.FLOOR, "IfcSlab", [r.to_bim(x, y, 0) for x, y in corners], [],
             np.array([0.0, 0.0, 1.0]))
        _add(sm, f"{r.prefix}-ceiling", Label.CEILING, "IfcSlab", [r.to_bim(x, y, r.height) for x, y in corners], [],
             np.array([0.0, 0.0, -1.0]))
    return sm


def site_map_message(sm: SiteMap, site_id: str | None = None) -> Any:
    m = T["site_map_t"]()
    m.site_id, m.source = site_id or sm.site_id, sm.source
    for s in sm:
        x = T["surface_t"]()
        x.guid, x.ifc_class, x.label = s.guid, s.ifc_class, int(s.label)
        x.normal, x.offset = [float(v) for v in s.normal], float(s.offset)
        x.vertices = [tuple(float(c) for c in v) for v in s.vertices]
        x.num_vertices = len(x.vertices)
        x.ring_start = list(s.ring_start) or [0]
        x.num_rings = len(x.ring_start)
        m.surfaces.append(x)
    m.num_surfaces = len(m.surfaces)
    return m


def _inside(ring: F64, q: F64) -> npt.NDArray[np.bool_]:
    """Even-odd test of points q (N, 2) against one ring (M, 2)."""
    inside = np.zeros(len(q), dtype=bool)
    for i in range(len(ring)):
        a, b = ring[i], ring[i - 1]
        cross = (a[1] > q[:, 1]) != (b[1] > q[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = (b[0] - a[0]) * (q[:, 1] - a[1]) / (b[1] - a[1]) + a[0]
        inside ^= cross & (q[:, 0] < xint)
    return inside


def surface_points(sm: SiteMap, density: float, rng: np.random.Generator, guids: set[str] | None = None) -> F64:
    """Points uniformly on every surface (holes excluded), `density` per m^2, bim [m]."""
    out = []
    for s in sm:
        if guids is not None and s.guid not in guids:
            continue
        n = s.normal
        u = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        o = s.vertices[0]
        uv = np.stack([(s.vertices - o) @ u, (s.vertices - o) @ v], axis=1)
        bounds = [*s.ring_start[1:], len(uv)]
        rings = [uv[a:b] for a, b in zip([0, *s.ring_start[1:]], bounds, strict=True)]
        lo, hi = rings[0].min(axis=0), rings[0].max(axis=0)
        k = int(np.prod(hi - lo) * density)
        q = lo + (hi - lo) * rng.random((k, 2))
        keep = _inside(rings[0], q)
        for h in rings[1:]:
            keep &= ~_inside(h, q)
        q = q[keep]
        out.append(o + q[:, :1] * u + q[:, 1:] * v)
    return np.vstack(out)


def pose(x: float, y: float, z: float, yaw: float) -> F64:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, z], [0, 0, 0, 1]], dtype=float)


def sweep(points_bim: F64, T_bim_lidar: F64, n: int, sigma: float, rng: np.random.Generator) -> F64:
    """`n` of the points as the LiDAR sees them: range noise `sigma` [m] along each ray, in
    the lidar frame, float32 (the box room's inside is fully visible from within)."""
    idx = rng.choice(len(points_bim), size=min(n, len(points_bim)), replace=False)
    p = points_bim[idx]
    sensor = T_bim_lidar[:3, 3]
    ray = p - sensor
    r = np.linalg.norm(ray, axis=1, keepdims=True)
    p = sensor + ray / r * (r + rng.normal(0.0, sigma, size=r.shape))
    T_lidar_bim = np.linalg.inv(T_bim_lidar)
    return (p @ T_lidar_bim[:3, :3].T + T_lidar_bim[:3, 3]).astype(np.float32)


def quat_to_matrix(position: Any, q: Any) -> F64:
    w, x, y, z = q
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    M = np.eye(4)
    M[:3, :3], M[:3, 3] = R, position
    return M


def transform_error(A: F64, B: F64) -> tuple[float, float]:
    """(translation [m], rotation [rad]) between two rigid transforms."""
    D = np.linalg.inv(A) @ B
    ang = math.acos(max(-1.0, min(1.0, (np.trace(D[:3, :3]) - 1) / 2)))
    return float(np.linalg.norm(A[:3, 3] - B[:3, 3])), ang
