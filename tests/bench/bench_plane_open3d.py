# SPDX-License-Identifier: Apache-2.0
# needs: bench-venv
"""Plane segmentation peers: Open3D's ``segment_plane`` in the same plain loop as the PCL peer
(segment the largest plane, remove its inliers, repeat) and Open3D's ``detect_planar_patches``
(its robust-statistics planar patch detector, normals estimated first), beside bimproj's
segmentation run in this same process on the same 1M-point cloud (written by
``bench_plane_segmentation --write-cloud``), all on one core. Prints one JSON object.

Runs in the benchmark-peer venv (tools/setup-bench-venv.sh): Open3D has no Debian 12 package.
"""

from __future__ import annotations

import os

# One core, as the target says; must be set before Open3D (OpenMP) is loaded.
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def load_cloud(path: Path) -> tuple[np.ndarray, np.ndarray, float, float]:
    raw = path.read_bytes()
    if raw[:8] != b"BPCLOUD1":
        raise SystemExit(f"{path}: not a BPCLOUD1 file")
    n, m = np.frombuffer(raw, np.uint64, 2, 8)
    thr, min_inl = np.frombuffer(raw, np.float64, 2, 24)
    off = 40
    pts = np.frombuffer(raw, np.float32, int(n) * 3, off).reshape(-1, 3)
    off += int(n) * 12
    gt = np.frombuffer(raw, np.float64, int(m) * 6, off).reshape(-1, 6)
    return pts, gt, float(thr), float(min_inl)


def accuracy(gt: np.ndarray, planes: list[tuple[np.ndarray, float]]) -> dict[str, float]:
    """Per ground-truth surface, the plane (n . p = d) nearest its centroid among those within
    2 degrees (sign ignored); recovered within 2 cm. Precision: the share of planes within 2
    degrees and 2 cm (at its centroid) of some ground-truth surface. The C++ benchmark's measure."""
    rec, dsum, asum = 0, 0.0, 0.0
    for row in gt:
        nrm, c = row[:3], row[3:]
        best, ang = 1e9, 0.0
        for n, d in planes:
            cosang = abs(float(n @ nrm))
            if cosang < np.cos(np.radians(2.0)):
                continue
            dist = abs(float(n @ c) - d)
            if dist < best:
                best, ang = dist, float(np.arccos(min(1.0, cosang)))
        if best <= 0.02:
            rec, dsum, asum = rec + 1, dsum + best, asum + ang
    matched = sum(1 for n, d in planes
                  if any(abs(float(n @ row[:3])) >= np.cos(np.radians(2.0)) and abs(float(n @ row[3:]) - d) <= 0.02 for row in gt))
    return {"recovered": rec, "recall": round(rec / len(gt), 3),
            "precision": round(matched / len(planes), 3) if planes else 0.0,
            "mean_offset_error_m": round(dsum / rec, 5) if rec else 0.0,
            "mean_normal_error_deg": round(np.degrees(asum / rec), 4) if rec else 0.0}


def open3d_loop(pts: np.ndarray, thr: float, min_inl: float, iterations: int, max_planes: int,
                stop_fraction: float) -> list[tuple[np.ndarray, float]]:
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts.astype(np.float64)))
    n0 = len(pts)
    out: list[tuple[np.ndarray, float]] = []
    while len(pc.points) > stop_fraction * n0 and len(out) < max_planes:
        model, inl = pc.segment_plane(distance_threshold=thr, ransac_n=3, num_iterations=iterations)
        if len(inl) < min_inl:
            break
        a = np.asarray(model, dtype=np.float64)
        out.append((a[:3], -float(a[3])))  # a.p + a3 = 0  ->  n . p = d
        pc = pc.select_by_index(inl, invert=True)
    return out


#: detect_planar_patches: Open3D's defaults (normal variance 60 deg, coplanarity 75 deg, outlier
#: ratio 0.75), our smallest plane as its smallest patch, k = 30 neighbours for its normals and
#: its search (Open3D's default, as the PCL region-growing peer).
PATCH_PARAMS = {"normal_variance_threshold_deg": 60.0, "coplanarity_deg": 75.0, "outlier_ratio": 0.75,
                "min_plane_edge_length": 0.0, "knn": 30}


