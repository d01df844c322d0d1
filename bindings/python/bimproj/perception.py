# SPDX-License-Identifier: Apache-2.0
"""Perception: the local map, plane segmentation and BIM-SLAM alignment of libbimproj.

Typical use (the daemon does the same through the C API)::

    lm = LocalMap(); lm.set_extrinsics(T_base_lidar)
    lm.add_odometry(utime, T_map_base); lm.add_scan(utime, points_lidar, time_offsets)
    planes = PlaneSet(); planes.segment_local_map(lm)
    result = Alignment().run(planes, site_map)   # result.outcome, result.T_bim_map, ...
"""

from __future__ import annotations

import ctypes
import enum
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native as n
from .sitemap import _H as _SiteH
from .sitemap import Label, SiteMap


class Orientation(enum.IntEnum):
    OTHER = 0
    HORIZONTAL = 1
    VERTICAL = 2


class OpeningType(enum.IntEnum):
    DOOR = 1
    WINDOW = 2


class Outcome(enum.IntEnum):
    """Verdict of an alignment run; only ALIGNED carries a usable T_bim_map."""

    ALIGNED = 0
    AMBIGUOUS = 1
    REFUSED = 2
    INSUFFICIENT = 3


class _LM(ctypes.Structure):
    pass


class _PS(ctypes.Structure):
    pass


class _AL(ctypes.Structure):
    pass


_LMp, _PSp, _ALp = ctypes.POINTER(_LM), ctypes.POINTER(_PS), ctypes.POINTER(_AL)
_i, _sz, _d, _cp = ctypes.c_int, ctypes.c_size_t, ctypes.c_double, ctypes.c_char_p
_fp = ctypes.POINTER(ctypes.c_float)
_dp, _szp, _u32p = n.c_double_p, n.c_size_t_p, n.c_uint32_p
_u64p = ctypes.POINTER(ctypes.c_uint64)

_lm_new = n.declare("bimproj_local_map_new", _i, ctypes.POINTER(_LMp))
_lm_free = n.declare("bimproj_local_map_free", None, _LMp)
_lm_err = n.declare("bimproj_local_map_last_error", _cp, _LMp)
_lm_set = n.declare("bimproj_local_map_set_param", _i, _LMp, _cp, _d)
_lm_get = n.declare("bimproj_local_map_get_param", _i, _LMp, _cp, _dp)
_lm_ext = n.declare("bimproj_local_map_set_extrinsics", _i, _LMp, _dp)
_lm_odo = n.declare("bimproj_local_map_add_odometry", _i, _LMp, ctypes.c_int64, _dp)
_lm_scan = n.declare("bimproj_local_map_add_scan", _i, _LMp, ctypes.c_int64, _fp, _sz, _fp)
_lm_pts = n.declare("bimproj_local_map_points", _i, _LMp, ctypes.POINTER(_fp), ctypes.POINTER(_fp), _szp)
_lm_stats = n.declare("bimproj_local_map_stats", _i, _LMp, _u64p, _sz, _szp)
_lm_pose = n.declare("bimproj_local_map_pose", _i, _LMp, _dp)
_lm_corr = n.declare("bimproj_local_map_correction", _i, _LMp, _dp)
_lm_clear = n.declare("bimproj_local_map_clear", _i, _LMp)

_ps_new = n.declare("bimproj_plane_set_new", _i, ctypes.POINTER(_PSp))
_ps_free = n.declare("bimproj_plane_set_free", None, _PSp)
_ps_err = n.declare("bimproj_plane_set_last_error", _cp, _PSp)
_ps_set = n.declare("bimproj_plane_set_set_param", _i, _PSp, _cp, _d)
_ps_get_param = n.declare("bimproj_plane_set_get_param", _i, _PSp, _cp, _dp)
_ps_seg = n.declare("bimproj_plane_set_segment", _i, _PSp, _fp, _fp, _sz)
_ps_seg_lm = n.declare("bimproj_plane_set_segment_local_map", _i, _PSp, _LMp)
_ps_add = n.declare("bimproj_plane_set_add", _i, _PSp, _dp, _dp, _i, _dp, _sz, ctypes.c_uint32, _szp)
_ps_count = n.declare("bimproj_plane_set_count", _i, _PSp, _szp)
_ps_get = n.declare(
    "bimproj_plane_set_get", _i, _PSp, _sz, _dp, _dp, _dp, ctypes.POINTER(_i), ctypes.POINTER(_i), _szp, _dp, _dp,
    _u32p,
)
_ps_hull = n.declare("bimproj_plane_set_hull", _i, _PSp, _sz, ctypes.POINTER(_dp), _szp)
_ps_inl = n.declare("bimproj_plane_set_inliers", _i, _PSp, _sz, ctypes.POINTER(_u32p), _szp)
_ps_oc = n.declare("bimproj_plane_set_opening_count", _i, _PSp, _sz, _szp)
_ps_og = n.declare(
    "bimproj_plane_set_opening_get", _i, _PSp, _sz, _sz, ctypes.POINTER(_i), _dp, _dp, _dp, _dp, _dp,
)
_ps_clear = n.declare("bimproj_plane_set_clear", _i, _PSp)

