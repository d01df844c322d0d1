# SPDX-License-Identifier: Apache-2.0
"""One exception hierarchy for every failure reported by libbimproj.

Each C status code maps to one class; all derive from :class:`BimprojError`, which
carries the numeric ``status`` and the handle's error text.
"""

from __future__ import annotations


class BimprojError(Exception):
    """A libbimproj call failed. ``status`` is the C ``bimproj_status`` value."""

    status: int = -1

    def __init__(self, message: str, status: int | None = None) -> None:
        super().__init__(message)
        if status is not None:
            self.status = status


class InvalidArgumentError(BimprojError, ValueError):
    status = 1


class NotFiniteError(BimprojError, ValueError):
    status = 2


class OutOfRangeError(BimprojError, IndexError):
    status = 3


class IOFailure(BimprojError, OSError):
    status = 4


class FormatError(BimprojError, ValueError):
    status = 5


class NotFoundError(BimprojError, LookupError):
    status = 6


class GeometryError(BimprojError, ValueError):
    status = 7


class BufferTooSmallError(BimprojError):
    status = 8


class NoMemoryError(BimprojError, MemoryError):
    status = 9


class StateError(BimprojError, RuntimeError):
    status = 10


class UnsupportedError(BimprojError, NotImplementedError):
    status = 11


class InternalError(BimprojError, RuntimeError):
    status = 12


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
