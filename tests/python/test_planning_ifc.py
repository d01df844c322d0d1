# SPDX-License-Identifier: Apache-2.0
"""Planning host, IFC side: import, tessellation cache, 4D schedule, lab model, site-map extraction.

Tessellations are made once per session (a session-scoped cache directory), so the suite stays
fast: the FZK-Haus takes a few seconds, everything else well under one.
"""

from __future__ import annotations

import datetime as dt
import json
import subprocess
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import bimproj
import numpy as np
import pytest
from bimproj import Label
from bimproj.planning import (
    ModelFormatError,
    ModelNotFoundError,
    NoTasksOnDateError,
    PlanningError,
    UnknownGuidError,
    UnknownTaskError,
    load_model,
    open_ifc,
)
from bimproj.planning.errors import EXIT_MODEL_FORMAT, EXIT_MODEL_MISSING, EXIT_SELECTION
from bimproj.planning.ifcmodel import IfcModel
from bimproj.planning.labmodel import LabParams, LabTruth, generate_lab
from bimproj.planning.schedule import read_schedule
from bimproj.planning.sitemap_build import SiteMapBuild, build_site_map

FAR = (500000.0, 5300000.0, 250.0)  # a georeferenced-looking origin (UTM-like easting/northing)


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("tess-cache")


@pytest.fixture(scope="session")
def lab(tmp_path_factory: pytest.TempPathFactory, cache_dir: Path) -> dict[str, tuple[Path, LabTruth, IfcModel, SiteMapBuild]]:
    out = {}
    d = tmp_path_factory.mktemp("lab")
    for key, origin in (("origin", (0.0, 0.0, 0.0)), ("far", FAR)):
        path = d / f"lab-{key}.ifc"
        _, truth = generate_lab(path, LabParams(origin=origin))
        model = load_model(path, cache_dir=cache_dir)
        out[key] = (path, truth, model, build_site_map(model))
    return out


@pytest.fixture(scope="session")
def real(shared_ifc: Path, cache_dir: Path) -> Any:
    models: dict[str, IfcModel] = {}

    def get(name: str) -> IfcModel:
        if name not in models:
            models[name] = load_model(shared_ifc / name, cache_dir=cache_dir)
        return models[name]

    return get


def _close(a: Any, b: Any, tol: float = 1e-3) -> bool:
    return bool(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))) <= tol)


# ------------------------------------------------------------------------------------ lab model


@pytest.mark.parametrize("key", ["origin", "far"])
def test_lab_elements_match_analytic_boxes(lab: Any, key: str) -> None:
    _, truth, model, _ = lab[key]
    assert model.schema == "IFC4" and model.unit_scale == 1.0
    for ob in truth.objects:
        e = model.element(ob.guid)
        assert e.ifc_class == ob.ifc_class and e.storey == "Lab floor"
        lo, hi = e.bounds
        assert _close(lo, ob.box.min, 1e-6) and _close(hi, ob.box.max, 1e-6), ob.name
        assert e.vertices.dtype == np.float64 and e.triangles.dtype == np.uint32
        assert e.triangles.shape[1] == 3 and e.triangles.max() < len(e.vertices)
    sockets = [model.element(o.guid) for o in truth.objects if o.ifc_class == "IfcOutlet"]
    assert {(e.type_class, e.type_name) for e in sockets} == {("IfcOutletType", "Socket 2-pole")}
    for name, (guid, box, _) in truth.walls.items():
        lo, hi = model.element(guid).bounds
        assert _close(lo, box.min, 1e-6) and _close(hi, box.max, 1e-6), name
    # the objects' back faces lie exactly on the inner face of their (perpendicular) walls
    for ob in truth.objects:
        n, off = ob.base_plane.normal, ob.base_plane.offset
        d = model.element(ob.guid).vertices @ n - off
        assert d.min() == pytest.approx(0.0, abs=1e-6) and d.max() > 0.0
    assert abs(float(truth.walls["north"][2].normal @ truth.walls["east"][2].normal)) < 1e-12


