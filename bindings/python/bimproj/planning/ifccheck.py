# SPDX-License-Identifier: Apache-2.0
"""Is a parsed IFC file the whole file? Checks IfcOpenShell does not make.

A file cut short and given back its ``ENDSEC; END-ISO-10303-21;`` trailer (a copy interrupted
and "repaired", a partial export) parses: IfcOpenShell drops an entity cut mid-way without a
word and resolves a reference to an entity that is not in the file as nothing, so a relation
that listed 82 elements lists 43 and the plan quietly serves half the building. This scans the
DATA section's text once (strings and comments removed, since either may hold ``#`` or ``;``):

- every ``#N`` referenced must be defined (a dangling reference means entities are missing);
- every ``#N=`` written must be one IfcOpenShell parsed (else it was cut or malformed);
- no ``#N`` is defined twice.

A file cut exactly between entities that nothing else references cannot be told from a smaller
model; that case stays undetected (docs/plan.md says so).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

_STRING_OR_COMMENT = re.compile(rb"'[^']*(?:''[^']*)*'|/\*.*?\*/", re.S)
_DEF = re.compile(rb"#(\d+)\s*=")
_REF = re.compile(rb"#(\d+)(?!\d|\s*=)")
_DATA = re.compile(rb"\bDATA\s*;")
_SCHEMA = re.compile(rb"FILE_SCHEMA\s*\(\s*\(\s*'([^']*)'")
_STATEMENT = re.compile(rb"#(\d+)\s*=\s*([A-Za-z0-9_]*)")

#: How many missing ids / referrers a message names (the rest are counted).
SHOWN = 4


@dataclass
class StepScan:
    defined: list[int] = field(default_factory=list)  #: ids in ``#N=`` order
    dangling: set[int] = field(default_factory=set)  #: referenced, never defined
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
    defined = [int(x) for x in _DEF.findall(data)]
    refs = {int(x) for x in _REF.findall(data)}
    return StepScan(defined, refs - set(defined), data)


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


def _ids(ids: list[int]) -> str:
    s = ", ".join(f"#{i}" for i in ids[:SHOWN])
    return s + (f" and {len(ids) - SHOWN} more" if len(ids) > SHOWN else "")


def problems(path: Path, parsed_ids: tuple[int, ...]) -> str | None:
    """One line naming what is cut or missing, or None when the file is whole."""
    s = scan(path)
    parts = []
    dup = len(s.defined) - len(set(s.defined))
    if dup:
        parts.append(f"{dup} entity id(s) defined twice")
    lost = sorted(set(s.defined) - set(parsed_ids))
    if lost:
        cls = _classes(s.data, set(lost[:SHOWN]))
        named = ", ".join(f"#{i} {cls.get(i, '?')}" for i in lost[:SHOWN])
        more = f" and {len(lost) - SHOWN} more" if len(lost) > SHOWN else ""
        parts.append(f"{len(lost)} entity(ies) cut or malformed ({named}{more})")
    if s.dangling:
        missing = sorted(s.dangling)
        who = _referrers(s.data, s.dangling, SHOWN)
        by = ", ".join(f"#{i} {c}" for i, c in who)
        parts.append(f"{len(missing)} referenced entity(ies) not in the file ({_ids(missing)}; referenced by {by}"
                     f"{' ...' if len(who) >= SHOWN else ''})")
    if not parts:
        return None
    return "truncated or damaged IFC file: " + "; ".join(parts)
