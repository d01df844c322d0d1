# SPDX-License-Identifier: Apache-2.0
"""The site map: BIM surfaces and mesh in the bim frame, held by libbimproj."""

from __future__ import annotations

import ctypes
import enum
import os
import weakref
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native as n


class Label(enum.IntEnum):
    """Semantic surface labels; values equal the C enum and surface_t.LABEL_*."""

    OTHER = 0
    WALL = 1
    FLOOR = 2
    CEILING = 3
    DOOR = 4
    WINDOW = 5
    COLUMN = 6
    SLAB = 7
    COVERING = 8


class _Handle(ctypes.Structure):
    pass


_H = ctypes.POINTER(_Handle)
_cp = ctypes.c_char_p
_cpp = ctypes.POINTER(ctypes.c_char_p)
_int_p = ctypes.POINTER(ctypes.c_int)

_new = n.declare("bimproj_site_map_new", ctypes.c_int, ctypes.POINTER(_H))
_free = n.declare("bimproj_site_map_free", None, _H)
_last_error = n.declare("bimproj_site_map_last_error", _cp, _H)
_load = n.declare("bimproj_site_map_load", ctypes.c_int, _H, _cp)
_save = n.declare("bimproj_site_map_save", ctypes.c_int, _H, _cp)
_set_source = n.declare("bimproj_site_map_set_source", ctypes.c_int, _H, _cp)
_source = n.declare("bimproj_site_map_source", _cp, _H)
_id = n.declare("bimproj_site_map_id", ctypes.c_int, _H, ctypes.c_char_p, ctypes.c_size_t)
_add_surface = n.declare(
    "bimproj_site_map_add_surface", ctypes.c_int, _H, _cp, _cp, ctypes.c_int, n.c_double_p,
    ctypes.c_size_t, n.c_uint32_p, ctypes.c_size_t, ctypes.c_double, n.c_size_t_p,
)
_surface_count = n.declare("bimproj_site_map_surface_count", ctypes.c_int, _H, n.c_size_t_p)
_surface_get = n.declare(
    "bimproj_site_map_surface_get", ctypes.c_int, _H, ctypes.c_size_t, _cpp, _cpp, _int_p,
    n.c_double_p, n.c_double_p, n.c_double_p,
)
_surface_polygon = n.declare(
    "bimproj_site_map_surface_polygon", ctypes.c_int, _H, ctypes.c_size_t, ctypes.POINTER(n.c_double_p),
    n.c_size_t_p, ctypes.POINTER(n.c_uint32_p), n.c_size_t_p,
)
_find = n.declare("bimproj_site_map_find_surface", ctypes.c_int, _H, _cp, n.c_size_t_p)
_nearest = n.declare(
    "bimproj_site_map_nearest_surface", ctypes.c_int, _H, n.c_double_p, ctypes.c_uint32, n.c_size_t_p,
    n.c_double_p,
)
_set_mesh = n.declare(
    "bimproj_site_map_set_mesh", ctypes.c_int, _H, n.c_double_p, ctypes.c_size_t, n.c_uint32_p,
    ctypes.c_size_t, n.c_uint32_p, _cpp, ctypes.c_size_t,
)
_mesh = n.declare(
    "bimproj_site_map_mesh", ctypes.c_int, _H, ctypes.POINTER(n.c_double_p), n.c_size_t_p,
    ctypes.POINTER(n.c_uint32_p), n.c_size_t_p, ctypes.POINTER(n.c_uint32_p),
)
_element_count = n.declare("bimproj_site_map_element_count", ctypes.c_int, _H, n.c_size_t_p)
_element_guid = n.declare("bimproj_site_map_element_guid", ctypes.c_int, _H, ctypes.c_size_t, _cpp)
_bounds = n.declare("bimproj_site_map_bounds", ctypes.c_int, _H, n.c_double_p, n.c_double_p)


@dataclass(frozen=True)
class Surface:
    """One planar surface (copied out of the map)."""

    index: int
    guid: str
    ifc_class: str
    label: Label
    normal: npt.NDArray[np.float64]  # unit, bim
    offset: float  # [m], normal . p = offset
    area: float  # outer ring [m^2]
    vertices: npt.NDArray[np.float64]  # (N, 3), all rings, bim [m]
    ring_start: tuple[int, ...]


@dataclass(frozen=True)
class Mesh:
    """Views into the map's mesh arrays. They stay valid while the SiteMap lives and is
    not modified; ``SiteMap.mesh()`` ties them to the map object."""

    vertices: npt.NDArray[np.float64]  # (V, 3)
    triangles: npt.NDArray[np.uint32]  # (T, 3)
    triangle_element: npt.NDArray[np.uint32] | None  # (T,)
    element_guids: tuple[str, ...]


