"""Re-localisation at the stand (DESIGN.md §4.5): T_bim_base from a static scan registered
point-to-plane against the site map's surfaces, with the trust checks of libbimproj.

Typical use (the daemon does the same through the C API)::

    rl = Relocalizer(); rl.set_site_map(site_map)          # index built once per site map
    r = rl.run(points_base, T_bim_base_prior)              # (N, 3) float32, 4x4
    if r.ok: use(r.T_bim_base)                             # None unless every check passed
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

F64 = npt.NDArray[np.float64]


class Outcome(enum.IntEnum):
    """Verdict of a run; values equal the C enum and relocalization_t.OUTCOME_*. Only OK
    carries a pose that may drive the projector."""

    OK = 0
    DEGENERATE = 1
    POOR_FIT = 2
    NO_DATA = 3


class DirectionKind(enum.IntEnum):
    TRANSLATION = 0
    ROTATION = 1


class _RL(ctypes.Structure):
    pass


_RLp = ctypes.POINTER(_RL)
_i, _sz, _d, _cp = ctypes.c_int, ctypes.c_size_t, ctypes.c_double, ctypes.c_char_p
_fp = ctypes.POINTER(ctypes.c_float)
_dp, _szp, _ip = n.c_double_p, n.c_size_t_p, ctypes.POINTER(ctypes.c_int)

try:
    _new = n.declare("bimproj_relocalizer_new", _i, ctypes.POINTER(_RLp))
    _rl_free = n.declare("bimproj_relocalizer_free", None, _RLp)
    _rl_err = n.declare("bimproj_relocalizer_last_error", _cp, _RLp)
    _set = n.declare("bimproj_relocalizer_set_param", _i, _RLp, _cp, _d)
    _get = n.declare("bimproj_relocalizer_get_param", _i, _RLp, _cp, _dp)
    _site = n.declare("bimproj_relocalizer_set_site_map", _i, _RLp, _SiteH)
    _run = n.declare("bimproj_relocalizer_run", _i, _RLp, _fp, _sz, _dp, _ip)
    _verdict = n.declare("bimproj_relocalizer_verdict", _i, _RLp, _ip, ctypes.POINTER(_cp))
    _T = n.declare("bimproj_relocalizer_transform", _i, _RLp, _dp)
    _est = n.declare("bimproj_relocalizer_estimate", _i, _RLp, _dp)
    _cov = n.declare("bimproj_relocalizer_covariance", _i, _RLp, _dp, _dp)
    _dc = n.declare("bimproj_relocalizer_degenerate_count", _i, _RLp, _szp)
    _dg = n.declare("bimproj_relocalizer_degenerate_get", _i, _RLp, _sz, _dp, _ip)
    _metrics = n.declare("bimproj_relocalizer_metrics", _i, _RLp, _dp, _sz, _szp)
    _sc = n.declare("bimproj_relocalizer_surface_count", _i, _RLp, _szp)
    _sg = n.declare("bimproj_relocalizer_surface_get", _i, _RLp, _sz, _szp, _szp, _dp, _dp, _ip)
    _outcome_str = n.declare("bimproj_reloc_outcome_str", _cp, _i)
except AttributeError as e:  # a libbimproj older than the re-localisation API
    raise ImportError(f"libbimproj has no re-localisation: {e}") from None

#: Names of bimproj_relocalizer_metrics' output, in order (BIMPROJ_RELOC_METRIC_*).
METRIC_NAMES = (
    "points_in", "points_used", "inliers", "inlier_ratio", "rms", "iterations", "time", "prior_translation",
    "prior_rotation", "min_eigenvalue",
)


@dataclass(frozen=True)
class SurfaceResidual:
    """Residuals of the scan points near one site-map surface at the estimate."""

    surface_index: int  # in the site map
    points: int
    mean: float  # signed, along the surface normal [m] (positive: as-built on the normal's side)
    rms: float  # about zero [m]
    flagged: bool  # |mean| > deviation


@dataclass(frozen=True)
class DegenerateDirection:
    direction: F64  # unit, bim frame
    kind: DirectionKind


@dataclass(frozen=True)
class RelocalizationResult:
    outcome: Outcome
    reason: str  # "" when OK
    T_bim_base: F64 | None  # None unless OK: no pose is claimed
    estimate: F64  # where the run ended, whatever the verdict (for reports, never for projection)
    covariance: F64  # (6, 6) order (x, y, z, rx, ry, rz); inf where the Hessian is singular
    eigenvalues: F64  # (6,) scaled Hessian per inlier, ascending
    degenerate: tuple[DegenerateDirection, ...]
    surfaces: tuple[SurfaceResidual, ...]
    metrics: dict[str, float]

    @property
    def ok(self) -> bool:
        return self.outcome == Outcome.OK


def _points(a: Any) -> Any:
    arr = np.ascontiguousarray(a, dtype=np.float32)
    if arr.ndim != 2 or arr.shape[1] != 3:
        n.check(1, f"points must have shape (N, 3), got {arr.shape}")
    return arr


def _mat(T: Any) -> Any:
    a = np.ascontiguousarray(T, dtype=np.float64)
    if a.shape != (4, 4):
        n.check(1, f"a transform must have shape (4, 4), got {a.shape}")
    return a


class Relocalizer(n.OwnedHandle):
    """Point-to-plane registration of a static scan to the site map (libbimproj)."""

    _free, _last_error = staticmethod(_rl_free), staticmethod(_rl_err)

    def __init__(self, **params: float) -> None:
        h = _RLp()
        n.check(_new(ctypes.byref(h)))
        self._h = h
        for k, v in params.items():
            self.set_param(k, v)

    def set_param(self, name: str, value: float) -> None:
        self._check(_set(self._h, name.encode(), float(value)))

    def get_param(self, name: str) -> float:
        v = ctypes.c_double()
        self._check(_get(self._h, name.encode(), ctypes.byref(v)))
        return v.value

    def set_site_map(self, site_map: SiteMap) -> None:
        """Build the nearest-surface index (set the index parameters first)."""
        self._check(_site(self._h, site_map._h))

    def run(self, points_base: Any, T_bim_base_prior: Any) -> RelocalizationResult:
        """Register ``points_base`` (N, 3), base frame [m], from ``T_bim_base_prior`` (4x4)."""
        self.run_only(points_base, T_bim_base_prior)
        return self.result()

    def run_only(self, points_base: Any, T_bim_base_prior: Any) -> Outcome:
        """The run alone (what a benchmark times); :meth:`result` reads it out."""
        p = _points(points_base)
        T = _mat(T_bim_base_prior)
        out = _i()
        self._check(_run(self._h, p.ctypes.data_as(_fp), p.shape[0], T.ctypes.data_as(_dp), ctypes.byref(out)))
        return Outcome(out.value)

    def result(self) -> RelocalizationResult:
        """Everything the last run reported."""
        out, reason = _i(), _cp()
        self._check(_verdict(self._h, ctypes.byref(out), ctypes.byref(reason)))
        outcome = Outcome(out.value)
        T = None
        if outcome == Outcome.OK:
            T = np.empty((4, 4))
            self._check(_T(self._h, T.ctypes.data_as(_dp)))
        est = np.empty((4, 4))
        self._check(_est(self._h, est.ctypes.data_as(_dp)))
        cov, ev = np.empty((6, 6)), np.empty(6)
        self._check(_cov(self._h, cov.ctypes.data_as(_dp), ev.ctypes.data_as(_dp)))
        c = _sz()
        self._check(_dc(self._h, ctypes.byref(c)))
        deg = []
        for i in range(c.value):
            d, k = (ctypes.c_double * 3)(), _i()
            self._check(_dg(self._h, i, d, ctypes.byref(k)))
            deg.append(DegenerateDirection(np.array(d[:]), DirectionKind(k.value)))
        self._check(_sc(self._h, ctypes.byref(c)))
        surf = []
        for i in range(c.value):
            si, pts, mean, rms, fl = _sz(), _sz(), _d(), _d(), _i()
            self._check(_sg(self._h, i, ctypes.byref(si), ctypes.byref(pts), ctypes.byref(mean), ctypes.byref(rms),
                            ctypes.byref(fl)))
            surf.append(SurfaceResidual(si.value, pts.value, mean.value, rms.value, bool(fl.value)))
        vals = (ctypes.c_double * len(METRIC_NAMES))()
        self._check(_metrics(self._h, vals, len(METRIC_NAMES), None))
        return RelocalizationResult(outcome, (reason.value or b"").decode(), T, est, cov, ev, tuple(deg), tuple(surf),
                                    dict(zip(METRIC_NAMES, vals[:], strict=False)))


def outcome_str(outcome: int) -> str | None:
    s = _outcome_str(int(outcome))
    return None if s is None else s.decode()


__all__ = [
    "Relocalizer", "RelocalizationResult", "Outcome", "DirectionKind", "DegenerateDirection", "SurfaceResidual",
    "METRIC_NAMES", "outcome_str",
]
