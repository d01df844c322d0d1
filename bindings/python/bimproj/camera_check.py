# SPDX-License-Identifier: Apache-2.0
"""The closed-loop camera check: each lit outline's light found in the check camera's image and
measured on its surface against where the BIM puts it; the projector pose refined from all of them.

Typical use (the daemon does the same through the C API)::

    cc = CameraCheck(); cc.set_camera(w, h, K, dist, T_projector_camera)   # from CAMERA_FRAME
    cc.add_outline(item, guid, normal, vertices, ring_start)               # what the renderer got
    r = cc.run(gray, T_bim_projector)     # r.outlines[i].outcome, .offset_mm, r.T_bim_projector ...

What a head-mounted camera can and cannot see is in docs/camera-check.md.
"""

from __future__ import annotations

import ctypes
import enum
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native as n


class CheckOutcome(enum.IntEnum):
    """Outcome of one outline (bimproj_check_outcome); only PASSED may stay lit."""

    PASSED = 0
    FAILED = 1
    NOT_FOUND = 2
    NOT_IN_VIEW = 3


class _CC(ctypes.Structure):
    pass


_CCp = ctypes.POINTER(_CC)
_i, _sz, _d, _cp, _u32 = ctypes.c_int, ctypes.c_size_t, ctypes.c_double, ctypes.c_char_p, ctypes.c_uint32
_dp, _szp = n.c_double_p, n.c_size_t_p
_ip = ctypes.POINTER(_i)
_u8p = ctypes.POINTER(ctypes.c_uint8)
_u32p = ctypes.POINTER(_u32)

_new = n.declare("bimproj_camera_check_new", _i, ctypes.POINTER(_CCp))
_free = n.declare("bimproj_camera_check_free", None, _CCp)
_err = n.declare("bimproj_camera_check_last_error", _cp, _CCp)
_set = n.declare("bimproj_camera_check_set_param", _i, _CCp, _cp, _d)
_get = n.declare("bimproj_camera_check_get_param", _i, _CCp, _cp, _dp)
_cam = n.declare("bimproj_camera_check_set_camera", _i, _CCp, _i, _i, _dp, _dp, _dp)
_clear = n.declare("bimproj_camera_check_clear_outlines", _i, _CCp)
_add = n.declare("bimproj_camera_check_add_outline", _i, _CCp, _u32, _cp, _dp, _dp, _sz, _u32p, _sz)
_run = n.declare("bimproj_camera_check_run", _i, _CCp, _u8p, _i, _i, _sz, _dp, _szp)
_count = n.declare("bimproj_camera_check_count", _i, _CCp, _szp)
_oget = n.declare("bimproj_camera_check_outline_get", _i, _CCp, _sz, _u32p, _szp, _ip, ctypes.POINTER(_cp),
                  ctypes.POINTER(_cp))
_ooff = n.declare("bimproj_camera_check_outline_offset", _i, _CCp, _sz, _dp, _dp, _dp, _dp)
_oaxes = n.declare("bimproj_camera_check_outline_axes", _i, _CCp, _sz, _dp, _dp)
_osamp = n.declare("bimproj_camera_check_outline_samples", _i, _CCp, _sz, _szp, _szp, _szp, _szp)
_refined = n.declare("bimproj_camera_check_refined", _i, _CCp, _dp, _ip, ctypes.POINTER(_cp))
_uc = n.declare("bimproj_camera_check_unconstrained_count", _i, _CCp, _szp)
_ug = n.declare("bimproj_camera_check_unconstrained_get", _i, _CCp, _sz, _dp, _dp)
_metrics = n.declare("bimproj_camera_check_metrics", _i, _CCp, _dp, _sz, _szp)

METRIC_NAMES = (
    "passed", "failed", "not_found", "worst_error_mm", "rms_before_mm", "rms_after_mm", "correction_m",
    "correction_deg", "samples_used", "lever_arm_m", "time", "worst_after_mm",
)


@dataclass(frozen=True)
class OutlineCheck:
    item: int
    outline: int  # its number among the item's outlines, in order of addition
    guid: str
    outcome: CheckOutcome
    reason: str  # "" when passed
    offset_mm: npt.NDArray[np.float64] | None  # (2,) along axis_u, axis_v; None when not measured
    rotation_deg: float | None  # about the surface normal, counter-clockwise seen from the room
    max_error_mm: float | None  # worst sample's distance across its line
    rms_mm: float | None
    axis_u: npt.NDArray[np.float64]
    axis_v: npt.NDArray[np.float64]
    samples: int
    in_view: int
    found: int
    used: int

    @property
    def measured(self) -> bool:
        return self.outcome in (CheckOutcome.PASSED, CheckOutcome.FAILED)


@dataclass(frozen=True)
class Unconstrained:
    twist: npt.NDArray[np.float64]  # (6,) tx ty tz [m], rx ry rz [rad], bim, about the projector centre
    std_mm: float  # its 1-sigma at the surfaces


@dataclass(frozen=True)
class CheckResult:
    outlines: tuple[OutlineCheck, ...]
    T_bim_projector: npt.NDArray[np.float64] | None  # refined; None when not refined (see refine_reason)
    observable: bool  # every pose direction constrained
    refine_reason: str
    unconstrained: tuple[Unconstrained, ...]
    metrics: dict[str, float]


