# SPDX-License-Identifier: Apache-2.0
"""Planning geometry in libbimproj: base surfaces, layout outlines and navigation goals.

A :class:`Scene` holds BIM elements as triangle meshes (bim frame, metres). For each
projection object, :meth:`Scene.find_bases` finds the candidate elements it touches and the
carrying face, and projects the object onto it (paper eq. 2) as one outline with marks;
:meth:`Scene.plan_goals` finds robot stand poses (paper §3.1.2). Results are copied out of
the library, so they stay valid after the scene changes.
"""

from __future__ import annotations

import ctypes
import enum
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native as n

F64 = npt.NDArray[np.float64]
I32 = npt.NDArray[np.int32]


class Role(enum.IntFlag):
    """Element roles; values equal BIMPROJ_ROLE_*. PROJECTION excludes the others."""

    CANDIDATE = 1  # may carry a projection (wall, slab, column, covering)
    OBSTACLE = 2  # the robot must not touch it
    PROJECTION = 4  # to be laid out (not built yet: never an obstacle or occluder)


class ObjectStatus(enum.IntEnum):
    OK = 0
    NO_BASE = 1


class Reason(enum.IntEnum):
    """Why a sample or an object was rejected; values equal BIMPROJ_REASON_*."""

    OK = 0
    COLLIDING = 1
    OUT_OF_VIEW = 2
    OCCLUDED = 3
    TOO_OBLIQUE = 4
    TOO_FAR = 5
    NO_BASE = 6


class Outcome(enum.IntEnum):
    """Overall goal-search result; values equal BIMPROJ_GOALS_*."""

    COMPLETE = 0
    PARTIAL = 1
    NONE_SERVED = 2
    NO_FREE_SAMPLE = 3
    NO_TARGETS = 4


class _S(ctypes.Structure):
    pass


class _Sc(ctypes.Structure):
    pass


_SP = ctypes.POINTER(_S)
_ScP = ctypes.POINTER(_Sc)
_c = ctypes.c_int
_cp = ctypes.c_char_p
_sz = ctypes.c_size_t
_szp = n.c_size_t_p
_dp = n.c_double_p
_dpp = ctypes.POINTER(n.c_double_p)
_u32pp = ctypes.POINTER(n.c_uint32_p)
_i32p = ctypes.POINTER(ctypes.c_int32)
_i32pp = ctypes.POINTER(_i32p)
_intp = ctypes.POINTER(ctypes.c_int)
_cpp = ctypes.POINTER(ctypes.c_char_p)

_reason_str = n.declare("bimproj_reason_str", _cp, _c)
_st_new = n.declare("bimproj_plan_settings_new", _c, ctypes.POINTER(_SP))
_st_free = n.declare("bimproj_plan_settings_free", None, _SP)
_st_err = n.declare("bimproj_plan_settings_last_error", _cp, _SP)
_st_set = n.declare("bimproj_plan_settings_set", _c, _SP, _cp, ctypes.c_double)
_st_get = n.declare("bimproj_plan_settings_get", _c, _SP, _cp, _dp)
_st_count = n.declare("bimproj_plan_settings_count", _sz)
_st_name = n.declare("bimproj_plan_settings_name", _cp, _sz)
_st_set_fp = n.declare("bimproj_plan_settings_set_footprint", _c, _SP, _dp, _sz)
_st_get_fp = n.declare("bimproj_plan_settings_get_footprint", _c, _SP, _dpp, _szp)
_st_set_T = n.declare("bimproj_plan_settings_set_T_base_projector", _c, _SP, _dp)
_st_get_T = n.declare("bimproj_plan_settings_get_T_base_projector", _c, _SP, _dp)
_st_fov = n.declare("bimproj_plan_settings_set_fov", _c, _SP, ctypes.c_double, ctypes.c_double)
_st_K = n.declare("bimproj_plan_settings_set_intrinsics", _c, _SP, *([ctypes.c_double] * 6))
_st_bounds = n.declare("bimproj_plan_settings_get_fov_bounds", _c, _SP, _dp)