def _fs(path: str | os.PathLike[str]) -> bytes:
    return os.fsencode(os.fspath(path))


class SiteMap(n.OwnedHandle):
    """A site map handle. Create empty, or ``SiteMap.load(path)``."""

    _free = staticmethod(_free)
    _last_error = staticmethod(_last_error)

    def __init__(self) -> None:
        h = _H()
        n.check(_new(ctypes.byref(h)))
        self._h = h
        # Live zero-copy mesh views; set_mesh would free the memory under them.
        self._views: weakref.WeakSet[_Keep] = weakref.WeakSet()

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SiteMap:
        m = cls()
        m._check(_load(m._h, _fs(path)))
        return m

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write atomically: readers see the old file or the complete new one."""
        self._check(_save(self._h, _fs(path)))

    @property
    def source(self) -> str:
        return (_source(self._h) or b"").decode()

    @source.setter
    def source(self, value: str) -> None:
        self._check(_set_source(self._h, value.encode()))

    @property
    def site_id(self) -> str:
        buf = ctypes.create_string_buffer(17)
        self._check(_id(self._h, buf, 17))
        return buf.value.decode()

    def add_surface(
        self,
        guid: str,
        label: Label | int,
        vertices: Any,
        *,
        ifc_class: str = "",
        ring_start: Sequence[int] | None = None,
        plane_tol: float = 0.01,
    ) -> int:
        """Add a planar polygon (outer ring, then holes); returns its index."""
        v = n.as_double_array(vertices, (3,), "vertices")
        rings = None
        nr = 0
        if ring_start is not None:
            rs = np.ascontiguousarray(ring_start, dtype=np.uint32)
            rings, nr = n.pointer(rs, ctypes.c_uint32), rs.size
        idx = ctypes.c_size_t()
        self._check(
            _add_surface(
                self._h, guid.encode(), ifc_class.encode(), int(label), n.pointer(v, ctypes.c_double),
                v.shape[0], rings, nr, float(plane_tol), ctypes.byref(idx),
            )
        )
        return idx.value

    def __len__(self) -> int:
        c = ctypes.c_size_t()
        self._check(_surface_count(self._h, ctypes.byref(c)))
        return c.value

    def surface(self, i: int) -> Surface:
        if i < 0:
            i += len(self)
        if i < 0:
            n.check(n.Status.OUT_OF_RANGE, "surface index is negative")
        g, c, lab = ctypes.c_char_p(), ctypes.c_char_p(), ctypes.c_int()
        nrm, off, area = (ctypes.c_double * 3)(), ctypes.c_double(), ctypes.c_double()
        self._check(_surface_get(self._h, i, ctypes.byref(g), ctypes.byref(c), ctypes.byref(lab), nrm,
                                 ctypes.byref(off), ctypes.byref(area)))
        vp, nv, rp, nr = n.c_double_p(), ctypes.c_size_t(), n.c_uint32_p(), ctypes.c_size_t()
        self._check(_surface_polygon(self._h, i, ctypes.byref(vp), ctypes.byref(nv), ctypes.byref(rp),
                                     ctypes.byref(nr)))
        verts = np.ctypeslib.as_array(vp, shape=(nv.value, 3)).copy()
        rings = tuple(int(rp[k]) for k in range(nr.value))
        return Surface(i, (g.value or b"").decode(), (c.value or b"").decode(), Label(lab.value),
                       np.array(nrm[:]), off.value, area.value, verts, rings)

    def __iter__(self) -> Iterator[Surface]:
        for i in range(len(self)):
            yield self.surface(i)

    def find(self, guid: str) -> Surface:
        idx = ctypes.c_size_t()
        self._check(_find(self._h, guid.encode(), ctypes.byref(idx)))
        return self.surface(idx.value)

    def nearest(self, p: Any, labels: Sequence[Label | int] = ()) -> tuple[Surface, float]:
        """Nearest surface to point ``p`` (bim [m]) among ``labels`` (all if empty)."""
        q = np.ascontiguousarray(p, dtype=np.float64).reshape(-1)
        if q.shape != (3,):
            n.check(n.Status.INVALID_ARGUMENT, "p must have 3 elements")
        mask = 0
        for lab in labels:
            if not 0 <= int(lab) < 32:
                n.check(n.Status.OUT_OF_RANGE, f"label {lab} out of range")
            mask |= 1 << int(lab)
        idx, dist = ctypes.c_size_t(), ctypes.c_double()
        self._check(_nearest(self._h, q.ctypes.data_as(n.c_double_p), mask, ctypes.byref(idx),
                             ctypes.byref(dist)))
        return self.surface(idx.value), dist.value

    def set_mesh(self, vertices: Any, triangles: Any, triangle_element: Any = None,
                 element_guids: Sequence[str] = ()) -> None:
        if len(self._views):
            n.check(n.Status.STATE, "numpy views of the current mesh are alive; drop them before set_mesh")
        v = n.as_double_array(vertices, (3,), "vertices")
        t = np.asarray(triangles)
        if t.ndim != 2 or t.shape[1] != 3:
            n.check(n.Status.INVALID_ARGUMENT, f"triangles must have shape (T, 3), got {t.shape}")
        if t.size and (t.min() < 0 or t.max() > 0xFFFFFFFF):
            n.check(n.Status.OUT_OF_RANGE, "triangle indices must be in [0, 2^32)")
        t = np.ascontiguousarray(t, dtype=np.uint32)
        te_p = None
        if triangle_element is not None:
            te = np.asarray(triangle_element)
            if te.shape != (t.shape[0],):
                n.check(n.Status.INVALID_ARGUMENT, f"triangle_element must have shape ({t.shape[0]},), got {te.shape}")
            if te.size and te.min() < 0:
                n.check(n.Status.OUT_OF_RANGE, "triangle_element indices must be >= 0")
            te = np.ascontiguousarray(te, dtype=np.uint32)
            te_p = te.ctypes.data_as(n.c_uint32_p)
        guids = (ctypes.c_char_p * max(1, len(element_guids)))(*[g.encode() for g in element_guids])
        self._check(_set_mesh(self._h, v.ctypes.data_as(n.c_double_p), v.shape[0],
                              t.ctypes.data_as(n.c_uint32_p), t.shape[0], te_p, guids,
                              len(element_guids)))

    def mesh(self) -> Mesh:
        """Zero-copy, read-only numpy views of the mesh (they keep this map alive)."""
        vp, nv, tp, nt, ep = n.c_double_p(), ctypes.c_size_t(), n.c_uint32_p(), ctypes.c_size_t(), n.c_uint32_p()
        self._check(_mesh(self._h, ctypes.byref(vp), ctypes.byref(nv), ctypes.byref(tp), ctypes.byref(nt),
                          ctypes.byref(ep)))
        verts = self._view(vp, (nv.value, 3), np.float64)
        tris = self._view(tp, (nt.value, 3), np.uint32)
        te = self._view(ep, (nt.value,), np.uint32) if ep else None
        ne = ctypes.c_size_t()
        self._check(_element_count(self._h, ctypes.byref(ne)))
        guids = []
        for i in range(ne.value):
            g = ctypes.c_char_p()
            self._check(_element_guid(self._h, i, ctypes.byref(g)))
            guids.append((g.value or b"").decode())
        return Mesh(verts, tris, te, tuple(guids))

    def _view(self, ptr: Any, shape: tuple[int, ...], dtype: Any) -> Any:
        if not ptr or shape[0] == 0:
            return np.zeros(shape, dtype=dtype)
        arr = np.ctypeslib.as_array(ptr, shape=shape).view(dtype)
        arr.flags.writeable = False
        # numpy keeps `base` alive; hang the map on a wrapper so the memory outlives the view.
        holder = _Keep(arr, self)
        self._views.add(holder)
        return holder.array

    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        lo, hi = np.empty(3), np.empty(3)
        self._check(_bounds(self._h, lo.ctypes.data_as(n.c_double_p), hi.ctypes.data_as(n.c_double_p)))
        return lo, hi


class _Keep:
    """Makes a numpy view own a reference to the SiteMap whose memory it points into."""

    def __init__(self, arr: Any, owner: SiteMap) -> None:
        self._owner = owner
        self.__array_interface__ = arr.__array_interface__
        self.array = np.asarray(self)
        self.array.flags.writeable = False


# --------------------------------------------------------------------------------------------
# Hidden faces (bimproj_occluders_*, docs/plan.md "Site map")


class _OccHandle(ctypes.Structure):
    pass


_OH = ctypes.POINTER(_OccHandle)
_u32p = n.c_uint32_p
_occ_new = n.declare("bimproj_occluders_new", ctypes.c_int, n.c_double_p, ctypes.c_size_t, _u32p, ctypes.c_size_t,
                     _u32p, _u32p, ctypes.c_size_t, ctypes.POINTER(_OH))
_occ_free = n.declare("bimproj_occluders_free", None, _OH)
_occ_err = n.declare("bimproj_occluders_last_error", _cp, _OH)
_occ_hidden = n.declare(
    "bimproj_occluders_hidden_faces", ctypes.c_int, _OH, n.c_double_p, _u32p, ctypes.c_size_t, n.c_double_p,
    ctypes.c_size_t, _u32p, ctypes.c_size_t, _u32p, ctypes.c_uint32, ctypes.c_double, ctypes.c_uint32,
    _u32p, _u32p, _u32p,
)

NO_SOLID = 0xFFFFFFFF  #: BIMPROJ_NO_ELEMENT: no solid / no key


def _u32(a: Any) -> npt.NDArray[np.uint32]:
    return np.ascontiguousarray(a, dtype=np.uint32)


@dataclass(frozen=True)
class HiddenFaces:
    """Per face: probes placed, probes inside another solid, the lowest-index solid holding one."""

    probes: npt.NDArray[np.uint32]
    inside: npt.NDArray[np.uint32]
    by: npt.NDArray[np.uint32]  #: solid index, or NO_SOLID

    def share(self) -> npt.NDArray[np.float64]:
        """inside / probes per face (0 for a face without probes)."""
        p = self.probes.astype(np.float64)
        return np.divide(self.inside.astype(np.float64), p, out=np.zeros_like(p), where=p > 0)


class Occluders(n.OwnedHandle):
    """Structural solids for the hidden-face test, held by libbimproj.

    ``vertices`` (V, 3) and ``triangles`` (T, 3) of every solid concatenated, ``triangle_solid``
    (T,) the solid of each triangle, ``solid_key`` (S,) a key per solid: a face is never tested
    against solids with its own key (its own element)."""

    _free = staticmethod(_occ_free)
    _last_error = staticmethod(_occ_err)

    def __init__(self, vertices: Any, triangles: Any, triangle_solid: Any, solid_key: Any) -> None:
        v = n.as_double_array(vertices, (3,), "vertices") if len(vertices) else np.zeros((0, 3))
        t = _u32(triangles).reshape(-1, 3)
        ts, key = _u32(triangle_solid), _u32(solid_key)
        if len(ts) != len(t):
            n.check(1, f"triangle_solid has {len(ts)} entries for {len(t)} triangles")
        h = _OH()
        n.check(_occ_new(v.ctypes.data_as(n.c_double_p), len(v), t.ctypes.data_as(_u32p), len(t),
                         ts.ctypes.data_as(_u32p), key.ctypes.data_as(_u32p), len(key), ctypes.byref(h)))
        self._h = h

    def hidden_faces(self, normals: Any, face_key: Any, faces: Sequence[Sequence[Any]], *, grid: int,
                     offset: float, num_threads: int = 0) -> HiddenFaces:
        """Test faces: ``normals`` (F, 3), ``face_key`` (F,), ``faces[f]`` its rings ((K, 3) each,
        outer ring first, then holes). ``num_threads`` 0 = the machine's cores."""
        nf = len(faces)
        nrm = n.as_double_array(normals, (3,), "normals") if nf else np.zeros((0, 3))
        fk = _u32(face_key)
        rings = [np.asarray(r, dtype=np.float64).reshape(-1, 3) for f in faces for r in f]
        pts = np.ascontiguousarray(np.concatenate(rings)) if rings else np.zeros((0, 3))
        ring_start = _u32(np.cumsum([0] + [len(r) for r in rings]))
        face_ring = _u32(np.cumsum([0] + [len(f) for f in faces]))
        probes, inside, by = (np.zeros(nf, dtype=np.uint32) for _ in range(3))
        self._check(_occ_hidden(self._h, nrm.ctypes.data_as(n.c_double_p), fk.ctypes.data_as(_u32p), nf,
                                pts.ctypes.data_as(n.c_double_p), len(pts), ring_start.ctypes.data_as(_u32p),
                                len(rings), face_ring.ctypes.data_as(_u32p), grid, offset, num_threads,
                                probes.ctypes.data_as(_u32p), inside.ctypes.data_as(_u32p),
                                by.ctypes.data_as(_u32p)))
        return HiddenFaces(probes, inside, by)