class CameraCheck(n.OwnedHandle):
    """The check of one camera against the outlines of the lit frame."""

    _free, _last_error = staticmethod(_free), staticmethod(_err)

    def __init__(self, **params: float) -> None:
        h = _CCp()
        n.check(_new(ctypes.byref(h)))
        self._h = h
        self._size: tuple[int, int] | None = None
        for k, v in params.items():
            self.set_param(k, v)

    def set_param(self, name: str, value: float) -> None:
        self._check(_set(self._h, name.encode(), float(value)))

    def get_param(self, name: str) -> float:
        v = _d()
        self._check(_get(self._h, name.encode(), ctypes.byref(v)))
        return v.value

    def set_camera(self, width: int, height: int, K: Any, distortion: Any, T_projector_camera: Any) -> None:
        Km = np.ascontiguousarray(K, dtype=np.float64)
        if Km.shape != (3, 3):
            n.check(n.Status.INVALID_ARGUMENT, f"K must have shape (3, 3), got {Km.shape}")
        dist = None
        if distortion is not None:
            dist = np.ascontiguousarray(distortion, dtype=np.float64).reshape(-1)
            if dist.shape != (5,):
                n.check(n.Status.INVALID_ARGUMENT, "distortion must have 5 elements (k1 k2 p1 p2 k3)")
        T = np.ascontiguousarray(T_projector_camera, dtype=np.float64)
        if T.shape != (4, 4):
            n.check(n.Status.INVALID_ARGUMENT, f"T_projector_camera must have shape (4, 4), got {T.shape}")
        self._check(_cam(self._h, int(width), int(height), Km.ctypes.data_as(_dp),
                         None if dist is None else dist.ctypes.data_as(_dp), T.ctypes.data_as(_dp)))
        self._size = (int(width), int(height))

    def clear_outlines(self) -> None:
        self._check(_clear(self._h))

    def add_outline(self, item: int, guid: str, normal: Any, vertices: Any, ring_start: Any = None) -> None:
        nv = np.ascontiguousarray(normal, dtype=np.float64).reshape(-1)
        if nv.shape != (3,):
            n.check(n.Status.INVALID_ARGUMENT, "normal must have 3 elements")
        v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3) if len(vertices) else np.empty((0, 3))
        rings = None if ring_start is None else np.ascontiguousarray(ring_start, dtype=np.uint32).reshape(-1)
        self._check(_add(self._h, int(item), guid.encode(), nv.ctypes.data_as(_dp), v.ctypes.data_as(_dp), v.shape[0],
                         None if rings is None else rings.ctypes.data_as(_u32p), 0 if rings is None else rings.size))

    def run(self, gray: Any, T_bim_projector: Any) -> CheckResult:
        """``gray``: (H, W) uint8 camera image of the frame rendered at ``T_bim_projector``."""
        img = np.ascontiguousarray(gray, dtype=np.uint8)
        if img.ndim != 2:
            n.check(n.Status.INVALID_ARGUMENT, f"the camera image must be 2-D (H, W), got shape {img.shape}")
        T = np.ascontiguousarray(T_bim_projector, dtype=np.float64)
        if T.shape != (4, 4):
            n.check(n.Status.INVALID_ARGUMENT, f"T_bim_projector must have shape (4, 4), got {T.shape}")
        self._check(_run(self._h, img.ctypes.data_as(_u8p), img.shape[1], img.shape[0], img.strides[0],
                         T.ctypes.data_as(_dp), None))
        return self._result()

    def _result(self) -> CheckResult:
        c = ctypes.c_size_t()
        self._check(_count(self._h, ctypes.byref(c)))
        outs = []
        for i in range(c.value):
            item, idx, oc, guid, why = _u32(), ctypes.c_size_t(), _i(), _cp(), _cp()
            self._check(_oget(self._h, i, ctypes.byref(item), ctypes.byref(idx), ctypes.byref(oc), ctypes.byref(guid),
                              ctypes.byref(why)))
            u, v = np.empty(3), np.empty(3)
            self._check(_oaxes(self._h, i, u.ctypes.data_as(_dp), v.ctypes.data_as(_dp)))
            s = [ctypes.c_size_t() for _ in range(4)]
            self._check(_osamp(self._h, i, *[ctypes.byref(x) for x in s]))
            outcome = CheckOutcome(oc.value)
            off: npt.NDArray[np.float64] | None = None
            rot = worst = rms = None
            if outcome in (CheckOutcome.PASSED, CheckOutcome.FAILED):
                o, r, w, q = np.empty(2), _d(), _d(), _d()
                self._check(_ooff(self._h, i, o.ctypes.data_as(_dp), ctypes.byref(r), ctypes.byref(w), ctypes.byref(q)))
                off, rot, worst, rms = o, r.value, w.value, q.value
            outs.append(OutlineCheck(item.value, idx.value, (guid.value or b"").decode(errors="replace"), outcome,
                                     (why.value or b"").decode(errors="replace"), off, rot, worst, rms, u, v,
                                     *[x.value for x in s]))
        T: npt.NDArray[np.float64] | None = np.empty((4, 4))
        obs, why = _i(), _cp()
        if _refined(self._h, T.ctypes.data_as(_dp), ctypes.byref(obs), ctypes.byref(why)) != 0:  # type: ignore[union-attr]
            T = None
        reason = (why.value or b"").decode(errors="replace")
        self._check(_uc(self._h, ctypes.byref(c)))
        unc = []
        for i in range(c.value):
            tw, sd = np.empty(6), _d()
            self._check(_ug(self._h, i, tw.ctypes.data_as(_dp), ctypes.byref(sd)))
            unc.append(Unconstrained(tw, sd.value))
        m = (ctypes.c_double * len(METRIC_NAMES))()
        self._check(_metrics(self._h, m, len(METRIC_NAMES), None))
        return CheckResult(tuple(outs), T, bool(obs.value), reason, tuple(unc),
                           dict(zip(METRIC_NAMES, list(m), strict=True)))


__all__ = ["CameraCheck", "CheckResult", "CheckOutcome", "OutlineCheck", "Unconstrained", "METRIC_NAMES"]
