# SPDX-License-Identifier: Apache-2.0
"""Benchmark of the simulator's ray casting: one OS1-32 1024 x 10 sweep of the lab (target <= 20 ms
on one core), against brute-force per-triangle casting of a ray sample measured in the same run
(extrapolated to a full sweep, and labelled so). Prints one JSON object."""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "sim"))

from bimproj import simcore, transform  # noqa: E402
from bimproj_sim import ifcworld  # noqa: E402

# `--quick`: every measurement once (tests/python/test_bench_smoke.py keeps this script
# runnable; the figures of a quick run mean nothing).
QUICK = "--quick" in sys.argv[1:]


def median_ms(fn, runs: int) -> tuple[float, float]:
    ts = []
    for i in range(1 if QUICK else runs):
        t0 = time.perf_counter()
        fn(i)
        ts.append((time.perf_counter() - t0) * 1e3)
    ts.sort()
    return statistics.median(ts), ts[int(0.9 * (len(ts) - 1))]


def subdivide(v: np.ndarray, t: np.ndarray, te: np.ndarray, levels: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split every triangle into 4, `levels` times: the lab as densely tessellated as an IFC export."""
    for _ in range(levels):
        a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        n = len(t)
        verts = np.concatenate([a, b, c, ab, bc, ca])
        i = np.arange(n)
        A, B, C, AB, BC, CA = (i + k * n for k in range(6))
        t = np.concatenate([np.stack([A, AB, CA], 1), np.stack([AB, B, BC], 1), np.stack([CA, BC, C], 1),
                            np.stack([AB, BC, CA], 1)]).astype(np.uint32)
        te = np.concatenate([te] * 4)
        v = verts
    return v, t, te


def generated_world(kind: str) -> ifcworld.World:
    """A world as a scenario gets it: the generated IFC model through the planner's import."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="bench-sim-") as tmp:
        return ifcworld.from_ifc(ifcworld.generate(kind, Path(tmp)), kind, None)


def main() -> None:
    cpus = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpus[-1]})  # one core: the C code is single-threaded; make it explicit
    w = generated_world("lab")
    v, t, te, _ = w.mesh_arrays()
    build_ms, _ = median_ms(lambda i: simcore.Raycaster(v, t, te), 50)
    rc = simcore.Raycaster(v, t, te)
    lidar = simcore.Lidar("os1-32", columns=1024, rate_hz=10, range_noise_m=0.015, dropout=0.01)
    T_base_lidar = transform.from_xyz_rpy([0.1, 0, 0.45], [0, 0, 0])
    # Inside the 6 m x 5 m lab (interior from the origin), turning as it goes.
    poses = [transform.from_xyz_rpy([1.0 + 0.18 * k, 1.0 + 0.14 * k, 0], [0, 0, 0.1 * k]) @ T_base_lidar for k in range(25)]
    # A walking sweep: 0.5 m/s during the 0.1 s period, as in a run.
    step = transform.from_xyz_rpy([0.05, 0, 0], [0, 0, 0.02])
    scan_ms, scan_p90 = median_ms(lambda i: lidar.scan(rc, poses[i % 25], poses[i % 25] @ step, seed=i), 50)
    n_points = len(lidar.scan(rc, poses[0], seed=0).range)

    # Same rays, BVH vs every triangle, on a sample of 8 columns (256 rays) per pose.
    el = lidar.elevations()
    az = -2 * np.pi * np.arange(0, 1024, 128) / 1024
    d = np.stack([np.cos(el)[None, :] * np.cos(az)[:, None], np.cos(el)[None, :] * np.sin(az)[:, None],
                  np.broadcast_to(np.sin(el)[None, :], (len(az), len(el)))], -1).reshape(-1, 3)
    origin = poses[0][:3, 3]
    dirs = d @ poses[0][:3, :3].T
    bvh_sample_ms, _ = median_ms(lambda i: rc.cast(origin, dirs), 20)
    rc.set_brute_force(True)
    brute_sample_ms, _ = median_ms(lambda i: rc.cast(origin, dirs), 20)
    h_b = rc.cast(origin, dirs)
    rc.set_brute_force(False)
    h = rc.cast(origin, dirs)
    agree = bool(np.array_equal(h.triangle, h_b.triangle) and np.allclose(h.t[h.hit], h_b.t[h_b.hit], atol=1e-12))
    full_rays = 32 * 1024

    # The same lab tessellated to ~10k triangles (as IFC exports are): the BVH's real job.
    vf, tf, tef = subdivide(v, t, te, 3)
    rcf = simcore.Raycaster(vf, tf, tef)
    fine_scan_ms, _ = median_ms(lambda i: lidar.scan(rcf, poses[i % 25], seed=i), 20)
    fine_bvh_ms, _ = median_ms(lambda i: rcf.cast(origin, dirs), 10)
    rcf.set_brute_force(True)
    fine_brute_ms, _ = median_ms(lambda i: rcf.cast(origin, dirs), 3)

    # A bigger world for scale: the hall with OS1-128 at 2048 columns.
    wh = generated_world("hall")
    vh, th, teh, _ = wh.mesh_arrays()
    rch = simcore.Raycaster(vh, th, teh)
    l128 = simcore.Lidar("os1-128", columns=2048)
    Th = transform.from_xyz_rpy([4, 3, 0.45], [0, 0, 0.3])
    hall_ms, _ = median_ms(lambda i: l128.scan(rch, Th, seed=i), 5)

    # The projector-light camera: one 1280x720 frame, 3x3 rays per pixel, shadow rays on.
    KP = np.array([[1100.0, 0, 639.5], [0, 1100.0, 359.5], [0, 0, 1]])
    KC = np.array([[920.0, 0, 639.5], [0, 920.0, 359.5], [0, 0, 1]])
    lm = simcore.LightModel(projector_size=(1280, 720), projector_K=KP, camera_size=(1280, 720), camera_K=KC,
                            T_projector_camera=transform.from_xyz_rpy([0.06, 0, 0], [0, 0, 0]), supersample=3)
    T_wp = transform.from_xyz_rpy([5.6, 3.0, 0], [0, 0, 0]) @ transform.from_xyz_rpy([0.15, 0, 0.55], np.radians([-80, 0, -90]))
    img = np.full((720, 1280), 128, dtype=np.uint8)
    light_ms, _ = median_ms(lambda i: lm.render(rc, T_wp, img), 3)

    print(json.dumps({
        "machine_note": "single core pinned (sched_setaffinity)", "quick": QUICK,
        "lab_triangles": int(len(t)), "bvh_nodes": rc.stats()["nodes"], "bvh_depth": rc.stats()["depth"],
        "bvh_build_ms_median": round(build_ms, 4),
        "lab_scan_os1_32_1024x10_ms_median": round(scan_ms, 3), "lab_scan_ms_p90": round(scan_p90, 3),
        "lab_scan_points": n_points, "lab_scan_target_ms": 20.0, "lab_scan_meets_target": scan_ms <= 20.0,
        "peer_bvh_sample_256_rays_ms_median": round(bvh_sample_ms, 4),
        "peer_bruteforce_sample_256_rays_ms_median": round(brute_sample_ms, 4),
        "peer_bruteforce_full_sweep_ms_extrapolated": round(brute_sample_ms * full_rays / len(dirs), 2),
        "peer_bvh_full_sweep_ms_extrapolated_same_way": round(bvh_sample_ms * full_rays / len(dirs), 2),
        "bvh_matches_bruteforce_on_sample": agree,
        "speedup_bvh_vs_bruteforce": round(brute_sample_ms / bvh_sample_ms, 2),
        "fine_lab_triangles": int(len(tf)), "fine_lab_scan_os1_32_1024x10_ms_median": round(fine_scan_ms, 3),
        "fine_peer_bvh_sample_256_rays_ms_median": round(fine_bvh_ms, 4),
        "fine_peer_bruteforce_sample_256_rays_ms_median": round(fine_brute_ms, 3),
        "fine_peer_bruteforce_full_sweep_ms_extrapolated": round(fine_brute_ms * full_rays / len(dirs), 1),
        "fine_speedup_bvh_vs_bruteforce": round(fine_brute_ms / fine_bvh_ms, 1),
        "hall_scan_os1_128_2048x10_ms_median": round(hall_ms, 2), "hall_triangles": int(len(th)),
        "light_1280x720_ss3_ms_median": round(light_ms, 1),
    }))


if __name__ == "__main__":
    main()