_sc_new = n.declare("bimproj_scene_new", _c, ctypes.POINTER(_ScP))
_sc_free = n.declare("bimproj_scene_free", None, _ScP)
_sc_err = n.declare("bimproj_scene_last_error", _cp, _ScP)
_sc_add = n.declare("bimproj_scene_add_element", _c, _ScP, _cp, _cp, ctypes.c_uint32, _dp, _sz, n.c_uint32_p, _sz, _szp)
_sc_count = n.declare("bimproj_scene_element_count", _c, _ScP, _szp)
_sc_get = n.declare("bimproj_scene_element_get", _c, _ScP, _sz, _cpp, _cpp, ctypes.POINTER(ctypes.c_uint32))
_sc_find = n.declare("bimproj_scene_find_element", _c, _ScP, _cp, _szp)
_sc_origin = n.declare("bimproj_scene_origin", _c, _ScP, _dp)
_sc_bases = n.declare("bimproj_scene_find_bases", _c, _ScP, _SP)
_sc_ocount = n.declare("bimproj_scene_object_count", _c, _ScP, _szp)
_sc_oget = n.declare("bimproj_scene_object_get", _c, _ScP, _sz, _szp, _intp, _szp, _szp)
_sc_ocontact = n.declare("bimproj_scene_object_contact", _c, _ScP, _sz, _sz, _szp)
_sc_bget = n.declare("bimproj_scene_base_get", _c, _ScP, _sz, _sz, _szp, _dp, _dp, _dp, _dp)
_sc_bface = n.declare("bimproj_scene_base_face", _c, _ScP, _sz, _sz, _dpp, _szp, _u32pp, _szp)
_sc_boutline = n.declare("bimproj_scene_base_outline", _c, _ScP, _sz, _sz, _dpp, _szp, _u32pp, _szp)
_sc_bmarks = n.declare("bimproj_scene_base_marks", _c, _ScP, _sz, _sz, _dp, _dp, _dp, _dp, _dp)
_sc_goals = n.declare("bimproj_scene_plan_goals", _c, _ScP, _SP)
_sc_outcome = n.declare("bimproj_scene_goals_outcome", _c, _ScP, _intp, _cpp, _dp)
_sc_gcount = n.declare("bimproj_scene_goal_count", _c, _ScP, _szp)
_sc_gget = n.declare("bimproj_scene_goal_get", _c, _ScP, _sz, _dp, _dp, _dp, _dp, _u32pp, _szp)
_sc_gpitch = n.declare("bimproj_scene_goal_pitch", _c, _ScP, _sz, _dp)
_sc_gobj = n.declare("bimproj_scene_goal_object", _c, _ScP, _sz, _intp, _intp)
_sc_gedge = n.declare("bimproj_scene_goal_object_at_edge", _c, _ScP, _sz, _intp)
_sc_samples = n.declare("bimproj_scene_samples", _c, _ScP, _dpp, _i32pp, _i32pp, _i32pp, _szp, _szp)
_sc_region = n.declare("bimproj_scene_region", _c, _ScP, _dpp, _szp, _u32pp, _szp)
_sc_stand = n.declare("bimproj_scene_set_stand_area", _c, _ScP, _dp, _sz)
_sc_stand_n = n.declare("bimproj_scene_stand_area_size", _c, _ScP, _szp)


def reason_str(reason: int) -> str:
    """"ok", "colliding", "out of view", ... for a :class:`Reason` value."""
    s = _reason_str(int(reason))
    if s is None:
        n.check(n.Status.OUT_OF_RANGE, f"reason {reason} out of range")
    return s.decode()


def _copy(ptr: Any, shape: tuple[int, ...], dtype: Any) -> Any:
    if not ptr or shape[0] == 0:
        return np.zeros(shape, dtype=dtype)
    return np.ctypeslib.as_array(ptr, shape=shape).astype(dtype, copy=True)


