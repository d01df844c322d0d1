# SPDX-License-Identifier: Apache-2.0
"""Static scans of the sim's worlds with known truth, for the re-localisation tests and bench.

A static scan is what bimprojd collects at a stand: several OS1 sweeps from a robot standing
still, put into the base frame with T_base_lidar. The truth T_bim_base is where the scan was
taken; the prior is that truth perturbed as the aligned odometry pose would be.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from bimproj import simcore, transform

T_BASE_LIDAR = transform.from_xyz_rpy([0.0, 0.0, 0.3], [0.0, 0.0, 0.0])


def static_scan(world: Any, T_bim_base: np.ndarray, *, sweeps: int = 3, sigma: float = 0.015, columns: int = 1024,
                seed: int = 0, profile: str = "os1-32") -> np.ndarray:
    """Points (N, 3) float32 in the base frame: `sweeps` sweeps of the world's as-built mesh."""
    v, t, te, _ = world.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    lidar = simcore.Lidar(profile, columns=columns, rate_hz=10.0, range_noise_m=sigma)
    T_bim_lidar = T_bim_base @ T_BASE_LIDAR
    out = []
    for k in range(sweeps):
        s = lidar.scan(rc, T_bim_lidar, seed=seed * 1000 + k)
        p = s.points.astype(np.float64)
        out.append((p @ T_BASE_LIDAR[:3, :3].T + T_BASE_LIDAR[:3, 3]).astype(np.float32))
    return np.concatenate(out)


def perturbed(T: np.ndarray, rng: np.random.Generator, max_t: float = 0.3, max_deg: float = 5.0) -> np.ndarray:
    """T moved by a random translation of up to max_t [m] (horizontal) and yaw of up to max_deg, with
    the small roll/pitch a legged body has."""
    a = rng.uniform(0, 2 * math.pi)
    d = rng.uniform(0.3, 1.0) * max_t
    yaw = math.radians(rng.uniform(-1, 1) * max_deg)
    rp = np.radians(rng.uniform(-0.5, 0.5, 2))
    D = transform.from_xyz_rpy([d * math.cos(a), d * math.sin(a), rng.uniform(-0.02, 0.02)], [rp[0], rp[1], yaw])
    out = T.copy()
    out[:3, :3] = D[:3, :3] @ T[:3, :3]
    out[:3, 3] = T[:3, 3] + D[:3, 3]
    return out


def pose_error(T_est: np.ndarray, T_true: np.ndarray) -> tuple[float, float]:
    """(translation [m], rotation [deg]) of T_est against T_true."""
    D = np.linalg.inv(T_true) @ T_est
    c = max(-1.0, min(1.0, (np.trace(D[:3, :3]) - 1) / 2))
    return float(np.linalg.norm(T_est[:3, 3] - T_true[:3, 3])), math.degrees(math.acos(c))
