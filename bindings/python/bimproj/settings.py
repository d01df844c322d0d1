# SPDX-License-Identifier: Apache-2.0
"""The settings tables of libbimproj's components (``bimproj_settings_describe``).

Each component that takes scalar settings by name (alignment, re-localisation, local map,
segmentation, camera check, planning) has one table in libcore: name, type, default, range,
unit and a line of doc. Its setter validates against that table; this module reads the same
table, so Python checks (the planner config's integer keys) and the docs' tests never copy a
number::

    from bimproj.settings import Component, describe
    {s.name: s.default for s in describe(Component.ALIGNMENT)}["min_support"]   # 0.75
"""

from __future__ import annotations

import ctypes
import enum
import functools
from dataclasses import dataclass

from . import _native as n


class Component(enum.IntEnum):
    """Values equal BIMPROJ_SETTINGS_*."""

    ALIGNMENT = 0
    RELOCALIZATION = 1
    LOCAL_MAP = 2
    SEGMENTATION = 3
    CAMERA_CHECK = 4
    PLANNING = 5


class SettingType(enum.IntEnum):
    """Values equal BIMPROJ_SETTING_*."""

    REAL = 0  #: any finite value in [min, max]
    INTEGER = 1  #: a whole number in [min, max] (0/1 for a flag)
    OPTIONAL = 2  #: finite in [min, max], or NaN = automatic / unset


@dataclass(frozen=True)
class Setting:
    """One row of a component's table."""

    name: str
    type: SettingType
    default: float  #: what a new handle holds (NaN: an unset optional)
    min: float
    max: float
    unit: str  #: "m", "rad", "m^2", ... or "" (a count, a ratio, a flag)
    doc: str


_sz = ctypes.c_size_t
_cp = ctypes.c_char_p
_cpp = ctypes.POINTER(ctypes.c_char_p)
_count = n.declare("bimproj_settings_count", ctypes.c_int, ctypes.c_int, n.c_size_t_p)
_describe = n.declare("bimproj_settings_describe", ctypes.c_int, ctypes.c_int, _sz, _cpp,
                      ctypes.POINTER(ctypes.c_int), n.c_double_p, n.c_double_p, n.c_double_p, _cpp, _cpp)


@functools.cache
def describe(component: Component) -> tuple[Setting, ...]:
    """Every setting of ``component``, in the table's order (fixed for a build of the library)."""
    count = ctypes.c_size_t()
    n.check(_count(int(component), ctypes.byref(count)))
    out = []
    for i in range(count.value):
        name, unit, doc = _cp(), _cp(), _cp()
        kind = ctypes.c_int()
        default, lo, hi = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
        n.check(_describe(int(component), i, ctypes.byref(name), ctypes.byref(kind), ctypes.byref(default),
                          ctypes.byref(lo), ctypes.byref(hi), ctypes.byref(unit), ctypes.byref(doc)))
        out.append(Setting((name.value or b"").decode(), SettingType(kind.value), default.value, lo.value, hi.value,
                           (unit.value or b"").decode(), (doc.value or b"").decode()))
    return tuple(out)


def setting(component: Component, name: str) -> Setting:
    """The row ``name`` of ``component``; KeyError if there is none."""
    for s in describe(component):
        if s.name == name:
            return s
    raise KeyError(f"{component.name.lower()} has no setting {name!r}")
