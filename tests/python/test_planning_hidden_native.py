# SPDX-License-Identifier: Apache-2.0
"""The site-map extraction's per-face loops in libbimproj — planar faces (bimproj_faces_extract)
and the hidden-face test (bimproj_occluders_hidden_faces) — against the numpy reference they
replaced (sitemap_reference.py): the same faces (rings within 1e-9 m), the same probe counts per
face, the same hidden face set and the same site map, on the lab, a generated multi-storey model
and (when present) FZK-Haus; the answer does not depend on the thread count; bad input is an
error, not a crash."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bimproj.errors import InvalidArgumentError, NotFiniteError, OutOfRangeError
from bimproj.planning.ifcmodel import IfcModel, load_model
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.sitemap_build import (
    HiddenFace,
    SiteMapSettings,
    _kind,
    build_site_map,
    native_hidden_test,
    planar_faces,
)
from bimproj.planning.storeymodel import StoreyParams, generate_storeys
from bimproj.sitemap import NO_SOLID, Occluders
from sitemap_reference import planar_faces as python_planar_faces
from sitemap_reference import python_hidden_test


def _solids_and_faces(model: IfcModel, s: SiteMapSettings) -> tuple[list, list[HiddenFace]]:
    structural = [(e, k) for e in model.elements if (k := _kind(model.schema, e.ifc_class, s.classes)) is not None]
    solids = [e for e, k in structural if k in ("wall", "slab", "covering", "column")]
    faces: list[HiddenFace] = []
    for e, _ in structural:  # every face, also OTHER ones: more cases than the planner tests
        for nrm, _, rings, _ in planar_faces(e, s):
            faces.append((e.guid, nrm, rings))
    return solids, faces


def _same_faces(model: IfcModel, s: SiteMapSettings) -> int:
    """Native faces = reference faces, element by element (matched by plane and area: the greedy
    grouping's seed order may break ties between equal triangles differently)."""
    count = 0
    for e in model.elements:
        nat, ref = planar_faces(e, s), python_planar_faces(e, s)
        assert len(nat) == len(ref), e.guid
        left = list(ref)
        for nrm, off, rings, area in nat:
            k = next(i for i, (n2, o2, _, a2) in enumerate(left)
                     if np.allclose(n2, nrm, atol=1e-12) and abs(o2 - off) < 1e-9 and abs(a2 - area) < 1e-9)
            _, _, rings2, _ = left.pop(k)
            assert len(rings) == len(rings2)
            for r, r2 in zip(rings, rings2, strict=True):
                assert r.shape == r2.shape and np.max(np.abs(r - r2)) < 1e-9
            count += 1
    return count


def _same(model: IfcModel) -> int:
    s = SiteMapSettings()
    assert _same_faces(model, s) > 0
    solids, faces = _solids_and_faces(model, s)
    ref = python_hidden_test(solids, faces, s)
    for threads in (1, 2):
        nat = native_hidden_test(solids, faces, s, num_threads=threads)
        assert np.array_equal(nat.probes, ref.probes)
        assert np.array_equal(nat.inside, ref.inside)
        assert np.array_equal(nat.by, ref.by)
    a = build_site_map(model)
    b = build_site_map(model, hidden_test=python_hidden_test)
    assert a.hidden == b.hidden and a.rejected == b.rejected
    assert [(r.guid, r.label, r.area) for r in a.surfaces] == [(r.guid, r.label, r.area) for r in b.surfaces]
    assert a.site_map.site_id == b.site_map.site_id
    return len(a.hidden)


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> dict[str, IfcModel]:
    d = tmp_path_factory.mktemp("hidden")
    generate_lab(d / "lab.ifc", LabParams(origin=(500000.0, 5300000.0, 250.0)))
    generate_storeys(d / "storeys.ifc", StoreyParams(storeys=3, suspended_ceiling=True, floor_covering=0.05,
                                                     origin=(1000.0, -2000.0, 30.0)))
    return {k: load_model(d / f"{k}.ifc") for k in ("lab", "storeys")}


def test_lab_native_equals_reference(models: dict[str, IfcModel]) -> None:
    assert _same(models["lab"]) == 5  # the 4 butting wall ends + the ground slab's underside


def test_storeys_native_equals_reference(models: dict[str, IfcModel]) -> None:
    assert _same(models["storeys"]) > 10


def test_fzk_haus_native_equals_reference(shared_ifc: Path) -> None:
    assert _same(load_model(shared_ifc / "AC20-FZK-Haus.ifc")) > 0


def _cube(lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x, y, z] for x in (lo, hi) for y in (lo, hi) for z in (lo, hi)], dtype=float)
    t = [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
         [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]]
    return v, np.array(t)


def test_occluders_direct() -> None:
    v, t = _cube(0.0, 1.0)
    occ = Occluders(v, t, np.zeros(len(t)), [7])
    square = np.array([[0.2, 0.2, 0.5], [0.8, 0.2, 0.5], [0.8, 0.8, 0.5], [0.2, 0.8, 0.5]])
    far = square + [0, 0, 5.0]
    hole = np.array([[0.3, 0.3, 0.5], [0.3, 0.7, 0.5], [0.7, 0.7, 0.5], [0.7, 0.3, 0.5]])
    r = occ.hidden_faces([[0, 0, 1]] * 4, [NO_SOLID, 7, NO_SOLID, NO_SOLID], [[square], [square], [far], [square, hole]],
                         grid=7, offset=0.01)
    assert list(r.probes[:3]) == [49, 49, 49] and r.probes[3] < 49
    assert list(r.inside) == [49, 0, 0, r.probes[3]]  # own key never hides; a hole's probes are left out
    assert list(r.by) == [0, NO_SOLID, NO_SOLID, 0]
    with pytest.raises(OutOfRangeError):
        occ.hidden_faces([[0, 0, 1]], [0], [[square]], grid=0, offset=0.01)
    with pytest.raises(NotFiniteError):
        occ.hidden_faces([[0, 0, 1]], [0], [[square]], grid=7, offset=float("nan"))
    with pytest.raises(InvalidArgumentError):
        occ.hidden_faces([[0, 0, 1]], [0], [[square[:2]]], grid=7, offset=0.01)
    with pytest.raises(OutOfRangeError):
        Occluders(v, t, np.full(len(t), 3), [7])  # names a solid that does not exist