def test_lab_far_origin_is_the_same_model_shifted(lab: Any) -> None:
    _, t0, m0, _ = lab["origin"]
    _, t1, m1, _ = lab["far"]
    shift = np.asarray(FAR)
    assert m1.storeys[0].elevation == pytest.approx(FAR[2])
    for e0 in m0:
        e1 = m1.element(e0.guid)
        a = np.unique(np.round(e0.vertices + shift, 6), axis=0)
        b = np.unique(np.round(e1.vertices, 6), axis=0)
        assert a.shape == b.shape and _close(a, b, 1e-6), e0.name


def _surfaces_of(b: SiteMapBuild, guid: str) -> list[Any]:
    return [s for s in b.surfaces if s.guid == guid]


@pytest.mark.parametrize("key", ["origin", "far"])
def test_lab_site_map_labels_every_surface(lab: Any, key: str) -> None:
    _, truth, model, b = lab[key]
    o = truth.origin
    p = truth.params
    want_label = {"IfcWall": Label.WALL, "IfcDoor": Label.DOOR, "IfcWindow": Label.WINDOW}
    for s in b.surfaces:
        if s.ifc_class in want_label:
            assert s.label == want_label[s.ifc_class], s
        else:
            assert s.ifc_class == "IfcSlab" and s.label in (Label.FLOOR, Label.CEILING, Label.SLAB), s
    assert not [s for s in b.surfaces if s.label == Label.OTHER]
    assert b.labels()["floor"] == 1 and b.labels()["ceiling"] == 1
    # each wall's inner face, with its analytic plane, to 1 mm
    for name, (guid, _, plane) in truth.walls.items():
        faces = [s for s in _surfaces_of(b, guid) if s.normal @ plane.normal > 0.9999]
        assert len(faces) == 1, name
        assert faces[0].offset == pytest.approx(plane.offset, abs=1e-3)
    # floor: the floor slab's top at the storey level; ceiling: the upper slab's underside
    fl = [s for s in _surfaces_of(b, truth.floor[0]) if s.label == Label.FLOOR]
    assert len(fl) == 1 and fl[0].normal[2] > 0.9999 and fl[0].offset == pytest.approx(o[2], abs=1e-3)
    ce = [s for s in _surfaces_of(b, truth.ceiling[0]) if s.label == Label.CEILING]
    assert len(ce) == 1 and ce[0].normal[2] < -0.9999 and -ce[0].offset == pytest.approx(o[2] + p.height, abs=1e-3)
    # the window leaves a hole in the west wall's inner face: its ring is the window's rectangle
    west = [s for s in _surfaces_of(b, truth.walls["west"][0]) if s.normal[0] > 0.9999][0]
    assert len(west.rings) == 2
    hole = west.rings[1]
    wlo, whi = truth.window[1].min, truth.window[1].max
    assert _close(hole[:, 1:].min(axis=0), wlo[1:], 1e-3) and _close(hole[:, 1:].max(axis=0), whi[1:], 1e-3)
    assert west.area == pytest.approx(p.depth * p.height - p.window_size[0] * p.window_size[1], abs=1e-4)
    # the door cuts a notch into the south wall's inner face (one ring, less area)
    south = [s for s in _surfaces_of(b, truth.walls["south"][0]) if s.normal[1] > 0.9999][0]
    assert len(south.rings) == 1
    assert south.area == pytest.approx((p.width + 2 * p.wall_thickness) * p.height - p.door_size[0] * p.door_size[1], abs=1e-4)
    assert len(_surfaces_of(b, truth.door[0])) == 2 and len(_surfaces_of(b, truth.window[0])) == 2
    # the map holds the same surfaces, and the mesh names its elements
    m = b.site_map
    assert len(m) == len(b.surfaces)
    mesh = m.mesh()
    assert set(mesh.element_guids) == {e.guid for e in b.elements}
    assert mesh.triangle_element is not None and mesh.triangles.shape[0] == sum(len(e.triangles) for e in b.elements)
    assert {truth.objects[0].guid, truth.objects[2].guid}.isdisjoint(mesh.element_guids)  # not structural