class PlanSettings(n.OwnedHandle):
    """Planning settings (defaults documented in bimproj.h); scalar ones by name::

        s = PlanSettings(grid_resolution=0.25, contact_tolerance=0.005)
        s["max_distance"] = 4.0
    """

    _free = staticmethod(_st_free)
    _last_error = staticmethod(_st_err)

    def __init__(self, **values: float) -> None:
        h = _SP()
        n.check(_st_new(ctypes.byref(h)))
        self._h = h
        for k, v in values.items():
            self[k] = v

    @staticmethod
    def names() -> list[str]:
        return [(_st_name(i) or b"").decode() for i in range(_st_count())]

    def __setitem__(self, name: str, value: float) -> None:
        self._check(_st_set(self._h, name.encode(), float(value)))

    def __getitem__(self, name: str) -> float:
        v = ctypes.c_double()
        self._check(_st_get(self._h, name.encode(), ctypes.byref(v)))
        return v.value

    def as_dict(self) -> dict[str, float]:
        return {k: self[k] for k in self.names()}

    @property
    def footprint(self) -> F64:
        """Robot footprint polygon (N, 2), base frame [m], counter-clockwise."""
        p, cnt = n.c_double_p(), ctypes.c_size_t()
        self._check(_st_get_fp(self._h, ctypes.byref(p), ctypes.byref(cnt)))
        return _copy(p, (cnt.value, 2), np.float64)

    @footprint.setter
    def footprint(self, xy: Any) -> None:
        a = n.as_double_array(xy, (2,), "footprint")
        self._check(_st_set_fp(self._h, a.ctypes.data_as(_dp), a.shape[0]))

    @property
    def T_base_projector(self) -> F64:
        T = np.empty((4, 4))
        self._check(_st_get_T(self._h, T.ctypes.data_as(_dp)))
        return T

    @T_base_projector.setter
    def T_base_projector(self, T: Any) -> None:
        a = np.ascontiguousarray(T, dtype=np.float64)
        if a.shape != (4, 4):
            n.check(n.Status.INVALID_ARGUMENT, f"T_base_projector must be 4x4, got {a.shape}")
        self._check(_st_set_T(self._h, a.ctypes.data_as(_dp)))

    def set_fov(self, hfov_rad: float, vfov_rad: float) -> None:
        self._check(_st_fov(self._h, float(hfov_rad), float(vfov_rad)))

    def set_intrinsics(self, fx: float, fy: float, cx: float, cy: float, width: float, height: float) -> None:
        self._check(_st_K(self._h, float(fx), float(fy), float(cx), float(cy), float(width), float(height)))

    @property
    def fov_bounds(self) -> F64:
        """(x_min, x_max, y_min, y_max) of x/z and y/z in the projector frame."""
        b = np.empty(4)
        self._check(_st_bounds(self._h, b.ctypes.data_as(_dp)))
        return b


@dataclass(frozen=True)
class Polygon:
    """Planar polygon in the bim frame: outer rings CCW about the normal, each followed by its holes."""

    vertices: F64  # (N, 3) [m]
    ring_start: tuple[int, ...]

    def rings(self) -> list[F64]:
        ends = list(self.ring_start[1:]) + [len(self.vertices)]
        return [self.vertices[b:e] for b, e in zip(self.ring_start, ends, strict=True)]


@dataclass(frozen=True)
class Marks:
    centre: F64  # centre cross (outline centroid), bim [m]
    text_dir: F64  # unit, in-plane reading direction
    text_up: F64  # unit, normal x text_dir
    label_anchor: F64  # bim [m]
    id_anchor: F64  # bim [m]


