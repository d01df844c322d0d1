# SPDX-License-Identifier: Apache-2.0
"""Floors and storeys (bimproj.planning.floors, plan.py's goal search per storey): every item laid
out from the floor of its own storey, on generated multi-storey models (always) and the shared
FZK-Haus (two storeys, ArchiCAD).

Each case plans with the shipped defaults and checks every item's floor against the model's
analytic answer, that every goal stands on its items' floor and storey, that a storey's goals
come together, and that the planned projector pose has each item's outline in its field of
view — so a goal on the wrong floor (which would put the items metres out of view) fails.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bimproj.planning.config import load_config
from bimproj.planning.floors import FloorIndex
from bimproj.planning.ifcmodel import load_model
from bimproj.planning.plan import ClassIndex, PlanRequest, PlanResult, plan
from bimproj.planning.storeymodel import StoreyParams, StoreyTruth, generate_storeys

FAR = (500000.0, 5300000.0, 250.0)


@pytest.fixture(scope="session")
def fcache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("floors-cache")


def _plan_all(tmp: Path, cache: Path, p: StoreyParams, config: Path | None = None) -> tuple[StoreyTruth, PlanResult]:
    path = tmp / f"{p.name}.ifc"
    _, truth = generate_storeys(path, p)
    guids = tuple(g for it in truth.items for g in it.values())
    return truth, plan(PlanRequest(path, tmp / "plan", guids=guids, cache_dir=cache, config=config, png=False))


def _in_view(d: dict[str, Any], item: dict[str, Any], goal: dict[str, Any]) -> bool:
    """Every outline point of ``item`` in front of the projector and inside its image at ``goal``."""
    prof = d["settings"]["projector"]
    fx, fy, cx, cy = prof["K"]
    w, h = prof["resolution"]
    T = np.asarray(goal["T_bim_projector"])
    for o in item["outlines"]:
        p = np.asarray(o["polygon"])
        q = (np.linalg.inv(T) @ np.column_stack([p, np.ones(len(p))]).T).T[:, :3]
        if (q[:, 2] <= 0).any():
            return False
        u, v = fx * q[:, 0] / q[:, 2] + cx, fy * q[:, 1] / q[:, 2] + cy
        if (u < 0).any() or (u > w).any() or (v < 0).any() or (v > h).any():
            return False
    return True


def _check_goals(d: dict[str, Any]) -> None:
    """Goals stand on their items' floor and storey, storey by storey, with the items in view."""
    by = {i["guid"]: i for i in d["items"]}
    seen: list[str] = []
    for g in d["goals"]:
        assert g["z"] == g["floor_z"]
        for guid in g["items"]:
            it = by[guid]
            assert it["goal_id"] == g["id"] and it["floor"]["z"] == pytest.approx(g["floor_z"], abs=1e-9)
            assert it["floor"]["storey_guid"] == g["storey_guid"]
            assert _in_view(d, it, g), (g["id"], it["name"])
        # the mount (0.15 m ahead, 0.55 m up) above its floor, the body pitched about base y by the goal's pitch
        lens_z = g["floor_z"] - 0.15 * math.sin(g["pitch"]) + 0.55 * math.cos(g["pitch"])
        assert abs(g["T_bim_projector"][2][3] - lens_z) < 1e-6
        if not seen or seen[-1] != g["storey_guid"]:
            assert g["storey_guid"] not in seen, "a storey's goals must come together"
            seen.append(g["storey_guid"])
    elev = {f["storey_guid"]: f["elevation"] for f in d["floors"]}
    assert [elev[s] for s in seen] == sorted(elev[s] for s in seen)  # bottom up


def _check_floors(d: dict[str, Any], truth: StoreyTruth) -> None:
    by = {i["guid"]: i for i in d["items"]}
    for k, its in enumerate(truth.items):
        for name, guid in its.items():
            fl = by[guid]["floor"]
            assert fl["storey_guid"] == truth.storey_guids[k], (name, k)
            assert fl["z"] == pytest.approx(truth.floors[k], abs=1e-6), (name, k, fl)
            assert fl["source"] == truth.floor_sources[k], (name, k, fl)


