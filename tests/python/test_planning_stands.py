# SPDX-License-Identifier: Apache-2.0
"""Stands are on the floor: the goal search keeps only samples over the floor's faces.

A region grown around an object on an outer wall reaches outdoors, where the object is in view
(a window, a facade fixture) but the robot cannot get from inside: docs/plan.md "Stands are on
the floor". Hand-made rooms for the library call, the FZK-Haus for the planner."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from bimproj import errors
from bimproj.planning.plan import PlanRequest, plan
from bimproj.planning_core import Outcome, PlanSettings, Role, Scene, box_mesh

WALL = Role.CANDIDATE | Role.OBSTACLE


@pytest.fixture(scope="module")
def fcache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("stands-cache")


def _open_room() -> Scene:
    """A 4 x 3 m room with no south wall: a sign on a free-standing panel on the room's south edge
    (y = 0) is in view from both sides of it, the slab only on the north side."""
    sc = Scene()
    for guid, label, role, lo, hi in [
        ("wall-N", "IfcWall", WALL, (-0.2, 3.0, 0.0), (4.2, 3.2, 2.7)),
        ("wall-W", "IfcWall", WALL, (-0.2, 0.0, 0.0), (0.0, 3.0, 2.7)),
        ("wall-E", "IfcWall", WALL, (4.0, 0.0, 0.0), (4.2, 3.0, 2.7)),
        ("floor", "IfcSlab", Role.CANDIDATE, (-0.2, 0.0, -0.2), (4.2, 3.2, 0.0)),
        ("panel", "IfcWall", WALL, (1.5, -0.01, 0.9), (2.5, 0.0, 1.6)),
        ("sign", "IfcSign", Role.PROJECTION, (1.9, -0.03, 1.2), (2.1, -0.01, 1.3)),
    ]:
        v, t = box_mesh(np.asarray(lo), np.asarray(hi))
        sc.add_element(guid, label, v, t, role)
    return sc


def _settings() -> PlanSettings:
    st = PlanSettings()
    st.set_fov(1.6, 1.2)
    st["floor_z"] = 0.0
    return st


def test_only_samples_over_the_stand_area_are_stands() -> None:
    sc = _open_room()
    st = _settings()
    free = sc.plan_goals(st)
    assert free.outcome is Outcome.COMPLETE, free.message
    assert (free.samples[:, 1] < 0).any(), "the region should reach outdoors (south of y = 0)"
    assert sc.stand_area_size == 0
    # the slab's top, seen from above, as two triangles
    sc.set_stand_area([[[-0.2, 0.0], [4.2, 0.0], [4.2, 3.2]], [[-0.2, 0.0], [4.2, 3.2], [-0.2, 3.2]]])
    assert sc.stand_area_size == 2
    kept = sc.plan_goals(st)
    assert len(kept.samples) and (kept.samples[:, 1] >= -1e-9).all()
    assert len(kept.samples) < len(free.samples)
    # the samples kept are exactly those of the free search over the slab
    over = free.samples[free.samples[:, 1] >= 0][:, :2]
    np.testing.assert_allclose(np.unique(kept.samples[:, :2], axis=0), np.unique(over, axis=0))
    # the sign faces south (its panel's outer face): from the slab it is behind the panel
    assert kept.outcome is not Outcome.COMPLETE
    sc.set_stand_area([])
    assert sc.stand_area_size == 0 and len(sc.plan_goals(st).samples) == len(free.samples)


def test_no_sample_on_the_area_says_so() -> None:
    sc = _open_room()
    sc.set_stand_area([[[50.0, 50.0], [51.0, 50.0], [51.0, 51.0]]])
    gp = sc.plan_goals(_settings())
    assert gp.outcome is Outcome.NO_FREE_SAMPLE and len(gp.samples) == 0
    assert "stand area" in gp.message and "1 triangles" in gp.message


@pytest.mark.parametrize(("tris", "err"), [
    ([[[0.0, 0.0], [1.0, 0.0], [math.nan, 1.0]]], errors.NotFiniteError),
    ([[[0.0, 0.0], [1.0, 0.0], [2e7, 1.0]]], errors.OutOfRangeError),
    ([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]], errors.GeometryError),
    ([[0.0, 0.0, 1.0, 0.0, 1.0, 1.0]], errors.InvalidArgumentError),
])
def test_bad_stand_area_is_refused_and_changes_nothing(tris, err) -> None:
    sc = _open_room()
    sc.set_stand_area([[[-0.2, 0.0], [4.2, 0.0], [4.2, 3.2]]])
    with pytest.raises(err):
        sc.set_stand_area(tris)
    assert sc.stand_area_size == 1


def test_fzk_haus_windows_are_served_from_inside(shared_ifc: Path, fcache: Path, tmp_path: Path) -> None:
    """Two ground-floor windows in the living room's outer walls (south y = 0, east x = 12): with
    the default config the goals stand over the Bodenplatte inside the house (its outer walls run
    along x = 0..12, y = 0..10), where a stand 1.6 m outdoors served the south one before."""
    path = shared_ifc / "AC20-FZK-Haus.ifc"
    south, east = "3BFcylCsX74PQAoRAe5fNv", "2EQh_jhP1B_A_AMuSJc5E0"
    res = plan(PlanRequest(path, tmp_path / "fzk", guids=(south, east), cache_dir=fcache, png=False))
    d = res.data
    (fl,) = d["floors"]
    assert fl["source"] == "slab" and fl["stand_area_triangles"] > 0
    served = {g for goal in d["goals"] for g in goal["items"]}
    assert served == {south, east}, d["rejected_objects"]
    for g in d["goals"]:
        assert 0.0 < g["x"] < 12.0 and 0.0 < g["y"] < 10.0, g
    for s in d["samples"]["list"]:
        assert -0.3 < s["x"] < 12.3 and -0.3 < s["y"] < 10.3, s  # over the slab (it runs under the walls)
    json.dumps(d)
