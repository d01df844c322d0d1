# SPDX-License-Identifier: Apache-2.0
"""Simulation core of libbimproj: BVH ray casting, the spinning LiDAR, drifting odometry and the
projector-light camera model. numpy in and out; inputs already float64/float32 C-contiguous are
passed to C without a copy, and outputs are numpy arrays the C code writes into directly.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native as n
from .sitemap import SiteMap

NO_ELEMENT = 0xFFFFFFFF  # BIMPROJ_NO_ELEMENT: no element set / nothing hit

F64 = npt.NDArray[np.float64]


class _RC(ctypes.Structure):
    pass


class _LI(ctypes.Structure):
    pass


class _OD(ctypes.Structure):
    pass


class _LM(ctypes.Structure):
    pass


_RCp, _LIp, _ODp, _LMp = (ctypes.POINTER(c) for c in (_RC, _LI, _OD, _LM))
_i = ctypes.c_int
_sz = ctypes.c_size_t
_d = ctypes.c_double
_dp = n.c_double_p
_u32p = n.c_uint32_p
_f32p = ctypes.POINTER(ctypes.c_float)
_i16p = ctypes.POINTER(ctypes.c_int16)
_i32p = ctypes.POINTER(ctypes.c_int32)
_u8p = ctypes.POINTER(ctypes.c_uint8)
_cp = ctypes.c_char_p

_rc_new = n.declare("bimproj_raycaster_new", _i, _dp, _sz, _u32p, _sz, _u32p, ctypes.POINTER(_RCp))
_rc_new_map = n.declare("bimproj_raycaster_new_from_site_map", _i, ctypes.c_void_p, ctypes.POINTER(_RCp))
_rc_free = n.declare("bimproj_raycaster_free", None, _RCp)
_rc_err = n.declare("bimproj_raycaster_last_error", _cp, _RCp)
_rc_stats = n.declare("bimproj_raycaster_stats", _i, _RCp, n.c_size_t_p, n.c_size_t_p, n.c_size_t_p)
_rc_brute = n.declare("bimproj_raycaster_set_brute_force", _i, _RCp, _i)
_rc_cast = n.declare("bimproj_raycaster_cast", _i, _RCp, _dp, _dp, _sz, _d, _d, _dp, _u32p, _u32p, _dp)
_rc_cast_f = n.declare("bimproj_raycaster_cast_f", _i, _RCp, _dp, _f32p, _sz, _d, _d, _dp, _u32p, _u32p, _dp)
_rc_blocked = n.declare("bimproj_raycaster_segments_blocked", _i, _RCp, _dp, _dp, _sz, _d, _u8p)

_li_new = n.declare("bimproj_lidar_new", _i, _cp, ctypes.POINTER(_LIp))
_li_free = n.declare("bimproj_lidar_free", None, _LIp)
_li_err = n.declare("bimproj_lidar_last_error", _cp, _LIp)
_li_mode = n.declare("bimproj_lidar_set_mode", _i, _LIp, _i, _d)
_li_beams = n.declare("bimproj_lidar_set_beams", _i, _LIp, _dp, _sz)
_li_range = n.declare("bimproj_lidar_set_range_limits", _i, _LIp, _d, _d)
_li_noise = n.declare("bimproj_lidar_set_range_noise", _i, _LIp, _d)
_li_drop = n.declare("bimproj_lidar_set_dropout", _i, _LIp, _d)
_li_info = n.declare("bimproj_lidar_info", _i, _LIp, n.c_size_t_p, ctypes.POINTER(_i), _dp, n.c_size_t_p)
_li_elev = n.declare("bimproj_lidar_beam_elevations", _i, _LIp, _dp, _sz)
_li_scan = n.declare(
    "bimproj_lidar_scan", _i, _LIp, _RCp, _dp, _dp, ctypes.c_uint64, _f32p, _i16p, _i32p, _f32p, _f32p, _u32p,
    _sz, n.c_size_t_p,
)

_od_new = n.declare("bimproj_odometry_new", _i, _dp, _d, _d, ctypes.POINTER(_ODp))
_od_free = n.declare("bimproj_odometry_free", None, _ODp)
_od_err = n.declare("bimproj_odometry_last_error", _cp, _ODp)
_od_update = n.declare("bimproj_odometry_update", _i, _ODp, _dp, _dp, _dp, _dp)

_lm_new = n.declare("bimproj_light_new", _i, ctypes.POINTER(_LMp))
_lm_free = n.declare("bimproj_light_free", None, _LMp)
_lm_err = n.declare("bimproj_light_last_error", _cp, _LMp)
_lm_proj = n.declare("bimproj_light_set_projector", _i, _LMp, _i, _i, _dp, _dp)
_lm_cam = n.declare("bimproj_light_set_camera", _i, _LMp, _i, _i, _dp, _dp)
_lm_cam_dist = n.declare("bimproj_light_set_camera_distortion", _i, _LMp, _dp)
_lm_ss = n.declare("bimproj_light_set_supersample", _i, _LMp, _i)
_lm_amb = n.declare("bimproj_light_set_ambient", _i, _LMp, _d)
_lm_shadow = n.declare("bimproj_light_set_shadows", _i, _LMp, _i)
_lm_render = n.declare("bimproj_light_render", _i, _LMp, _RCp, _dp, _u8p, _sz, _f32p, _dp, _u32p, _dp)


def _p(a: Any, ct: Any) -> Any:
    return None if a is None else a.ctypes.data_as(ct)


def _mat4(T: Any, name: str) -> F64:
    a = np.ascontiguousarray(T, dtype=np.float64)
    if a.shape != (4, 4):
        n.check(n.Status.INVALID_ARGUMENT, f"{name} must be a 4x4 matrix, got shape {a.shape}")
    return a


def _mat3(K: Any, name: str) -> F64:
    a = np.ascontiguousarray(K, dtype=np.float64)
    if a.shape != (3, 3):
        n.check(n.Status.INVALID_ARGUMENT, f"{name} must be a 3x3 matrix, got shape {a.shape}")
    return a


class _Handle(n.OwnedHandle):
    def __init__(self, h: Any) -> None:
        self._h = h


@dataclass(frozen=True)
class Hits:
    """First hits of a batch of rays; misses have t = inf and index NO_ELEMENT."""

    t: F64  # (N,) distance along the unit direction [m]
    triangle: npt.NDArray[np.uint32]  # (N,)
    element: npt.NDArray[np.uint32]  # (N,)
    normal: F64  # (N, 3) unit, facing the ray origin; 0 on a miss

    @property
    def hit(self) -> npt.NDArray[np.bool_]:
        return np.isfinite(self.t)


class Raycaster(_Handle):
    """BVH over a triangle mesh (binned SAH, exact double-precision hits)."""

    _free = _rc_free
    _last_error = _rc_err

    def __init__(self, vertices: Any, triangles: Any, triangle_element: Any = None) -> None:
        v = n.as_double_array(vertices, (3,), "vertices")
        t = np.asarray(triangles)
        if t.ndim != 2 or t.shape[1] != 3:
            n.check(n.Status.INVALID_ARGUMENT, f"triangles must have shape (T, 3), got {t.shape}")
        if t.size and t.min() < 0:
            n.check(n.Status.OUT_OF_RANGE, "triangle indices must be >= 0")
        t = np.ascontiguousarray(t, dtype=np.uint32)
        te = None
        if triangle_element is not None:
            te = np.ascontiguousarray(triangle_element, dtype=np.uint32)
            if te.shape != (t.shape[0],):
                n.check(n.Status.INVALID_ARGUMENT, f"triangle_element must have shape ({t.shape[0]},), got {te.shape}")
        h = _RCp()
        n.check(_rc_new(_p(v, _dp), v.shape[0], _p(t, _u32p), t.shape[0], _p(te, _u32p), ctypes.byref(h)),
                "cannot build the ray caster (empty, degenerate or invalid mesh)")
        super().__init__(h)

    @classmethod
    def from_site_map(cls, site_map: SiteMap) -> Raycaster:
        """Over the site map's mesh (bim frame); hits report its element indices."""
        self = cls.__new__(cls)
        h = _RCp()
        status = _rc_new_map(ctypes.cast(site_map._h, ctypes.c_void_p), ctypes.byref(h))
        if status == n.Status.STATE:
            n.check(status, "the site map has no mesh to cast rays against")
        n.check(status, "cannot build the ray caster from the site map's mesh")
        _Handle.__init__(self, h)
        return self

    def stats(self) -> dict[str, int]:
        a, b, c = _sz(), _sz(), _sz()
        self._check(_rc_stats(self._h, ctypes.byref(a), ctypes.byref(b), ctypes.byref(c)))
        return {"triangles": a.value, "nodes": b.value, "depth": c.value}

    def set_brute_force(self, on: bool) -> None:
        """Answer casts by testing every triangle (the slow reference)."""
        self._check(_rc_brute(self._h, 1 if on else 0))

    def cast(self, origin: Any, directions: Any, t_min: float = 0.0, t_max: float = float("inf")) -> Hits:
        """First hits of rays from one ``origin`` (3,) along ``directions`` (N, 3), float32 or float64."""
        o = np.ascontiguousarray(origin, dtype=np.float64).reshape(-1)
        if o.shape != (3,):
            n.check(n.Status.INVALID_ARGUMENT, "origin must have 3 elements")
        d = np.asarray(directions)
        if d.ndim != 2 or d.shape[1] != 3:
            n.check(n.Status.INVALID_ARGUMENT, f"directions must have shape (N, 3), got {d.shape}")
        N = d.shape[0]
        t = np.empty(N)
        tri = np.empty(N, dtype=np.uint32)
        el = np.empty(N, dtype=np.uint32)
        nrm = np.empty((N, 3))
        args = (t_min, t_max, _p(t, _dp), _p(tri, _u32p), _p(el, _u32p), _p(nrm, _dp))
        if d.dtype == np.float32:
            d = np.ascontiguousarray(d)
            self._check(_rc_cast_f(self._h, _p(o, _dp), _p(d, _f32p), N, *args))
        else:
            d = np.ascontiguousarray(d, dtype=np.float64)
            self._check(_rc_cast(self._h, _p(o, _dp), _p(d, _dp), N, *args))
        return Hits(t, tri, el, nrm)

    def segments_blocked(self, start: Any, end: Any, end_tol: float = 1e-3) -> npt.NDArray[np.bool_]:
        """Line of sight: True where a triangle lies between start[i] and end[i] (minus end_tol)."""
        a = n.as_double_array(start, (3,), "start")
        b = n.as_double_array(end, (3,), "end")
        if a.shape != b.shape:
            n.check(n.Status.INVALID_ARGUMENT, "start and end must have the same shape")
        out = np.empty(a.shape[0], dtype=np.uint8)
        self._check(_rc_blocked(self._h, _p(a, _dp), _p(b, _dp), a.shape[0], end_tol, _p(out, _u8p)))
        return out.astype(bool)