@pytest.mark.parametrize("origin", [(0.0, 0.0, 0.0), FAR])
def test_stacked_identical_rooms_each_item_on_its_storey(tmp_path: Path, fcache: Path, origin: Any) -> None:
    p = StoreyParams(storeys=2, origin=origin, name=f"stacked-{origin[0]:g}")
    truth, res = _plan_all(tmp_path, fcache, p)
    d = res.data
    assert d["outcome"] == "complete", d["rejected_objects"]
    assert res.exit_error is None
    # the rooms are identical: the same item on each storey differs only by the floor-to-floor height
    by = {i["guid"]: i for i in d["items"]}
    s0, s1 = (np.asarray(by[truth.items[k]["socket"]]["outlines"][0]["polygon"]) for k in (0, 1))
    assert np.allclose(s1 - s0, [0, 0, p.pitch], atol=1e-6)
    _check_floors(d, truth)
    _check_goals(d)
    assert [f["floor_z"] for f in d["floors"]] == pytest.approx(truth.floors)
    assert {g["storey"] for g in d["goals"]} == {"Storey 0", "Storey 1"}


def test_three_storeys_with_floor_coverings(tmp_path: Path, fcache: Path) -> None:
    # a 6 cm FLOORING screed on each slab: the robot stands on its top, not on the slab's
    truth, res = _plan_all(tmp_path, fcache, StoreyParams(storeys=3, floor_covering=0.06, name="screed"))
    assert res.data["outcome"] == "complete", res.data["rejected_objects"]
    assert truth.floor_sources == ["covering"] * 3
    _check_floors(res.data, truth)
    _check_goals(res.data)


@pytest.mark.parametrize("in_space", [False, True])
def test_no_ground_slab_floor_from_the_space(tmp_path: Path, fcache: Path, in_space: bool) -> None:
    # the ground storey's elevation is a structural level 15 cm below the finished floor, and no
    # slab is modelled under it: the floor is the bottom of the room's IfcSpace (found by
    # containment, or by where the item is), not the elevation
    p = StoreyParams(ground_slab=False, storey_offset=0.15, items_in_space=in_space, name=f"noslab-{in_space}")
    truth, res = _plan_all(tmp_path, fcache, p)
    d = res.data
    assert d["outcome"] == "complete", d["rejected_objects"]
    assert truth.floor_sources == ["space", "slab"] and truth.elevations[0] == pytest.approx(-0.15)
    _check_floors(d, truth)
    _check_goals(d)
    space0 = truth.guids[f"{p.name}/space-0"]
    assert all(d["items"][i]["floor"]["guid"] == space0 for i in range(3))


def test_suspended_ceilings_under_slabs_are_not_floors(tmp_path: Path, fcache: Path) -> None:
    # a CEILING covering hung 5 cm under each slab: its top is a horizontal upward face inside the
    # upper storey's band (25 cm below its floor); the light under it is a ceiling target whose
    # floor is still the slab of its own storey
    p = StoreyParams(suspended_ceiling=True, plenum=0.05, name="suspended")
    truth, res = _plan_all(tmp_path, fcache, p)
    d = res.data
    assert d["outcome"] == "complete", d["rejected_objects"]
    _check_floors(d, truth)
    _check_goals(d)
    by = {i["guid"]: i for i in d["items"]}
    for k in range(2):
        light = by[truth.items[k]["light"]]
        assert [b["name"] for b in light["bases"]] == [f"Suspended ceiling {k}"]
        assert light["floor"]["guid"] == truth.guids[f"suspended/slab-{k}"]
    ceilings = {truth.guids[f"suspended/ceiling-{k}"] for k in range(2)}
    assert not ceilings & {i["floor"]["guid"] for i in d["items"]}


