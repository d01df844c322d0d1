# SPDX-License-Identifier: Apache-2.0
"""One exception hierarchy for every failure reported by libbimproj.

Each C status code maps to one class; all derive from :class:`BimprojError`, which
carries the numeric ``status`` and the handle's error text.
"""

from __future__ import annotations

import enum


class Status(enum.IntEnum):
    """``bimproj_status`` of bimproj.h: the one Python copy of the codes (tests/python/test_abi_drift.py)."""

    OK = 0
    INVALID_ARGUMENT = 1
    NOT_FINITE = 2
    OUT_OF_RANGE = 3
    IO = 4
    FORMAT = 5
    NOT_FOUND = 6
    GEOMETRY = 7
    BUFFER_TOO_SMALL = 8
    NO_MEMORY = 9
    STATE = 10
    UNSUPPORTED = 11
    INTERNAL = 12


class BimprojError(Exception):
    """A libbimproj call failed. ``status`` is the C ``bimproj_status`` value."""

    status: int = -1

    def __init__(self, message: str, status: int | None = None) -> None:
        super().__init__(message)
        if status is not None:
            self.status = status


class InvalidArgumentError(BimprojError, ValueError):
    status = Status.INVALID_ARGUMENT


class NotFiniteError(BimprojError, ValueError):
    status = Status.NOT_FINITE


class OutOfRangeError(BimprojError, IndexError):
    status = Status.OUT_OF_RANGE


class IOFailure(BimprojError, OSError):
    status = Status.IO


class FormatError(BimprojError, ValueError):
    status = Status.FORMAT


class NotFoundError(BimprojError, LookupError):
    status = Status.NOT_FOUND


class GeometryError(BimprojError, ValueError):
    status = Status.GEOMETRY


class BufferTooSmallError(BimprojError):
    status = Status.BUFFER_TOO_SMALL


class NoMemoryError(BimprojError, MemoryError):
    status = Status.NO_MEMORY


class StateError(BimprojError, RuntimeError):
    status = Status.STATE


class UnsupportedError(BimprojError, NotImplementedError):
    status = Status.UNSUPPORTED


class InternalError(BimprojError, RuntimeError):
    status = Status.INTERNAL


_BY_STATUS: dict[int, type[BimprojError]] = {
    cls.status: cls
    for cls in (
        InvalidArgumentError,
        NotFiniteError,
        OutOfRangeError,
        IOFailure,
        FormatError,
        NotFoundError,
        GeometryError,
        BufferTooSmallError,
        NoMemoryError,
        StateError,
        UnsupportedError,
        InternalError,
    )
}


def error_for(status: int, message: str) -> BimprojError:
    """The exception instance for a non-zero C status."""
    cls = _BY_STATUS.get(status, BimprojError)
    return cls(message, status)
