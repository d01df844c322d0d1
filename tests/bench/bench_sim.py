# SPDX-License-Identifier: Apache-2.0
"""Benchmark of the simulator's ray casting: one OS1-32 1024 x 10 sweep of the lab (target <= 20 ms
on one core), against brute-force per-triangle casting of a ray sample measured in the same run
(extrapolated to a full sweep, and labelled so), and against Embree (Open3D's RaycastingScene,
one thread, in the benchmark-peer venv: tests/bench/raycast_peer_embree.py) casting the same
full sweeps on the same meshes, with how far the hits agree. Prints one JSON object."""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "sim"))

from bimproj import simcore, transform  # noqa: E402
from bimproj_sim import ifcworld  # noqa: E402
from venv_python import bench_venv_python  # noqa: E402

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


def sweep_rays(lidar: simcore.Lidar, columns: int, poses: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Every ray of one full sweep (all beams x all columns, no motion) from each pose: origins
    (P, 3), unit directions (P, beams * columns, 3)."""
    el = lidar.elevations()
    az = -2 * np.pi * np.arange(columns) / columns
    d = np.stack([np.cos(el)[None, :] * np.cos(az)[:, None], np.cos(el)[None, :] * np.sin(az)[:, None],
                  np.broadcast_to(np.sin(el)[None, :], (columns, len(el)))], -1).reshape(-1, 3)
    return np.stack([T[:3, 3] for T in poses]), np.stack([d @ T[:3, :3].T for T in poses])


def embree_peer(rc: simcore.Raycaster, v: np.ndarray, t: np.ndarray, te: np.ndarray, origins: np.ndarray,
                dirs: np.ndarray, repeats: int) -> dict:
    """bimproj's BVH and Embree on the same rays and mesh: median time of casting every batch (one
    call per origin for both), per million rays, and how far the first hits agree."""
    ts: list[float] = []
    cpu: list[float] = []
    hits: list[simcore.Hits] = []

    def ours(k: int) -> None:  # wall and CPU time (this shared machine's load inflates the first most)
        nonlocal hits
        for _ in range(k):
            t0, c0 = time.perf_counter(), time.process_time()
            hits = [rc.cast(o, d) for o, d in zip(origins, dirs, strict=True)]
            ts.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)

    # Half of our repetitions before the peer's, half after: the load drifts between the two.
    ours(1 if QUICK else (repeats + 1) // 2)
    n_rays = int(dirs.shape[0] * dirs.shape[1])
    out: dict = {"rays": n_rays, "batches": int(len(origins)), "triangles": int(len(t))}

    def ours_fields() -> None:
        ours_s = statistics.median(ts)
        out.update({"bimproj_median_s": round(ours_s, 5), "bimproj_cpu_median_s": round(statistics.median(cpu), 5),
                    "bimproj_runs": len(ts), "bimproj_ms_per_million_rays": round(ours_s * 1e3 * 1e6 / n_rays, 2)})

    py, why = bench_venv_python()
    if py is None:
        ours_fields()
        out["embree"] = {"skipped": why}
        return out
    with tempfile.TemporaryDirectory(prefix="bench-sim-embree-") as td:
        fin, fout = Path(td) / "in.npz", Path(td) / "out.npz"
        np.savez(fin, vertices=v, triangles=t, origins=origins, directions=dirs, repeats=1 if QUICK else repeats)
        r = subprocess.run([str(py), str(HERE / "raycast_peer_embree.py"), str(fin), str(fout)], capture_output=True,
                           text=True)
        if r.returncode != 0:
            ours_fields()
            out["embree"] = {"skipped": "raycast_peer_embree.py failed: " + (r.stderr.strip().splitlines() or ["?"])[-1]}
            return out
        peer = json.loads(r.stdout)
        e = np.load(fout)
        e_t, e_tri = e["t"].astype(np.float64), e["triangle"]
    if not QUICK:
        ours(repeats // 2)
    ours_fields()
    o_t = np.stack([h.t for h in hits])
    o_tri = np.stack([h.triangle for h in hits])
    o_hit, e_hit = np.isfinite(o_t), np.isfinite(e_t)
    both = o_hit & e_hit
    dt = np.abs(o_t[both] - e_t[both])
    same_el = te[o_tri[both]] == te[e_tri[both]]
    out["embree"] = {
        **peer, "median_s": round(peer["median_s"], 5), "cpu_median_s": round(peer["cpu_median_s"], 5),
        "ms_per_million_rays": round(peer["median_s"] * 1e3 * 1e6 / n_rays, 2),
        "hit_miss_agree": round(float(np.mean(o_hit == e_hit)), 6),
        "same_triangle_of_both_hit": round(float(np.mean(o_tri[both] == e_tri[both])), 6) if both.any() else None,
        "same_element_of_both_hit": round(float(np.mean(same_el)), 6) if both.any() else None,
        "t_diff_m_median": float(np.median(dt)) if both.any() else None,
        "t_diff_m_p99": float(np.percentile(dt, 99)) if both.any() else None,
        "t_diff_m_max": float(dt.max()) if both.any() else None,
        "note": "Embree is float32 (bimproj double): hits on the shared edge of two triangles may name either",
    }
    out["ratio_bimproj_over_embree"] = round(out["bimproj_median_s"] / max(peer["median_s"], 1e-12), 2)
    out["ratio_cpu_bimproj_over_embree"] = round(out["bimproj_cpu_median_s"] / max(peer["cpu_median_s"], 1e-12), 2)
    return out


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
    rcf.set_brute_force(False)

    # A bigger world for scale: the hall with OS1-128 at 2048 columns.
    wh = generated_world("hall")
    vh, th, teh, _ = wh.mesh_arrays()
    rch = simcore.Raycaster(vh, th, teh)
    l128 = simcore.Lidar("os1-128", columns=2048)
    Th = transform.from_xyz_rpy([4, 3, 0.45], [0, 0, 0.3])
    hall_ms, _ = median_ms(lambda i: l128.scan(rch, Th, seed=i), 5)

    # Embree on the same full sweeps (all 32 x 1024 rays from each of the 25 poses; the hall's
    # 128 x 2048 from its pose): the strongest BVH peer, one thread.
    o25, d25 = sweep_rays(lidar, 1024, poses[:2] if QUICK else poses)
    oh, dh = sweep_rays(l128, 2048, [Th])
    embree = {"lab": embree_peer(rc, v, t, te, o25, d25, 5), "fine_lab": embree_peer(rcf, vf, tf, tef, o25, d25, 5),
              "hall_os1_128": embree_peer(rch, vh, th, teh, oh, dh, 5)}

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
        "peer_embree_same_rays": embree,
    }))


if __name__ == "__main__":
    main()
