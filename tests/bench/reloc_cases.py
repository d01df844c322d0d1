# SPDX-License-Identifier: Apache-2.0
"""Cases of the re-localisation benchmark (issue #8 part 6): simulated static scans at known
stands, the perturbed starts, the dense point sampling of the BIM surfaces the peers register
against, the pose errors, and the little binary format the peer programs read.

Worlds are built the way the simulator builds them (sim/bimproj_sim: the generated lab IFC
through the planner's import, ``ifcworld.from_ifc``); the cluttered room is the same lab with
the deviations of config/scenarios/lab_cluttered.yaml applied to the as-built mesh only
(``world.apply_deviations``: twelve random boxes of material, the door left open), so the site
map every method gets is the same BIM in both rooms. A static scan is three OS1-32 sweeps
(libcore's LiDAR model) from the standing robot, points in the base frame.
"""

from __future__ import annotations

import math
import struct
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "sim"))

from bimproj import Label, SiteMap, simcore  # noqa: E402
from bimproj_sim import ifcworld, world  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from align_quality import pose  # noqa: E402,F401  (the benches' one pose helper)

F = np.ndarray

#: Success: the estimate within both of these of the truth (issue #8: mm-level re-localisation).
SUCCESS_MM, SUCCESS_DEG = 10.0, 0.1
#: Starts: the truth moved by up to this much (uniform magnitude, uniform random direction/axis).
START_MAX_M, START_MAX_DEG = 0.3, 5.0
SWEEPS = 3
T_BASE_LIDAR_XYZ = (0.1, 0.0, 0.45)  # the simulator's default mounting (scenario robot.T_base_lidar)
DROPOUT = 0.01
#: Stands as fractions of the lab's free floor (interior_min .. interior_max) and a yaw [rad].
STANDS: tuple[tuple[float, float, float], ...] = ((0.5, 0.5, 0.3), (0.15, 0.25, 1.9), (0.85, 0.8, -2.4))
#: The surfaces the site map gives re-localisation: the peers' dense sampling covers the same ones
#: bimproj indexes (door leaves in, windows out: libcore/src/perception/relocalization.cpp).
INDEXED = (Label.WALL, Label.FLOOR, Label.CEILING, Label.COLUMN, Label.SLAB, Label.COVERING, Label.DOOR)
#: Twelve random boxes and the door open: harder than the hand-placed lab_cluttered scenario
#: (the robot never drives here, so boxes may stand anywhere), ~22 % of the points off the BIM.
CLUTTER_DEVIATIONS: tuple[dict[str, Any], ...] = ({"type": "clutter", "count": 12},
                                                  {"type": "door", "role": "door", "state": "open"})
CLUTTER_SEED = 3


def rodrigues(axis: F, angle: float) -> F:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


@dataclass
class Room:
    name: str  # "lab" | "cluttered"
    world: world.World
    caster: simcore.Raycaster
    stands: list[F]  # true T_bim_base of each stand

    @property
    def site_map(self) -> SiteMap:
        return self.world.site_map


def build_rooms(names: tuple[str, ...] = ("lab", "cluttered")) -> dict[str, Room]:
    """The lab and the cluttered lab, each from a freshly generated lab IFC (the simulator's way)."""
    out: dict[str, Room] = {}
    for name in names:
        with tempfile.TemporaryDirectory(prefix="bench-reloc-") as tmp:
            w = ifcworld.from_ifc(ifcworld.generate("lab", Path(tmp)), name, None)
        lo, hi = w.interior_min, w.interior_max
        stands = [pose(lo[0] + fx * (hi[0] - lo[0]), lo[1] + fy * (hi[1] - lo[1]), w.floor_z, yaw)
                  for fx, fy, yaw in STANDS]
        if name == "cluttered":
            devs = [dict(d) for d in CLUTTER_DEVIATIONS]
            for i, d in enumerate(devs):
                if d["type"] == "door":
                    devs[i] = {**d, "guid": ifcworld.resolve(w, d, f"deviations[{i}]")}
            world.apply_deviations(w, devs, np.random.default_rng(CLUTTER_SEED),
                                   keep_clear=[T[:2, 3].copy() for T in stands])
        elif name != "lab":
            raise ValueError(f"unknown room {name}")
        v, t, te, _ = w.mesh_arrays()
        out[name] = Room(name, w, simcore.Raycaster(v, t, te), stands)
    return out


def static_scan(room: Room, T_bim_base: F, columns: int, sigma: float, seed: int) -> F:
    """SWEEPS sweeps of a standing OS1-32 (10 Hz), float32 (N, 3) in the base frame."""
    lidar = simcore.Lidar("os1-32", columns=columns, rate_hz=10, range_noise_m=sigma, dropout=DROPOUT)
    T_bl = pose(*T_BASE_LIDAR_XYZ, 0.0)
    pts = []
    for k in range(SWEEPS):
        s = lidar.scan(room.caster, T_bim_base @ T_bl, seed=seed * 100 + k)
        pts.append(s.points.astype(np.float64) @ T_bl[:3, :3].T + T_bl[:3, 3])
    return np.ascontiguousarray(np.concatenate(pts), dtype=np.float32)