def open3d_patches(pts: np.ndarray, min_inl: float) -> list[tuple[np.ndarray, float]]:
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts.astype(np.float64)))
    knn = o3d.geometry.KDTreeSearchParamKNN(knn=PATCH_PARAMS["knn"])
    pc.estimate_normals(search_param=knn)
    boxes = pc.detect_planar_patches(
        normal_variance_threshold_deg=PATCH_PARAMS["normal_variance_threshold_deg"],
        coplanarity_deg=PATCH_PARAMS["coplanarity_deg"], outlier_ratio=PATCH_PARAMS["outlier_ratio"],
        min_plane_edge_length=PATCH_PARAMS["min_plane_edge_length"], min_num_points=int(min_inl), search_param=knn)
    out: list[tuple[np.ndarray, float]] = []
    for b in boxes:  # the patch normal is R's third column; the box centre lies on the patch
        n = np.asarray(b.R, dtype=np.float64)[:, 2]
        out.append((n, float(n @ np.asarray(b.center, dtype=np.float64))))
    return out


def median(v: list[float]) -> float:
    return float(sorted(v)[len(v) // 2])


def main() -> int:
    build = Path(os.environ["BIMPROJ_BUILD_DIR"])
    exe = build / "bin" / "bench_plane_segmentation"
    if not exe.exists():
        print(json.dumps({"skipped": f"{exe} not built (PCL missing)"}))
        return 0
    import bimproj
    import open3d as o3d

    with tempfile.TemporaryDirectory() as td:
        f = Path(td) / "cloud.bin"
        subprocess.run([str(exe), "--write-cloud", str(f)], check=True)
        pts, gt, thr, min_inl = load_cloud(f)
    pts = np.ascontiguousarray(pts)

    ours_t, ps = [], bimproj.perception.PlaneSet()
    for _ in range(5):
        t0 = time.perf_counter()
        ps.segment(pts)
        ours_t.append(time.perf_counter() - t0)
    ours = [(p.normal, p.offset) for p in ps]

    o3d_t: list[float] = []
    o3d_planes: list[tuple[np.ndarray, float]] = []
    for _ in range(2):
        t0 = time.perf_counter()
        o3d_planes = open3d_loop(pts, thr, min_inl, 200, 80, 0.03)
        o3d_t.append(time.perf_counter() - t0)

    patch_t: list[float] = []
    patches: list[tuple[np.ndarray, float]] = []
    for _ in range(2):
        t0 = time.perf_counter()
        patches = open3d_patches(pts, min_inl)
        patch_t.append(time.perf_counter() - t0)

    res = {
        "points": len(pts), "ground_truth_surfaces": len(gt), "target_s": 0.5, "omp_num_threads": os.environ["OMP_NUM_THREADS"],
        "bimproj": {"median_s": round(median(ours_t), 4), "runs": len(ours_t), "planes": len(ours), **accuracy(gt, ours)},
        "open3d_segment_plane_loop": {"version": o3d.__version__, "median_s": round(median(o3d_t), 4), "runs": len(o3d_t),
                                      "planes": len(o3d_planes), "max_iterations": 200, **accuracy(gt, o3d_planes),
                                      "note": "plain loop: coplanar surfaces of different rooms come out as one plane"},
        "open3d_detect_planar_patches": {"version": o3d.__version__, "median_s": round(median(patch_t), 4), "runs": len(patch_t),
                                         "planes": len(patches), "min_num_points": int(min_inl), **PATCH_PARAMS,
                                         **accuracy(gt, patches),
                                         "note": "estimate_normals (timed) + detect_planar_patches; plane = patch box centre and R[:, 2]"},
    }
    ours_s = max(res["bimproj"]["median_s"], 1e-9)
    res["speedup_vs_open3d"] = round(res["open3d_segment_plane_loop"]["median_s"] / ours_s, 1)
    res["ratio_open3d_detect_planar_patches_over_bimproj"] = round(res["open3d_detect_planar_patches"]["median_s"] / ours_s, 2)
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