def test_lab_site_map_round_trip(lab: Any, tmp_path: Path) -> None:
    _, truth, _, b = lab["far"]
    path = tmp_path / "lab.bpmap"
    b.site_map.save(path)
    m = bimproj.SiteMap.load(path)
    assert m.site_id == b.site_map.site_id and len(m) == len(b.surfaces)
    back = truth.objects[2].box  # the grille's back face lies on the east wall
    s, dist = m.nearest([back.max[0], *(back.min[1:] + back.max[1:]) / 2], labels=[Label.WALL])
    assert s.guid == truth.walls["east"][0] and dist == pytest.approx(0.0, abs=1e-6)


def test_lab_task_on_its_date_gives_the_three_objects(lab: Any) -> None:
    path, truth, model, _ = lab["far"]
    s = read_schedule(model.file)
    sel = s.select(truth.params.task_date)
    assert [t.guid for t in sel.tasks] == [truth.task_guid]
    assert sorted(p.guid for p in sel.products) == sorted(o.guid for o in truth.objects)
    classes = Counter(p.ifc_class for p in sel.products)
    assert classes == {"IfcOutlet": 2, "IfcAirTerminal": 1}
    # the summary task has no dates of its own: it spans its children
    summary = s.tasks[s.tasks[truth.task_guid].parent]
    assert summary.date_source == "children" and summary.is_summary
    assert summary.start == dt.datetime(2026, 12, 14, 8) and summary.finish == dt.datetime(2026, 12, 15, 16)
    assert {t.guid for t in s.tasks_active_on(dt.date(2026, 12, 14))} == {summary.guid, truth.task_guid}
    nxt = s.select(truth.params.task_date + dt.timedelta(days=1))
    assert [p.guid for p in nxt.products] == [truth.ceiling[0]]
    assert s.tasks[truth.ceiling_task_guid].date_source == "early"
    with pytest.raises(NoTasksOnDateError, match="no task is active on 2026-12-13 .tasks span 2026-12-14..2026-12-15"):
        s.select(dt.date(2026, 12, 13))
    # by name: the summary brings every product below it
    assert len(s.select(task_names=["Fit-out"]).products) == 4
    with pytest.raises(UnknownTaskError):
        s.select(task_names=["Paint"])
    assert [p.guid for p in s.select(guids=[truth.door[0]]).products] == [truth.door[0]]
    with pytest.raises(UnknownGuidError):
        s.select(guids=["0000000000000000000000"])
    with pytest.raises(UnknownGuidError, match="is an IfcTask, not a product"):
        s.select(guids=[truth.task_guid])


def test_lab_parameters_vary_the_model(tmp_path: Path) -> None:
    p = LabParams(width=4.0, depth=3.5, height=2.6, sockets_x=(0.5, 3.5), task_date=dt.date(2027, 1, 5))
    _, truth = generate_lab(tmp_path / "small.ifc", p)
    model = load_model(tmp_path / "small.ifc")
    assert _close(model.element(truth.walls["east"][0]).bounds[0], [4.0, 0.0, 0.0], 1e-9)
    assert read_schedule(model.file).select(dt.date(2027, 1, 5)).products
    with pytest.raises(ValueError):
        generate_lab(None, LabParams(width=0.0))


# ------------------------------------------------------------------------------------ cache