@dataclass(frozen=True)
class Scan:
    """One LiDAR sweep (valid returns only), points in the sensor frame at their firing time."""

    points: npt.NDArray[np.float32]  # (N, 3) [m]
    ring: npt.NDArray[np.int16]
    time_offset_us: npt.NDArray[np.int32]
    range: npt.NDArray[np.float32]
    intensity: npt.NDArray[np.float32]
    element: npt.NDArray[np.uint32]  # truth: element index hit


class Lidar(_Handle):
    """A spinning LiDAR: built-in profile ("os1-32", "os1-64", "os1-128") plus settings."""

    _free = _li_free
    _last_error = _li_err

    def __init__(self, profile: str = "os1-32", *, columns: int | None = None, rate_hz: float | None = None,
                 range_noise_m: float | None = None, dropout: float | None = None,
                 range_min: float | None = None, range_max: float | None = None,
                 elevation_rad: Any = None) -> None:
        h = _LIp()
        n.check(_li_new(profile.encode(), ctypes.byref(h)),
                f"unknown LiDAR profile '{profile}' (known: os1-32, os1-64, os1-128)")
        super().__init__(h)
        if columns is not None or rate_hz is not None:
            info = self.info()
            self._check(_li_mode(self._h, int(columns if columns is not None else info["columns"]),
                                 float(rate_hz if rate_hz is not None else info["rate_hz"])))
        if elevation_rad is not None:
            e = np.ascontiguousarray(elevation_rad, dtype=np.float64).reshape(-1)
            self._check(_li_beams(self._h, _p(e, _dp), e.size))
        if range_min is not None or range_max is not None:
            self._check(_li_range(self._h, float(0.3 if range_min is None else range_min),
                                  float(120.0 if range_max is None else range_max)))
        if range_noise_m is not None:
            self._check(_li_noise(self._h, float(range_noise_m)))
        if dropout is not None:
            self._check(_li_drop(self._h, float(dropout)))

    def info(self) -> dict[str, Any]:
        nb, cols, rate, mp = _sz(), _i(), _d(), _sz()
        self._check(_li_info(self._h, ctypes.byref(nb), ctypes.byref(cols), ctypes.byref(rate), ctypes.byref(mp)))
        return {"beams": nb.value, "columns": cols.value, "rate_hz": rate.value, "max_points": mp.value}

    def elevations(self) -> F64:
        nb = self.info()["beams"]
        out = np.empty(nb)
        self._check(_li_elev(self._h, _p(out, _dp), nb))
        return out

    def scan(self, caster: Raycaster, T_world_lidar_start: Any, T_world_lidar_end: Any | None = None,
             seed: int = 0) -> Scan:
        A = _mat4(T_world_lidar_start, "T_world_lidar_start")
        B = A if T_world_lidar_end is None else _mat4(T_world_lidar_end, "T_world_lidar_end")
        cap = self.info()["max_points"]
        pts = np.empty((cap, 3), dtype=np.float32)
        ring = np.empty(cap, dtype=np.int16)
        toff = np.empty(cap, dtype=np.int32)
        rng = np.empty(cap, dtype=np.float32)
        inten = np.empty(cap, dtype=np.float32)
        el = np.empty(cap, dtype=np.uint32)
        cnt = _sz()
        self._check(_li_scan(self._h, caster._h, _p(A, _dp), _p(B, _dp), int(seed) & 0xFFFFFFFFFFFFFFFF,
                             _p(pts, _f32p), _p(ring, _i16p), _p(toff, _i32p), _p(rng, _f32p), _p(inten, _f32p),
                             _p(el, _u32p), cap, ctypes.byref(cnt)))
        k = cnt.value
        return Scan(pts[:k], ring[:k], toff[:k], rng[:k], inten[:k], el[:k])


