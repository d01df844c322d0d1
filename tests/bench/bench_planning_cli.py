# SPDX-License-Identifier: Apache-2.0
"""Benchmark of `bimproj plan` (bimproj.planning.plan.plan, in process): re-planning from the
cached tessellation + site map + schedule, against the un-cached run (fresh cache directory:
IFC parse, tessellation, site-map extraction) measured in the same run, and against the peer
that bounds it: IfcOpenShell's geometry iterator over the same file (ifcopenshell.open, then
geom.iterator with the planner's tessellation settings, exclusions and thread count, every
shape's vertices and faces read; the planner's thread count, os.cpu_count() = 2 on this VM),
its runs interleaved with the uncached plans, before and after them in turn; the iterator
also over the elements and the IfcSpaces for reference. Prints one JSON object with medians [s]. Targets (DESIGN.md §6): cached <= 1 s; an uncached plan of the
~1,000-element multi-storey model within 1.3x of the iterator (``uncached_over_iterator``);
full planning including tessellation of a real IFC <= 15 s. On the 125-storey tower this 2-core
VM measured 1.64x and 1.38x in two runs at load average 9-19 from other work, after the
element pass stopped tessellating the IfcSpaces; docs/plan.md "Site map" says where the rest
goes. The ``iterator_with_spaces`` figures are for reference: the planner now tessellates only
the few spaces a plan needs, after the element pass.

``--quick``: the lab and a 10-storey model, one rep each (a smoke test, not a measurement).
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bimproj.planning.errors import PlanningError
from bimproj.planning.ifcmodel import TessellationSettings, _geom_settings, _schema_has
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.plan import PlanRequest, plan
from bimproj.planning.storeymodel import StoreyParams, generate_storeys

ROOT = Path(__file__).resolve().parents[2]
# Optional real models (not in the repository): $BIMPROJ_IFC_DIR, else the folder beside the checkout.
SHARED = Path(os.environ.get("BIMPROJ_IFC_DIR", ROOT.parent / "shared" / "data" / "ifc"))
TARGET_RATIO = 1.3  #: uncached plan / geometry iterator, on the multi-storey model
TOWER_STOREYS = 125  #: 8 elements a storey + the roof: 1,001 tessellated elements


def iterator_run(model: Path, with_spaces: bool = False) -> float:
    """The peer: what tessellating the file costs IfcOpenShell alone, as the planner calls it —
    its elements (the planner's exclusions, which include IfcSpace) or, ``with_spaces``, also
    every IfcSpace (the planner tessellates only those of the planned storeys, apart)."""
    import ifcopenshell
    import ifcopenshell.geom as geom

    settings = TessellationSettings()
    threads = settings.num_threads or os.cpu_count() or 1
    t = time.perf_counter()
    f = ifcopenshell.open(str(model))
    excl = [c for c in settings.exclude_classes if _schema_has(f, c) and not (with_spaces and c == "IfcSpace")]
    it = geom.iterator(_geom_settings(settings), f, threads, exclude=excl)
    n = 0
    if it.initialize():
        while True:
            sh = it.get()
            n += len(sh.geometry.verts) + len(sh.geometry.faces)
            if not it.next():
                break
    return time.perf_counter() - t


def _run(req: PlanRequest) -> tuple[float, str]:
    t = time.perf_counter()
    try:
        res = plan(req)
        outcome = res.data["outcome"]
    except PlanningError as e:  # e.g. not served: the files are written all the same
        outcome = type(e).__name__
    return time.perf_counter() - t, outcome


def case(name: str, model: Path, tmp: Path, reps_cold: int, reps_warm: int, **sel: Any) -> dict[str, Any]:
    cold, peer, peer_sp = [], [], []
    # CPU time of this process (every thread), beside the wall time: on this shared VM a load
    # that comes and goes between the interleaved runs moves their wall-time ratio far more
    cold_cpu, peer_cpu = [], []
    timing: dict[str, list[float]] = {}

    def peer_run() -> None:
        c = time.process_time()
        peer.append(iterator_run(model))
        peer_cpu.append(time.process_time() - c)

    for k in range(reps_cold):
        # interleaved, so all three see the same machine load, and in turn first and last, so
        # neither side always runs after the other (page cache, a load that builds up)
        if k % 2 == 0:
            peer_run()
            peer_sp.append(iterator_run(model, with_spaces=True))
        cache = tmp / f"{name}-cold-{k}"  # a new cache every time: parse + tessellate + site map
        t, c = time.perf_counter(), time.process_time()
        try:
            res = plan(PlanRequest(model, tmp / f"{name}-out", cache_dir=cache, **sel))
            for step, dt in res.timing.items():
                timing.setdefault(step, []).append(dt)
        except PlanningError:
            pass
        cold.append(time.perf_counter() - t)
        cold_cpu.append(time.process_time() - c)
        if k % 2 == 1:
            peer_sp.append(iterator_run(model, with_spaces=True))
            peer_run()
    warm_cache = tmp / f"{name}-warm"
    _run(PlanRequest(model, tmp / f"{name}-out", cache_dir=warm_cache, **sel))  # fill
    warm, outcome = [], ""
    for _ in range(reps_warm):
        dt, outcome = _run(PlanRequest(model, tmp / f"{name}-out", cache_dir=warm_cache, **sel))
        warm.append(dt)
    med = statistics.median
    return {"model": model.name, "outcome": outcome, "cached_median_s": med(warm),
            "uncached_median_s": med(cold), "iterator_median_s": med(peer),
            "uncached_over_iterator": med(cold) / med(peer),
            "uncached_cpu_median_s": med(cold_cpu), "iterator_cpu_median_s": med(peer_cpu),
            "uncached_over_iterator_cpu": med(cold_cpu) / med(peer_cpu),
            "iterator_with_spaces_median_s": med(peer_sp),
            "uncached_over_iterator_with_spaces": med(cold) / med(peer_sp),
            "reps_cached": reps_warm, "reps_uncached": reps_cold,
            "speedup": med(cold) / med(warm),
            "uncached_steps_median_s": {k: round(med(v), 4) for k, v in timing.items()},
            "threads": TessellationSettings().num_threads or os.cpu_count()}


def main() -> int:
    quick = "--quick" in sys.argv[1:]
    out: dict[str, Any] = {"machine_cores": os.cpu_count(), "load_avg_start": os.getloadavg(),
                           "targets_s": {"cached": 1.0, "uncached_real": 15.0},
                           "target_uncached_over_iterator": TARGET_RATIO}
    cold, warm = (1, 1) if quick else (3, 7)
    with tempfile.TemporaryDirectory(prefix="bench-plan-") as td:
        tmp = Path(td)
        lab = tmp / "lab.ifc"
        _, truth = generate_lab(lab, LabParams(origin=(500000.0, 5300000.0, 0.0)))
        out["lab"] = case("lab", lab, tmp, cold, warm, date=truth.params.task_date)
        tower = tmp / "tower.ifc"
        n = 10 if quick else TOWER_STOREYS
        _, st = generate_storeys(tower, StoreyParams(storeys=n, name=f"tower{n}", origin=(500000.0, 5300000.0, 0.0)))
        # 5 uncached reps: the ratio is the target here, and one run of a loaded 2-core VM moves it by 0.2
        r = case("tower", tower, tmp, 1 if quick else 5, 3 if quick else warm, guids=tuple(st.items[0].values()))
        r["storeys"] = n
        r["meets_target"] = r["uncached_over_iterator"] <= TARGET_RATIO and r["cached_median_s"] <= 1.0
        out["multi_storey"] = r
        if not quick and SHARED.is_dir():
            import ifcopenshell

            fzk = SHARED / "AC20-FZK-Haus.ifc"  # the largest shared model (2.6 MB, 82 elements, 10k triangles)
            f = ifcopenshell.open(str(fzk))
            beam = str(f.by_type("IfcBeam")[0].GlobalId)
            stair = str(f.by_type("IfcStair")[0].GlobalId)
            out["fzk_haus"] = case("fzk", fzk, tmp, 3, 7, guids=(beam, stair))
            rooms = SHARED / "3rooms_Heater_AirTerminal_Table_with_SB.ifc"
            f = ifcopenshell.open(str(rooms))
            g = tuple(str(e.GlobalId) for e in f.by_type("IfcAirTerminal") + f.by_type("IfcSpaceHeater"))
            out["3rooms"] = case("3rooms", rooms, tmp, 3, 7, guids=g)
        elif not quick:
            out["fzk_haus"] = f"skipped: {SHARED} not found"
    out["load_avg_end"] = os.getloadavg()
    json.dump(out, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