# --------------------------------------------------------------------------------------------
# Planar faces of tessellated elements (bimproj_faces_*, docs/plan.md "Site map")


class _FacesHandle(ctypes.Structure):
    pass


_FH = ctypes.POINTER(_FacesHandle)
_u32pp = ctypes.POINTER(_u32p)
_dpp = ctypes.POINTER(n.c_double_p)
_faces_new = n.declare("bimproj_faces_new", ctypes.c_int, ctypes.POINTER(_FH))
_faces_free = n.declare("bimproj_faces_free", None, _FH)
_faces_err = n.declare("bimproj_faces_last_error", _cp, _FH)
_faces_extract = n.declare(
    "bimproj_faces_extract", ctypes.c_int, _FH, n.c_double_p, ctypes.c_size_t, _u32p, ctypes.c_size_t, _u32p, _u32p,
    ctypes.c_size_t, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_uint32,
)
_faces_result = n.declare(
    "bimproj_faces_result", ctypes.c_int, _FH, n.c_size_t_p, _u32pp, _dpp, _u32pp, n.c_size_t_p, _u32pp,
    n.c_size_t_p, _dpp,
)

#: one face: (outward unit normal, offset, rings [outer, holes...] (K, 3) bim [m], area [m^2])
PlanarFace = tuple[npt.NDArray[np.float64], float, list[npt.NDArray[np.float64]], float]


