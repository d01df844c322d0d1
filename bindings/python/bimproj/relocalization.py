# SPDX-License-Identifier: Apache-2.0
"""Re-localisation at the stand: T_bim_base from a static scan against the site map's surfaces.

Typical use (the daemon does the same through the C API)::

    rl = Relocalizer(); rl.set_site_map(site_map)       # index built once per site map
    r = rl.run(points_base, T_bim_base_prior)           # r.outcome, r.T_bim_base, r.covariance ...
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
from .sitemap import SiteMap


class RelocOutcome(enum.IntEnum):
    """Verdict of a run; only OK may drive the projector."""

    OK = 0
    DEGENERATE = 1
    POOR_FIT = 2
    NO_DATA = 3


class _RL(ctypes.Structure):
    pass


_RLp = ctypes.POINTER(_RL)
_i, _sz, _d, _cp = ctypes.c_int, ctypes.c_size_t, ctypes.c_double, ctypes.c_char_p
_fp = ctypes.POINTER(ctypes.c_float)
_dp, _szp = n.c_double_p, n.c_size_t_p
_ip = ctypes.POINTER(_i)

_new = n.declare("bimproj_relocalizer_new", _i, ctypes.POINTER(_RLp))
_free = n.declare("bimproj_relocalizer_free", None, _RLp)
_err = n.declare("bimproj_relocalizer_last_error", _cp, _RLp)
_set = n.declare("bimproj_relocalizer_set_param", _i, _RLp, _cp, _d)
_get = n.declare("bimproj_relocalizer_get_param", _i, _RLp, _cp, _dp)
_site = n.declare("bimproj_relocalizer_set_site_map", _i, _RLp, _SiteH)
_run = n.declare("bimproj_relocalizer_run", _i, _RLp, _fp, _sz, _dp, _ip)
_verdict = n.declare("bimproj_relocalizer_verdict", _i, _RLp, _ip, ctypes.POINTER(_cp))
_estimate = n.declare("bimproj_relocalizer_estimate", _i, _RLp, _dp)
_cov = n.declare("bimproj_relocalizer_covariance", _i, _RLp, _dp, _dp)
_dc = n.declare("bimproj_relocalizer_degenerate_count", _i, _RLp, _szp)
_dg = n.declare("bimproj_relocalizer_degenerate_get", _i, _RLp, _sz, _dp, _ip)
_metrics = n.declare("bimproj_relocalizer_metrics", _i, _RLp, _dp, _sz, _szp)
_sc = n.declare("bimproj_relocalizer_surface_count", _i, _RLp, _szp)
_sg = n.declare("bimproj_relocalizer_surface_get", _i, _RLp, _sz, _szp, _szp, _dp, _dp, _ip)

METRIC_NAMES = (
    "points_in", "points_used", "inliers", "inlier_ratio", "rms", "iterations", "time", "prior_translation",
    "prior_rotation", "min_eigenvalue",
)


@dataclass(frozen=True)
class SurfaceResidual:
    surface_index: int
    guid: str
    points: int
    mean: float  # signed, along the surface normal [m]
    rms: float
    flagged: bool


@dataclass(frozen=True)
class Degenerate:
    direction: npt.NDArray[np.float64]  # unit, bim
    kind: str  # "translation" (along) or "rotation" (about)


@dataclass(frozen=True)
class RelocResult:
    outcome: RelocOutcome
    reason: str
    T_bim_base: npt.NDArray[np.float64] | None  # the estimate, whatever the verdict (None without one)
    covariance: npt.NDArray[np.float64]  # (6, 6) x y z rx ry rz
    eigenvalues: npt.NDArray[np.float64]
    degenerate: tuple[Degenerate, ...]
    surfaces: tuple[SurfaceResidual, ...]
    metrics: dict[str, float]

    @property
    def ok(self) -> bool:
        return self.outcome == RelocOutcome.OK


class Relocalizer(n.OwnedHandle):
    """Point-to-plane registration of a static scan (base frame) to a site map."""

    _free, _last_error = staticmethod(_free), staticmethod(_err)

    def __init__(self, **params: float) -> None:
        h = _RLp()
        n.check(_new(ctypes.byref(h)))
        self._h = h
        self._site: SiteMap | None = None
        for k, v in params.items():
            self.set_param(k, v)

    def set_param(self, name: str, value: float) -> None:
        self._check(_set(self._h, name.encode(), float(value)))

    def get_param(self, name: str) -> float:
        v = ctypes.c_double()
        self._check(_get(self._h, name.encode(), ctypes.byref(v)))
        return v.value

    def set_site_map(self, site_map: SiteMap) -> None:
        self._check(_site(self._h, site_map._h))
        self._site = site_map

    def run(self, points_base: Any, T_bim_base_prior: Any) -> RelocResult:
        p = np.ascontiguousarray(points_base, dtype=np.float32)
        if p.ndim != 2 or p.shape[1] != 3:
            n.check(n.Status.INVALID_ARGUMENT, f"points_base must have shape (N, 3), got {p.shape}")
        T = np.ascontiguousarray(T_bim_base_prior, dtype=np.float64)
        if T.shape != (4, 4):
            n.check(n.Status.INVALID_ARGUMENT, f"T_bim_base_prior must have shape (4, 4), got {T.shape}")
        out = _i()
        self._check(_run(self._h, p.ctypes.data_as(_fp), p.shape[0], T.ctypes.data_as(_dp), ctypes.byref(out)))
        return self._result()

    def _result(self) -> RelocResult:
        oc, why = _i(), _cp()
        self._check(_verdict(self._h, ctypes.byref(oc), ctypes.byref(why)))
        T: npt.NDArray[np.float64] | None = np.empty((4, 4))
        if _estimate(self._h, T.ctypes.data_as(_dp)) != 0:  # type: ignore[union-attr]
            T = None
        cov, ev = np.empty((6, 6)), np.empty(6)
        self._check(_cov(self._h, cov.ctypes.data_as(_dp), ev.ctypes.data_as(_dp)))
        c = ctypes.c_size_t()
        self._check(_dc(self._h, ctypes.byref(c)))
        deg = []
        for i in range(c.value):
            d, k = np.empty(3), _i()
            self._check(_dg(self._h, i, d.ctypes.data_as(_dp), ctypes.byref(k)))
            deg.append(Degenerate(d, "translation" if k.value == 0 else "rotation"))
        self._check(_sc(self._h, ctypes.byref(c)))
        surfs = []
        for i in range(c.value):
            si, npts, mean, rms, fl = ctypes.c_size_t(), ctypes.c_size_t(), _d(), _d(), _i()
            self._check(_sg(self._h, i, ctypes.byref(si), ctypes.byref(npts), ctypes.byref(mean), ctypes.byref(rms),
                            ctypes.byref(fl)))
            guid = self._site.surface(si.value).guid if self._site is not None else ""
            surfs.append(SurfaceResidual(si.value, guid, npts.value, mean.value, rms.value, bool(fl.value)))
        m = (ctypes.c_double * len(METRIC_NAMES))()
        self._check(_metrics(self._h, m, len(METRIC_NAMES), None))
        return RelocResult(RelocOutcome(oc.value), (why.value or b"").decode(errors="replace"), T, cov, ev,
                           tuple(deg), tuple(surfs), dict(zip(METRIC_NAMES, list(m), strict=True)))


__all__ = ["Relocalizer", "RelocResult", "RelocOutcome", "SurfaceResidual", "Degenerate", "METRIC_NAMES"]