_al_new = n.declare("bimproj_alignment_new", _i, ctypes.POINTER(_ALp))
_al_free = n.declare("bimproj_alignment_free", None, _ALp)
_al_err = n.declare("bimproj_alignment_last_error", _cp, _ALp)
_al_set = n.declare("bimproj_alignment_set_param", _i, _ALp, _cp, _d)
_al_get = n.declare("bimproj_alignment_get_param", _i, _ALp, _cp, _dp)
_al_run = n.declare("bimproj_alignment_run", _i, _ALp, _PSp, _SiteH, ctypes.POINTER(_i))
_al_verdict = n.declare("bimproj_alignment_verdict", _i, _ALp, ctypes.POINTER(_i), ctypes.POINTER(_cp))
_al_T = n.declare("bimproj_alignment_transform", _i, _ALp, _dp)
_al_hyp = n.declare("bimproj_alignment_hypothesis", _i, _ALp, _i, _dp, _dp, _szp, _szp)
_al_mc = n.declare("bimproj_alignment_match_count", _i, _ALp, _szp)
_al_mg = n.declare("bimproj_alignment_match_get", _i, _ALp, _sz, _szp, _szp, _dp, _dp, ctypes.POINTER(_i))
_al_metrics = n.declare("bimproj_alignment_metrics", _i, _ALp, _dp, _sz, _szp)

STAT_NAMES = (
    "scans_added", "scans_rejected", "points_in", "points_non_finite", "points_out_of_range", "dropped_cap",
    "dropped_radius", "odometry_accepted", "odometry_rejected", "icp_applied", "icp_refused", "points",
)
METRIC_NAMES = (
    "detected", "matched", "ratio", "distance_mean", "distance_rmse", "distance_max", "normal_mean",
    "normal_rmse", "normal_max", "hypotheses", "observed_area", "support", "conflict", "runner_up_support",
    "runner_up_conflict", "zone_discarded",
)


def _mat(T: Any) -> Any:
    a = np.ascontiguousarray(T, dtype=np.float64)
    if a.shape != (4, 4):
        n.check(n.Status.INVALID_ARGUMENT, f"a transform must have shape (4, 4), got {a.shape}")
    return a


def _points(a: Any, name: str) -> Any:
    arr = np.ascontiguousarray(a, dtype=np.float32)
    if arr.ndim != 2 or arr.shape[1] != 3:
        n.check(n.Status.INVALID_ARGUMENT, f"{name} must have shape (N, 3), got {arr.shape}")
    return arr


class _Wrapped(n.OwnedHandle):
    """A handle whose settings go by name (``_setp`` / ``_getp``: its set/get_param C functions)."""

    _setp: Any = None
    _getp: Any = None

    def set_param(self, name: str, value: float) -> None:
        self._check(type(self)._setp(self._h, name.encode(), float(value)))

    def get_param(self, name: str) -> float:
        v = ctypes.c_double()
        self._check(type(self)._getp(self._h, name.encode(), ctypes.byref(v)))
        return v.value


class LocalMap(_Wrapped):
    """Odometry + LiDAR sweeps -> voxel-filtered points in the map frame."""

    _free, _last_error, _setp, _getp = staticmethod(_lm_free), staticmethod(_lm_err), staticmethod(_lm_set), staticmethod(_lm_get)

    def __init__(self, **params: float) -> None:
        h = _LMp()
        n.check(_lm_new(ctypes.byref(h)))
        self._h = h
        for k, v in params.items():
            self.set_param(k, v)

    def set_extrinsics(self, T_base_lidar: Any) -> None:
        self._check(_lm_ext(self._h, _mat(T_base_lidar).ctypes.data_as(_dp)))

    def add_odometry(self, utime: int, T_map_base: Any) -> None:
        self._check(_lm_odo(self._h, int(utime), _mat(T_map_base).ctypes.data_as(_dp)))

    def add_scan(self, utime: int, points_lidar: Any, time_offsets: Any = None) -> None:
        p = _points(points_lidar, "points_lidar")
        t_p = None
        if time_offsets is not None:
            t = np.ascontiguousarray(time_offsets, dtype=np.float32)
            if t.shape != (p.shape[0],):
                n.check(n.Status.INVALID_ARGUMENT, f"time_offsets must have shape ({p.shape[0]},), got {t.shape}")
            t_p = t.ctypes.data_as(_fp)
        self._check(_lm_scan(self._h, int(utime), p.ctypes.data_as(_fp), p.shape[0], t_p))

    def points(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """Copies of the map points (N, 3) and their summed view directions (N, 3)."""
        pp, vp, c = _fp(), _fp(), ctypes.c_size_t()
        self._check(_lm_pts(self._h, ctypes.byref(pp), ctypes.byref(vp), ctypes.byref(c)))
        if c.value == 0:
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32)
        return (np.ctypeslib.as_array(pp, shape=(c.value, 3)).copy(),
                np.ctypeslib.as_array(vp, shape=(c.value, 3)).copy())

    def stats(self) -> dict[str, int]:
        out = (ctypes.c_uint64 * len(STAT_NAMES))()
        self._check(_lm_stats(self._h, out, len(STAT_NAMES), None))
        return dict(zip(STAT_NAMES, (int(v) for v in out), strict=False))

    def pose(self) -> npt.NDArray[np.float64]:
        T = np.empty((4, 4))
        self._check(_lm_pose(self._h, T.ctypes.data_as(_dp)))
        return T

    def correction(self) -> npt.NDArray[np.float64]:
        T = np.empty((4, 4))
        self._check(_lm_corr(self._h, T.ctypes.data_as(_dp)))
        return T

    def clear(self) -> None:
        self._check(_lm_clear(self._h))