@dataclass(frozen=True)
class Base:
    element: int  # scene index of the base element
    guid: str
    label: str
    normal: F64  # unit, away from the base element into the room
    offset: float  # normal . p = offset, bim [m]
    distance: float  # FCL gap object-base [m], 0 when intersecting
    overlap_area: float  # outline area on the face [m^2]
    face: Polygon  # the contact face
    outline: Polygon  # the layout outline (eq. 2 projection, merged)
    marks: Marks


@dataclass(frozen=True)
class ProjectionObject:
    index: int  # object index (order of projection elements added)
    element: int  # scene index
    guid: str
    label: str
    status: ObjectStatus
    bases: tuple[Base, ...]
    contacts: tuple[str, ...]  # GUIDs of candidates within tolerance


@dataclass(frozen=True)
class Goal:
    x: float  # bim [m]
    y: float
    yaw: float  # [rad], base frame x axis
    score: float  # lower is better
    objects: tuple[int, ...]  # object indices served
    pitch: float = 0.0  # [rad] body pitch about base y (positive = nose down): T_bim_base = T(x, y, z) Rz(yaw) Ry(pitch)


@dataclass(frozen=True)
class GoalPlan:
    outcome: Outcome
    message: str
    floor_z: float
    goals: tuple[Goal, ...]  # travel order
    samples: F64  # (S, 3): bim x, y [m], yaw [rad] (NaN when serving nothing)
    sample_status: I32  # (S,) Reason
    sample_goal: I32  # (S,) goal index or -1
    sample_object_reason: I32  # (S, O) Reason per sample and object
    object_reason: I32  # (O,) OK if served, else furthest reason
    object_goal: I32  # (O,) goal index or -1
    region: Polygon  # feasible region (vertices with z = floor_z)
    #: (O,) 1 when served only at the exact goal pose (a real stop within the tolerance may clip it)
    object_at_edge: I32 = field(default_factory=lambda: np.zeros(0, np.int32))


