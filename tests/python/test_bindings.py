# SPDX-License-Identifier: Apache-2.0
"""The Python bindings over the C API: real calls, every error path, zero-copy views."""

from __future__ import annotations

import ctypes
import gc
import math
from pathlib import Path

import bimproj
import numpy as np
import pytest
from bimproj import Label, SiteMap, transform

WALL = np.array([[0, 0, 0], [0, 5, 0], [0, 5, 3], [0, 0, 3]], dtype=float)


def test_version_matches_c_library() -> None:
    lib = bimproj._native.lib
    lib.bimproj_version.restype = ctypes.c_char_p
    assert bimproj.__version__ == lib.bimproj_version().decode()
    major, minor, patch = (int(x) for x in bimproj.__version__.split("."))
    assert bimproj._native.version_number() == (major << 16) | (minor << 8) | patch


def test_transform_roundtrips_and_composes() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        t = rng.uniform(-1e5, 1e5, size=3)
        T = transform.from_quaternion(t, q)
        t2, q2 = transform.to_quaternion(T)
        np.testing.assert_allclose(t2, t, atol=1e-9)
        qn = q / np.linalg.norm(q) * np.sign(q[0])
        np.testing.assert_allclose(q2, qn, atol=1e-12)
        Ti = transform.inverse(T)
        np.testing.assert_allclose(transform.compose(T, Ti), np.eye(4), atol=1e-9)
        pts = rng.uniform(-10, 10, size=(5, 3))
        np.testing.assert_allclose(transform.apply(Ti, transform.apply(T, pts)), pts, atol=1e-7)
    T = transform.from_xyz_rpy([1, 2, 3], [0, 0, math.pi / 2])
    np.testing.assert_allclose(transform.apply(T, [[1, 0, 0]]), [[1, 3, 3]], atol=1e-12)
    ang, dist = transform.distance(np.eye(4), T)
    assert ang == pytest.approx(math.pi / 2)
    assert dist == pytest.approx(math.sqrt(14))


