# SPDX-License-Identifier: Apache-2.0
"""Ray-casting peer of bench_sim.py: Embree through Open3D's ``RaycastingScene``, one thread,
casting the rays bench_sim.py cast with bimproj's BVH, on the same mesh. Runs in the
benchmark-peer venv (tools/setup-bench-venv.sh); bench_sim.py starts it.

    raycast_peer_embree.py IN.npz OUT.npz

IN: ``vertices`` (V, 3), ``triangles`` (T, 3), ``origins`` (P, 3), ``directions`` (P, N, 3) (unit),
``repeats``. OUT: ``t`` (P, N) float32 (inf on a miss) and ``triangle`` (P, N) uint32 of the
last repetition. Prints one JSON object: the scene build and the median wall and CPU time of
casting all P batches (one ``cast_rays`` call per origin, as bimproj's caster is called).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def main() -> int:
    import open3d as o3d

    d = np.load(sys.argv[1])
    v = np.ascontiguousarray(d["vertices"], dtype=np.float32)
    tri = np.ascontiguousarray(d["triangles"], dtype=np.uint32)
    origins, dirs, repeats = d["origins"], d["directions"], int(d["repeats"])
    t0 = time.perf_counter()
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(tri))
    # Embree builds its BVH lazily, on the first query: a one-ray cast makes the build part of
    # the build time, not of the first repetition.
    scene.cast_rays(o3d.core.Tensor(np.zeros((1, 6), np.float32)), nthreads=1)
    build_ms = (time.perf_counter() - t0) * 1e3
    rays = [np.ascontiguousarray(np.concatenate([np.broadcast_to(o, dd.shape), dd], 1), dtype=np.float32)
            for o, dd in zip(origins, dirs, strict=True)]
    ts: list[float] = []
    cpu: list[float] = []
    out_t = np.empty(dirs.shape[:2], np.float32)
    out_tri = np.empty(dirs.shape[:2], np.uint32)
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = [scene.cast_rays(o3d.core.Tensor(r), nthreads=1) for r in rays]
        ts.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    for k, r in enumerate(res):
        out_t[k] = r["t_hit"].numpy()
        out_tri[k] = r["primitive_ids"].numpy()
    np.savez(sys.argv[2], t=out_t, triangle=out_tri)
    ts.sort()
    cpu.sort()
    print(json.dumps({"open3d": o3d.__version__, "build_ms": round(build_ms, 3), "median_s": ts[len(ts) // 2],
                      "cpu_median_s": cpu[len(cpu) // 2],
                      "runs": len(ts), "threads": 1}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
