# SPDX-License-Identifier: Apache-2.0
"""The LCM wire contract (lcmtypes/, package ``bimproj``) as Python classes.

lcm-gen writes one module per type (``bimproj/<type>.py``) at build time; their code
refers to sibling types as ``bimproj.<type>``, so the generated folder is joined to
this package's search path and every class is bound as ``bimproj.<type>`` too, exactly
as lcm-gen's own ``__init__`` would. Found at ``$BIMPROJ_LCMTYPES_DIR``, beside this file
(installed), in a checkout's ``build/python/bimproj``, or beside the libbimproj this package
loaded (``<libdir>/bimproj/python/bimproj``, where ``make install`` puts them: a package
installed with pip against an installed libbimproj).

Known quirk of lcm-gen 1.3.1 (Debian 12): a new message's ``byte`` arrays default to ``""``
(a str); assign ``b""`` or real bytes before encoding.
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path
from typing import Any

import bimproj


def _generated_dir() -> Path:
    from ._native import library_path

    env = os.environ.get("BIMPROJ_LCMTYPES_DIR")
    here = Path(__file__).resolve().parent
    dirs = ([Path(env)] if env else []) + [here, here.parents[2] / "build" / "python" / "bimproj"]
    lib = library_path()
    if lib is not None:  # installed by `make install` beside the library this package loaded
        dirs.append(lib.parent / "bimproj" / "python" / "bimproj")
    for d in dirs:
        if (d / "status_t.py").is_file():
            return d
    raise ImportError("generated LCM types not found: run `make` (or set BIMPROJ_LCMTYPES_DIR)")


_dir = _generated_dir()
if str(_dir) not in bimproj.__path__:
    bimproj.__path__.append(str(_dir))

TYPES: dict[str, Any] = {}
for _f in sorted(_dir.glob("*_t.py")):
    _name = _f.stem
    _cls = getattr(importlib.import_module(f"bimproj.{_name}"), _name)
    setattr(bimproj, _name, _cls)
    TYPES[_name] = _cls
    globals()[_name] = _cls

channels = importlib.import_module("bimproj.channels")


def constant_names(type_name: str, prefix: str, sep: str = "_") -> dict[int, str]:
    """Value -> name of an LCM type's ``PREFIX_*`` constants, in lower case without the prefix (``sep``
    between words): the wire's numbers named from the .lcm file, never typed again by hand.
    E.g. ``constant_names("alignment_t", "OUTCOME_")[4] == "failed"``."""
    return {int(v): k.removeprefix(prefix).lower().replace("_", sep)
            for k, v in vars(TYPES[type_name]).items() if k.startswith(prefix) and isinstance(v, int)}


def __getattr__(name: str) -> Any:  # for type checkers: names are bound dynamically above
    raise AttributeError(name)
