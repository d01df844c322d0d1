# SPDX-License-Identifier: Apache-2.0
"""`bimproj plan` and `bimproj publish` end to end (DESIGN.md §3): the generated lab model against
its analytic answer, the shared real models, bad input and exit codes, LCM publication in a
private network namespace (to a Python subscriber and to the real bimprojd).

Everything model-dependent is computed once per session (tessellation/site-map cache shared).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import bimproj
import numpy as np
import pytest
from bimproj import Label
from bimproj.planning.config import ConfigError, load_config, mount_matrix
from bimproj.planning.errors import (
    EXIT_MODEL_FORMAT,
    EXIT_MODEL_MISSING,
    EXIT_NO_BASE,
    EXIT_NO_POSE,
    EXIT_NOT_SERVED,
    EXIT_PARTIAL,
    EXIT_SELECTION,
)
from bimproj.planning.labmodel import LabParams, LabTruth, generate_lab
from bimproj.planning.plan import PlanRequest, PlanResult, plan
from bimproj.planning.sitemap_build import build_site_map

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FAR = (500000.0, 5300000.0, 250.0)
EXIT_USAGE = 2


@pytest.fixture(scope="session")
def pcache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("plan-cache")


@pytest.fixture(scope="session")
def lab_plans(tmp_path_factory: pytest.TempPathFactory, pcache: Path) -> dict[str, tuple[Path, LabTruth, PlanResult]]:
    d = tmp_path_factory.mktemp("lab-plans")
    out = {}
    for key, origin in (("origin", (0.0, 0.0, 0.0)), ("far", FAR)):
        path = d / f"lab-{key}.ifc"
        _, truth = generate_lab(path, LabParams(origin=origin))
        res = plan(PlanRequest(path, d / f"plan-{key}", date=truth.params.task_date, cache_dir=pcache))
        out[key] = (path, truth, res)
    return out


def cli(bin_dir: Path, *args: str, cache: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    if cache is not None:
        env["BIMPROJ_CACHE_DIR"] = str(cache)
    return subprocess.run([str(bin_dir / "bimproj"), *args], capture_output=True, text=True, timeout=timeout, env=env)


def one_error_line(r: subprocess.CompletedProcess[str]) -> str:
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bimproj: error: "), r.stderr
    assert "Traceback" not in r.stderr
    return lines[0]


# ------------------------------------------------------------------------------------ config


def test_mount_matrix_and_shipped_config() -> None:
    T = mount_matrix([0.15, 0.0, 0.55], 0.0, 15.0)
    c, s = math.cos(math.radians(15)), math.sin(math.radians(15))
    np.testing.assert_allclose(T[:3, 2], [c, 0, s], atol=1e-15)  # optical axis forward, pitched up
    np.testing.assert_allclose(T[:3, 0], [0, -1, 0], atol=1e-15)  # image right = base right
    np.testing.assert_allclose(T[:3, 1], [s, 0, -c], atol=1e-15)  # image down, tilted with the axis
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-15)
    cfg = load_config()
    assert cfg.projector.name == "st-1080p" and (cfg.projector.width, cfg.projector.height) == (1920, 1080)
    assert math.degrees(cfg.projector.hfov) == pytest.approx(90.0) and cfg.max_distance == 5.0
    st = cfg.plan_settings()
    assert st["grid_resolution"] == 0.5 and st["contact_tolerance"] == 0.003
    np.testing.assert_allclose(st.fov_bounds, [-1.0, 1.0, -0.5625, 0.5625])  # x/z, y/z from K
    np.testing.assert_allclose(st.T_base_projector, T, atol=1e-12)
    np.testing.assert_allclose(st.footprint, [[0.35, 0.2], [-0.35, 0.2], [-0.35, -0.2], [0.35, -0.2]])


def test_config_errors_are_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("search:\n  grid_resolutoin: 0.25\n")
    with pytest.raises(ConfigError, match="unknown key 'grid_resolutoin'"):
        load_config(bad)
    bad.write_text("search:\n  grid_resolution: -1\n")
    with pytest.raises(ConfigError, match="grid_resolution"):
        load_config(bad)
    bad.write_text("projector: no-such-projector\n")
    with pytest.raises(ConfigError, match="projector profile 'no-such-projector' not found"):
        load_config(bad)
    with pytest.raises(ConfigError, match="config file not found"):
        load_config(tmp_path / "missing.yaml")


# ------------------------------------------------------------------------------------ lab model


def _analytic_outline(obj: Any, truth: LabTruth) -> np.ndarray:
    """The box's back face on its wall: the four corners of the analytic outline, bim [m]."""
    lo, hi = obj.box.min, obj.box.max
    if obj.wall == "north":
        y = truth.walls["north"][2].offset * -1  # normal (0, -1, 0): -y = offset
        return np.array([[lo[0], y, lo[2]], [hi[0], y, lo[2]], [hi[0], y, hi[2]], [lo[0], y, hi[2]]])
    x = -truth.walls["east"][2].offset  # normal (-1, 0, 0)
    return np.array([[x, lo[1], lo[2]], [x, hi[1], lo[2]], [x, hi[1], hi[2]], [x, lo[1], hi[2]]])