class Odometry(_Handle):
    """Drifting odometry in the robot's own map frame."""

    _free = _od_free
    _last_error = _od_err

    def __init__(self, T_map_base0: Any, scale_error: float = 0.0, yaw_drift_per_m: float = 0.0) -> None:
        T = _mat4(T_map_base0, "T_map_base0")
        h = _ODp()
        n.check(_od_new(_p(T, _dp), float(scale_error), float(yaw_drift_per_m), ctypes.byref(h)),
                "odometry needs a rigid start pose, |scale_error| < 0.5 and |yaw_drift_per_m| < 0.5")
        super().__init__(h)
        self.distance_m = 0.0

    def update(self, T_world_base_prev: Any, T_world_base_cur: Any) -> F64:
        """Integrate the true motion; returns the new T_map_base."""
        A = _mat4(T_world_base_prev, "T_world_base_prev")
        B = _mat4(T_world_base_cur, "T_world_base_cur")
        out = np.empty((4, 4))
        dist = _d()
        self._check(_od_update(self._h, _p(A, _dp), _p(B, _dp), _p(out, _dp), ctypes.byref(dist)))
        self.distance_m = dist.value
        return out


@dataclass(frozen=True)
class CameraView:
    image: npt.NDArray[np.float32]  # (H, W) in [0, 1]
    hit_points: F64 | None  # (H, W, 3) world hit at pixel centres, NaN where none [m]
    elements: npt.NDArray[np.uint32] | None  # (H, W)
    projector_uv: F64 | None  # (H, W, 2) projector pixel lighting each pixel centre, NaN if none