def off_bim_fraction(room: Room, T_bim_base: F, columns: int, seed: int) -> float:
    """Share of a noiseless sweep's returns on as-built geometry that has no indexed site-map
    surface (clutter, an open or closed door leaf, fixtures)."""
    lidar = simcore.Lidar("os1-32", columns=columns, rate_hz=10, range_noise_m=0.0, dropout=0.0)
    s = lidar.scan(room.caster, T_bim_base @ pose(*T_BASE_LIDAR_XYZ, 0.0), seed=seed)
    indexed = {srf.guid for srf in room.site_map if srf.label in INDEXED}
    off = np.array([e.guid not in indexed for e in room.world.elements])
    return float(np.mean(off[s.element]))


def starts(T_true: F, n: int, seed: int) -> list[F]:
    """n priors around T_true: translation |dt| ~ U(0, 0.3 m) in a random direction, rotation
    ~ U(0, 5 deg) about a random axis (applied in the bim frame at the base origin)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        d = rng.normal(size=3)
        a = rng.normal(size=3)
        T = np.eye(4)
        T[:3, :3] = rodrigues(a, math.radians(rng.uniform(0, START_MAX_DEG))) @ T_true[:3, :3]
        T[:3, 3] = T_true[:3, 3] + d / np.linalg.norm(d) * rng.uniform(0, START_MAX_M)
        out.append(T)
    return out


def pose_error(T_est: F, T_true: F) -> tuple[float, float]:
    """(|t_est - t_true| [mm], angle of R_true^T R_est [deg])."""
    dt = float(np.linalg.norm(T_est[:3, 3] - T_true[:3, 3])) * 1e3
    c = (np.trace(T_true[:3, :3].T @ T_est[:3, :3]) - 1) / 2
    return dt, math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _inside(p: F, ring_list: list[F]) -> F:
    """Even-odd point-in-polygon over every ring (holes included) for 2-D points p (M, 2)."""
    ins = np.zeros(len(p), bool)
    x, y = p[:, 0], p[:, 1]
    for r in ring_list:
        a, b = r, np.roll(r, -1, axis=0)
        for (x0, y0), (x1, y1) in zip(a, b, strict=True):
            if y0 == y1:
                continue
            cross = ((y0 > y) != (y1 > y)) & (x < x0 + (y - y0) * (x1 - x0) / (y1 - y0))
            ins ^= cross
    return ins


def sample_site_map(sm: SiteMap, spacing: float) -> F:
    """Points every ``spacing`` metres on every indexed site-map surface (polygon with holes),
    with the surface normal: float32 (N, 6) xyz + normal, bim frame."""
    out = []
    for s in sm:
        if s.label not in INDEXED:
            continue
        nrm = np.asarray(s.normal, float)
        u = np.cross(nrm, [0, 0, 1] if abs(nrm[2]) < 0.9 else [1, 0, 0])
        u /= np.linalg.norm(u)
        v = np.cross(nrm, u)
        o = s.vertices[0]
        uv = np.stack([(s.vertices - o) @ u, (s.vertices - o) @ v], 1)
        bounds = list(s.ring_start) + [len(s.vertices)]
        rings = [uv[bounds[k]:bounds[k + 1]] for k in range(len(s.ring_start))]
        lo, hi = uv.min(0), uv.max(0)
        gu = np.arange(lo[0] + spacing / 2, hi[0], spacing)
        gv = np.arange(lo[1] + spacing / 2, hi[1], spacing)
        if len(gu) == 0 or len(gv) == 0:
            continue
        g = np.stack(np.meshgrid(gu, gv, indexing="ij"), -1).reshape(-1, 2)
        g = g[_inside(g, rings)]
        p = o + g[:, :1] * u + g[:, 1:] * v
        p = p - (p @ nrm - float(s.offset))[:, None] * nrm  # exactly on the plane n . p = offset
        out.append(np.hstack([p, np.broadcast_to(nrm, p.shape)]))
    return np.ascontiguousarray(np.concatenate(out), dtype=np.float32)


# ----------------------------------------------------------------------------- peer file format
# target file: b"BPRLTGT1", uint64 N, float32 (N, 6) xyz + normal (bim frame)
# case file:   b"BPRLCAS1", uint64 N, uint64 K, float32 (N, 3) scan (base frame),
#              float64 (K, 16) row-major priors T_bim_base


def write_target(path: Path, xyzn: F) -> None:
    a = np.ascontiguousarray(xyzn, dtype=np.float32)
    path.write_bytes(b"BPRLTGT1" + struct.pack("<Q", len(a)) + a.tobytes())


def write_case(path: Path, scan: F, priors: list[F]) -> None:
    s = np.ascontiguousarray(scan, dtype=np.float32)
    T = np.ascontiguousarray(np.stack([np.asarray(p, float).reshape(16) for p in priors]), dtype=np.float64)
    path.write_bytes(b"BPRLCAS1" + struct.pack("<QQ", len(s), len(T)) + s.tobytes() + T.tobytes())


__all__ = ["SUCCESS_MM", "SUCCESS_DEG", "Room", "build_rooms", "static_scan", "starts", "pose_error",
           "sample_site_map", "write_target", "write_case", "off_bim_fraction"]
