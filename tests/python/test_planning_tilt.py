# SPDX-License-Identifier: Apache-2.0
"""The projector's tilt as part of the stand pose (issue 11 item 2, docs/plan.md "Tilt"): with the
SHIPPED planner config, a ceiling light, a partition line on the floor and a partition touching
floor + ceiling + wall are served, each by a goal whose body pitch lies in
robot.body_pitch_range_deg, with every outline point inside the projector image at the goal's
T_bim_projector and an unobstructed line of sight to it through the model's other elements
(checked here with the libbimproj ray caster, not the planner's own test). The ceiling light in
a small room is out of view for a level body: a level-only config must fail it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bimproj import simcore
from bimproj.planning.config import load_config
from bimproj.planning.errors import NotServedError
from bimproj.planning.ifcmodel import load_model
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.plan import PlanRequest, T_bim_base, plan


@pytest.fixture(scope="module")
def tcache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("tilt-cache")


def _plan(tmp: Path, cache: Path, p: LabParams, key: str, config: Path | None = None) -> tuple[Path, dict[str, Any], str]:
    path = tmp / "model.ifc"
    _, truth = generate_lab(path, p)
    guid = truth.guids[key]
    res = plan(PlanRequest(path, tmp / "plan", guids=(guid,), cache_dir=cache, config=config, png=False))
    return path, json.loads((res.out_dir / "plan.json").read_text()), guid


def _served_checked(model: Path, d: dict[str, Any], guid: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """The item's goal, after checking its pitch, T_bim_projector, view and line of sight."""
    item = next(i for i in d["items"] if i["guid"] == guid)
    assert item["status"] == "ok", (item["status"], d["rejected_objects"])
    goal = next(g for g in d["goals"] if g["id"] == item["goal_id"])
    lo, hi = load_config().raw["robot"]["body_pitch_range_deg"]
    assert math.radians(lo) - 1e-9 <= goal["pitch"] <= math.radians(hi) + 1e-9
    # T_bim_projector is the stand pose with its pitch times the mount: the daemon's eq. 1.
    T = np.asarray(goal["T_bim_projector"])
    mount = np.asarray(d["settings"]["T_base_projector"])
    expect = T_bim_base(goal["x"], goal["y"], goal["floor_z"], goal["yaw"], goal["pitch"]) @ mount
    assert np.allclose(T, expect, atol=1e-8)
    prof = d["settings"]["projector"]
    fx, fy, cx, cy = prof["K"]
    w, h = prof["resolution"]
    m = load_model(model)
    others = [e for e in m.elements if e.guid != guid]
    verts = np.concatenate([e.vertices for e in others])
    offs = np.cumsum([0] + [len(e.vertices) for e in others[:-1]])
    tris = np.concatenate([e.triangles.astype(np.int64) + o for e, o in zip(others, offs, strict=True)])
    caster = simcore.Raycaster(verts, tris.astype(np.uint32))
    P = T[:3, 3]
    for o in item["outlines"]:
        pts = np.asarray(o["polygon"])
        q = (np.linalg.inv(T) @ np.column_stack([pts, np.ones(len(pts))]).T).T[:, :3]
        assert (q[:, 2] > 0).all()
        u, v = fx * q[:, 0] / q[:, 2] + cx, fy * q[:, 1] / q[:, 2] + cy
        assert ((u >= 0) & (u <= w) & (v >= 0) & (v <= h)).all(), (o["base_guid"], u.min(), u.max(), v.min(), v.max())
        if not item["at_frame_edge"]:
            # ... and stays inside when the robot stops off the goal by the stopping tolerance:
            # every point's bearing keeps the heading tolerance plus the position tolerance's
            # bearing change at its distance from the frame's edges (docs/plan.md).
            _assert_in_frame_over_stop(q, prof, d["settings"]["planner"]["robot"]["stop_tolerance"])
        # sight lines end 2 cm short of the surface the outline lies on (it is hit there, by design)
        r = P - pts
        ends = pts + r * (0.02 / np.linalg.norm(r, axis=1))[:, None]
        blocked = caster.segments_blocked(np.repeat(P[None], len(ends), 0), ends)
        assert not blocked.any(), (o["base_guid"], int(blocked.sum()))
    return item, goal


def _assert_in_frame_over_stop(q: np.ndarray, prof: dict[str, Any], tol: dict[str, float]) -> None:
    fx, fy, cx, cy = prof["K"]
    w, h = prof["resolution"]
    m = math.radians(tol["yaw_deg"]) + np.arctan(tol["position"] / np.linalg.norm(q, axis=1))
    ax, ay = np.arctan2(q[:, 0], q[:, 2]), np.arctan2(q[:, 1], q[:, 2])
    ax0, ax1 = math.atan(-cx / fx), math.atan((w - cx) / fx)
    ay0, ay1 = math.atan(-cy / fy), math.atan((h - cy) / fy)
    assert (ax - m >= ax0 - 1e-9).all() and (ax + m <= ax1 + 1e-9).all(), (np.degrees(ax).min(), np.degrees(ax).max())
    assert (ay - m >= ay0 - 1e-9).all() and (ay + m <= ay1 + 1e-9).all(), (np.degrees(ay).min(), np.degrees(ay).max())


def _labels(item: dict[str, Any]) -> set[str]:
    return {b["label"] for b in item["bases"]}