@pytest.mark.parametrize("variant", ["lab", "rooms", "storeys", "in_space"])
def test_bulk_metadata_is_element_meta(variant: str, tmp_path: Path) -> None:
    """MetaReader (the relations read once, by type) answers what element_meta (IfcOpenShell's
    per-element lookups) does for every product, and finds each space's storey as _storey_of."""
    import ifcopenshell
    from bimproj.planning.ifcmodel import MetaReader, _storey_of, element_meta
    from bimproj.planning.storeymodel import StoreyParams, generate_storeys

    path = tmp_path / f"{variant}.ifc"
    if variant == "lab":
        generate_lab(path, LabParams())  # a door and a window in openings, typed sockets
    elif variant == "rooms":
        generate_lab(path, LabParams(slab_types=("BASESLAB", "ROOF"), ceiling_diffusers=((1.5, 3.5),),
                                     heaters=(("west", 3.5, 0.05),)))
    else:
        generate_storeys(path, StoreyParams(storeys=3, items_in_space=variant == "in_space", suspended_ceiling=True,
                                            name=variant))
    f = ifcopenshell.open(str(path))
    r = MetaReader(f)
    products = f.by_type("IfcProduct")
    got = [r.meta(p) for p in products]
    assert got == [element_meta(p) for p in products]
    if variant == "in_space":
        assert any(m["space_guid"] for m in got)  # the case the container's space is for
    spaces = f.by_type("IfcSpace")
    assert [r.storey_of(s) for s in spaces] == [_storey_of(s) for s in spaces]
    assert variant in ("lab", "rooms") or all(r.storey_of(s) is not None for s in spaces)


def test_bulk_metadata_of_the_shared_models(shared_ifc: Path) -> None:
    """The same on the shared real models: IFC2X3 among them, where a port listed in a
    containment has no ContainedInStructure, and typed and aggregated elements."""
    import ifcopenshell
    from bimproj.planning.ifcmodel import MetaReader, element_meta

    for name in ("AC20-FZK-Haus.ifc", "3rooms_Heater_AirTerminal_Table_with_SB.ifc", "Elektro_080729.Ifc"):
        f = ifcopenshell.open(str(shared_ifc / name))
        r = MetaReader(f)
        products = f.by_type("IfcProduct")
        assert [r.meta(p) for p in products] == [element_meta(p) for p in products], name


def test_tessellation_cache_is_reused_and_keyed_by_content(tmp_path: Path) -> None:
    path = tmp_path / "lab.ifc"
    generate_lab(path)
    cache = tmp_path / "cache"
    m1 = load_model(path, cache_dir=cache)
    assert not m1.from_cache and len(list(cache.glob("*.npz"))) == 1 and len(list(cache.glob("*.json"))) == 1
    m2 = load_model(path, cache_dir=cache)
    assert m2.from_cache and m2.sha256 == m1.sha256 and len(m2) == len(m1)
    for a in m1:
        b = m2.element(a.guid)
        assert a.meta() == b.meta()
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
    assert m2.file.schema == "IFC4"  # opened lazily when needed
    generate_lab(path, LabParams(width=7.0))  # new content -> new key -> tessellated again
    m3 = load_model(path, cache_dir=cache)
    assert not m3.from_cache and len(list(cache.glob("*.npz"))) == 2
    # a corrupt cache entry is ignored, not trusted
    for f in cache.glob("*.npz"):
        f.write_bytes(b"garbage")
    assert not load_model(path, cache_dir=cache).from_cache


