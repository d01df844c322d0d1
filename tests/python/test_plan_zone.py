# SPDX-License-Identifier: Apache-2.0
"""The plan's work zone (bimproj.planning.zone, docs/plan.md "Work zone"): regions from the IFC's
spaces and storeys of the goals, grown by zone.margin, in plan.json and on the wire (plan_t.zone)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from bimproj.planning import zone
from bimproj.planning.plan import PlanRequest, plan
from bimproj.planning.storeymodel import StoreyParams, generate_storeys


def _inside(poly: list[list[float]], x: float, y: float) -> bool:
    return zone._inside(np.asarray(poly, float), x, y)


def test_convex_hull_and_growth() -> None:
    sq = np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0.5], [1, 0]], float)  # an inner and an edge point
    h = zone.convex_hull(sq)
    assert len(h) == 4 and {tuple(p) for p in h} == {(0, 0), (2, 0), (2, 1), (0, 1)}
    area = 0.5 * sum(h[i - 1, 0] * h[i, 1] - h[i, 0] * h[i - 1, 1] for i in range(len(h)))
    assert area == pytest.approx(2.0)  # counter-clockwise: positive
    g = zone.grown_hull(sq, 0.5)
    # every point within the margin of the rectangle is inside, and nothing much beyond it
    for x, y in [(-0.49, 0.5), (2.49, 0.5), (1, -0.49), (1, 1.49), (-0.34, -0.34)]:
        assert zone._inside(g, x, y), (x, y)
    for x, y in [(-0.6, 0.5), (2.6, 0.5), (1, 1.6), (-0.45, -0.45)]:
        assert not zone._inside(g, x, y), (x, y)


@pytest.fixture(scope="module")
def stacked_plan(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Three identical stacked rooms, the socket and grille of the middle one planned (as the
    stacked_storeys scenario)."""
    tmp = tmp_path_factory.mktemp("zone")
    path = tmp / "stacked.ifc"
    _, truth = generate_storeys(path, StoreyParams(storeys=3, name="zone-stacked"))
    guids = (truth.items[1]["socket"], truth.items[1]["grille"])
    res = plan(PlanRequest(path, tmp / "plan", guids=guids, cache_dir=tmp / "cache", png=False))
    assert res.exit_error is None
    return {"data": res.data, "truth": truth, "dir": tmp / "plan"}


def test_zone_is_the_goals_space_on_their_storey(stacked_plan: dict) -> None:
    d, truth = stacked_plan["data"], stacked_plan["truth"]
    z = d["zone"]
    assert z["margin"] == 1.0  # planner.yaml zone.margin
    regions = z["regions"]
    assert len(regions) == 1, regions  # one room on one storey, whatever the number of goals
    r = regions[0]
    assert r["kind"] == "space" and r["storey_guid"] == truth.storey_guids[1] and r["name"] == "Room 1"
    assert r["floor_z"] == pytest.approx(truth.floors[1])
    assert sorted(r["goals"]) == sorted(g["id"] for g in d["goals"])
    W, D = truth.params.width, truth.params.depth
    # the room (interior 0..W x 0..D) grown by the margin, no more than a little beyond it
    for x, y in [(0.0, 0.0), (W, D), (-0.95, D / 2), (W + 0.95, D / 2), (W / 2, -0.95), (3.5, 2.0)]:
        assert _inside(r["polygon"], x, y), (x, y)
    for x, y in [(-1.2, D / 2), (W + 1.2, D / 2), (W / 2, D + 1.2)]:
        assert not _inside(r["polygon"], x, y), (x, y)
    for g in d["goals"]:
        assert _inside(r["polygon"], g["x"], g["y"])


def test_zone_margin_from_config_changes_the_plan_id(stacked_plan: dict, tmp_path: Path) -> None:
    cfg = tmp_path / "zone.yaml"
    cfg.write_text("zone: {margin: 0.25}\n")
    truth = stacked_plan["truth"]
    path = tmp_path / "stacked.ifc"
    generate_storeys(path, StoreyParams(storeys=3, name="zone-stacked"))
    res = plan(PlanRequest(path, tmp_path / "plan", guids=(truth.items[1]["socket"], truth.items[1]["grille"]),
                           cache_dir=tmp_path / "cache", config=cfg, png=False))
    d = res.data
    assert d["zone"]["margin"] == 0.25
    assert not _inside(d["zone"]["regions"][0]["polygon"], -0.5, truth.params.depth / 2)
    assert d["plan_id"] != stacked_plan["data"]["plan_id"]  # another zone is another plan for the daemon


@pytest.mark.parametrize("bad", ["-1", "nan", "'x'"])
def test_bad_zone_margin_is_one_config_error(tmp_path: Path, bad: str) -> None:
    from bimproj.planning.config import ConfigError, load_config

    cfg = tmp_path / "zone.yaml"
    cfg.write_text(f"zone: {{margin: {bad}}}\n")
    with pytest.raises(ConfigError) as e:
        load_config(cfg)
    assert "zone.margin" in str(e.value) and "\n" not in str(e.value)


def test_zone_on_the_wire(stacked_plan: dict) -> None:
    from bimproj import msgs
    from bimproj.planning.publish import plan_message

    d = stacked_plan["data"]
    m = plan_message(d)
    back = msgs.TYPES["plan_t"].decode(m.encode())
    assert back.zone_margin == 1.0 and back.num_zone == 1
    r, want = back.zone[0], d["zone"]["regions"][0]
    assert (r.kind, r.guid, r.name, r.storey_guid) == (want["kind"], want["guid"], want["name"], want["storey_guid"])
    assert r.floor_z == pytest.approx(want["floor_z"]) and r.num_vertices == len(want["polygon"])
    assert np.allclose(r.xy, want["polygon"])
    # a plan.json from before the zone publishes an empty one (the daemon then searches the site)
    old = {k: v for k, v in d.items() if k != "zone"}
    m = plan_message(old)
    assert m.num_zone == 0 and m.zone_margin == 0.0
    assert math.isfinite(msgs.TYPES["plan_t"].decode(m.encode()).zone_margin)