def _project(T_bim_projector: np.ndarray, K: tuple[float, ...], p_bim: np.ndarray) -> np.ndarray:
    T_projector_bim = np.linalg.inv(T_bim_projector)
    p = (T_projector_bim[:3, :3] @ p_bim.T).T + T_projector_bim[:3, 3]
    fx, fy, cx, cy = K
    return np.column_stack([fx * p[:, 0] / p[:, 2] + cx, fy * p[:, 1] / p[:, 2] + cy, p[:, 2]])


@pytest.mark.parametrize("key", ["origin", "far"])
def test_lab_plan_matches_the_analytic_answer(lab_plans: Any, key: str) -> None:
    _, truth, res = lab_plans[key]
    d = res.data
    cfg = load_config()
    assert d["outcome"] == "complete" and not d["rejected_objects"], d["rejected_objects"]
    assert d["selection"]["date"] == truth.params.task_date.isoformat()
    assert [i["guid"] for i in d["items"]] == [o.guid for o in truth.objects]
    o = truth.origin
    for item, obj in zip(d["items"], truth.objects, strict=True):
        assert item["status"] == "ok" and item["goal_id"] == "g1"
        assert len(item["bases"]) == 1, item["bases"]
        b = item["bases"][0]
        wall_guid, _, plane = truth.walls[obj.wall]
        assert b["guid"] == wall_guid and b["label"] == "wall" and b["name"] == f"Wall {obj.wall}"
        np.testing.assert_allclose(b["plane"]["normal"], plane.normal, atol=1e-9)
        assert b["plane"]["offset"] == pytest.approx(plane.offset, abs=1e-3)
        assert len(item["outlines"]) == 1 and item["outlines"][0]["holes"] == []
        poly = np.asarray(item["outlines"][0]["polygon"])
        want = _analytic_outline(obj, truth)
        assert len(poly) == 4
        # every vertex within 1 mm of a distinct analytic corner
        dist = np.linalg.norm(poly[:, None, :] - want[None, :, :], axis=2)
        assert dist.min(axis=1).max() <= 1e-3 and len(set(dist.argmin(axis=1))) == 4, poly
        assert abs(item["outlines"][0]["area"]) == pytest.approx(
            np.prod(np.sort(obj.box.max - obj.box.min)[1:]), rel=1e-6)
        kinds = [m["kind"] for m in item["marks"]]
        assert kinds == ["cross", "label", "element_id"] and item["marks"][1]["text"] == obj.name
        np.testing.assert_allclose(item["marks"][0]["position"], want.mean(axis=0), atol=1e-3)
    # one goal serves all three, collision-free and with every outline inside the projector image
    assert len(d["goals"]) == 1
    g = d["goals"][0]
    assert g["items"] == [ob.guid for ob in truth.objects]
    P = truth.params
    c, s = math.cos(g["yaw"]), math.sin(g["yaw"])
    fp = np.asarray(cfg.raw["robot"]["footprint"], float)
    corners = np.column_stack([g["x"] + c * fp[:, 0] - s * fp[:, 1], g["y"] + s * fp[:, 0] + c * fp[:, 1]]) - o[:2]
    assert (corners > 0).all() and (corners[:, 0] < P.width).all() and (corners[:, 1] < P.depth).all(), corners
    assert g["z"] == pytest.approx(o[2], abs=1e-6)
    T_bp = np.asarray(g["T_bim_projector"])
    # the stand pose pitched about base y by the goal's pitch (docs/plan.md "Tilt")
    lo, hi = cfg.raw["robot"]["body_pitch_range_deg"]
    assert math.radians(lo) <= g["pitch"] <= math.radians(hi)
    cp, sp = math.cos(g["pitch"]), math.sin(g["pitch"])
    T_bim_base = np.array([[c, -s, 0, g["x"]], [s, c, 0, g["y"]], [0, 0, 1, g["z"]], [0, 0, 0, 1]]) @ np.array(
        [[cp, 0, sp, 0], [0, 1, 0, 0], [-sp, 0, cp, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(T_bp, T_bim_base @ cfg.T_base_projector, atol=1e-6)
    for item in d["items"]:
        poly = np.asarray(item["outlines"][0]["polygon"])
        uvz = _project(T_bp, cfg.projector.K, poly)
        assert (uvz[:, 2] > 0).all()
        assert (uvz[:, 0] >= 0).all() and (uvz[:, 0] <= 1920).all(), uvz
        assert (uvz[:, 1] >= 0).all() and (uvz[:, 1] <= 1080).all(), uvz
        lens = T_bp[:3, 3]
        assert np.linalg.norm(poly.mean(axis=0) - lens) <= cfg.max_distance
        n = np.asarray(item["bases"][0]["plane"]["normal"])
        view = lens - poly.mean(axis=0)
        assert math.degrees(math.acos(view @ n / np.linalg.norm(view))) <= 60.0
    # samples and why they were rejected
    sm = d["samples"]
    assert sm["count"] == len(sm["list"]) > 50 and sm["by_status"]["ok"] > 0 and sm["by_status"]["colliding"] > 0
    assert {s["status"] for s in sm["list"]} <= {"ok", "colliding", "out of view", "occluded", "too oblique", "too far"}
    free = [s for s in sm["list"] if s["status"] != "colliding"]
    assert all(set(s["objects"]) == set(g["items"]) for s in free)
    assert d["settings"]["libbimproj"]["grid_resolution"] == 0.5 and d["model"]["sha256"]
    # the site map and the picture
    m = bimproj.SiteMap.load(res.out_dir / "site.bpmap")
    assert m.site_id == d["site_id"] and len(m) == d["site_map"]["surfaces"]
    from PIL import Image

    img = Image.open(res.out_dir / "plan.png")
    assert img.size[0] > 100 and img.size[1] > 100


def test_lab_far_origin_gives_the_same_plan_shifted(lab_plans: Any) -> None:
    a, b = lab_plans["origin"][2].data, lab_plans["far"][2].data
    shift = np.asarray(FAR)
    ga, gb = a["goals"][0], b["goals"][0]
    assert gb["x"] - shift[0] == pytest.approx(ga["x"], abs=1e-6) and gb["y"] - shift[1] == pytest.approx(ga["y"], abs=1e-6)
    assert gb["yaw"] == pytest.approx(ga["yaw"], abs=1e-9)
    for ia, ib in zip(a["items"], b["items"], strict=True):
        np.testing.assert_allclose(np.asarray(ib["outlines"][0]["polygon"]) - shift, ia["outlines"][0]["polygon"], atol=1e-6)


def test_replanning_reads_the_caches(lab_plans: Any, pcache: Path, tmp_path: Path) -> None:
    path, truth, first = lab_plans["origin"]
    again = plan(PlanRequest(path, tmp_path / "again", date=truth.params.task_date, cache_dir=pcache))
    assert again.data["site_map"]["from_cache"] is True
    assert again.plan_id == first.plan_id  # content hash: same model, same selection, same plan
    for k in ("items", "goals", "site_id"):
        assert again.data[k] == first.data[k]


def test_lab_site_map_leaves_hidden_faces_out(lab_plans: Any, pcache: Path) -> None:
    from bimproj.planning import load_model

    path, truth, _ = lab_plans["origin"]
    b = build_site_map(load_model(path, cache_dir=pcache))
    P = truth.params
    # west and east walls butt against the south and north walls: their 4 end faces are hidden;
    # the south and north walls' ends are the building's outer corners and stay
    for k in ("west", "east"):
        ends = [s for s in b.surfaces if s.guid == truth.walls[k][0] and abs(s.normal[1]) > 0.99]
        assert ends == [], k
    for k in ("south", "north"):
        ends = [s for s in b.surfaces if s.guid == truth.walls[k][0] and abs(s.normal[0]) > 0.99
                and s.area == pytest.approx(P.wall_thickness * P.height, abs=1e-6)]  # not the door's reveals
        xs = sorted(round(float(s.rings[0][:, 0].mean()), 6) for s in ends)
        assert xs == [-P.wall_thickness, P.width + P.wall_thickness], (k, xs)
    # the floor slab's underside rests on the ground; its top (the floor) and the ceiling stay
    fl = [s for s in b.surfaces if s.guid == truth.floor[0]]
    assert not [s for s in fl if s.normal[2] < -0.99] and [s for s in fl if s.label == Label.FLOOR]
    assert len(b.hidden) == 5 and sum("rests on the ground" in why for _, why in b.hidden) == 1


# ------------------------------------------------------------------------------------ real models


def test_3rooms_air_terminals_on_the_ceiling_heaters_on_walls(shared_ifc: Path, pcache: Path, tmp_path: Path) -> None:
    import ifcopenshell

    path = shared_ifc / "3rooms_Heater_AirTerminal_Table_with_SB.ifc"
    f = ifcopenshell.open(str(path))
    terminals = [str(e.GlobalId) for e in f.by_type("IfcAirTerminal")]
    heaters = [str(e.GlobalId) for e in f.by_type("IfcSpaceHeater")]
    res = plan(PlanRequest(path, tmp_path / "p", guids=tuple(terminals + heaters), cache_dir=pcache))
    d = res.data
    assert d["outcome"] == "complete", d["rejected_objects"]
    by = {i["guid"]: i for i in d["items"]}
    for g in terminals:
        assert [b["label"] for b in by[g]["bases"]] == ["ceiling"] and by[g]["status"] == "ok"
        b = by[g]["bases"][0]
        assert b["plane"]["normal"][2] == pytest.approx(-1.0) and -b["plane"]["offset"] == pytest.approx(2.5, abs=1e-3)
        assert all(abs(p[2] - 2.5) < 1e-3 for p in by[g]["outlines"][0]["polygon"])
    for g in heaters:
        bases = by[g]["bases"]
        assert [b["label"] for b in bases] == ["wall"] and by[g]["status"] == "ok"
        # radiators hang on brackets: found by the standoff pass, with their real gap
        assert bases[0]["distance"] == pytest.approx(0.05, abs=2e-3)
    served = {gi for gl in d["goals"] for gi in gl["items"]}
    assert served == set(terminals + heaters)
    # one storey, one floor: the BASESLAB's top, not the ROOF slab the diffusers hang from
    base = next(s for s in f.by_type("IfcSlab") if s.PredefinedType == "BASESLAB")
    floors = {(i["floor"]["guid"], i["floor"]["source"], round(i["floor"]["z"], 6)) for i in d["items"]}
    assert floors == {(str(base.GlobalId), "slab", round(d["floor_z"], 6))} and len(d["floors"]) == 1
    assert {g["floor_z"] for g in d["goals"]} == {d["floor_z"]}
    from bimproj.planning.ifcmodel import load_model

    top = float(load_model(path, cache_dir=pcache).element(str(base.GlobalId)).bounds[1][2])
    assert d["floor_z"] == pytest.approx(top, abs=1e-9)


def test_generated_twin_of_3rooms_diffusers_on_the_roof_heaters_on_brackets(pcache: Path, tmp_path: Path) -> None:
    """What test_3rooms... checks on the shared model, on a generated one that always runs: ceiling
    diffusers hang from a ROOF slab, radiators stand 5 cm off their walls, and the one floor is the
    BASESLAB's top, not the roof the diffusers hang from."""
    path = tmp_path / "rooms.ifc"
    params = LabParams(slab_types=("BASESLAB", "ROOF"), ceiling_diffusers=((1.5, 3.5), (4.5, 1.5)),
                       heaters=(("west", 3.5, 0.05), ("north", 4.5, 0.05)))
    _, truth = generate_lab(path, params)
    guids = [truth.guids[k] for k in ("diffuser-1", "diffuser-2", "heater-1", "heater-2")]
    res = plan(PlanRequest(path, tmp_path / "p", guids=tuple(guids), cache_dir=pcache))
    d = res.data
    assert d["outcome"] == "complete", d["rejected_objects"]
    by = {i["guid"]: i for i in d["items"]}
    for g in guids[:2]:
        assert [b["label"] for b in by[g]["bases"]] == ["ceiling"] and by[g]["status"] == "ok"
        b = by[g]["bases"][0]
        assert b["guid"] == truth.ceiling[0]
        assert b["plane"]["normal"][2] == pytest.approx(-1.0) and -b["plane"]["offset"] == pytest.approx(3.0, abs=1e-3)
        assert all(abs(p[2] - 3.0) < 1e-3 for p in by[g]["outlines"][0]["polygon"])
    for g, wall in zip(guids[2:], ("west", "north"), strict=True):
        bases = by[g]["bases"]
        assert [b["label"] for b in bases] == ["wall"] and by[g]["status"] == "ok"
        assert bases[0]["guid"] == truth.walls[wall][0]
        assert bases[0]["distance"] == pytest.approx(0.05, abs=2e-3)  # across the bracket gap
    assert {gi for gl in d["goals"] for gi in gl["items"]} == set(guids)
    floors = {(i["floor"]["guid"], i["floor"]["source"], round(i["floor"]["z"], 6)) for i in d["items"]}
    assert floors == {(truth.floor[0], "slab", 0.0)} and len(d["floors"]) == 1
    assert {g["floor_z"] for g in d["goals"]} == {0.0}


def test_generated_twin_of_elektro_ifc2x3_outlets_without_walls(bin_dir: Path, tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """What test_elektro_outlets_have_no_base checks on the shared model, on a generated one: an
    IFC2X3 services model of outlets (IfcFlowTerminal typed IfcOutletType) and nothing to host them
    is refused with the no-base exit code, naming the objects and their type."""
    import ifcopenshell
    import ifcopenshell.api.aggregate
    import ifcopenshell.api.context
    import ifcopenshell.api.geometry
    import ifcopenshell.api.owner.settings
    import ifcopenshell.api.project
    import ifcopenshell.api.root
    import ifcopenshell.api.spatial
    import ifcopenshell.api.type
    import ifcopenshell.api.unit

    f = ifcopenshell.api.project.create_file(version="IFC2X3")
    # IFC2X3 requires an owner history on every rooted entity: an authoring user and application.
    org = f.createIfcOrganization(None, "bimproj")
    user = f.createIfcPersonAndOrganization(f.createIfcPerson(None, "Test", None), org)
    app = f.createIfcApplication(org, "1", "bimproj tests", "bimproj-tests")
    monkeypatch.setattr(ifcopenshell.api.owner.settings, "get_user", lambda _f: user)
    monkeypatch.setattr(ifcopenshell.api.owner.settings, "get_application", lambda _f: app)
    root = ifcopenshell.api.root
    project = root.create_entity(f, ifc_class="IfcProject", name="services")
    ifcopenshell.api.unit.assign_unit(f, units=[f.createIfcSIUnit(None, "LENGTHUNIT", "MILLI", "METRE")])
    body = ifcopenshell.api.context.add_context(f, context_type="Model")
    body = ifcopenshell.api.context.add_context(f, context_type="Model", context_identifier="Body",
                                                target_view="MODEL_VIEW", parent=body)
    site = root.create_entity(f, ifc_class="IfcSite", name="Site")
    building = root.create_entity(f, ifc_class="IfcBuilding", name="Building")
    storey = root.create_entity(f, ifc_class="IfcBuildingStorey", name="EG")
    ifcopenshell.api.aggregate.assign_object(f, products=[site], relating_object=project)
    ifcopenshell.api.aggregate.assign_object(f, products=[building], relating_object=site)
    ifcopenshell.api.aggregate.assign_object(f, products=[storey], relating_object=building)
    otype = root.create_entity(f, ifc_class="IfcOutletType", name="Steckdose", predefined_type="POWEROUTLET")
    outlets = []
    for i in range(3):
        e = root.create_entity(f, ifc_class="IfcFlowTerminal", name=f"Steckdose {i + 1}")
        axis = f.createIfcAxis2Placement3D(f.createIfcCartesianPoint([1000.0 * i, 0.0, 300.0]), None, None)
        e.ObjectPlacement = f.createIfcLocalPlacement(None, axis)
        rep = ifcopenshell.api.geometry.add_wall_representation(f, context=body, length=86.0, height=86.0, thickness=40.0)
        ifcopenshell.api.geometry.assign_representation(f, product=e, representation=rep)
        ifcopenshell.api.spatial.assign_container(f, products=[e], relating_structure=storey)
        outlets.append(e)
    ifcopenshell.api.type.assign_type(f, related_objects=outlets, relating_type=otype, should_map_representations=False)
    model = tmp_path / "services.ifc"
    f.write(str(model))
    args = [a for e in outlets for a in ("--guid", str(e.GlobalId))]
    r = cli(bin_dir, "plan", str(model), *args, "--out", str(tmp_path / "e"), cache=tmp_path / "cache")
    assert r.returncode == EXIT_NO_BASE, r.stderr
    line = one_error_line(r)
    assert "no base surface for any of the 3 selected object(s): the model has no candidate base element" in line
    assert str(outlets[0].GlobalId) in line and "IfcOutletType" in line


def test_inches_model_plans_the_day_in_metres(bin_dir: Path, shared_ifc: Path, pcache: Path, tmp_path: Path) -> None:
    model = shared_ifc / "construction_scheduling_task.ifc"
    # default robot: the partition line on the floor is out of view -> its own exit code, plan.json explains
    r = cli(bin_dir, "plan", str(model), "--date", "2010-09-21", "--out", str(tmp_path / "a"), cache=pcache)
    assert r.returncode == EXIT_NOT_SERVED, r.stderr
    line = one_error_line(r)
    assert "no collision-free stand pose serves any of the 1 object(s) (out of view: IfcWallStandardCase 'Wall #1' [" in line
    d = json.loads((tmp_path / "a" / "plan.json").read_text())
    assert d["rejected_objects"][0]["reason"] == "out of view" and d["rejected_objects"][0]["explanation"]
    # with the floor-layout example config the line is in view, but only from outside the four
    # walls, where there is no floor at the slab's height (the site lies 6 in lower): the stands
    # are on the slab (docs/plan.md "Stands are on the floor"), and from there the ends of the
    # line, under the walls crossing it, are hidden
    r = cli(bin_dir, "plan", str(model), "--date", "2010-09-21", "--out", str(tmp_path / "b"), "--config",
            str(ROOT / "config" / "examples" / "floor-layout.yaml"), cache=pcache)
    assert r.returncode == EXIT_NOT_SERVED, r.stderr
    d = json.loads((tmp_path / "b" / "plan.json").read_text())
    assert d["outcome"] == "none_served" and d["floors"][0]["stand_area_triangles"] > 0
    slab_lo, slab_hi = np.array([576, 240]) * 0.0254, np.array([864, 432]) * 0.0254  # Slab #1, xy [in]
    xy = np.array([[s["x"], s["y"]] for s in d["samples"]["list"]])
    assert len(xy) and (xy >= slab_lo - 1e-6).all() and (xy <= slab_hi + 1e-6).all()
    (item,) = d["items"]
    assert item["name"] == "Wall #1" and item["ifc_class"] == "IfcWallStandardCase"
    (base,) = item["bases"]
    assert base["label"] == "floor" and base["name"] == "Slab #1"
    assert base["plane"]["offset"] == pytest.approx(54 * 0.0254, abs=1e-6)  # slab top: 48 in + 6 in
    poly = np.asarray(item["outlines"][0]["polygon"])
    ext = np.sort(poly.max(axis=0)[:2] - poly.min(axis=0)[:2])
    assert ext[1] == pytest.approx(198 * 0.0254, abs=1e-3) and ext[0] == pytest.approx(6 * 0.0254, abs=1e-3)
    assert np.allclose(poly[:, 2], 54 * 0.0254, atol=1e-6) and d["floor_z"] == pytest.approx(54 * 0.0254, abs=1e-6)


def test_elektro_outlets_have_no_base(bin_dir: Path, shared_ifc: Path, pcache: Path, tmp_path: Path) -> None:
    import ifcopenshell
    import ifcopenshell.util.element as ue

    model = shared_ifc / "Elektro_080729.Ifc"
    f = ifcopenshell.open(str(model))
    outlets = [str(e.GlobalId) for e in f.by_type("IfcFlowTerminal") if e.Representation is not None
               and (t := ue.get_type(e)) is not None and t.is_a("IfcOutletType")][:3]
    args = [a for g in outlets for a in ("--guid", g)]
    r = cli(bin_dir, "plan", str(model), *args, "--out", str(tmp_path / "e"), cache=pcache)
    assert r.returncode == EXIT_NO_BASE, r.stderr
    line = one_error_line(r)
    assert "no base surface for any of the 3 selected object(s): the model has no candidate base element" in line
    assert outlets[0] in line and "IfcOutletType" in line


def test_fzk_haus_plan_writes_a_labelled_site_map(shared_ifc: Path, pcache: Path, tmp_path: Path) -> None:
    import ifcopenshell

    path = shared_ifc / "AC20-FZK-Haus.ifc"
    stair = str(ifcopenshell.open(str(path)).by_type("IfcStair")[0].GlobalId)
    # the stair's footprint lies on the ground slab: a floor target, beyond 60 deg of incidence from
    # any stand; floor bases take up to 80 deg (docs/plan.md "Tilt"), within the pitch range
    plan(PlanRequest(path, tmp_path / "fzk", guids=(stair,), cache_dir=pcache))
    d = json.loads((tmp_path / "fzk" / "plan.json").read_text())
    assert d["items"][0]["bases"][0]["label"] == "floor" and d["items"][0]["bases"][0]["name"] == "Bodenplatte"
    assert d["items"][0]["status"] == "ok" and not d["rejected_objects"]
    assert abs(d["goals"][0]["pitch"]) <= math.radians(20) + 1e-9
    m = bimproj.SiteMap.load(tmp_path / "fzk" / "site.bpmap")
    labels = {s.label for s in m}
    assert {Label.WALL, Label.FLOOR, Label.CEILING, Label.DOOR, Label.WINDOW, Label.SLAB} <= labels
    assert d["site_map"]["hidden_faces_removed"] > 0 and m.site_id == d["site_id"]


# ------------------------------------------------------------------------------------ bad input


def test_bad_input_one_line_and_exit_code(bin_dir: Path, lab_plans: Any, shared_ifc: Path, pcache: Path,
                                          tmp_path: Path) -> None:
    lab, truth, _ = lab_plans["origin"]
    out = str(tmp_path / "o")
    trunc = tmp_path / "truncated.ifc"
    trunc.write_bytes(lab.read_bytes()[:3000])
    text = tmp_path / "notes.ifc"
    text.write_text("this is not a model\n")
    huge = tmp_path / "huge.yaml"
    huge.write_text("robot:\n  footprint: [[4, 3], [-4, 3], [-4, -3], [4, -3]]\n")
    cases = [
        (["plan", str(tmp_path / "missing.ifc"), "--date", "2026-12-14"], EXIT_MODEL_MISSING, "no such file"),
        (["plan", str(trunc), "--date", "2026-12-14"], EXIT_MODEL_FORMAT, "truncated IFC file"),
        (["plan", str(text), "--date", "2026-12-14"], EXIT_MODEL_FORMAT, "not an IFC file"),
        (["plan", str(lab), "--date", "2027-01-01"], EXIT_SELECTION, "no task is active on 2027-01-01 (tasks span"),
        (["plan", str(lab), "--guid", "0000000000000000000000"], EXIT_SELECTION, "no product has GlobalId"),
        (["plan", str(lab), "--task", "Paint"], EXIT_SELECTION, "no task named 'Paint'"),
        (["plan", str(lab), "--date", "2026-12-14", "--config", str(huge)], EXIT_NO_POSE,
         "the robot footprint fits nowhere: all"),
        (["plan", str(lab), "--date", "14.12.2026"], EXIT_USAGE, "is not a date"),
        (["plan", str(lab)], EXIT_USAGE, "plan needs --date, --task or --guid"),
        (["publish", str(tmp_path / "nothing-here")], EXIT_MODEL_MISSING, "no plan.json"),
    ]
    for args, code, text_part in cases:
        if args[0] == "plan" and "--out" not in args:
            args = [*args, "--out", out]
        r = cli(bin_dir, *args, cache=pcache)
        assert r.returncode == code, (args, r.returncode, r.stderr)
        if code == EXIT_USAGE and "not a date" in text_part:
            assert text_part in r.stderr and "Traceback" not in r.stderr
            continue
        assert text_part in one_error_line(r), (args, r.stderr)


def test_cli_plan_lab_summary(bin_dir: Path, lab_plans: Any, pcache: Path, tmp_path: Path) -> None:
    lab, truth, res = lab_plans["origin"]
    r = cli(bin_dir, "plan", str(lab), "--date", truth.params.task_date.isoformat(), "--out", str(tmp_path / "c"),
            cache=pcache)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    s = json.loads(r.stdout)
    assert s["plan_id"] == res.plan_id and s["outcome"] == "complete" and len(s["goals"]) == 1
    for f in ("plan.json", "site.bpmap", "plan.png"):
        assert (tmp_path / "c" / f).is_file()


# ------------------------------------------------------------------------------------ partial plans

EXIT_INCOMPLETE_STRICT = 9


# A layout object no stand can serve, the rest of the lab as it is: the grille hung so high that it
# runs 5 cm into the ceiling slab (a clash as authoring tools let it be drawn), "occluded" from
# every stand. (The lab's door was this object until doors and windows in openings were laid out
# on their wall's face: docs/plan.md "Objects in openings".)
_CLASHING_GRILLE_Z = 2.9


@pytest.fixture(scope="module")
def lab_clash(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, LabTruth, str]:
    path = tmp_path_factory.mktemp("lab-clash") / "lab-clash.ifc"
    _, truth = generate_lab(path, LabParams(grille_z=_CLASHING_GRILLE_Z))
    (grille,) = [o.guid for o in truth.objects if o.name == "Grille"]
    return path, truth, grille


def test_partial_plan_is_written_and_publishable(bin_dir: Path, lab_clash: Any, pcache: Path, tmp_path: Path) -> None:
    from bimproj.planning.publish import load_plan_dir, plan_message

    lab, truth, grille = lab_clash
    args = ["plan", str(lab), "--date", truth.params.task_date.isoformat(), "--no-png"]
    r = cli(bin_dir, *args, "--out", str(tmp_path / "p"), cache=pcache)
    assert r.returncode == EXIT_PARTIAL == 11, r.stderr
    (line,) = r.stderr.strip().splitlines()
    d = json.loads((tmp_path / "p" / "plan.json").read_text())
    n_goals = len(d["goals"])
    assert n_goals >= 1
    assert line == (f"bimproj: partial plan: 1 of 3 object(s) not served ({grille}: occluded); "
                    f"the {n_goals} goal(s) serve the rest")
    assert d["outcome"] == "partial" and d["strict"] is False
    assert [(o["guid"], o["reason"]) for o in d["rejected_objects"]] == [(grille, "occluded")]
    assert d["rejected_objects"][0]["explanation"]
    served = sorted(g for gl in d["goals"] for g in gl["items"])
    assert served == sorted(o.guid for o in truth.objects if o.guid != grille)  # the two sockets
    assert {(g["storey"], g["floor_z"]) for g in d["goals"]} == {("Lab floor", 0.0)}
    data, _site = load_plan_dir(tmp_path / "p")  # publish's own checks accept it
    assert plan_message(data).num_goals == n_goals
    # --strict: all or nothing — the plan is written for diagnosis, exit 9, and publish refuses it
    r = cli(bin_dir, *args, "--out", str(tmp_path / "s"), "--strict", cache=pcache)
    assert r.returncode == EXIT_INCOMPLETE_STRICT, r.stderr
    assert f"plan incomplete (--strict): 1 of 3 object(s) not served ({grille}: occluded)" in one_error_line(r)
    assert json.loads((tmp_path / "s" / "plan.json").read_text())["strict"] is True
    r = cli(bin_dir, "publish", str(tmp_path / "s"))
    assert r.returncode == EXIT_MODEL_MISSING
    assert "planned with --strict and incomplete (1 object(s) not served): nothing to publish" in one_error_line(r)


def test_complete_plan_is_the_same_with_strict(bin_dir: Path, lab_plans: Any, pcache: Path, tmp_path: Path) -> None:
    lab, truth, _ = lab_plans["origin"]
    r = cli(bin_dir, "plan", str(lab), "--date", truth.params.task_date.isoformat(), "--strict", "--no-png",
            "--out", str(tmp_path / "c"), cache=pcache)
    assert r.returncode == 0 and r.stderr == "", r.stderr


def test_partial_plan_runs_in_the_sim(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    """The lab scenario with the clashing grille: the sim plans (exit 11), runs the goal that serves
    the two sockets end to end, and reports the grille as not served."""
    sc = tmp_path / "lab-partial.yaml"
    text = (ROOT / "config" / "scenarios" / "lab.yaml").read_text()
    assert "\n  generate: lab\n" in text
    sc.write_text(text.replace("\n  generate: lab\n",
                               f"\n  generate: lab\n  params: {{grille_z: {_CLASHING_GRILLE_Z}}}\n"))
    r = subprocess.run([str(bin_dir / "bimproj-sim"), "run", str(sc), "--out", str(tmp_path / "run"),
                        "--daemon", str(bin_dir / "bimprojd")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rep = json.loads((tmp_path / "run" / "report.json").read_text())
    m = rep["mission"]
    assert m["plan_exit"] == EXIT_PARTIAL
    (ns,) = m["not_served"]
    assert ns["reason"] in ("occluded", "too oblique", "out of view"), ns
    assert len(m["goals"]) >= 1 and {o["result"] for o in m["outcomes"].values()} == {"projected"}


def test_errors_name_the_setting_not_the_status(bin_dir: Path, lab_plans: Any, pcache: Path, tmp_path: Path) -> None:
    lab, truth, _ = lab_plans["origin"]
    statuses = [bimproj._native.status_str(i).decode() for i in range(1, 13)]
    cases = [
        ("search:\n  grid_resolution: 0.02\n  max_samples: 1000\n", EXIT_USAGE,
         "search.grid_resolution = 0.02 m: on storey 'Lab floor', floor z = 0.000 m: goal grid would have"),
        ("search:\n  grid_resolution: -1\n", EXIT_USAGE, "planner config: search.grid_resolution = -1: "),
        ("robot:\n  clearance: 0.7\n", EXIT_USAGE, "planner config: robot.clearance = 0.7: robot_clearance must be below robot_height"),
        ("robot:\n  footprint: [[0, 0], [1, 0], [0.5, 0.1], [1, 1], [0, 1]]\n", EXIT_USAGE,
         "planner config: robot.footprint / projector_mount / st-1080p: footprint must be convex"),
        ("floors:\n  stack_gap: -0.1\n", EXIT_USAGE, "floors.stack_gap: must be >= 0.0"),
    ]
    for i, (yaml_text, code, want) in enumerate(cases):
        cfg = tmp_path / f"c{i}.yaml"
        cfg.write_text(yaml_text)
        out = tmp_path / f"o{i}"
        r = cli(bin_dir, "plan", str(lab), "--date", truth.params.task_date.isoformat(), "--config", str(cfg),
                "--out", str(out), cache=pcache)
        assert r.returncode == code, (yaml_text, r.stderr)
        line = one_error_line(r)
        assert want in line, (yaml_text, line)
        assert not any(f"{st}:" in line for st in statuses), line  # no C-API status text
        assert not out.exists()  # bad input changes nothing


# ------------------------------------------------------------------------------------ publish


def _in_netns(netns: str, code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                          capture_output=True, text=True, timeout=120, env=dict(os.environ))


def test_publish_to_a_subscriber(netns: str, bin_dir: Path, lab_plans: Any) -> None:
    d = lab_plans["far"][2].out_dir
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _publish_rig as r; from pathlib import Path; "
            f"r.scenario_subscriber(Path({str(bin_dir)!r}), Path({str(d)!r}))")
    r = _in_netns(netns, code)
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"


def test_publish_is_accepted_by_bimprojd(netns: str, bin_dir: Path, lab_plans: Any, tmp_path: Path) -> None:
    d = lab_plans["far"][2].out_dir
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _publish_rig as r; from pathlib import Path; "
            f"r.scenario_daemon_acks(Path({str(bin_dir)!r}), Path({str(d)!r}), Path({str(tmp_path)!r}))")
    r = _in_netns(netns, code)
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"


def test_publish_message_sizes_and_mesh_policy(lab_plans: Any, shared_ifc: Path, pcache: Path, tmp_path: Path) -> None:
    from bimproj.planning.publish import Publisher, PublishOptions

    d = lab_plans["origin"][2].out_dir
    p = Publisher(PublishOptions(d, lcm_url="memq://"))
    assert p.mesh == "included" and p.site_msg.mesh.num_triangles > 0 and p.site_bytes < 64 << 10
    p = Publisher(PublishOptions(d, lcm_url="memq://", max_mesh_bytes=p.site_bytes - 1))
    assert p.mesh.startswith("omitted: ") and p.site_msg.mesh.num_triangles == 0 and p.site_msg.num_surfaces > 0
    p = Publisher(PublishOptions(d, lcm_url="memq://", no_mesh=True))
    assert p.mesh == "omitted (--no-mesh)" and p.site_msg.num_elements == 0
