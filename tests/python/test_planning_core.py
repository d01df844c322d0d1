# SPDX-License-Identifier: Apache-2.0
"""bimproj.planning_core over the C library: the paper's lab room, analytic answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bimproj import errors
from bimproj.planning_core import (
    ObjectStatus,
    Outcome,
    PlanSettings,
    Reason,
    Role,
    Scene,
    box_mesh,
    reason_str,
)

WALL = Role.CANDIDATE | Role.OBSTACLE


def lab(shift=(0.0, 0.0, 0.0), extra=()):
    s = np.asarray(shift)
    items = [
        ("wall-S", "IfcWall", WALL, (-0.2, -0.2, 0.0), (4.2, 0.0, 2.7)),
        ("wall-N", "IfcWall", WALL, (-0.2, 3.0, 0.0), (4.2, 3.2, 2.7)),
        ("wall-W", "IfcWall", WALL, (-0.2, 0.0, 0.0), (0.0, 3.0, 2.7)),
        ("wall-E", "IfcWall", WALL, (4.0, 0.0, 0.0), (4.2, 3.0, 2.7)),
        ("floor", "IfcSlab", Role.CANDIDATE, (-0.2, -0.2, -0.2), (4.2, 3.2, 0.0)),
        ("ceiling", "IfcSlab", Role.CANDIDATE, (-0.2, -0.2, 2.7), (4.2, 3.2, 2.9)),
        ("socket-1", "IfcOutlet", Role.PROJECTION, (1.0, 0.0, 0.30), (1.08, 0.05, 0.38)),
        ("socket-2", "IfcOutlet", Role.PROJECTION, (1.5, 0.0, 0.30), (1.58, 0.05, 0.38)),
        ("grille", "IfcAirTerminal", Role.PROJECTION, (0.0, 1.0, 2.2), (0.03, 1.6, 2.4)),
        *extra,
    ]
    sc = Scene()
    for guid, label, role, lo, hi in items:
        v, t = box_mesh(np.asarray(lo) + s, np.asarray(hi) + s)
        sc.add_element(guid, label, v, t, role)
    return sc


def wide() -> PlanSettings:
    st = PlanSettings()
    st.set_fov(1.6, 1.2)
    return st


def same_corners(poly: np.ndarray, corners: np.ndarray, tol: float) -> bool:
    d = np.linalg.norm(poly[:, None, :] - corners[None, :, :], axis=2)
    return len(poly) == len(corners) and d.min(axis=1).max() < tol and d.min(axis=0).max() < tol


@pytest.mark.parametrize("shift", [(0.0, 0.0, 0.0), (5e5, -3e5, 100.0)])
def test_lab_bases_outlines_and_one_goal(shift):
    s = np.asarray(shift)
    sc = lab(shift)
    objs = sc.find_bases(wide())
    assert [o.guid for o in objs] == ["socket-1", "socket-2", "grille"]
    for o, x0 in zip(objs[:2], (1.0, 1.5), strict=True):
        assert o.status is ObjectStatus.OK
        (b,) = o.bases
        assert b.guid == "wall-S" and b.label == "IfcWall"
        np.testing.assert_allclose(b.normal, [0, 1, 0], atol=1e-12)
        assert b.offset == pytest.approx(s[1], abs=1e-6)
        want = np.array([[x0, 0, 0.30], [x0 + 0.08, 0, 0.30], [x0 + 0.08, 0, 0.38], [x0, 0, 0.38]]) + s
        assert same_corners(b.outline.vertices, want, 1e-3)
        assert b.outline.ring_start == (0,)
        np.testing.assert_allclose(b.marks.centre, [x0 + 0.04 + s[0], s[1], 0.34 + s[2]], atol=1e-6)
        np.testing.assert_allclose(b.marks.text_up, [0, 0, 1], atol=1e-12)
    (g,) = objs[2].bases
    assert g.guid == "wall-W"
    want = np.array([[0, 1.0, 2.2], [0, 1.6, 2.2], [0, 1.6, 2.4], [0, 1.0, 2.4]]) + s
    assert same_corners(g.outline.vertices, want, 1e-3)

    plan = sc.plan_goals(wide())
    assert plan.outcome is Outcome.COMPLETE, plan.message
    assert len(plan.goals) == 1
    goal = plan.goals[0]
    assert sorted(goal.objects) == [0, 1, 2]
    assert 0.0 < goal.x - s[0] < 4.0 and 0.0 < goal.y - s[1] < 3.0
    assert plan.floor_z == pytest.approx(s[2])
    assert plan.samples.shape[1] == 3 and plan.sample_object_reason.shape == (len(plan.samples), 3)
    assert (plan.sample_goal == 0).sum() == 1
    assert (plan.object_reason == Reason.OK).all()
    assert plan.region.vertices.shape[1] == 3


def test_occluding_column_gives_occluded_reason():
    sc = lab(extra=[("column", "IfcColumn", WALL, (0.6, 1.0, 0.0), (0.9, 1.6, 2.7))])
    plan = sc.plan_goals(wide())
    assert (plan.sample_object_reason[:, 2] == Reason.OCCLUDED).any()
    assert reason_str(Reason.OCCLUDED) == "occluded"


def test_two_bases_and_no_base():
    sc = Scene()
    for guid, role, lo, hi in [
        ("wall", WALL, (-0.2, -0.2, 0.0), (4.2, 0.0, 2.7)),
        ("floor", Role.CANDIDATE, (-0.2, -0.2, -0.2), (4.2, 3.2, 0.0)),
        ("cabinet", Role.PROJECTION, (2.0, 0.0, 0.0), (2.6, 0.4, 0.9)),
        ("lamp", Role.PROJECTION, (2.0, 1.5, 1.5), (2.2, 1.7, 1.6)),
    ]:
        sc.add_element(guid, "", *box_mesh(lo, hi), role)
    cab, lamp = sc.find_bases()
    assert sorted(b.guid for b in cab.bases) == ["floor", "wall"]
    assert lamp.status is ObjectStatus.NO_BASE and lamp.bases == ()


def test_footprint_too_big():
    sc = lab()
    st = wide()
    st.footprint = [[3, 2], [-3, 2], [-3, -2], [3, -2]]
    plan = sc.plan_goals(st)
    assert plan.outcome is Outcome.NO_FREE_SAMPLE
    assert plan.goals == ()
    assert (plan.sample_status == Reason.COLLIDING).all()


def test_settings_round_trip_and_errors():
    st = PlanSettings(grid_resolution=0.25)
    assert st["grid_resolution"] == 0.25
    assert "contact_tolerance" in PlanSettings.names()
    assert st.as_dict()["contact_tolerance"] == 0.003
    assert math.isnan(st["floor_z"])
    with pytest.raises(errors.NotFoundError):
        st["nope"] = 1.0
    with pytest.raises(errors.NotFiniteError):
        st["grid_resolution"] = float("nan")
    with pytest.raises(errors.OutOfRangeError):
        st["grid_resolution"] = -1.0
    with pytest.raises(errors.GeometryError):
        st.footprint = [[0, 0], [1, 0], [0.5, 0.1], [1, 1], [0, 1]]
    T = st.T_base_projector
    assert T.shape == (4, 4) and T[2, 3] == pytest.approx(0.55)
    T[0, 0] = 3.0
    with pytest.raises(errors.GeometryError):
        st.T_base_projector = T
    st.set_intrinsics(1000, 1000, 960, 540, 1920, 1080)
    np.testing.assert_allclose(st.fov_bounds, [-0.96, 0.96, -0.54, 0.54])


def test_bad_meshes_raise_exact_errors():
    sc = Scene()
    v, t = box_mesh((0, 0, 0), (1, 1, 1))
    bad = v.copy()
    bad[2, 1] = np.nan
    with pytest.raises(errors.NotFiniteError):
        sc.add_element("a", "", bad, t, WALL)
    t2 = t.copy()
    t2[3, 0] = 8
    with pytest.raises(errors.OutOfRangeError):
        sc.add_element("a", "", v, t2, WALL)
    with pytest.raises(errors.InvalidArgumentError):
        sc.add_element("a", "", np.zeros((0, 3)), np.zeros((0, 3), np.uint32), WALL)
    with pytest.raises(errors.InvalidArgumentError):
        sc.add_element("a", "", v, t, Role.PROJECTION | Role.OBSTACLE)
    assert len(sc) == 0
    with pytest.raises(errors.StateError):
        sc.find_bases()
    sc.add_element("a", "IfcWall", v, t, WALL)
    with pytest.raises(errors.InvalidArgumentError):
        sc.add_element("a", "", v, t, WALL)
    with pytest.raises(errors.NotFoundError):
        sc.find("unknown-guid")
    assert sc.element(0) == ("a", "IfcWall", WALL)
    np.testing.assert_allclose(sc.origin, [0.5, 0.5, 0.5])