def test_ceiling_light_in_a_small_room_needs_the_tilt(tmp_path: Path, tcache: Path) -> None:
    # 4.4 x 3.6 x 3 m: level, the light's near edge is in the image only from >= 2.7 m away, more
    # than any stand in the room; pitched 20 deg nose up, from 1.5 m.
    p = LabParams(width=4.4, depth=3.6, sockets_x=(1.5, 2.5), grille_y=1.8, window_y=1.2, door_x=0.8,
                  ceiling_light=(2.2, 1.8))
    model, d, guid = _plan(tmp_path, tcache, p, "ceiling-light")
    item, goal = _served_checked(model, d, guid)
    assert _labels(item) == {"ceiling"}
    assert goal["pitch"] < -math.radians(1)  # nose up: the level mount's top edge is 44 deg up
    # The same with the body held level: out of view (what the shipped mount alone gave).
    cfg = tmp_path / "level.yaml"
    cfg.write_text("robot:\n  body_pitch_range_deg: [0.0, 0.0]\n")
    with pytest.raises(NotServedError, match="out of view: IfcLightFixture 'Ceiling light'"):
        _plan(tmp_path / "level", tcache, p, "ceiling-light", config=cfg)


def test_floor_partition_line_is_served(tmp_path: Path, tcache: Path) -> None:
    # a partition standing on the floor, free of walls and ceiling: its footprint line is the layout
    p = LabParams(partition=(1.5, 2.45, 3.5, 2.55, 2.0))
    model, d, guid = _plan(tmp_path, tcache, p, "partition")
    item, goal = _served_checked(model, d, guid)
    assert _labels(item) == {"floor"}
    assert goal["pitch"] > math.radians(1)  # nose down: towards the floor


def test_partition_on_floor_ceiling_and_wall_is_served_from_one_stand(tmp_path: Path, tcache: Path) -> None:
    # floor to ceiling (2.7 m, an office's clear height), its end against the north wall: three
    # bases, all lit from one goal. The whole strip on the wall, the ceiling's near end and the
    # floor's far end must share the 58.7 deg image height, and the floor stays within 80 deg of
    # incidence: seen diagonally from ~3 m. (In a 3 m room that stand lies beyond the default
    # search.region_margin of 2 m: region_margin 3 serves it.)
    p = LabParams(height=2.7, partition=(2.95, 3.8, 3.05, 5.0, 2.7))
    model, d, guid = _plan(tmp_path, tcache, p, "partition")
    item, _goal = _served_checked(model, d, guid)
    assert _labels(item) == {"floor", "ceiling", "wall"}, [b["name"] for b in item["bases"]]
    # The strip fills the frame's height: no stand keeps it inside over the stopping tolerance,
    # so it is served at the exact goal pose and flagged as such rather than refused.
    assert item["at_frame_edge"] is True


def test_body_pitch_range_is_checked(tmp_path: Path) -> None:
    from bimproj.planning.config import ConfigError

    cfg = tmp_path / "bad.yaml"
    cfg.write_text("robot:\n  body_pitch_range_deg: [10.0, -10.0]\n")
    with pytest.raises(ConfigError, match="robot.body_pitch_range_deg"):
        load_config(cfg)
    cfg.write_text("robot:\n  body_pitch_range_deg: [-70.0, 0.0]\n")
    with pytest.raises(ConfigError, match="robot.body_pitch_range_deg"):
        load_config(cfg)


def test_stop_tolerance_keeps_outlines_off_the_frame_edge(tmp_path: Path, tcache: Path) -> None:
    # The stacked-storeys room: from one stand the socket (north wall, low) and the grille (east
    # wall, high) can share a stand only with an outline close to the frame's edge; a robot that
    # stops within the nav tolerance turned the other way clips it (measured in the sim: 49 %
    # IoU). With `stop_tolerance` 0, 0 (the paper's exact-pose test) some outline is inside the
    # frame but not by the margin; with the shipped tolerance every outline keeps it.
    import datetime as dt

    from bimproj_sim import rooms

    model = tmp_path / "stacked.ifc"
    rooms.write("stacked", model)
    date = dt.date(2026, 12, 14)

    def run(out: str, config: Path | None) -> dict[str, Any]:
        res = plan(PlanRequest(model, tmp_path / out, date=date, config=config, cache_dir=tcache, png=False))
        return json.loads((res.out_dir / "plan.json").read_text())

    exact_cfg = tmp_path / "exact.yaml"
    exact_cfg.write_text("robot:\n  stop_tolerance: {position: 0.0, yaw_deg: 0.0}\n")
    exact = run("exact", exact_cfg)
    assert len(exact["items"]) == 2 and all(i["status"] == "ok" for i in exact["items"])
    tol = load_config().raw["robot"]["stop_tolerance"]
    clipped = 0
    for item in exact["items"]:
        T = np.asarray(next(g for g in exact["goals"] if g["id"] == item["goal_id"])["T_bim_projector"])
        for o in item["outlines"]:
            pts = np.asarray(o["polygon"])
            q = (np.linalg.inv(T) @ np.column_stack([pts, np.ones(len(pts))]).T).T[:, :3]
            try:
                _assert_in_frame_over_stop(q, exact["settings"]["projector"], tol)
            except AssertionError:
                clipped += 1
    assert clipped >= 1, "the exact-pose plan keeps the margin anyway: this room no longer tests it"
    d = run("margin", None)
    assert all(i["status"] == "ok" and not i["at_frame_edge"] for i in d["items"]), d["rejected_objects"]
    for item in d["items"]:
        _served_checked(model, d, item["guid"])  # in the frame, and in it over the stopping tolerance


def test_stop_tolerance_is_checked(tmp_path: Path) -> None:
    from bimproj.planning.config import ConfigError

    cfg = tmp_path / "bad.yaml"
    for bad in ("{position: -0.1, yaw_deg: 2.0}", "{position: 0.1, yaw_deg: two}", "{position: 2.0, yaw_deg: 2.0}"):
        cfg.write_text(f"robot:\n  stop_tolerance: {bad}\n")
        with pytest.raises(ConfigError, match="stop_tolerance"):
            load_config(cfg)
