# SPDX-License-Identifier: Apache-2.0
"""Objects in openings (docs/plan.md "Objects in openings"): a window or door filling a wall's
IfcOpeningElement touches only the opening's reveals, and is laid out on the wall's face around
the opening, on the room side — the rough opening as a site crew marks it on the wall — not on the
soffit under the lintel (the FZK-Haus windows were planned there and lit at about 1 % IoU).

A hand-made room (IfcOpenShell, the lab model's builder) with a window set near the outer face of
its wall, so that the nearer face is the wrong one, a door in another outer wall and a radiator in
a wall niche (carried on the niche's back, not moved to the wall face); and every window of the
shared FZK-Haus (ArchiCAD, two storeys)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bimproj.planning.ifcmodel import load_model
from bimproj.planning.labmodel import LabParams, _Builder
from bimproj.planning.plan import PlanRequest, plan

W, D, H, T = 4.0, 3.0, 2.7, 0.3  # room interior [m], wall thickness


@pytest.fixture(scope="module")
def ocache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("openings-cache")


def _room(path: Path) -> dict[str, str]:
    """One room, interior [0, W] x [0, D] x [0, H], outer walls T thick, floor and roof slabs.
    South wall: a 1.2 x 1.2 m window whose 6 cm frame sits 2 cm inside the OUTER face (0.22 m from
    the room's face). North wall: a 0.9 x 2.1 m door, frame in the middle. East wall: a niche 0.1 m
    deep with a radiator on its back. GUIDs by key."""
    import ifcopenshell.api.feature as feat

    b = _Builder(LabParams())
    f = b.f
    walls = {
        "south": ((-T, -T, 0), (W + T, 0, H)),
        "north": ((-T, D, 0), (W + T, D + T, H)),
        "west": ((-T, 0, 0), (0, D, H)),
        "east": ((W, 0, 0), (W + T, D, H)),
    }
    ents = {k: b.box_element("IfcWall", f"o-wall-{k}", f"Wall {k}", lo, hi, predefined="SOLIDWALL")[0]
            for k, (lo, hi) in walls.items()}
    b.box_element("IfcSlab", "o-floor", "Floor", (-T, -T, -0.2), (W + T, D + T, 0), predefined="FLOOR")
    b.box_element("IfcSlab", "o-roof", "Roof slab", (-T, -T, H), (W + T, D + T, H + 0.2), predefined="ROOF")

    def void(key: str, wall: str, lo: Any, hi: Any) -> Any:
        op, _ = b.box_element("IfcOpeningElement", f"o-{key}-opening", f"{key} opening", lo, hi,
                              predefined="OPENING", contained=False)
        feat.add_feature(f, feature=op, element=ents[wall])
        return op

    e = 0.05  # openings reach past both faces: a clean cut
    win, _ = b.box_element("IfcWindow", "o-window", "Window", (1.0, -0.28, 0.9), (2.2, -0.22, 2.1), predefined="WINDOW")
    feat.add_filling(f, opening=void("window", "south", (1.0, -T - e, 0.9), (2.2, e, 2.1)), element=win)
    door, _ = b.box_element("IfcDoor", "o-door", "Door", (2.5, D + 0.13, 0.0), (3.4, D + 0.17, 2.1), predefined="DOOR")
    feat.add_filling(f, opening=void("door", "north", (2.5, D - e, 0.0), (3.4, D + T + e, 2.1)), element=door)
    void("niche", "east", (W - e, 1.0, 0.3), (W + 0.1, 2.0, 0.9))
    b.box_element("IfcSpaceHeater", "o-radiator", "Radiator", (W + 0.05, 1.1, 0.35), (W + 0.1, 1.9, 0.85),
                  predefined="RADIATOR")
    f.write(str(path))
    return b.guids


def _wall_face(model: Any, wall_guid: str, normal: np.ndarray) -> float:
    """Offset (n . p) of the wall's face that looks along ``normal``: its extreme vertex that way."""
    return float((model.element(wall_guid).vertices @ normal).max())


def _check_on_wall(item: dict[str, Any], model: Any, wall_guid: str, inward: np.ndarray) -> dict[str, Any]:
    """The item's base on ``wall_guid`` lies on that wall's face looking ``inward`` (into the room),
    and its outline is the item's whole front, on that plane."""
    (b,) = [b for b in item["bases"] if b["guid"] == wall_guid]
    n = np.asarray(b["plane"]["normal"])
    assert n @ inward > 0.9999, (item["name"], n)
    assert b["plane"]["offset"] == pytest.approx(_wall_face(model, wall_guid, inward), abs=1e-6)
    el = model.element(item["guid"])
    along = [k for k in range(3) if abs(inward[k]) < 0.5]
    ext = el.vertices[:, along].max(0) - el.vertices[:, along].min(0)
    (o,) = [o for o in item["outlines"] if o["base_guid"] == wall_guid]
    poly = np.asarray(o["polygon"])
    np.testing.assert_allclose(poly @ n, b["plane"]["offset"], atol=1e-6)  # on the plane
    # the object's whole front (a round window's too): the outline spans the object's extent
    span = poly[:, along].max(0) - poly[:, along].min(0)
    np.testing.assert_allclose(span, ext, atol=1e-6)
    assert 0.75 * float(np.prod(ext)) < o["area"] <= float(np.prod(ext)) * (1 + 1e-9)
    assert b["overlap_area"] == pytest.approx(o["area"], rel=1e-6)  # all of it in the opening
    return b


def test_window_door_and_niche_in_a_hand_made_room(tmp_path: Path, ocache: Path) -> None:
    path = tmp_path / "openings.ifc"
    g = _room(path)
    res = plan(PlanRequest(path, tmp_path / "plan", guids=(g["o-window"], g["o-door"], g["o-radiator"]),
                           cache_dir=ocache, png=False))
    d = res.data
    model = load_model(path, cache_dir=ocache)
    by = {i["guid"]: i for i in d["items"]}
    # the window: on the south wall's ROOM face (y = 0, normal +y), though its frame is 2 cm from
    # the outer face and 22 cm from this one; one base only (no reveal)
    win = by[g["o-window"]]
    assert len(win["bases"]) == 1, win["bases"]
    _check_on_wall(win, model, g["o-wall-south"], np.array([0.0, 1.0, 0.0]))
    assert _wall_face(model, g["o-wall-south"], np.array([0.0, 1.0, 0.0])) == pytest.approx(0.0, abs=1e-9)
    # the door: the north wall's room face (y = D, normal -y) only; the floor under it closes the
    # opening's foot inside the wall (it touches the door, but is across the wall: not a base)
    door = by[g["o-door"]]
    _check_on_wall(door, model, g["o-wall-north"], np.array([0.0, -1.0, 0.0]))
    assert [b["guid"] for b in door["bases"]] == [g["o-wall-north"]]
    # the radiator in the niche stays on the niche's back (x = W + 0.1), not the wall's face
    (rb,) = by[g["o-radiator"]]["bases"]
    assert rb["guid"] == g["o-wall-east"] and rb["plane"]["normal"] == pytest.approx([-1.0, 0.0, 0.0], abs=1e-9)
    assert rb["plane"]["offset"] == pytest.approx(-(W + 0.1), abs=1e-6)
    # and all three are served from inside the room
    assert d["outcome"] == "complete", d["rejected_objects"]
    for goal in d["goals"]:
        assert 0.0 < goal["x"] < W and 0.0 < goal["y"] < D, goal


def test_the_sims_truth_puts_them_on_the_same_faces(tmp_path: Path, ocache: Path) -> None:
    """The simulator's own truth (bimproj_sim.ifcworld.items_of, written apart from the planner):
    the window and the door on their walls' room faces, the outline the planner's, no reveal."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "sim"))
    from bimproj_sim import ifcworld

    path = tmp_path / "openings.ifc"
    g = _room(path)
    guids = (g["o-window"], g["o-door"])
    w = ifcworld.from_ifc(path, "openings", ocache, guids=guids)
    d = plan(PlanRequest(path, tmp_path / "plan", guids=guids, cache_dir=ocache, png=False)).data
    by = {i["guid"]: i for i in d["items"]}
    for guid, wall in ((g["o-window"], "o-wall-south"), (g["o-door"], "o-wall-north")):
        (truth,) = [i for i in w.items if i.guid == guid]
        (b,) = by[guid]["bases"]
        assert truth.base_guid == b["guid"] == g[wall]
        np.testing.assert_allclose(truth.normal, b["plane"]["normal"], atol=1e-9)
        planned = np.asarray(by[guid]["outlines"][0]["polygon"])
        # the same corners (the truth is the hull of the projected vertices, the plan their union)
        np.testing.assert_allclose(np.unique(truth.outline.round(6), axis=0), np.unique(planned.round(6), axis=0),
                                   atol=2e-6)


def test_fzk_haus_windows_are_laid_out_on_the_wall_face(shared_ifc: Path, ocache: Path, tmp_path: Path) -> None:
    """Every window of the FZK-Haus (nine on the ground floor, two gable windows upstairs), each set
    in the middle of its outer wall: the base is the host wall's inner face, the outline the
    window's front (width x height) on it, the normal along the window's depth axis (its thin
    horizontal extent) and pointing into the house."""
    path = shared_ifc / "AC20-FZK-Haus.ifc"
    model = load_model(path, cache_dir=ocache)
    windows = model.of_class("IfcWindow")
    assert len(windows) == 11
    res = plan(PlanRequest(path, tmp_path / "fzk", guids=tuple(w.guid for w in windows), cache_dir=ocache, png=False))
    d = res.data
    walls = [e for e in model.elements if e.ifc_class.startswith("IfcWall")]
    centre = np.array([6.0, 5.0])  # the house's outer walls run along x = 0..12, y = 0..10
    for it in d["items"]:
        el = model.element(it["guid"])
        lo, hi = el.vertices.min(0), el.vertices.max(0)
        depth_axis = int(np.argmin((hi - lo)[:2]))
        inward = np.zeros(3)
        inward[depth_axis] = np.sign(centre[depth_axis] - 0.5 * (lo + hi)[depth_axis])
        (b,) = it["bases"]
        host = next(w for w in walls if w.guid == b["guid"])
        assert host.ifc_class.startswith("IfcWall") and b["label"] == "wall", (it["name"], b)
        wlo, whi = host.vertices.min(0), host.vertices.max(0)
        assert (wlo[depth_axis] <= lo[depth_axis]) and (hi[depth_axis] <= whi[depth_axis]), it["name"]  # in its wall
        b = _check_on_wall(it, model, host.guid, inward)
        assert abs(np.asarray(b["plane"]["normal"])[depth_axis]) == pytest.approx(1.0, abs=1e-9)
        assert b["distance"] == 0.0  # it touches its wall (the reveals)
    served = {g for goal in d["goals"] for g in goal["items"]}
    ground = {w.guid for w in windows if w.storey == "Erdgeschoss"}
    assert ground <= served, [r for r in d["rejected_objects"] if r["guid"] in ground]
