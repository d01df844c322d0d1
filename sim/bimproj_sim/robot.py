# SPDX-License-Identifier: Apache-2.0
"""The legged base: drives to NAV_GOALs (given in its own odometry `map` frame) under speed and
yaw-rate limits, along a grid path around the as-built obstacles, and stops with an error. At the
goal it pitches its body to the goal's pitch (the projector's tilt, docs/plan.md "Tilt"): the
LiDAR and the projector, fixed to the body, pitch with it. It walks level.

The controller closes the loop on the drifting odometry, as a real navigation stack does, so the
true pose ends where the odometry *believes* the goal is, plus the stop error.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import ndimage

F = np.ndarray


def pose_T(x: float, y: float, yaw: float, z: float = 0.0) -> F:
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = [x, y, z]
    return T


def T_xy_yaw(T: F) -> tuple[float, float, float]:
    return float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0])


def T_pitch(T: F) -> float:
    """Body pitch of R = Rz(yaw) Ry(pitch) (about base y, positive = nose down) in a z-up parent."""
    return math.asin(max(-1.0, min(1.0, -float(T[2, 0]))))


def Ry(pitch: float) -> F:
    c, s = math.cos(pitch), math.sin(pitch)
    R = np.eye(4)
    R[:3, :3] = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return R


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class FloorProbe:
    """The walkable surface under the feet: what a legged base stands on, storey by storey.

    A ray cast straight down from ``step_up`` above the feet finds the first surface facing up
    within ``step_up + max_drop``: a slab top, a floor covering, a low obstacle the base steps on.
    A storey's floor is found whatever its elevation (an upper storey, a model placed at its site
    height), and a ceiling or roof above the feet is never stood on because the ray starts below it.
    """

    def __init__(self, caster: Any, step_up: float = 0.3, max_drop: float = 0.5, min_up: float = 0.7) -> None:
        self.caster, self.step_up, self.max_drop, self.min_up = caster, step_up, max_drop, min_up

    def height(self, x: float, y: float, z_feet: float) -> float | None:
        """z of the walkable surface under (x, y) near ``z_feet``, or None where there is none."""
        o = np.array([x, y, z_feet + self.step_up])
        h = self.caster.cast(o, np.array([[0.0, 0.0, -1.0]]), 0.0, self.step_up + self.max_drop)
        t = float(h.t[0])
        # The hit normal faces the ray's origin (above), so a walkable face reads close to +z.
        if not math.isfinite(t) or float(h.normal[0][2]) < self.min_up:
            return None
        return float(o[2] - t)


def inflate(occ: np.ndarray, r: int) -> np.ndarray:
    """Cells within ``r`` cells (Euclidean, centre to centre) of an occupied one: the grid inflated by
    the robot radius. Cells beyond the grid are free."""
    di, dj = np.mgrid[-r:r + 1, -r:r + 1]
    return np.asarray(ndimage.binary_dilation(occ, structure=di * di + dj * dj <= r * r), dtype=bool)


class OccupancyGrid:
    """2-D obstacles from the as-built triangles between ankle and body height, inflated by the robot radius."""

    def __init__(self, vertices: F, triangles: F, floor_z: float, radius: float, res: float = 0.1,
                 z_band: tuple[float, float] = (0.1, 0.7)) -> None:
        lo = vertices[:, :2].min(0) - 1.0
        hi = vertices[:, :2].max(0) + 1.0
        self.res, self.origin = res, lo
        self.shape = tuple((np.ceil((hi - lo) / res)).astype(int) + 1)
        occ = np.zeros(self.shape, dtype=bool)
        tri = vertices[triangles]  # (T, 3, 3)
        z0, z1 = floor_z + z_band[0], floor_z + z_band[1]
        keep = (tri[:, :, 2].max(1) >= z0) & (tri[:, :, 2].min(1) <= z1)
        for t in tri[keep]:
            # Sample the triangle densely enough for the grid (walls are large, clutter small).
            e = max(float(np.linalg.norm(t[1] - t[0])), float(np.linalg.norm(t[2] - t[0])), 1e-6)
            k = int(np.ceil(e / (res / 2))) + 1
            a, b = np.meshgrid(np.linspace(0, 1, k), np.linspace(0, 1, k))
            m = (a + b) <= 1
            p = t[0] + a[m][:, None] * (t[1] - t[0]) + b[m][:, None] * (t[2] - t[0])
            p = p[(p[:, 2] >= z0) & (p[:, 2] <= z1)]
            ij = np.floor((p[:, :2] - lo) / res).astype(int)
            occ[ij[:, 0], ij[:, 1]] = True
        self.occ = inflate(occ, int(math.ceil(radius / res)))

    def cell(self, xy: F) -> tuple[int, int]:
        ij = np.floor((np.asarray(xy) - self.origin) / self.res).astype(int)
        return int(np.clip(ij[0], 0, self.shape[0] - 1)), int(np.clip(ij[1], 0, self.shape[1] - 1))

    def path(self, start: F, goal: F) -> list[F] | None:
        """A* over 8-neighbours; start/goal cells are allowed even if inflated (the robot is there)."""
        s, g = self.cell(start), self.cell(goal)
        openq = [(0.0, s)]
        came: dict[tuple[int, int], tuple[int, int]] = {}
        cost = {s: 0.0}
        while openq:
            _, c = heapq.heappop(openq)
            if c == g:
                cells = [c]
                while c in came:
                    c = came[c]
                    cells.append(c)
                pts = [self.origin + (np.array(cc) + 0.5) * self.res for cc in reversed(cells)]
                return self._simplify(pts, start, goal)
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    if not di and not dj:
                        continue
                    nb = (c[0] + di, c[1] + dj)
                    if not (0 <= nb[0] < self.shape[0] and 0 <= nb[1] < self.shape[1]):
                        continue
                    if self.occ[nb] and nb != g:
                        continue
                    nc = cost[c] + math.hypot(di, dj)
                    if nc < cost.get(nb, math.inf):
                        cost[nb] = nc
                        came[nb] = c
                        heapq.heappush(openq, (nc + math.hypot(nb[0] - g[0], nb[1] - g[1]), nb))
        return None

    def _free_line(self, a: F, b: F) -> bool:
        n = int(np.ceil(np.linalg.norm(b - a) / (self.res / 2))) + 1
        for t in np.linspace(0, 1, n):
            if self.occ[self.cell(a + t * (b - a))]:
                return False
        return True

    def _simplify(self, pts: list[F], start: F, goal: F) -> list[F]:
        pts = [np.asarray(start, float)] + pts[1:-1] + [np.asarray(goal, float)]
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            j = len(pts) - 1
            while j > i + 1 and not self._free_line(pts[i], pts[j]):
                j -= 1
            out.append(pts[j])
            i = j
        return out


@dataclass
class Goal:
    goal_id: str
    waypoints_map: list[F]  # xy in map
    yaw_map: float
    pitch: float = 0.0  # body pitch to hold at the goal [rad] (map is gravity aligned: the same in bim)
    reached: bool = False


@dataclass
class Robot:
    """True planar pose in bim; the controller sees only the odometry pose in map."""

    x: float
    y: float
    yaw: float
    max_speed: float
    max_yaw_rate: float
    stop_error_m: float
    stop_error_rad: float
    sway_rad: float
    sway_m: float
    sway_hz: float
    rng: np.random.Generator
    goal: Goal | None = None
    arrived_ids: list[str] = field(default_factory=list)
    moving: bool = False
    pos_tol: float = 0.01
    yaw_tol: float = math.radians(0.3)
    z: float = 0.0  # feet: the floor under the base, kept by `floor` as it walks
    floor: Callable[[float, float, float], float | None] | None = None  # FloorProbe.height
    # Body pitch about base y through the base origin (positive = nose down): what the legs hold.
    pitch: float = 0.0
    max_pitch_rate: float = math.radians(20.0)  # [rad/s]
    pitch_tol: float = math.radians(0.05)  # attitude control settles this close (IMU-levelled)
    pitch_rate: float = 0.0  # deliberate pitch rate of the last step [rad/s] (odometry reports it)

    def T_bim_base(self, t_s: float) -> F:
        """True body pose (base frame at the feet, on the floor), with the standing sway when not walking."""
        T = pose_T(self.x, self.y, self.yaw, self.z) @ Ry(self.pitch)
        if (self.sway_rad or self.sway_m) and not self.moving:
            w = 2 * math.pi * self.sway_hz * t_s
            roll, pitch, dz = self.sway_rad * math.sin(w), self.sway_rad * math.sin(0.7 * w + 1.0), self.sway_m * math.sin(1.3 * w)
            cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
            S = np.eye(4)
            S[:3, :3] = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
            S[2, 3] = dz
            T = T @ S
        return T

    def set_goal(self, goal_id: str, x_map: float, y_map: float, yaw_map: float, T_map_bim: F,
                 grid: OccupancyGrid | None, pitch: float = 0.0) -> bool:
        """Plan in bim with the current map<->bim relation, follow in map. False if no path exists."""
        # The stop error: the base settles this far from the goal (drawn per goal, uniform in a disc).
        r = self.stop_error_m * math.sqrt(self.rng.uniform())
        a = self.rng.uniform(0, 2 * math.pi)
        dyaw = self.rng.uniform(-self.stop_error_rad, self.stop_error_rad)
        gx, gy = x_map + r * math.cos(a), y_map + r * math.sin(a)
        T_bim_map = np.linalg.inv(T_map_bim)
        goal_bim = T_bim_map[:2, :2] @ np.array([gx, gy]) + T_bim_map[:2, 3]
        wps_bim = [goal_bim]
        if grid is not None:
            p = grid.path(np.array([self.x, self.y]), goal_bim)
            if p is None:
                return False
            wps_bim = p[1:]
        wps_map = [T_map_bim[:2, :2] @ w + T_map_bim[:2, 3] for w in wps_bim]
        self.goal = Goal(goal_id, wps_map, wrap(yaw_map + dyaw), pitch)
        return True

    def _pitch_towards(self, target: float, dt: float) -> bool:
        """One step of the body's pitch towards ``target`` under the rate limit; True once there."""
        err = target - self.pitch
        step = float(np.clip(err, -self.max_pitch_rate * dt, self.max_pitch_rate * dt))
        self.pitch += step
        self.pitch_rate = step / dt
        return abs(target - self.pitch) <= self.pitch_tol

    def cancel(self) -> None:
        self.goal = None
        self.moving = False

    def step(self, dt: float, odom_xy_yaw: tuple[float, float, float]) -> None:
        """Advance the true pose by one control step; the command comes from the odometry pose."""
        self.pitch_rate = 0.0
        if self.goal is None or self.goal.reached:
            self.moving = False
            return
        ox, oy, oyaw = odom_xy_yaw
        g = self.goal
        v = w = 0.0
        while len(g.waypoints_map) > 1 and math.hypot(g.waypoints_map[0][0] - ox, g.waypoints_map[0][1] - oy) < 0.15:
            g.waypoints_map.pop(0)
        tx, ty = g.waypoints_map[0]
        dist = math.hypot(tx - ox, ty - oy)
        final = len(g.waypoints_map) == 1
        if (not final or dist > self.pos_tol) and abs(self.pitch) > self.pitch_tol:
            # Level the body before walking: a legged base walks level.
            self._pitch_towards(0.0, dt)
            self.moving = True
            return
        if not final or dist > self.pos_tol:
            heading = math.atan2(ty - oy, tx - ox)
            err = wrap(heading - oyaw)
            if dist < 0.3 and final and abs(err) > math.pi / 2:
                # Close and behind: step backwards instead of turning round.
                err = wrap(err + math.pi)
                v = -min(self.max_speed, dist / dt) * max(0.0, math.cos(err))
            else:
                v = min(self.max_speed, dist / dt) * max(0.0, math.cos(err)) ** 4 if abs(err) < math.radians(45) else 0.0
            w = float(np.clip(2.0 * err, -self.max_yaw_rate, self.max_yaw_rate))
        else:
            err = wrap(g.yaw_map - oyaw)
            if abs(err) <= self.yaw_tol:
                # Then the body's pitch (the attitude is measured by the IMU: no drift in pitch).
                if not self._pitch_towards(g.pitch, dt):
                    self.moving = True
                    return
                g.reached = True
                self.moving = False
                self.arrived_ids.append(g.goal_id)
                return
            w = float(np.clip(err / dt, -self.max_yaw_rate, self.max_yaw_rate))
        self.moving = True
        # Integrate the true motion (unicycle, exact for constant v, w over dt).
        if abs(w) > 1e-9:
            self.x += v / w * (math.sin(self.yaw + w * dt) - math.sin(self.yaw))
            self.y -= v / w * (math.cos(self.yaw + w * dt) - math.cos(self.yaw))
        else:
            self.x += v * dt * math.cos(self.yaw)
            self.y += v * dt * math.sin(self.yaw)
        self.yaw = wrap(self.yaw + w * dt)
        if self.floor is not None:
            # Follow the floor it walks on (a threshold, a ramp, a covering); where the probe finds
            # none (the grid keeps the path on the floor, so only at a hole) the base keeps its height.
            z = self.floor(self.x, self.y, self.z)
            if z is not None:
                self.z = z
