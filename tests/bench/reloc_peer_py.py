# SPDX-License-Identifier: Apache-2.0
"""Python peers of the re-localisation benchmark, run by tests/bench/bench_relocalization.py in
the benchmark-peer venv (tools/setup-bench-venv.sh): small_gicp's GICP and KISS-ICP's
registration core (its voxel-hash map filled with the BIM sampling, ``Registration.
align_points_to_map`` with its Geman-McClure kernel), each registering the static scan (base
frame) to the dense point sampling of the BIM surfaces from the same priors as bimproj.

    python reloc_peer_py.py METHOD TARGET CASE...      METHOD: small_gicp | kiss_icp | kiss_icp_fine

Prints one JSON object per line per case and prior (the time of the registration: the source's
downsampling/covariances and the alignment; the target's structures are built once, untimed,
as bimproj builds its index once per site map), then one line with the peer's parameters; a
peer that cannot be imported prints {"skipped": reason}. One thread each.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import struct  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from importlib import metadata  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

#: small_gicp: source voxel filter (its default 0.25 m: as accurate as 0.1 / 0.2 here, and the
#: fastest), target voxel filter (the BIM sampling is denser), gate (0.3 / 0.5 / 1.0 tried: equal
#: on the lab, 0.5 the best on the cluttered lab without losing convergence).
SMALL_GICP = {"source_downsampling_m": 0.25, "target_downsampling_m": 0.05, "num_neighbors": 10,
              "max_correspondence_m": 0.5, "max_iterations": 50, "num_threads": 1}
#: KISS-ICP: its voxel map and its two-level source voxelisation (0.5 and 1.5 voxel), its
#: threshold sigma fixed (KISS adapts it to the motion; a static re-localisation has none):
#: gate 3 sigma, Geman-McClure kernel sigma, as it does. Two settings, both measured: kiss_icp
#: (voxel 0.2 m, sigma 0.1 m: the faster) and kiss_icp_fine (voxel 0.1 m, sigma 0.2 m: the more
#: accurate and the more often converged on a grid of voxel 0.1/0.2 x sigma 0.05/0.1/0.2 tried
#: on the lab and the cluttered lab at 1024 columns, 1.5 cm).
KISS_ICP = {"voxel_size_m": 0.2, "max_points_per_voxel": 20, "sigma_m": 0.1, "max_num_iterations": 500,
            "convergence_criterion": 1e-4, "max_num_threads": 1}
KISS_ICP_FINE = {**KISS_ICP, "voxel_size_m": 0.1, "sigma_m": 0.2}


def read_target(path: Path) -> np.ndarray:
    raw = path.read_bytes()
    if raw[:8] != b"BPRLTGT1":
        raise SystemExit(f"{path}: not a BPRLTGT1 file")
    (n,) = struct.unpack_from("<Q", raw, 8)
    return np.frombuffer(raw, np.float32, int(n) * 6, 16).reshape(-1, 6)


def read_case(path: Path) -> tuple[np.ndarray, np.ndarray]:
    raw = path.read_bytes()
    if raw[:8] != b"BPRLCAS1":
        raise SystemExit(f"{path}: not a BPRLCAS1 file")
    n, k = struct.unpack_from("<QQ", raw, 8)
    pts = np.frombuffer(raw, np.float32, int(n) * 3, 24).reshape(-1, 3)
    T = np.frombuffer(raw, np.float64, int(k) * 16, 24 + int(n) * 12).reshape(-1, 4, 4)
    return pts, T


def emit(case: int, method: str, trial: int, ms: float, T: np.ndarray, **extra: object) -> None:
    print(json.dumps({"case": case, "method": method, "trial": trial, "ms": ms, "T": T.reshape(-1).tolist(), **extra}),
          flush=True)


def run_small_gicp(target: np.ndarray, cases: list[Path]) -> dict[str, object]:
    import small_gicp

    p = SMALL_GICP
    tgt, tree = small_gicp.preprocess_points(target[:, :3].astype(np.float64), p["target_downsampling_m"],
                                             num_neighbors=p["num_neighbors"], num_threads=1)
    for ci, path in enumerate(cases):
        pts, priors = read_case(path)
        src64 = pts.astype(np.float64)  # the conversion is input handling, not registration
        for k, T0 in enumerate(priors):
            t0 = time.perf_counter()
            src, _ = small_gicp.preprocess_points(src64, p["source_downsampling_m"], num_neighbors=p["num_neighbors"],
                                                  num_threads=1)
            r = small_gicp.align(tgt, src, tree, init_T_target_source=T0, registration_type="GICP",
                                 max_correspondence_distance=p["max_correspondence_m"], num_threads=1,
                                 max_iterations=p["max_iterations"])
            ms = (time.perf_counter() - t0) * 1e3
            emit(ci, "small_gicp", k, ms, np.asarray(r.T_target_source), converged=bool(r.converged),
                 iterations=int(r.iterations), source_points=src.size())
    return {"small_gicp": {**p, "target_points": tgt.size(), "version": metadata.version("small-gicp")}}


def run_kiss_icp(target: np.ndarray, cases: list[Path], name: str = "kiss_icp") -> dict[str, object]:
    from kiss_icp.mapping import VoxelHashMap
    from kiss_icp.registration import Registration
    from kiss_icp.voxelization import voxel_down_sample

    p = KISS_ICP_FINE if name == "kiss_icp_fine" else KISS_ICP
    vmap = VoxelHashMap(voxel_size=p["voxel_size_m"], max_distance=1e6, max_points_per_voxel=p["max_points_per_voxel"])
    vmap.add_points(target[:, :3].astype(np.float64))
    reg = Registration(max_num_iterations=p["max_num_iterations"], convergence_criterion=p["convergence_criterion"],
                       max_num_threads=p["max_num_threads"])
    v, s = p["voxel_size_m"], p["sigma_m"]
    for ci, path in enumerate(cases):
        pts, priors = read_case(path)
        src64 = pts.astype(np.float64)
        for k, T0 in enumerate(priors):
            t0 = time.perf_counter()
            src = voxel_down_sample(voxel_down_sample(src64, v * 0.5), v * 1.5)
            T = reg.align_points_to_map(src, vmap, np.ascontiguousarray(T0), max_correspondance_distance=3 * s, kernel=s)
            ms = (time.perf_counter() - t0) * 1e3
            emit(ci, name, k, ms, np.asarray(T), source_points=len(src))
    return {name: {**p, "target_points": len(vmap.point_cloud()), "version": metadata.version("kiss-icp")}}


def main() -> int:
    method, target_path, *cases = sys.argv[1:]
    module = {"small_gicp": "small_gicp", "kiss_icp": "kiss_icp", "kiss_icp_fine": "kiss_icp"}[method]
    try:
        __import__(module)
    except ImportError as e:
        print(json.dumps({"skipped": f"{module} does not import: {e}"}))
        return 0
    target, paths = read_target(Path(target_path)), [Path(c) for c in cases]
    params = run_small_gicp(target, paths) if method == "small_gicp" else run_kiss_icp(target, paths, method)
    print(json.dumps({"params": params}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
