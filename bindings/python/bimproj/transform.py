# SPDX-License-Identifier: Apache-2.0
"""Rigid transforms ``T_a_b`` (maps frame-b points into frame a) as 4x4 numpy arrays.

Every function calls libbimproj, so Python and C++ agree on conventions to the bit.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native as n

Array = npt.NDArray[np.float64]

_identity = n.declare("bimproj_transform_identity", ctypes.c_int, n.c_double_p)
_from_q = n.declare("bimproj_transform_from_quaternion", ctypes.c_int, n.c_double_p, n.c_double_p, n.c_double_p)
_to_q = n.declare("bimproj_transform_to_quaternion", ctypes.c_int, n.c_double_p, n.c_double_p, n.c_double_p)
_from_rpy = n.declare("bimproj_transform_from_xyz_rpy", ctypes.c_int, n.c_double_p, n.c_double_p, n.c_double_p)
_validate = n.declare("bimproj_transform_validate", ctypes.c_int, n.c_double_p, ctypes.c_double)
_compose = n.declare("bimproj_transform_compose", ctypes.c_int, n.c_double_p, n.c_double_p, n.c_double_p)
_inverse = n.declare("bimproj_transform_inverse", ctypes.c_int, n.c_double_p, n.c_double_p)
_apply = n.declare(
    "bimproj_transform_apply", ctypes.c_int, n.c_double_p, n.c_double_p, ctypes.c_size_t, n.c_double_p
)
_distance = n.declare(
    "bimproj_transform_distance", ctypes.c_int, n.c_double_p, n.c_double_p, n.c_double_p, n.c_double_p
)


def _ptr(a: Array) -> Any:
    return a.ctypes.data_as(n.c_double_p)


def _mat(T: Any, name: str = "T") -> Array:
    a = np.ascontiguousarray(T, dtype=np.float64)
    if a.shape != (4, 4):
        n.check(n.Status.INVALID_ARGUMENT, f"{name} must be a 4x4 matrix, got shape {a.shape}")
    return a


def _vec(v: Any, k: int, name: str) -> Array:
    a = np.ascontiguousarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (k,):
        n.check(n.Status.INVALID_ARGUMENT, f"{name} must have {k} elements, got {a.size}")
    return a


def identity() -> Array:
    out = np.empty((4, 4))
    n.check(_identity(_ptr(out)))
    return out


def from_quaternion(t: Any, q_wxyz: Any) -> Array:
    """T from a translation [m] and a quaternion (w, x, y, z); the quaternion is normalised."""
    tt, qq, out = _vec(t, 3, "t"), _vec(q_wxyz, 4, "q_wxyz"), np.empty((4, 4))
    n.check(_from_q(_ptr(tt), _ptr(qq), _ptr(out)), "quaternion must be finite and non-zero")
    return out


def to_quaternion(T: Any) -> tuple[Array, Array]:
    """(translation [m], unit quaternion (w, x, y, z) with w >= 0)."""
    m, t, q = _mat(T), np.empty(3), np.empty(4)
    n.check(_to_q(_ptr(m), _ptr(t), _ptr(q)), "T must be a finite rigid transform")
    return t, q


def from_xyz_rpy(xyz: Any, rpy: Any) -> Array:
    """T from position [m] and roll, pitch, yaw [rad], R = Rz(yaw) Ry(pitch) Rx(roll)."""
    a, b, out = _vec(xyz, 3, "xyz"), _vec(rpy, 3, "rpy"), np.empty((4, 4))
    n.check(_from_rpy(_ptr(a), _ptr(b), _ptr(out)), "xyz and rpy must be finite")
    return out


def validate(T: Any, tol: float = 1e-6) -> None:
    """Raise unless T is a finite rigid transform within ``tol``."""
    m = _mat(T)
    n.check(_validate(_ptr(m), tol), "T must be a finite rigid transform")


def compose(T_a_b: Any, T_b_c: Any) -> Array:
    """T_a_c = T_a_b @ T_b_c, checked and re-orthonormalised."""
    a, b, out = _mat(T_a_b, "T_a_b"), _mat(T_b_c, "T_b_c"), np.empty((4, 4))
    n.check(_compose(_ptr(a), _ptr(b), _ptr(out)), "both inputs must be finite rigid transforms")
    return out


def inverse(T_a_b: Any) -> Array:
    a, out = _mat(T_a_b, "T_a_b"), np.empty((4, 4))
    n.check(_inverse(_ptr(a), _ptr(out)), "T_a_b must be a finite rigid transform")
    return out


def apply(T_a_b: Any, points_b: Any) -> Array:
    """Map an (N, 3) array of frame-b points into frame a."""
    a = _mat(T_a_b, "T_a_b")
    p = n.as_double_array(points_b, (3,), "points_b")
    out = np.empty_like(p)
    n.check(_apply(_ptr(a), _ptr(p), p.shape[0], _ptr(out)), "T must be rigid and points finite")
    return out


def distance(T1: Any, T2: Any) -> tuple[float, float]:
    """(rotation angle [rad], translation distance [m]) between two transforms."""
    a, b = _mat(T1, "T1"), _mat(T2, "T2")
    ang, dist = ctypes.c_double(), ctypes.c_double()
    n.check(_distance(_ptr(a), _ptr(b), ctypes.byref(ang), ctypes.byref(dist)), "inputs must be rigid")
    return ang.value, dist.value