class _Faces(n.OwnedHandle):
    _free = staticmethod(_faces_free)
    _last_error = staticmethod(_faces_err)

    def __init__(self) -> None:
        h = _FH()
        n.check(_faces_new(ctypes.byref(h)))
        self._h = h


def extract_planar_faces(meshes: Sequence[tuple[Any, Any]], *, weld_tol: float, normal_tol_rad: float,
                         plane_tol: float, min_area: float, num_threads: int = 0) -> list[list[PlanarFace]]:
    """The planar faces of every (vertices (V, 3), triangles (T, 3)) mesh, one list per mesh, in
    libbimproj (see bimproj_faces_extract). ``num_threads`` 0 = the machine's cores."""
    vs = [np.asarray(v, dtype=np.float64).reshape(-1, 3) for v, _ in meshes]
    ts = [np.asarray(t, dtype=np.uint32).reshape(-1, 3) for _, t in meshes]
    verts = np.ascontiguousarray(np.concatenate(vs)) if vs else np.zeros((0, 3))
    tris = np.ascontiguousarray(np.concatenate(ts)) if ts else np.zeros((0, 3), dtype=np.uint32)
    evs = _u32(np.cumsum([0] + [len(v) for v in vs]))
    ets = _u32(np.cumsum([0] + [len(t) for t in ts]))
    h = _Faces()
    h._check(_faces_extract(h._h, verts.ctypes.data_as(n.c_double_p), len(verts), tris.ctypes.data_as(_u32p), len(tris),
                            evs.ctypes.data_as(_u32p), ets.ctypes.data_as(_u32p), len(meshes), weld_tol,
                            normal_tol_rad, plane_tol, min_area, num_threads))
    nf, nr, npt_ = ctypes.c_size_t(), ctypes.c_size_t(), ctypes.c_size_t()
    fe, fr, rs = _u32p(), _u32p(), _u32p()
    fd, pts = n.c_double_p(), n.c_double_p()
    h._check(_faces_result(h._h, ctypes.byref(nf), ctypes.byref(fe), ctypes.byref(fd), ctypes.byref(fr),
                           ctypes.byref(nr), ctypes.byref(rs), ctypes.byref(npt_), ctypes.byref(pts)))
    out: list[list[PlanarFace]] = [[] for _ in meshes]
    if nf.value == 0:
        return out
    # copies: the handle's memory goes with it
    face_el = np.ctypeslib.as_array(fe, (nf.value,)).copy()
    data = np.ctypeslib.as_array(fd, (nf.value, 5)).copy()
    face_ring = np.ctypeslib.as_array(fr, (nf.value + 1,)).copy()
    ring_start = np.ctypeslib.as_array(rs, (nr.value + 1,)).copy()
    points = np.ctypeslib.as_array(pts, (npt_.value, 3)).copy()
    # Python ints and floats for the per-face loop: numpy scalar indexing cost more than the
    # extraction itself on a site map of thousands of faces
    rs, fr, el = ring_start.tolist(), face_ring.tolist(), face_el.tolist()
    offset, area = data[:, 3].tolist(), data[:, 4].tolist()
    for f in range(nf.value):
        rings = [points[rs[r]:rs[r + 1]] for r in range(fr[f], fr[f + 1])]
        out[el[f]].append((data[f, :3].copy(), offset[f], rings, area[f]))
    return out