def test_floor_index_storey_by_height_and_ceiling_panel(tmp_path: Path, fcache: Path) -> None:
    """FloorIndex directly: an item in no storey goes to the storey whose range holds its middle;
    a ceiling panel's top is never a floor, even right under an item."""
    p = StoreyParams(suspended_ceiling=True, name="rules")
    path = tmp_path / "rules.ifc"
    _, truth = generate_storeys(path, p)
    m = load_model(path, cache_dir=fcache)
    fi = FloorIndex(m, ClassIndex(m, None).is_a, load_config().floor_settings)
    assert sorted(s.name for s in m.spaces) == ["Room 0", "Room 1"]
    light0 = m.element(truth.items[0]["light"])
    f0 = fi.floor(light0, [np.array([0.0, 0.0, -1.0])])
    assert f0 is not None and (f0.z, f0.source, f0.storey_guid) == (pytest.approx(0.0), "slab", truth.storey_guids[0])
    # the same light with its containment dropped: still storey 0 (its middle is below storey 1)
    loose = dataclasses.replace(light0, storey_guid="", storey="")
    assert fi.storey_of(loose).guid == truth.storey_guids[0]  # type: ignore[union-attr]
    # the ceiling panel of storey 0 as an "item": its own top is an upward horizontal face right
    # there, in storey 1's band; its floor is storey 0's slab all the same
    panel = m.element(truth.guids["rules/ceiling-0"])
    fp = fi.floor(panel, [])
    assert fp is not None and fp.guid == truth.guids["rules/slab-0"]


# ------------------------------------------------------------------------------------ real model


def test_fzk_haus_one_plan_on_both_storeys(shared_ifc: Path, fcache: Path, tmp_path: Path) -> None:
    """A ground-floor window (Erdgeschoss, on the Bodenplatte) and an upper-floor railing
    (Dachgeschoss, on Slab-033 at 2.7 m) in one plan: one goal on each floor. The projector is
    level (pitch 0) so that one mount reaches a window 0.8-2 m up and a line on the floor."""
    path = shared_ifc / "AC20-FZK-Haus.ifc"
    window, railing = "13aSY79zb8fP4HApEJ0z_e", "0o5vgCKyTBzO5$QJcI2YDP"
    cfg = tmp_path / "level.yaml"
    cfg.write_text("robot:\n  projector_mount: {xyz: [0.15, 0.0, 0.55], yaw_deg: 0.0, pitch_up_deg: 0.0}\n"
                   "search:\n  max_incidence_deg: 85.0\n  region_margin: 4.0\n")
    res = plan(PlanRequest(path, tmp_path / "fzk", guids=(window, railing), cache_dir=fcache, config=cfg, png=False))
    d = res.data
    assert d["outcome"] == "complete", d["rejected_objects"]
    by = {i["guid"]: i for i in d["items"]}
    assert by[window]["floor"]["storey"] == "Erdgeschoss" and by[window]["floor"]["z"] == pytest.approx(0.0, abs=1e-6)
    assert by[railing]["floor"]["storey"] == "Dachgeschoss" and by[railing]["floor"]["z"] == pytest.approx(2.7, abs=1e-6)
    slabs = {b: n for b, n in ((by[window]["floor"]["guid"], "Bodenplatte"), (by[railing]["floor"]["guid"], "Slab-033"))}
    model = load_model(path, cache_dir=fcache)
    assert {model.element(g).name for g in slabs} == set(slabs.values())
    assert [(g["storey"], g["floor_z"]) for g in d["goals"]] == [("Erdgeschoss", pytest.approx(0.0, abs=1e-6)),
                                                                 ("Dachgeschoss", pytest.approx(2.7, abs=1e-6))]
    _check_goals(d)
    # the rooms' spaces are in the tessellation cache beside the elements
    assert len(model.spaces) == 7 and {s.storey_guid for s in model.spaces} == {f["storey_guid"] for f in d["floors"]}
    json.dumps(d)  # plan.json stays plain JSON
    assert math.isfinite(d["floor_z"])
