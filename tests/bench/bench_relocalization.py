# SPDX-License-Identifier: Apache-2.0
"""Re-localisation benchmark with peers (issue #8 part 6, DESIGN.md §4.5): bimproj's
point-to-plane registration to the site map against small_gicp (GICP), KISS-ICP's registration
core (two settings: kiss_icp, kiss_icp_fine), PCL GICP and PCL point-to-plane ICP, on the same
simulated static scans from the same perturbed starts, one thread each. The peers' settings are
in tests/bench/reloc_peer_py.py and reloc_peer_pcl.cpp, each with why it was chosen.

Cases: room (the lab; the cluttered lab: twelve boxes and the open door of lab_cluttered.yaml
in the as-built mesh only) x OS1-32 columns (1024, 2048) x range noise sigma (1.5 cm, 3 cm).
Each case: three stands, a static scan (three sweeps, base frame) at each, and the same random
starts at every stand (up to 0.3 m / 5 deg off the truth, fixed seeds) for every method and case.
bimproj gets the site map; the peers a dense point sampling of the same surfaces (every 3 cm,
with the surfaces' normals). Timed: the registration only (source downsampling and alignment;
target structures are built once per site map, untimed, as bimproj's index). A run succeeds
when its pose is within 10 mm and 0.1 deg of the truth (and, for bimproj, its verdict is ok:
a refused pose cannot be used; a run without an estimate is scored at its start). The peers
have no verdict: their pose is always taken. Writes ``$BIMPROJ_BUILD_DIR/bench/relocalization.json``
(a list, one entry per method and case; a method that could not run is an entry with
``skipped`` and the reason), every run in ``relocalization_trials.json`` beside it, and prints
one JSON object with the same list.

    python tests/bench/bench_relocalization.py [--quick] [--starts N] [--out FILE] [--table]

``--quick``: one case (the lab, 1024 columns, 1.5 cm), one stand, two starts, bimproj and
small_gicp only (the others are reported skipped); for the smoke test, its figures mean little.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reloc_cases as rc  # noqa: E402
from venv_python import bench_venv_python  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
METHODS = ("bimproj", "small_gicp", "kiss_icp", "kiss_icp_fine", "pcl_gicp", "pcl_icp_point_to_plane")
SAMPLING_M = 0.03
COLUMNS = (1024, 2048)
SIGMAS = (0.015, 0.03)


def case_name(room: str, cols: int, sigma: float) -> str:
    return f"{room}/os1-32x{cols}/sigma{round(sigma * 1000, 1):g}mm"


def pct(v: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(v, float), q))


def summarise(method: str, case: str, runs: list[dict[str, Any]], extra: dict[str, Any]) -> dict[str, Any]:
    ms = [r["ms"] for r in runs]
    te = [r["trans_err_mm"] for r in runs]
    re_ = [r["rot_err_deg"] for r in runs]
    ok = [r["success"] for r in runs]
    return {
        "method": method, "case": case, "n_trials": len(runs),
        "median_ms": round(pct(ms, 50), 3), "p95_ms": round(pct(ms, 95), 3),
        "trans_err_mm_median": round(pct(te, 50), 3), "trans_err_mm_p95": round(pct(te, 95), 3),
        "rot_err_deg_median": round(pct(re_, 50), 4), "rot_err_deg_p95": round(pct(re_, 95), 4),
        "success_rate": round(sum(ok) / len(ok), 3),
        "points_median": int(pct([r["points"] for r in runs], 50)),
        **extra,
    }


def score(T_est: np.ndarray, T_true: np.ndarray, usable: bool) -> dict[str, Any]:
    te, re_ = rc.pose_error(T_est, T_true)
    return {"trans_err_mm": te, "rot_err_deg": re_,
            "success": bool(usable and te <= rc.SUCCESS_MM and re_ <= rc.SUCCESS_DEG)}


def run_bimproj(rooms: dict[str, rc.Room], jobs: list[dict[str, Any]]) -> tuple[dict[str, list[dict[str, Any]]], dict[str, Any] | str]:
    """Times Relocalizer.run (the public call: the run and the read-out of its report; the
    library runs on one thread) per job and start; returns per case the runs, or a skip reason."""
    try:
        from bimproj.relocalization import Relocalizer, RelocOutcome
    except (ImportError, AttributeError) as e:  # AttributeError: a library without its symbols
        return {}, f"bimproj.relocalization does not load: {e}"
    out: dict[str, list[dict[str, Any]]] = {}
    rls: dict[str, Any] = {}
    build_ms = {}
    for name, room in rooms.items():
        rl = Relocalizer()
        t0 = time.perf_counter()
        rl.set_site_map(room.site_map)
        build_ms[name] = round((time.perf_counter() - t0) * 1e3, 2)
        rls[name] = rl
    warmed: set[str] = set()
    for j in jobs:
        rl = rls[j["room"]]
        if j["room"] not in warmed:  # first touch of the index and the allocator, untimed
            rl.run(j["scan"], j["priors"][0])
            warmed.add(j["room"])
        for k, T0 in enumerate(j["priors"]):
            t0 = time.perf_counter()
            r = rl.run(j["scan"], T0)
            ms = (time.perf_counter() - t0) * 1e3
            T = r.T_bim_base if r.T_bim_base is not None else np.asarray(T0)  # no estimate: scored at the start
            run = {"stand": j["stand"], "trial": k, "ms": ms, "points": int(r.metrics["points_used"]), "outcome": r.outcome.name, "reason": r.reason,
                   "lib_ms": 1e3 * r.metrics["time"], "iterations": r.metrics["iterations"],
                   **score(T, j["T_true"], r.outcome == RelocOutcome.OK)}
            out.setdefault(j["case"], []).append(run)
    names = ("levels", "voxel_coarse", "voxel_fine", "gate_coarse", "gate_fine", "kernel_coarse", "kernel_fine",
             "iterations", "max_points")
    return out, {"index_build_ms": build_ms, "params": {p: rls[next(iter(rls))].get_param(p) for p in names}}


def run_peer(cmd: list[str], what: str) -> tuple[list[dict[str, Any]], dict[str, Any] | str]:
    """Runs one peer program; returns its result lines and its parameters, or a skip reason."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        return [], f"{what} failed (exit {r.returncode}): {r.stderr.strip().splitlines()[-1:] or ''}"
    lines = [json.loads(x) for x in r.stdout.splitlines() if x.strip()]
    for x in lines:
        if "skipped" in x:
            return [], str(x["skipped"])
    params: dict[str, Any] = {}
    for x in lines:
        params.update(x.get("params", {}))
    print(f"bench_relocalization: {what}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return [x for x in lines if "trial" in x], params


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--starts", type=int, default=8, help="starts per stand (default 8)")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--table", action="store_true", help="Markdown table on stderr")
    a = ap.parse_args()
    build = Path(os.environ.get("BIMPROJ_BUILD_DIR") or ROOT / "build")
    out_path = a.out or build / "bench" / "relocalization.json"
    t_start = time.perf_counter()

    room_names = ("lab",) if a.quick else ("lab", "cluttered")
    cols_list = (1024,) if a.quick else COLUMNS
    sigmas = (0.015,) if a.quick else SIGMAS
    n_stands = 1 if a.quick else len(rc.STANDS)
    n_starts = 2 if a.quick else a.starts
    methods = ("bimproj", "small_gicp") if a.quick else METHODS

    rooms = rc.build_rooms(room_names)
    jobs: list[dict[str, Any]] = []
    info: dict[str, dict[str, Any]] = {}
    for rname, room in rooms.items():
        for cols in cols_list:
            for sigma in sigmas:
                case = case_name(rname, cols, sigma)
                for si in range(n_stands):
                    T_true = room.stands[si]
                    scan = rc.static_scan(room, T_true, cols, sigma, seed=1 + si)
                    jobs.append({"case": case, "room": rname, "stand": si, "T_true": T_true, "scan": scan,
                                 "priors": rc.starts(T_true, n_starts, seed=100 + si)})
                info[case] = {"room": rname, "columns": cols, "sigma_m": sigma,
                              "scan_points_median": int(np.median([len(j["scan"]) for j in jobs if j["case"] == case]))}
                info[case]["off_bim_fraction"] = round(float(np.mean(
                    [rc.off_bim_fraction(room, room.stands[si], cols, seed=1 + si) for si in range(n_stands)])), 3)
    runs: dict[str, dict[str, list[dict[str, Any]]]] = {m: {} for m in METHODS}
    skipped: dict[str, str] = {m: "--quick: not run" for m in METHODS if m not in methods}
    params: dict[str, Any] = {}

    if "bimproj" in methods:
        res, p = run_bimproj(rooms, jobs)
        if isinstance(p, str):
            skipped["bimproj"] = p
        else:
            runs["bimproj"], params["bimproj"] = res, p

    peers = [m for m in methods if m != "bimproj"]
    with tempfile.TemporaryDirectory(prefix="bench-reloc-") as td:
        tdir = Path(td)
        files: dict[str, tuple[Path, list[Path], list[dict[str, Any]]]] = {}
        target_points = {}
        for rname, room in rooms.items():
            tgt = rc.sample_site_map(room.site_map, SAMPLING_M)
            target_points[rname] = len(tgt)
            tp = tdir / f"target-{rname}.bin"
            rc.write_target(tp, tgt)
            rj = [j for j in jobs if j["room"] == rname]
            cps = []
            for i, j in enumerate(rj):
                cp = tdir / f"case-{rname}-{i}.bin"
                rc.write_case(cp, j["scan"], j["priors"])
                cps.append(cp)
            files[rname] = (tp, cps, rj)
        py, why = bench_venv_python()
        pcl = build / "bin" / "reloc_peer_pcl"
        groups: list[tuple[tuple[str, ...], Any]] = []
        for m in ("small_gicp", "kiss_icp", "kiss_icp_fine"):
            if m in peers:
                groups.append(((m,), None if py is None else (lambda tp, cps, m=m: [str(py), str(HERE / "reloc_peer_py.py"), m,
                                                                                    str(tp), *map(str, cps)])))
                if py is None:
                    skipped[m] = why
        pm = tuple(m for m in ("pcl_gicp", "pcl_icp_point_to_plane") if m in peers)
        if pm:
            if pcl.is_file():
                groups.append((pm, lambda tp, cps: [str(pcl), str(tp), *map(str, cps)]))
            else:
                for m in pm:
                    skipped[m] = f"{pcl} not built (libpcl-dev with the registration component missing)"
        for ms, mk in groups:
            if mk is None:
                continue
            for rname, (tp, cps, rj) in files.items():
                lines, p = run_peer(mk(tp, cps), f"{'+'.join(ms)} on {rname}")
                if isinstance(p, str):
                    for m in ms:
                        skipped[m] = p
                    break
                params.update(p)
                for x in lines:
                    j = rj[x["case"]]
                    T = np.asarray(x["T"], float).reshape(4, 4)
                    finite = bool(np.all(np.isfinite(T)))
                    usable = finite and bool(x.get("converged", True))  # a peer's own failure flag
                    runs[x["method"]].setdefault(j["case"], []).append(
                        {"stand": j["stand"], "trial": x["trial"], "ms": x["ms"], "points": x.get("source_points", 0),
                         "converged": x.get("converged"),
                         **score(T if finite else np.asarray(j["priors"][x["trial"]]), j["T_true"], usable)})

    entries: list[dict[str, Any]] = []
    for case in info:
        for m in METHODS:
            if m in skipped:
                entries.append({"method": m, "case": case, "skipped": skipped[m]})
            elif runs[m].get(case):
                extra: dict[str, Any] = {}
                if m == "bimproj":
                    oc: dict[str, int] = {}
                    for r in runs[m][case]:
                        oc[r["outcome"]] = oc.get(r["outcome"], 0) + 1
                    extra = {"outcomes": oc, "lib_median_ms": round(pct([r["lib_ms"] for r in runs[m][case]], 50), 3),
                             "iterations_median": pct([r["iterations"] for r in runs[m][case]], 50),
                             "reasons": sorted({r["reason"] for r in runs[m][case] if r["reason"]})}
                entries.append(summarise(m, case, runs[m][case], {**info[case], **extra}))
            else:
                entries.append({"method": m, "case": case, "skipped": "no result lines from the peer program"})
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps(entries, indent=1) + "\n")
    trials = [{"method": m, "case": c, **r} for m in METHODS for c, rs in runs[m].items() for r in rs]
    trials_path = out_path.with_name(out_path.stem + "_trials.json")
    trials_path.write_text(json.dumps(trials) + "\n")
    summary = {
        "what": "re-localisation of a static OS1-32 scan to the BIM: bimproj vs peers on the same scans and starts",
        "quick": a.quick, "file": str(out_path), "trials_file": str(trials_path), "omp_num_threads": os.environ["OMP_NUM_THREADS"],
        "success_if": {"trans_err_mm_max": rc.SUCCESS_MM, "rot_err_deg_max": rc.SUCCESS_DEG},
        "starts": {"max_m": rc.START_MAX_M, "max_deg": rc.START_MAX_DEG, "per_stand": n_starts, "stands": n_stands},
        "static_scan": {"sweeps": rc.SWEEPS, "dropout": rc.DROPOUT, "T_base_lidar_xyz": rc.T_BASE_LIDAR_XYZ},
        "peer_target": {"sampling_m": SAMPLING_M, "points": target_points}, "params": params,
        "points_median_is": "points the method registered, after its own downsampling (bimproj: after its fine voxel filter)",
        "scored": "errors of the estimate (a run without a finite one at its start); success also needs bimproj's "
                  "verdict ok, a peer's converged flag where it has one",
        "targets": targets(entries),
        "wall_s": round(time.perf_counter() - t_start, 1), "loadavg_at_end": [round(x, 2) for x in os.getloadavg()],
        "entries": entries,
    }
    print(json.dumps(summary))
    if a.table:
        print(markdown(entries), file=sys.stderr)
    return 0


