# SPDX-License-Identifier: Apache-2.0
"""bimproj: BIM-driven construction layout projection.

The Python face of libbimproj (geometry, site maps, ...) and the planning host's tools.
Errors from the C library are raised as :class:`bimproj.BimprojError` subclasses.
LCM message classes are in :mod:`bimproj.msgs`.
"""

from __future__ import annotations

from . import perception, transform
from ._native import version as _version
from .errors import (
    BimprojError,
    BufferTooSmallError,
    FormatError,
    GeometryError,
    InternalError,
    InvalidArgumentError,
    IOFailure,
    NoMemoryError,
    NotFiniteError,
    NotFoundError,
    OutOfRangeError,
    StateError,
    Status,
    UnsupportedError,
)
from .sitemap import Label, Mesh, SiteMap, Surface

__version__: str = _version()

__all__ = [
    "__version__",
    "transform",
    "perception",
    "SiteMap",
    "Surface",
    "Mesh",
    "Label",
    "BimprojError",
    "BufferTooSmallError",
    "FormatError",
    "GeometryError",
    "InternalError",
    "InvalidArgumentError",
    "IOFailure",
    "NoMemoryError",
    "NotFiniteError",
    "NotFoundError",
    "OutOfRangeError",
    "StateError",
    "Status",
    "UnsupportedError",
]
