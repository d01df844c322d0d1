# SPDX-License-Identifier: Apache-2.0
"""Is a parsed IFC file the whole file? Checks IfcOpenShell does not make.

A file cut short and given back its ``ENDSEC; END-ISO-10303-21;`` trailer (a copy interrupted
and "repaired", a partial export) parses: IfcOpenShell drops an entity cut mid-way without a
word and resolves a reference to an entity that is not in the file as nothing, so a relation
that listed 82 elements lists 43 and the plan quietly serves half the building. This scans the
DATA section's text once (strings and comments removed, since either may hold ``#`` or ``;``):

- every ``#N`` referenced must be defined (a dangling reference means entities are missing);
- every ``#N=`` written must be one IfcOpenShell parsed (else it was cut or malformed);
- no ``#N`` is defined twice;
- no number is NaN or infinite (STEP has no such reals, but IfcOpenShell reads ``NAN`` and
  ``1E999``, and its geometry kernel then never returns);
- no IfcCartesianPoint lies beyond :data:`MAX_COORDINATE_M` (checked in file units here, in
  metres by :func:`coordinate_problem` once the unit is known): such a value is a damaged file
  or a wrong unit, and the library's collision geometry overflows on it.

A file cut exactly between entities that nothing else references cannot be told from a smaller
model; that case stays undetected (docs/plan.md says so).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

_STRING_OR_COMMENT = re.compile(rb"'[^']*(?:''[^']*)*'|/\*.*?\*/", re.S)
_DEF = re.compile(rb"#(\d+)\s*=")
_REF = re.compile(rb"#(\d+)(?!\d|\s*=)")
_DATA = re.compile(rb"\bDATA\s*;")
_SCHEMA = re.compile(rb"FILE_SCHEMA\s*\(\s*\(\s*'([^']*)'")
_STATEMENT = re.compile(rb"#(\d+)\s*=\s*([A-Za-z0-9_]*)")
_NONFINITE = re.compile(rb"(?<![\w.])[+-]?(?:NAN|INF(?:INITY)?)(?![\w.])", re.I)
_BIG_EXPONENT = re.compile(rb"(?<![\w.#])[+-]?\d+\.\d*E[+-]?\d{3,}", re.I)
_NONFINITE_HINT = re.compile(rb"[(,]\s*[+-]?(?:NAN|INF|nan|inf|NaN|Inf)")  # a value, not ...MAINTENANCE...
_EXPONENT_3 = re.compile(rb"[eE][+-]?\d{3}")
_POINT = re.compile(rb"IFCCARTESIANPOINT\s*\(\s*\(([^)]*)\)")  # STEP keywords are upper case

#: No coordinate of a building lies farther from the origin than this [m] (the Earth's radius is
#: 6.4e6 m, so even geocentric coordinates stay far below).
MAX_COORDINATE_M = 1e9

#: How many missing ids / referrers a message names (the rest are counted).
SHOWN = 4


@dataclass
class StepScan:
    defined: list[int] = field(default_factory=list)  #: ids in ``#N=`` order
    dangling: set[int] = field(default_factory=set)  #: referenced, never defined
    nonfinite: list[int] = field(default_factory=list)  #: statements holding a NaN / Inf number
    max_point: float = 0.0  #: largest |coordinate| of any IfcCartesianPoint [file units]
    max_point_id: int = 0  #: the point holding it
    data: bytes = b""  #: the DATA section without strings and comments (for the slow path)


def header_schema(path: Path, limit: int = 1 << 16) -> str:
    """The FILE_SCHEMA name of the header ('' if none is written), from the text alone."""
    with open(path, "rb") as fh:
        head = fh.read(limit)
    m = _SCHEMA.search(head)
    return m.group(1).decode("latin-1").strip() if m else ""


def scan(path: Path) -> StepScan:
    text = _STRING_OR_COMMENT.sub(b"''", path.read_bytes())
    m = _DATA.search(text)
    data = text[m.end():] if m else b""
    # ids stay bytes until one is reported: int() of every '#' costs more than the regexes
    defined_b = _DEF.findall(data)
    dangling_b = set(_REF.findall(data)).difference(defined_b)
    out = StepScan([int(x) for x in defined_b], {int(x) for x in dangling_b}, data=data)
    # Cheap pre-checks first: the exact patterns are slow, and a whole file never needs them.
    bad = [mm.start() for mm in _NONFINITE.finditer(data)] if _NONFINITE_HINT.search(data) else []
    if _EXPONENT_3.search(data):
        bad += [mm.start() for mm in _BIG_EXPONENT.finditer(data) if math.isinf(float(mm.group(0)))]
    for pos in sorted(bad):
        st = _STATEMENT.search(data, data.rfind(b";", 0, pos) + 1)
        if st is not None and int(st.group(1)) not in out.nonfinite:
            out.nonfinite.append(int(st.group(1)))
    at = -1
    for mm in _POINT.finditer(data):
        try:
            v = max((abs(float(x)) for x in mm.group(1).split(b",") if x.strip()), default=0.0)
        except ValueError:
            continue  # not a number list: the parser has its own word on it
        if v > out.max_point:
            out.max_point, at = v, mm.start()
    if at >= 0:
        st = _STATEMENT.search(data, data.rfind(b";", 0, at) + 1)
        out.max_point_id = int(st.group(1)) if st is not None else 0
    return out


def _classes(data: bytes, ids: set[int]) -> dict[int, str]:
    out = {}
    for st in data.split(b";"):
        m = _STATEMENT.search(st)
        if m and int(m.group(1)) in ids:
            out[int(m.group(1))] = m.group(2).decode("latin-1")
    return out


def _referrers(data: bytes, missing: set[int], limit: int) -> list[tuple[int, str]]:
    out = []
    for st in data.split(b";"):
        m = _STATEMENT.search(st)
        if m and any(int(r) in missing for r in _REF.findall(st[m.end():])):
            out.append((int(m.group(1)), m.group(2).decode("latin-1")))
            if len(out) >= limit:
                break
    return out


def _named(ids: list[int], cls: dict[int, str]) -> str:
    named = ", ".join(f"#{i} {cls.get(i, '?')}" for i in ids[:SHOWN])
    return named + (f" and {len(ids) - SHOWN} more" if len(ids) > SHOWN else "")


def _ids(ids: list[int]) -> str:
    s = ", ".join(f"#{i}" for i in ids[:SHOWN])
    return s + (f" and {len(ids) - SHOWN} more" if len(ids) > SHOWN else "")


def problems(path: Path, parsed_ids: tuple[int, ...], unit_scale: float | None = None,
             scanned: StepScan | None = None) -> str | None:
    """One line naming what is cut, missing or absurd, or None when the file is whole.
    ``unit_scale`` (m per file unit) bounds the coordinates; None checks them in metres.
    ``scanned``: ``scan(path)`` when the caller has it already (it scans while the file parses)."""
    s = scanned if scanned is not None else scan(path)
    parts = []
    if s.nonfinite:
        cls = _classes(s.data, set(s.nonfinite[:SHOWN]))
        parts.append(f"NaN or infinite number(s) in {_named(s.nonfinite, cls)}")
    scale = 1.0 if unit_scale is None else unit_scale
    if s.max_point * scale > MAX_COORDINATE_M:
        parts.append(f"#{s.max_point_id} IFCCARTESIANPOINT lies {s.max_point * scale:.3g} m from the origin, beyond "
                     f"{MAX_COORDINATE_M:.0e} m (a damaged file or a wrong length unit)")
    dup = len(s.defined) - len(set(s.defined))
    if dup:
        parts.append(f"{dup} entity id(s) defined twice")
    lost = sorted(set(s.defined) - set(parsed_ids))
    if lost:
        cls = _classes(s.data, set(lost[:SHOWN]))
        parts.append(f"{len(lost)} entity(ies) cut, malformed or of a type the schema does not have, which "
                     f"IfcOpenShell left out ({_named(lost, cls)})")
    if s.dangling:
        missing = sorted(s.dangling)
        who = _referrers(s.data, s.dangling, SHOWN)
        by = ", ".join(f"#{i} {c}" for i, c in who)
        parts.append(f"{len(missing)} referenced entity(ies) not in the file ({_ids(missing)}; referenced by {by}"
                     f"{' ...' if len(who) >= SHOWN else ''})")
    if not parts:
        return None
    return "truncated or damaged IFC file: " + "; ".join(parts)