def test_transform_errors() -> None:
    with pytest.raises(bimproj.InvalidArgumentError, match="4x4"):
        transform.inverse(np.eye(3))
    bad = np.eye(4)
    bad[0, 0] = 2
    with pytest.raises(bimproj.GeometryError) as ei:
        transform.compose(bad, np.eye(4))
    assert ei.value.status == 7
    with pytest.raises(bimproj.GeometryError):
        transform.from_quaternion([0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(bimproj.NotFiniteError):
        transform.from_xyz_rpy([np.nan, 0, 0], [0, 0, 0])
    with pytest.raises(bimproj.NotFiniteError):
        transform.apply(np.eye(4), [[0, np.inf, 0]])
    with pytest.raises(bimproj.InvalidArgumentError, match=r"\(N, 3\)"):
        transform.apply(np.eye(4), [1, 2, 3, 4])
    with pytest.raises(bimproj.InvalidArgumentError):
        transform.validate(np.eye(4), tol=-1)
    assert isinstance(bimproj.InvalidArgumentError("x"), ValueError)


def _lab_map() -> SiteMap:
    m = SiteMap()
    m.source = "lab.ifc"
    m.add_surface("W1", Label.WALL, WALL, ifc_class="IfcWall")
    floor = [[0, 0, 0], [4, 0, 0], [4, 5, 0], [0, 5, 0], [1, 1, 0], [1, 2, 0], [2, 2, 0], [2, 1, 0]]
    m.add_surface("F1", Label.FLOOR, floor, ring_start=[0, 4], ifc_class="IfcSlab")
    return m


def test_site_map_build_query_save_load(tmp_path: Path) -> None:
    m = _lab_map()
    assert len(m) == 2
    s = m.find("F1")
    assert s.label is Label.FLOOR and s.ifc_class == "IfcSlab"
    assert s.area == pytest.approx(20.0)
    np.testing.assert_allclose(s.normal, [0, 0, 1])
    assert s.ring_start == (0, 4)
    w = m.surface(0)
    np.testing.assert_allclose(abs(w.normal[0]), 1.0)
    near, d = m.nearest([0.5, 2.5, 1.0], labels=[Label.WALL])
    assert near.guid == "W1" and d == pytest.approx(0.5)
    verts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    m.set_mesh(verts, [[0, 1, 2], [1, 3, 2]], [0, 1], ["W1", "F1"])
    site_id = m.site_id
    assert len(site_id) == 16
    p = tmp_path / "lab.bpmap"
    m.save(p)
    back = SiteMap.load(p)
    assert back.site_id == site_id and back.source == "lab.ifc"
    mesh = back.mesh()
    np.testing.assert_array_equal(mesh.vertices, verts)
    assert mesh.triangles.dtype == np.uint32 and mesh.triangles.shape == (2, 3)
    assert mesh.element_guids == ("W1", "F1")
    lo, hi = back.bounds()
    np.testing.assert_allclose(hi, [4, 5, 3])


def test_mesh_views_are_zero_copy_and_keep_the_map_alive() -> None:
    m = SiteMap()
    verts = np.arange(12, dtype=float).reshape(4, 3)
    m.set_mesh(verts, [[0, 1, 2]])
    mesh = m.mesh()
    v = mesh.vertices
    assert not v.flags.writeable
    ptr = ctypes.POINTER(ctypes.c_double)()
    mesh2 = m.mesh()
    assert mesh2.vertices.__array_interface__["data"][0] == v.__array_interface__["data"][0]
    del ptr, mesh2
    # Changing the mesh while views exist would free their memory: refused.
    with pytest.raises(bimproj.StateError, match="views"):
        m.set_mesh(verts, [[0, 1, 2]])
    del m, mesh
    gc.collect()
    np.testing.assert_array_equal(v, verts)  # the map lives on through the view


def test_site_map_errors(tmp_path: Path) -> None:
    m = SiteMap()
    with pytest.raises(bimproj.InvalidArgumentError, match="guid"):
        m.add_surface("", Label.WALL, WALL)
    with pytest.raises(bimproj.GeometryError, match="zero area"):
        m.add_surface("L", Label.WALL, [[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    with pytest.raises(bimproj.GeometryError, match="not planar"):
        m.add_surface("B", Label.WALL, [[0, 0, 0], [1, 0, 0], [1, 1, 0.5], [0, 1, 0]], plane_tol=0.01)
    with pytest.raises(bimproj.NotFiniteError):
        m.add_surface("N", Label.WALL, [[0, 0, 0], [1, 0, np.nan], [1, 1, 0]])
    with pytest.raises(bimproj.OutOfRangeError):
        m.add_surface("X", 42, WALL)
    with pytest.raises(bimproj.InvalidArgumentError, match=r"shape"):
        m.add_surface("S", Label.WALL, [1, 2, 3])
    assert len(m) == 0
    with pytest.raises(bimproj.OutOfRangeError):
        m.surface(0)
    with pytest.raises(bimproj.NotFoundError, match="no surface with GUID nope"):
        m.find("nope")
    with pytest.raises(bimproj.NotFoundError):
        m.nearest([0, 0, 0])
    with pytest.raises(bimproj.NotFiniteError):
        m.nearest([0, np.nan, 0])
    with pytest.raises(bimproj.StateError):
        m.bounds()
    with pytest.raises(bimproj.OutOfRangeError):
        m.set_mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 7]])
    with pytest.raises(bimproj.OutOfRangeError):
        m.set_mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, -1]])
    with pytest.raises(bimproj.InvalidArgumentError):
        m.set_mesh([[0, 0, 0]], [[0, 1]])
    with pytest.raises(bimproj.IOFailure, match="cannot open"):
        SiteMap.load(tmp_path / "missing.bpmap")
    junk = tmp_path / "model.ifc"
    junk.write_text("ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition'),'2;1');\n")
    with pytest.raises(bimproj.FormatError, match="wrong magic"):
        SiteMap.load(junk)
    good = tmp_path / "good.bpmap"
    _lab_map().save(good)
    data = good.read_bytes()
    (tmp_path / "trunc.bpmap").write_bytes(data[:-10])
    with pytest.raises(bimproj.FormatError, match="truncated"):
        SiteMap.load(tmp_path / "trunc.bpmap")
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0xFF
    (tmp_path / "flip.bpmap").write_bytes(bytes(flipped))
    with pytest.raises(bimproj.FormatError, match="checksum"):
        SiteMap.load(tmp_path / "flip.bpmap")
    with pytest.raises(bimproj.IOFailure):
        _lab_map().save(tmp_path / "no-such-dir" / "x.bpmap")