def test_spaces_tessellated_on_demand_and_cached(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The element pass leaves the IfcSpaces out (as the bench's iterator peer does); a plan's
    spaces are tessellated when asked for, the same meshes one by one as in an iterator pass,
    kept beside the tessellation, and read back from there without parsing the file."""
    import ifcopenshell
    from bimproj.planning import ifcmodel
    from bimproj.planning.storeymodel import StoreyParams, generate_storeys

    path = tmp_path / "st.ifc"
    _, truth = generate_storeys(path, StoreyParams(storeys=3, items_in_space=True, name="lazy"))
    cache = tmp_path / "cache"
    m1 = load_model(path, cache_dir=cache)
    assert len(m1.space_refs) == 3 and not list(cache.glob("*.spaces.npz"))
    assert {r["storey_guid"] for r in m1.space_refs} == set(truth.storey_guids)
    one = m1.spaces_of([truth.storey_guids[1]])
    assert [sp.storey_guid for sp in one] == [truth.storey_guids[1]] and len(list(cache.glob("*.spaces.npz"))) == 1
    f = ifcopenshell.open(str(path))
    settings = ifcmodel.TessellationSettings()
    by_one = ifcmodel.tessellate_spaces(f, settings)
    monkeypatch.setattr(ifcmodel, "SPACES_ONE_BY_ONE", 0)
    by_iter = ifcmodel.tessellate_spaces(f, settings)
    assert [sp.meta() for sp in by_one] == [sp.meta() for sp in by_iter] == m1.space_refs
    for a, b in zip(by_one, by_iter, strict=True):
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
    assert np.array_equal(one[0].vertices, next(sp for sp in by_one if sp.guid == one[0].guid).vertices)
    m2 = load_model(path, cache_dir=cache)
    again = m2.spaces_of([truth.storey_guids[1]])
    assert m2._file is None  # from the cache: not parsed
    assert [sp.guid for sp in again] == [sp.guid for sp in one]
    assert np.array_equal(again[0].vertices, one[0].vertices) and np.array_equal(again[0].triangles, one[0].triangles)
    assert [sp.meta() for sp in m2.spaces] == m1.space_refs  # the rest on demand (the file parsed now)
    assert len(load_model(path, cache_dir=cache).spaces_of(None)) == 3 and m2._file is not None


# ------------------------------------------------------------------------------------ real models


def test_fzk_haus_site_map(real: Any) -> None:
    model = real("AC20-FZK-Haus.ifc")
    assert model.schema == "IFC4" and [s.name for s in model.storeys] == ["Erdgeschoss", "Dachgeschoss"]
    b = build_site_map(model)
    labels = b.labels()
    for lab_name in ("wall", "floor", "ceiling", "door", "window", "slab"):
        assert labels.get(lab_name, 0) > 0, (lab_name, labels)
    by_class: dict[str, set[str]] = defaultdict(set)
    for s in b.surfaces:
        by_class[s.ifc_class].add(s.guid)
        assert s.area >= 0.2 and abs(np.linalg.norm(s.normal) - 1) < 1e-9
    assert by_class["IfcWallStandardCase"] == {e.guid for e in model.of_class("IfcWall")}  # all 13 walls
    assert len(by_class["IfcDoor"]) == 5
    assert len(by_class["IfcWindow"]) >= 9  # two small windows have no face >= 0.2 m^2
    # floors at the two storey levels (0 m and 2.7 m), a ceiling under the upper floor
    floors = sorted(round(s.offset, 3) for s in b.surfaces if s.label == Label.FLOOR)
    assert floors == [0.0, 2.7]
    assert [round(-s.offset, 3) for s in b.surfaces if s.label == Label.CEILING] == [2.5]
    # windows are holes in their walls: some wall face has inner rings
    assert any(len(s.rings) > 1 for s in b.surfaces if s.label == Label.WALL)


def test_3rooms_air_terminals_and_heaters_by_guid(real: Any) -> None:
    model = real("3rooms_Heater_AirTerminal_Table_with_SB.ifc")
    f = model.file
    guids = [str(e.GlobalId) for e in f.by_type("IfcAirTerminal")] + [str(e.GlobalId) for e in f.by_type("IfcSpaceHeater")]
    assert len(guids) == 4
    sel = read_schedule(f).select(guids=guids)
    assert Counter(p.ifc_class for p in sel.products) == {"IfcAirTerminal": 2, "IfcSpaceHeater": 2}
    for g in guids:
        e = model.element(g)
        lo, hi = e.bounds
        if e.ifc_class == "IfcAirTerminal":
            assert hi[2] == pytest.approx(2.5, abs=1e-3)  # ceiling diffusers
        else:
            assert 0.0 < lo[2] < hi[2] < 1.5  # on walls
    b = build_site_map(model)
    assert b.labels().get("ceiling", 0) >= 1 and b.labels().get("wall", 0) > 0


def test_inches_schedule_dates_and_metre_coordinates(real: Any) -> None:
    import ifcopenshell.util.placement as up

    model = real("construction_scheduling_task.ifc")
    assert model.unit_scale == pytest.approx(0.0254)
    s = read_schedule(model.file)
    assert len(s) == 8 and s.span() == (dt.date(2010, 9, 20), dt.date(2010, 9, 24))
    days = {t.name: (t.start.date(), t.finish.date()) for t in s.tasks.values() if t.start and t.finish}
    for k in range(1, 5):
        assert days[f"Wall #{k}"] == (dt.date(2010, 9, 20 + k),) * 2
    sel = s.select(dt.date(2010, 9, 21))
    assert [t.name for t in sel.tasks] == ["Wall #1"]
    assert [(p.ifc_class, p.name) for p in sel.products] == [("IfcWallStandardCase", "Wall #1")]
    wall = model.element(sel.products[0].guid)
    lo, hi = wall.bounds
    # body: 198 x 6 in profile extruded 120 in from its placement (54 in: on the 6 in slab at 48 in)
    place = up.get_local_placement(model.file.by_guid(wall.guid).ObjectPlacement)[:3, 3] * 0.0254
    assert hi[2] - lo[2] == pytest.approx(120 * 0.0254, abs=1e-6)
    assert lo[2] == pytest.approx(place[2], abs=1e-6) and lo[2] == pytest.approx(54 * 0.0254, abs=1e-6)
    assert max(hi[:2] - lo[:2]) == pytest.approx(198 * 0.0254, abs=1e-6)
    assert min(hi[:2] - lo[:2]) == pytest.approx(6 * 0.0254, abs=1e-6)
    assert model.storeys[0].elevation == pytest.approx(48 * 0.0254)


def test_elektro_ifc2x3_outlets_and_no_walls(real: Any) -> None:
    model = real("Elektro_080729.Ifc")
    assert model.schema == "IFC2X3"
    outlets = [e for e in model if e.type_class == "IfcOutletType"]
    in_file = [e for e in model.file.by_type("IfcFlowTerminal") if e.Representation is not None
               and (t := __import__("ifcopenshell.util.element").util.element.get_type(e)) is not None
               and t.is_a("IfcOutletType")]
    assert len(outlets) == len(in_file) >= 90
    assert all(e.ifc_class == "IfcFlowTerminal" and e.storey for e in outlets)
    b = build_site_map(model)
    assert b.labels().get("wall", 0) == 0 and not b.elements  # nothing to host them


# ------------------------------------------------------------------------------------ bad input


def _bad_files(tmp: Path, shared_ifc: Path) -> dict[str, Path]:
    trunc = tmp / "truncated.ifc"
    trunc.write_bytes((shared_ifc / "construction_scheduling_task.ifc").read_bytes()[:6000])
    text = tmp / "notes.ifc"
    text.write_text("this is not a model\n")
    broken = tmp / "broken.ifc"  # header and trailer, garbage between
    broken.write_text("ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('NOT_A_SCHEMA'));\nENDSEC;\nDATA;\n#1=FOO(;\nENDSEC;\nEND-ISO-10303-21;\n")
    return {"truncated": trunc, "text": text, "broken": broken}


def test_bad_model_files_raise_clear_errors(tmp_path: Path, shared_ifc: Path) -> None:
    with pytest.raises(ModelNotFoundError, match="no such file"):
        open_ifc(tmp_path / "missing.ifc")
    with pytest.raises(ModelNotFoundError, match="not a regular file"):
        load_model(tmp_path)
    bad = _bad_files(tmp_path, shared_ifc)
    with pytest.raises(ModelFormatError, match="truncated IFC file"):
        load_model(bad["truncated"])
    with pytest.raises(ModelFormatError, match="not an IFC file"):
        open_ifc(bad["text"])
    with pytest.raises(ModelFormatError):
        open_ifc(bad["broken"])
    for cls in (ModelNotFoundError, ModelFormatError, NoTasksOnDateError, UnknownGuidError):
        assert issubclass(cls, PlanningError) and issubclass(cls, bimproj.BimprojError)


def _cli(bin_dir: Path, *args: str, cache: Path) -> subprocess.CompletedProcess[str]:
    import os

    env = dict(os.environ, BIMPROJ_CACHE_DIR=str(cache))
    return subprocess.run([str(bin_dir / "bimproj"), *args], capture_output=True, text=True, timeout=120, env=env)


def test_cli_tasks_and_errors(bin_dir: Path, shared_ifc: Path, tmp_path: Path, cache_dir: Path) -> None:
    sched = str(shared_ifc / "construction_scheduling_task.ifc")
    r = _cli(bin_dir, "tasks", sched, "--json", cache=cache_dir)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert len(data["tasks"]) == 8 and len(data["schedules"]) >= 1
    walls = {t["name"]: t for t in data["tasks"]}
    assert walls["Wall #1"]["start"].startswith("2010-09-21") and walls["Wall #1"]["products"][0]["name"] == "Wall #1"
    r = _cli(bin_dir, "tasks", sched, "--date", "2010-09-21", "--json", cache=cache_dir)
    assert r.returncode == 0 and [p["name"] for p in json.loads(r.stdout)["selected_products"]] == ["Wall #1"]
    r = _cli(bin_dir, "tasks", sched, cache=cache_dir)
    assert r.returncode == 0 and "Wall (Standard)" in r.stdout and "2010-09-24" in r.stdout
    bad = _bad_files(tmp_path, shared_ifc)
    cases = [
        (["tasks", str(tmp_path / "missing.ifc")], EXIT_MODEL_MISSING, "no such file"),
        (["tasks", str(bad["truncated"])], EXIT_MODEL_FORMAT, "truncated IFC file"),
        (["tasks", str(bad["text"])], EXIT_MODEL_FORMAT, "not an IFC file"),
        (["tasks", str(bad["broken"])], EXIT_MODEL_FORMAT, "cannot parse IFC"),
        (["tasks", sched, "--date", "2011-01-01"], EXIT_SELECTION, "no task is active on 2011-01-01"),
        (["tasks", sched, "--guid", "3vesIabXX7guLU5lIRuXh0"], EXIT_SELECTION, "no product has GlobalId"),
        (["tasks", sched, "--task", "Roof"], EXIT_SELECTION, "no task named 'Roof'"),
        (["sitemap", "build", str(bad["text"]), "--out", str(tmp_path / "x.bpmap")], EXIT_MODEL_FORMAT, "not an IFC"),
    ]
    for args, code, text in cases:
        r = _cli(bin_dir, *args, cache=cache_dir)
        assert r.returncode == code, (args, r.returncode, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("bimproj: error: ") and text in lines[0], (args, r.stderr)
    r = _cli(bin_dir, "tasks", sched, "--date", "21.09.2010", cache=cache_dir)
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_cli_sitemap_build(bin_dir: Path, tmp_path: Path, cache_dir: Path) -> None:
    path = tmp_path / "lab.ifc"
    _, truth = generate_lab(path, LabParams(origin=FAR))
    out = tmp_path / "lab.bpmap"
    r = _cli(bin_dir, "sitemap", "build", str(path), "--out", str(out), cache=tmp_path / "c")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["labels"] == build_site_map(load_model(path)).labels()  # the CLI is the library
    assert info["labels"]["floor"] == 1 and info["labels"]["ceiling"] == 1
    assert info["labels"]["door"] == 2 and info["labels"]["window"] == 2 and not info["tessellation_cached"]
    r = _cli(bin_dir, "sitemap", "build", str(path), "--out", str(out), cache=tmp_path / "c")
    assert r.returncode == 0 and json.loads(r.stdout)["tessellation_cached"]
    r = _cli(bin_dir, "sitemap", "info", str(out), cache=cache_dir)
    assert r.returncode == 0
    info = json.loads(r.stdout)
    assert info["bounds_min"][0] == pytest.approx(FAR[0] - 0.2, abs=1e-3)
    assert info["elements"] == 8  # 4 walls, 2 slabs, door, window
