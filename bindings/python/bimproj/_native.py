# SPDX-License-Identifier: Apache-2.0
"""Private: loads libbimproj and declares the C prototypes (ctypes).

The library is found, in order, at ``$BIMPROJ_LIBRARY``, beside an installed package
(``<prefix>/lib/libbimproj.so.N``), in a source checkout's ``build/lib``, then by the
dynamic loader's search path.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import BimprojError, Status, error_for

ABI_VERSION = 0

c_double_p = ctypes.POINTER(ctypes.c_double)
c_uint32_p = ctypes.POINTER(ctypes.c_uint32)
c_size_t_p = ctypes.POINTER(ctypes.c_size_t)


def _candidates() -> list[str]:
    out: list[str] = []
    env = os.environ.get("BIMPROJ_LIBRARY")
    if env:
        return [env]  # explicit choice: do not fall back to another copy silently
    here = Path(__file__).resolve().parent
    # installed: <prefix>/lib/bimproj/python/bimproj/_native.py -> <prefix>/lib
    out.append(str(here.parents[3] / f"libbimproj.so.{ABI_VERSION}"))
    # source checkout: bindings/python/bimproj -> <repo>/build/lib
    out.append(str(here.parents[3] / "build" / "lib" / f"libbimproj.so.{ABI_VERSION}"))
    found = ctypes.util.find_library("bimproj")
    if found:
        out.append(found)
    return out


def _load() -> ctypes.CDLL:
    errors = []
    for path in _candidates():
        try:
            return ctypes.CDLL(path)
        except OSError as e:
            errors.append(f"{path}: {e}")
    raise ImportError(
        "cannot load libbimproj (build it with `make`, or set BIMPROJ_LIBRARY): " + "; ".join(errors)
    )


lib = _load()


#: Every prototype declared through :func:`declare`: C name -> (restype, argtypes). The ABI drift
#: test (tests/python/test_abi_drift.py) checks each against bimproj.h, as clang parses it.
DECLARED: dict[str, tuple[Any, tuple[Any, ...]]] = {}


def declare(name: str, restype: Any, *argtypes: Any) -> Callable[..., Any]:
    """Declare a C function's prototype and return it.

    ctypes keeps one function object per name, so a second declaration with another prototype
    would silently change the first module's calls: that is refused."""
    proto = (restype, tuple(argtypes))
    if DECLARED.setdefault(name, proto) != proto:
        raise TypeError(f"{name} declared again with another prototype: {DECLARED[name]} vs {proto}")
    fn = getattr(lib, name)
    fn.restype = restype
    fn.argtypes = list(argtypes)
    return fn


status_str = declare("bimproj_status_str", ctypes.c_char_p, ctypes.c_int)
_version = declare("bimproj_version", ctypes.c_char_p)
version_number = declare("bimproj_version_number", ctypes.c_uint32)


def version() -> str:
    return _version().decode()


class _DlInfo(ctypes.Structure):
    _fields_ = [("dli_fname", ctypes.c_char_p), ("dli_fbase", ctypes.c_void_p),
                ("dli_sname", ctypes.c_char_p), ("dli_saddr", ctypes.c_void_p)]


def library_path() -> Path | None:
    """The file the native library was loaded from (dladdr on one of its functions), or None.

    A package installed with pip finds an installed libbimproj through the loader's search path;
    the generated LCM types installed beside it (``<libdir>/bimproj/python/bimproj``) are found
    from here (bimproj.msgs)."""
    try:
        libc = ctypes.CDLL(None)
        info = _DlInfo()
        addr = ctypes.cast(_version, ctypes.c_void_p)  # type: ignore[arg-type]  # a CFUNCTYPE is a _CData
        if libc.dladdr(addr, ctypes.byref(info)) and info.dli_fname:
            return Path(os.fsdecode(info.dli_fname)).resolve()
    except (OSError, AttributeError):
        pass
    return None


def pointer(arr: Any, ctype: Any) -> Any:
    """A C-contiguous numpy array's data as an argument for a ``POINTER(ctype)`` parameter.

    ``arr.ctypes.data_as`` builds numpy's ctypes helper on every call, 17 us on this 2-core VM
    against 2-3 us for a ctypes array over the same memory: the difference mattered for calls
    made once per surface or element (thousands in a site map). A read-only or empty array
    (``from_buffer`` takes neither) goes the first way."""
    if arr.size and arr.flags.writeable and arr.flags.c_contiguous:
        return (ctype * arr.size).from_buffer(arr)
    return arr.ctypes.data_as(ctypes.POINTER(ctype))


def check(status: int, detail: str = "") -> None:
    """Raise the matching :class:`BimprojError` for a non-zero status."""
    if status == Status.OK:
        return
    what = status_str(status).decode()
    raise error_for(status, f"{what}: {detail}" if detail else what)


def as_double_array(a: Any, shape_tail: tuple[int, ...], name: str) -> Any:
    """A C-contiguous float64 numpy view of ``a`` (copied only when it must be)."""
    import numpy as np

    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != 1 + len(shape_tail) or tuple(arr.shape[1:]) != shape_tail:
        want = "(N, " + ", ".join(map(str, shape_tail)) + ")"
        raise error_for(Status.INVALID_ARGUMENT, f"invalid argument: {name} must have shape {want}, got {arr.shape}")
    return arr


class OwnedHandle:
    """Base of the Python objects that own one libbimproj handle (``self._h``).

    Subclasses set ``_free`` and ``_last_error`` to the handle type's C functions (through
    ``staticmethod`` so they are not bound); ``_check`` turns a status into the matching
    exception carrying the handle's last-error text, and the handle is freed exactly once.
    """

    _free: Any = None
    _last_error: Any = None
    _h: Any = None

    def __del__(self) -> None:
        h = self._h
        if h:
            type(self)._free(h)
            self._h = None

    def _check(self, status: int) -> None:
        if status:
            check(status, (type(self)._last_error(self._h) or b"").decode(errors="replace"))


__all__ = ["lib", "declare", "DECLARED", "check", "version", "BimprojError", "Status", "OwnedHandle"]
