# SPDX-License-Identifier: Apache-2.0
"""Benchmark of `bimproj plan` (bimproj.planning.plan.plan, in process): re-planning from the
cached tessellation + site map + schedule, against the un-cached run (fresh cache directory:
IFC parse, tessellation, site-map extraction) measured in the same run. Prints one JSON object
with medians [s]. Targets (DESIGN.md §6): cached <= 1 s for the lab and the largest shared model;
full planning including tessellation of a real IFC <= 15 s.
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
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.plan import PlanRequest, plan

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared" / "data" / "ifc"


def _run(req: PlanRequest) -> tuple[float, str]:
    t = time.perf_counter()
    try:
        res = plan(req)
        outcome = res.data["outcome"]
    except PlanningError as e:  # e.g. not served: the files are written all the same
        outcome = type(e).__name__
    return time.perf_counter() - t, outcome


def case(name: str, model: Path, tmp: Path, reps_cold: int, reps_warm: int, **sel: Any) -> dict[str, Any]:
    cold = []
    for k in range(reps_cold):
        cache = tmp / f"{name}-cold-{k}"  # a new cache every time: parse + tessellate + site map
        cold.append(_run(PlanRequest(model, tmp / f"{name}-out", cache_dir=cache, **sel))[0])
    warm_cache = tmp / f"{name}-warm"
    _run(PlanRequest(model, tmp / f"{name}-out", cache_dir=warm_cache, **sel))  # fill
    warm, outcome = [], ""
    for _ in range(reps_warm):
        dt, outcome = _run(PlanRequest(model, tmp / f"{name}-out", cache_dir=warm_cache, **sel))
        warm.append(dt)
    return {"model": model.name, "outcome": outcome, "cached_median_s": statistics.median(warm),
            "uncached_median_s": statistics.median(cold), "reps_cached": reps_warm, "reps_uncached": reps_cold,
            "speedup": statistics.median(cold) / statistics.median(warm)}


def main() -> int:
    out: dict[str, Any] = {"machine_cores": os.cpu_count(), "targets_s": {"cached": 1.0, "uncached_real": 15.0}}
    with tempfile.TemporaryDirectory(prefix="bench-plan-") as td:
        tmp = Path(td)
        lab = tmp / "lab.ifc"
        _, truth = generate_lab(lab, LabParams(origin=(500000.0, 5300000.0, 0.0)))
        out["lab"] = case("lab", lab, tmp, 3, 7, date=truth.params.task_date)
        if SHARED.is_dir():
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
        else:
            out["fzk_haus"] = f"skipped: {SHARED} not found"
    json.dump(out, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