@dataclass(frozen=True)
class Opening:
    type: OpeningType
    corner_min: npt.NDArray[np.float64]  # map [m]
    corner_max: npt.NDArray[np.float64]
    width: float
    height: float
    sill: float


@dataclass(frozen=True)
class Plane:
    index: int
    centroid: npt.NDArray[np.float64]  # map [m]
    normal: npt.NDArray[np.float64]
    offset: float
    orientation: Orientation
    label: Label
    num_inliers: int
    rms: float
    area: float
    opening_mask: int
    hull: npt.NDArray[np.float64]  # (K, 3) map [m]
    openings: tuple[Opening, ...]


class PlaneSet(_Wrapped):
    """Planes segmented from a map (or added by hand), labelled and opening-classified."""

    _free, _last_error, _setp, _getp = staticmethod(_ps_free), staticmethod(_ps_err), staticmethod(_ps_set), staticmethod(_ps_get_param)

    def __init__(self, **params: float) -> None:
        h = _PSp()
        n.check(_ps_new(ctypes.byref(h)))
        self._h = h
        for k, v in params.items():
            self.set_param(k, v)

    def segment(self, points_map: Any, view_dirs: Any = None) -> None:
        p = _points(points_map, "points_map")
        v_p = None
        if view_dirs is not None:
            v = _points(view_dirs, "view_dirs")
            if v.shape != p.shape:
                n.check(n.Status.INVALID_ARGUMENT, "view_dirs must have the shape of points_map")
            v_p = v.ctypes.data_as(_fp)
        self._check(_ps_seg(self._h, p.ctypes.data_as(_fp), v_p, p.shape[0]))

    def segment_local_map(self, local_map: LocalMap) -> None:
        self._check(_ps_seg_lm(self._h, local_map._h))

    def add(self, centroid: Any, normal: Any, label: Label | int, hull: Any, opening_mask: int = 0) -> int:
        c = np.ascontiguousarray(centroid, dtype=np.float64).reshape(3)
        nn = np.ascontiguousarray(normal, dtype=np.float64).reshape(3)
        h = n.as_double_array(hull, (3,), "hull")
        idx = ctypes.c_size_t()
        self._check(_ps_add(self._h, c.ctypes.data_as(_dp), nn.ctypes.data_as(_dp), int(label), h.ctypes.data_as(_dp),
                            h.shape[0], int(opening_mask), ctypes.byref(idx)))
        return idx.value

    def __len__(self) -> int:
        c = ctypes.c_size_t()
        self._check(_ps_count(self._h, ctypes.byref(c)))
        return c.value

    def __getitem__(self, i: int) -> Plane:
        if i < 0:
            i += len(self)
        if i < 0:
            n.check(n.Status.OUT_OF_RANGE, "plane index is negative")
        c, nn, off = (ctypes.c_double * 3)(), (ctypes.c_double * 3)(), ctypes.c_double()
        ori, lab, inl, rms, area, mask = _i(), _i(), ctypes.c_size_t(), ctypes.c_double(), ctypes.c_double(), ctypes.c_uint32()
        self._check(_ps_get(self._h, i, c, nn, ctypes.byref(off), ctypes.byref(ori), ctypes.byref(lab), ctypes.byref(inl),
                            ctypes.byref(rms), ctypes.byref(area), ctypes.byref(mask)))
        hp, hn = _dp(), ctypes.c_size_t()
        self._check(_ps_hull(self._h, i, ctypes.byref(hp), ctypes.byref(hn)))
        hull = np.ctypeslib.as_array(hp, shape=(hn.value, 3)).copy() if hn.value else np.zeros((0, 3))
        no = ctypes.c_size_t()
        self._check(_ps_oc(self._h, i, ctypes.byref(no)))
        ops = []
        for k in range(no.value):
            t, lo, hi = _i(), (ctypes.c_double * 3)(), (ctypes.c_double * 3)()
            w, ht, sill = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
            self._check(_ps_og(self._h, i, k, ctypes.byref(t), lo, hi, ctypes.byref(w), ctypes.byref(ht), ctypes.byref(sill)))
            ops.append(Opening(OpeningType(t.value), np.array(lo[:]), np.array(hi[:]), w.value, ht.value, sill.value))
        return Plane(i, np.array(c[:]), np.array(nn[:]), off.value, Orientation(ori.value), Label(lab.value), inl.value,
                     rms.value, area.value, mask.value, hull, tuple(ops))

    def __iter__(self) -> Any:
        for i in range(len(self)):
            yield self[i]

    def inliers(self, i: int) -> npt.NDArray[np.uint32]:
        p, c = _u32p(), ctypes.c_size_t()
        self._check(_ps_inl(self._h, i, ctypes.byref(p), ctypes.byref(c)))
        return np.ctypeslib.as_array(p, shape=(c.value,)).copy() if c.value else np.zeros(0, np.uint32)

    def clear(self) -> None:
        self._check(_ps_clear(self._h))


