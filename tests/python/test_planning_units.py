# SPDX-License-Identifier: Apache-2.0
"""The generated twin of the real inches model (test_plan_cli's construction_scheduling_task.ifc):
the same lab written in metres, millimetres and inches plans to the same goals and outlines in
metres, so unit handling is tested on every machine, with or without the real models."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.plan import PlanRequest, plan


def _plan(tmp: Path, unit: str) -> dict:
    path = tmp / f"lab-{unit}.ifc"
    _, truth = generate_lab(path, LabParams(length_unit=unit))
    res = plan(PlanRequest(path, tmp / f"plan-{unit}", date=truth.params.task_date, cache_dir=tmp / "cache",
                           png=False))
    assert res.data["outcome"] == "complete", res.data["rejected_objects"]
    return json.loads((tmp / f"plan-{unit}" / "plan.json").read_text())


@pytest.mark.parametrize("unit", ["MILLIMETRE", "INCH"])
def test_lab_in_other_length_units_plans_the_same_in_metres(tmp_path: Path, unit: str) -> None:
    ref, other = _plan(tmp_path, "METRE"), _plan(tmp_path, unit)
    assert [g["id"] for g in other["goals"]] == [g["id"] for g in ref["goals"]]
    for a, b in zip(ref["goals"], other["goals"], strict=True):
        assert (b["x"], b["y"], b["floor_z"]) == pytest.approx((a["x"], a["y"], a["floor_z"]), abs=1e-6)
        assert b["yaw"] == pytest.approx(a["yaw"], abs=1e-9) and b["items"] == a["items"]
    by = {i["guid"]: i for i in ref["items"]}
    for it in other["items"]:
        want = np.asarray(by[it["guid"]]["outlines"][0]["polygon"])
        got = np.asarray(it["outlines"][0]["polygon"])
        assert got.shape == want.shape and np.allclose(got, want, atol=1e-6), it["name"]
    assert other["floor_z"] == pytest.approx(ref["floor_z"], abs=1e-9)


def test_unknown_length_unit_is_refused() -> None:
    with pytest.raises(ValueError, match="length_unit 'FOOT'"):
        generate_lab(None, LabParams(length_unit="FOOT"))