#: Issue #8: one OS1-32 1024 scan in <= 10 ms median on one core; faster than, and at least as
#: accurate as, every peer in every case of the same run.
TARGET_MS_1024 = 10.0


def targets(entries: list[dict[str, Any]]) -> dict[str, Any]:
    """Per case, how bimproj's measured entry compares with every measured peer's."""
    out: dict[str, Any] = {"target_ms_os1_32x1024": TARGET_MS_1024, "cases": {}}
    for case in dict.fromkeys(e["case"] for e in entries):
        ours = next((e for e in entries if e["case"] == case and e["method"] == "bimproj" and "skipped" not in e), None)
        peers = [e for e in entries if e["case"] == case and e["method"] != "bimproj" and "skipped" not in e]
        if ours is None:
            continue
        c: dict[str, Any] = {
            "faster_than": sorted(p["method"] for p in peers if ours["median_ms"] < p["median_ms"]),
            "slower_than": sorted(p["method"] for p in peers if ours["median_ms"] >= p["median_ms"]),
            "higher_error_than": sorted(
                p["method"] for p in peers
                if ours["trans_err_mm_median"] > p["trans_err_mm_median"] or ours["rot_err_deg_median"] > p["rot_err_deg_median"]),
            "lower_success_than": sorted(p["method"] for p in peers if ours["success_rate"] < p["success_rate"]),
        }
        if "x1024/" in case:
            c["meets_target_ms"] = ours["median_ms"] <= TARGET_MS_1024
        c["met"] = (not c["slower_than"] and not c["higher_error_than"] and not c["lower_success_than"]
                    and c.get("meets_target_ms", True))
        out["cases"][case] = c
    out["all_met"] = bool(out["cases"]) and all(c["met"] for c in out["cases"].values())
    return out


def markdown(entries: list[dict[str, Any]]) -> str:
    lines = ["| case | method | median ms | p95 ms | trans err mm (med) | rot err deg (med) | success | n |",
             "|---|---|---|---|---|---|---|---|"]
    for e in entries:
        if "skipped" in e:
            lines.append(f"| {e['case']} | {e['method']} | skipped: {e['skipped']} | | | | | |")
        else:
            lines.append(f"| {e['case']} | {e['method']} | {e['median_ms']:.1f} | {e['p95_ms']:.1f} "
                         f"| {e['trans_err_mm_median']:.2f} | {e['rot_err_deg_median']:.3f} | {e['success_rate']:.2f} "
                         f"| {e['n_trials']} |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