@dataclass(frozen=True)
class Match:
    plane_index: int
    surface_index: int
    distance: float  # [m]
    angle: float  # [rad]
    semantic: bool


@dataclass(frozen=True)
class Hypothesis:
    T_bim_map: npt.NDArray[np.float64]
    score: float
    n_geom: int
    n_sem: int


@dataclass(frozen=True)
class AlignmentResult:
    outcome: Outcome
    reason: str
    T_bim_map: npt.NDArray[np.float64] | None  # None unless ALIGNED: no alignment is claimed
    best: Hypothesis | None
    second: Hypothesis | None
    matches: tuple[Match, ...]
    metrics: dict[str, float]

    @property
    def aligned(self) -> bool:
        return self.outcome == Outcome.ALIGNED


class Alignment(_Wrapped):
    """Semantic plane-based BIM-SLAM alignment (paper eqs. 3-5)."""

    _free, _last_error, _setp, _getp = staticmethod(_al_free), staticmethod(_al_err), staticmethod(_al_set), staticmethod(_al_get)

    def __init__(self, **params: float) -> None:
        h = _ALp()
        n.check(_al_new(ctypes.byref(h)))
        self._h = h
        for k, v in params.items():
            self.set_param(k, v)

    def _hyp(self, rank: int) -> Hypothesis | None:
        T, s, g, m = np.empty((4, 4)), ctypes.c_double(), ctypes.c_size_t(), ctypes.c_size_t()
        st = _al_hyp(self._h, rank, T.ctypes.data_as(_dp), ctypes.byref(s), ctypes.byref(g), ctypes.byref(m))
        if st == 6:  # not found
            return None
        self._check(st)
        return Hypothesis(T, s.value, g.value, m.value)

    def run(self, planes: PlaneSet, site: SiteMap) -> AlignmentResult:
        out = _i()
        self._check(_al_run(self._h, planes._h, site._h, ctypes.byref(out)))
        reason = _cp()
        self._check(_al_verdict(self._h, ctypes.byref(out), ctypes.byref(reason)))
        outcome = Outcome(out.value)
        T = None
        if outcome == Outcome.ALIGNED:
            T = np.empty((4, 4))
            self._check(_al_T(self._h, T.ctypes.data_as(_dp)))
        nm = ctypes.c_size_t()
        self._check(_al_mc(self._h, ctypes.byref(nm)))
        matches = []
        for i in range(nm.value):
            p, s, d, a, sem = ctypes.c_size_t(), ctypes.c_size_t(), ctypes.c_double(), ctypes.c_double(), _i()
            self._check(_al_mg(self._h, i, ctypes.byref(p), ctypes.byref(s), ctypes.byref(d), ctypes.byref(a), ctypes.byref(sem)))
            matches.append(Match(p.value, s.value, d.value, a.value, bool(sem.value)))
        vals = (ctypes.c_double * len(METRIC_NAMES))()
        self._check(_al_metrics(self._h, vals, len(METRIC_NAMES), None))
        return AlignmentResult(outcome, (reason.value or b"").decode(), T, self._hyp(0), self._hyp(1), tuple(matches),
                               dict(zip(METRIC_NAMES, vals[:], strict=False)))


__all__ = [
    "LocalMap", "PlaneSet", "Plane", "Opening", "OpeningType", "Orientation", "Alignment", "AlignmentResult",
    "Hypothesis", "Match", "Outcome",
]