class LightModel(_Handle):
    """Camera on the projector head watching the projected light on the true surfaces."""

    _free = _lm_free
    _last_error = _lm_err

    def __init__(self, *, projector_size: tuple[int, int], projector_K: Any, camera_size: tuple[int, int],
                 camera_K: Any, T_projector_camera: Any, projector_distortion: Any = None,
                 camera_distortion: Any = None, supersample: int = 3, ambient: float = 0.05,
                 shadows: bool = True) -> None:
        h = _LMp()
        n.check(_lm_new(ctypes.byref(h)))
        super().__init__(h)
        Kp = _mat3(projector_K, "projector_K")
        dist = None
        if projector_distortion is not None:
            dist = np.ascontiguousarray(projector_distortion, dtype=np.float64).reshape(-1)
            if dist.shape != (5,):
                n.check(n.Status.INVALID_ARGUMENT, "projector_distortion must have 5 elements (k1 k2 p1 p2 k3)")
        self._check(_lm_proj(self._h, int(projector_size[0]), int(projector_size[1]), _p(Kp, _dp), _p(dist, _dp)))
        Kc = _mat3(camera_K, "camera_K")
        T = _mat4(T_projector_camera, "T_projector_camera")
        self._check(_lm_cam(self._h, int(camera_size[0]), int(camera_size[1]), _p(Kc, _dp), _p(T, _dp)))
        if camera_distortion is not None:
            cd = np.ascontiguousarray(camera_distortion, dtype=np.float64).reshape(-1)
            if cd.shape != (5,):
                n.check(n.Status.INVALID_ARGUMENT, "camera_distortion must have 5 elements (k1 k2 p1 p2 k3)")
            self._check(_lm_cam_dist(self._h, _p(cd, _dp)))
        self._check(_lm_ss(self._h, int(supersample)))
        self._check(_lm_amb(self._h, float(ambient)))
        self._check(_lm_shadow(self._h, 1 if shadows else 0))
        self.projector_size = (int(projector_size[0]), int(projector_size[1]))
        self.camera_size = (int(camera_size[0]), int(camera_size[1]))

    def render(self, caster: Raycaster, T_world_projector: Any, projector_image: Any, *,
               with_geometry: bool = False) -> CameraView:
        """``projector_image``: (H, W) uint8 of the projector's size."""
        T = _mat4(T_world_projector, "T_world_projector")
        img = np.ascontiguousarray(projector_image, dtype=np.uint8)
        pw, ph = self.projector_size
        if img.shape != (ph, pw):
            n.check(n.Status.INVALID_ARGUMENT, f"projector image must have shape ({ph}, {pw}), got {img.shape}")
        cw, chh = self.camera_size
        out = np.empty((chh, cw), dtype=np.float32)
        hits = np.empty((chh, cw, 3)) if with_geometry else None
        el = np.empty((chh, cw), dtype=np.uint32) if with_geometry else None
        uv = np.empty((chh, cw, 2)) if with_geometry else None
        self._check(_lm_render(self._h, caster._h, _p(T, _dp), _p(img, _u8p), img.size, _p(out, _f32p),
                               _p(hits, _dp), _p(el, _u32p), _p(uv, _dp)))
        return CameraView(out, hits, el, uv)


__all__ = ["NO_ELEMENT", "Hits", "Raycaster", "Scan", "Lidar", "Odometry", "CameraView", "LightModel"]