class Scene(n.OwnedHandle):
    """Elements as triangle meshes; base search and goal planning run in libbimproj."""

    _free = staticmethod(_sc_free)
    _last_error = staticmethod(_sc_err)

    def __init__(self) -> None:
        h = _ScP()
        n.check(_sc_new(ctypes.byref(h)))
        self._h = h

    def add_element(self, guid: str, label: str, vertices: Any, triangles: Any, role: Role | int) -> int:
        """Add a mesh: ``vertices`` (N, 3) bim [m], ``triangles`` (M, 3) indices. Returns its index."""
        v = n.as_double_array(vertices, (3,), "vertices")
        t = np.asarray(triangles)
        if t.ndim != 2 or t.shape[1] != 3:
            n.check(n.Status.INVALID_ARGUMENT, f"triangles must have shape (M, 3), got {t.shape}")
        if t.size and t.dtype != np.uint32 and (t.min() < 0 or t.max() > 0xFFFFFFFF):  # uint32 is in range
            n.check(n.Status.OUT_OF_RANGE, "triangle indices must be in [0, 2^32)")
        t = np.ascontiguousarray(t, dtype=np.uint32)
        idx = ctypes.c_size_t()
        self._check(_sc_add(self._h, guid.encode(), label.encode(), int(role), n.pointer(v, ctypes.c_double), v.shape[0],
                            n.pointer(t, ctypes.c_uint32), t.shape[0], ctypes.byref(idx)))
        return idx.value

    def set_stand_area(self, triangles_xy: Any) -> None:
        """Where the next :meth:`plan_goals` may stand the robot: (T, 3, 2) xy triangles, bim [m],
        the walkable faces of one floor; an empty array: anywhere (the default)."""
        t = np.ascontiguousarray(np.asarray(triangles_xy, dtype=np.float64))
        if t.size == 0:
            self._check(_sc_stand(self._h, None, 0))
            return
        if t.ndim != 3 or t.shape[1:] != (3, 2):
            n.check(n.Status.INVALID_ARGUMENT, f"stand area triangles must have shape (T, 3, 2), got {t.shape}")
        self._check(_sc_stand(self._h, n.pointer(t, ctypes.c_double), t.shape[0]))

    @property
    def stand_area_size(self) -> int:
        """Triangles of the stand area (0: the robot may stand anywhere in the region)."""
        c = ctypes.c_size_t()
        self._check(_sc_stand_n(self._h, ctypes.byref(c)))
        return c.value

    def __len__(self) -> int:
        c = ctypes.c_size_t()
        self._check(_sc_count(self._h, ctypes.byref(c)))
        return c.value

    def element(self, i: int) -> tuple[str, str, Role]:
        """(guid, label, role) of element ``i``."""
        g, lab, r = ctypes.c_char_p(), ctypes.c_char_p(), ctypes.c_uint32()
        if i < 0:
            n.check(n.Status.OUT_OF_RANGE, "element index is negative")
        self._check(_sc_get(self._h, i, ctypes.byref(g), ctypes.byref(lab), ctypes.byref(r)))
        return (g.value or b"").decode(), (lab.value or b"").decode(), Role(r.value)

    def find(self, guid: str) -> int:
        idx = ctypes.c_size_t()
        self._check(_sc_find(self._h, guid.encode(), ctypes.byref(idx)))
        return idx.value

    @property
    def origin(self) -> F64:
        o = np.empty(3)
        self._check(_sc_origin(self._h, o.ctypes.data_as(_dp)))
        return o

    def _polygon(self, fn: Any, k: int, b: int) -> Polygon:
        vp, nv, rp, nr = n.c_double_p(), ctypes.c_size_t(), n.c_uint32_p(), ctypes.c_size_t()
        self._check(fn(self._h, k, b, ctypes.byref(vp), ctypes.byref(nv), ctypes.byref(rp), ctypes.byref(nr)))
        return Polygon(_copy(vp, (nv.value, 3), np.float64), tuple(int(rp[i]) for i in range(nr.value)))

    def find_bases(self, settings: PlanSettings | None = None) -> list[ProjectionObject]:
        """Bases, outlines and marks of every projection element (scene order)."""
        self._check(_sc_bases(self._h, settings._h if settings else None))
        cnt = ctypes.c_size_t()
        self._check(_sc_ocount(self._h, ctypes.byref(cnt)))
        out: list[ProjectionObject] = []
        for k in range(cnt.value):
            el, st, nb, nc = ctypes.c_size_t(), ctypes.c_int(), ctypes.c_size_t(), ctypes.c_size_t()
            self._check(_sc_oget(self._h, k, ctypes.byref(el), ctypes.byref(st), ctypes.byref(nb), ctypes.byref(nc)))
            guid, label, _ = self.element(el.value)
            contacts = []
            for c in range(nc.value):
                ce = ctypes.c_size_t()
                self._check(_sc_ocontact(self._h, k, c, ctypes.byref(ce)))
                contacts.append(self.element(ce.value)[0])
            bases = []
            for b in range(nb.value):
                be, nrm, off, dist, area = ctypes.c_size_t(), np.empty(3), ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
                self._check(_sc_bget(self._h, k, b, ctypes.byref(be), nrm.ctypes.data_as(_dp), ctypes.byref(off),
                                     ctypes.byref(dist), ctypes.byref(area)))
                m = [np.empty(3) for _ in range(5)]
                self._check(_sc_bmarks(self._h, k, b, *[a.ctypes.data_as(_dp) for a in m]))
                bg, bl, _ = self.element(be.value)
                bases.append(Base(be.value, bg, bl, nrm, off.value, dist.value, area.value,
                                  self._polygon(_sc_bface, k, b), self._polygon(_sc_boutline, k, b), Marks(*m)))
            out.append(ProjectionObject(k, el.value, guid, label, ObjectStatus(st.value), tuple(bases), tuple(contacts)))
        return out

    def plan_goals(self, settings: PlanSettings | None = None) -> GoalPlan:
        """Navigation goals for the projection objects (runs find_bases if needed)."""
        self._check(_sc_goals(self._h, settings._h if settings else None))
        oc, msg, fz = ctypes.c_int(), ctypes.c_char_p(), ctypes.c_double()
        self._check(_sc_outcome(self._h, ctypes.byref(oc), ctypes.byref(msg), ctypes.byref(fz)))
        cnt = ctypes.c_size_t()
        self._check(_sc_gcount(self._h, ctypes.byref(cnt)))
        goals = []
        for g in range(cnt.value):
            x, y, yaw, sc = ctypes.c_double(), ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
            op, no = n.c_uint32_p(), ctypes.c_size_t()
            self._check(_sc_gget(self._h, g, ctypes.byref(x), ctypes.byref(y), ctypes.byref(yaw), ctypes.byref(sc),
                                 ctypes.byref(op), ctypes.byref(no)))
            pitch = ctypes.c_double()
            self._check(_sc_gpitch(self._h, g, ctypes.byref(pitch)))
            goals.append(Goal(x.value, y.value, yaw.value, sc.value, tuple(int(op[i]) for i in range(no.value)),
                              pitch.value))
        xyy, st, sg, so = n.c_double_p(), _i32p(), _i32p(), _i32p()
        ns, no = ctypes.c_size_t(), ctypes.c_size_t()
        self._check(_sc_samples(self._h, ctypes.byref(xyy), ctypes.byref(st), ctypes.byref(sg), ctypes.byref(so),
                                ctypes.byref(ns), ctypes.byref(no)))
        n_s, n_o = ns.value, no.value
        reasons, goal_of, edge = np.empty(n_o, np.int32), np.empty(n_o, np.int32), np.empty(n_o, np.int32)
        for k in range(n_o):
            r, gi, e = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
            self._check(_sc_gobj(self._h, k, ctypes.byref(r), ctypes.byref(gi)))
            self._check(_sc_gedge(self._h, k, ctypes.byref(e)))
            reasons[k], goal_of[k], edge[k] = r.value, gi.value, e.value
        rp, npts, rsp, nr = n.c_double_p(), ctypes.c_size_t(), n.c_uint32_p(), ctypes.c_size_t()
        self._check(_sc_region(self._h, ctypes.byref(rp), ctypes.byref(npts), ctypes.byref(rsp), ctypes.byref(nr)))
        xy = _copy(rp, (npts.value, 2), np.float64)
        region = Polygon(np.column_stack([xy, np.full(len(xy), fz.value)]) if len(xy) else np.zeros((0, 3)),
                         tuple(int(rsp[i]) for i in range(nr.value)))
        return GoalPlan(
            Outcome(oc.value), (msg.value or b"").decode(), fz.value, tuple(goals),
            _copy(xyy, (n_s, 3), np.float64), _copy(st, (n_s,), np.int32), _copy(sg, (n_s,), np.int32),
            _copy(so, (n_s, n_o), np.int32) if n_s and n_o else np.zeros((n_s, n_o), np.int32), reasons, goal_of,
            region, edge,
        )


def box_mesh(lo: Sequence[float], hi: Sequence[float]) -> tuple[F64, npt.NDArray[np.uint32]]:
    """Axis-aligned box [lo, hi] as (8, 3) vertices and (12, 3) outward-wound triangles."""
    lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[hi_a[0] if i & 1 else lo_a[0], hi_a[1] if i & 2 else lo_a[1], hi_a[2] if i & 4 else lo_a[2]]
                  for i in range(8)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    t = np.array([tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))], dtype=np.uint32)
    return v, t


__all__ = [
    "Role", "ObjectStatus", "Reason", "Outcome", "PlanSettings", "Scene", "Polygon", "Marks", "Base",
    "ProjectionObject", "Goal", "GoalPlan", "reason_str", "box_mesh",
]
