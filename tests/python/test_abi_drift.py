# SPDX-License-Identifier: Apache-2.0
"""The Python mirrors of the C API never drift from bimproj.h (issue 15, items 3 and 5).

bimproj.h is the one definition. clang parses it (its JSON AST for prototypes, enums and structs;
``-E -dM`` for the macros) and this test compares with it:

* every prototype Python declares through ``_native.declare`` (``_native.DECLARED``): the name
  exists, the argument count, the restype and each argtype match the C types (ctypes.Structure
  fields where Python mirrors a struct, CFUNCTYPE callbacks, one Python handle class per C handle);
* every header function is declared in Python or named in :data:`NOT_BOUND`, with the reason;
* every header enum Python or the LCM types mirror equals its mirrors (names and values), and
  every Python IntEnum and LCM constant group is either such a mirror or named as its own concept;
* the ABI: ``_native.ABI_VERSION``, BIMPROJ_ABI_VERSION, the library's soname and version.

The comparison functions return the list of differences; :func:`test_the_checks_see_drift` feeds
them altered copies (a header with changed types, a fake registry entry, a changed .lcm text, ...)
and asserts each difference is reported, so the checks cannot pass by seeing nothing.
"""

from __future__ import annotations

import ctypes
import dataclasses
import enum
import importlib
import json
import re
import shutil
import struct
import subprocess
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
INCLUDE = ROOT / "libcore/include"
HEADER = INCLUDE / "bimproj/bimproj.h"
LCM_DIR = ROOT / "lcmtypes"
PY_ROOTS = {"bimproj": ROOT / "bindings/python/bimproj", "bimproj_sim": ROOT / "sim/bimproj_sim"}

CLANG = shutil.which("clang")
pytestmark = pytest.mark.skipif(CLANG is None, reason="clang not installed (tools/deps/test.txt): bimproj.h "
                                "is read through clang's AST")

#: Header functions Python does not bind, each a decision with its reason. A new C function must be
#: declared in Python or added here.
NOT_BOUND: dict[str, str] = {
    # Work-zone prior of the alignment: set by the daemon from the plan's zones (daemon/src/zone.cpp);
    # the Python Alignment searches the whole site.
    "bimproj_alignment_set_robot": "daemon-only work-zone prior",
    "bimproj_alignment_zone_add": "daemon-only work-zone prior",
    "bimproj_alignment_zone_clear": "daemon-only work-zone prior",
    "bimproj_alignment_zone_yaw": "daemon-only work-zone prior",
    # The refined pose's re-check is the daemon's (daemon/src/frame_check.cpp).
    "bimproj_camera_check_outline_refined": "daemon-only re-show decision",
    # Python names enum values through its IntEnums (CheckOutcome, Label, RelocOutcome), not the C strings.
    "bimproj_check_outcome_str": "Python's CheckOutcome names the values",
    "bimproj_label_str": "Python's Label names the values",
    "bimproj_label_parse": "Python's Label[...] parses the names",
    "bimproj_reloc_outcome_str": "Python's RelocOutcome names the values",
    # RelocResult carries bimproj_relocalizer_estimate and the verdict; only OK makes it usable.
    "bimproj_relocalizer_transform": "estimate + verdict instead",
    # Needs an EGLDisplay the caller initialised (the daemon's KMS/GBM one): not for Python.
    "bimproj_renderer_open_on_display": "takes a caller's EGLDisplay",
    # Python finds objects through the element GUIDs (bimproj_scene_find_element).
    "bimproj_scene_find_object": "find_element covers it in Python",
}

# ===================================================================================== header ===


@dataclass
class Header:
    """What bimproj.h declares, as clang sees it."""

    functions: dict[str, tuple[str, list[str]]] = field(default_factory=dict)  # name -> (return, params)
    enums: dict[str, dict[str, int]] = field(default_factory=dict)  # typedef'd enum name -> {constant: value}
    constants: dict[str, int] = field(default_factory=dict)  # every enum constant, named or anonymous
    structs: dict[str, list[tuple[str, str]] | None] = field(default_factory=dict)  # name -> fields; None: opaque
    typedefs: dict[str, str] = field(default_factory=dict)  # name -> desugared type ("struct x", "enum y")
    macros: dict[str, int | str] = field(default_factory=dict)  # BIMPROJ_* object-like macros


def _loc_file(node: Mapping[str, Any]) -> str | None:
    loc = node.get("loc", {})
    for where in (loc, loc.get("expansionLoc", {}), loc.get("spellingLoc", {})):
        if "file" in where:
            return str(where["file"])
    return None


def _macro_value(text: str) -> int | str | None:
    text = text.strip()
    if text.startswith('"') and text.endswith('"'):
        return text[1:-1]
    m = re.fullmatch(r"\(?\s*(0[xX][0-9a-fA-F]+|\d+)[uUlL]*\s*\)?", text)
    return int(m.group(1), 0) if m else None


def parse_header(path: Path, include: Path = INCLUDE) -> Header:
    assert CLANG is not None
    ast = subprocess.run([CLANG, "-x", "c", "-fsyntax-only", "-Xclang", "-ast-dump=json", "-I", str(include),
                          str(path)], capture_output=True, text=True, check=True).stdout
    h = Header()
    current: str | None = None
    for node in json.loads(ast).get("inner", []):
        current = _loc_file(node) or current
        if current is None or Path(current).resolve() != path.resolve():
            continue  # <stddef.h>, <stdint.h> and the builtins
        kind, name = node["kind"], node.get("name")
        if kind == "FunctionDecl":
            params = [p["type"]["qualType"] for p in node.get("inner", []) if p["kind"] == "ParmVarDecl"]
            h.functions[name] = (node["type"]["qualType"].split("(")[0].strip(), params)
        elif kind == "EnumDecl":
            values: dict[str, int] = {}
            for c in node.get("inner", []):
                if c["kind"] == "EnumConstantDecl":
                    values[c["name"]] = _enum_value(c, values)
            h.constants.update(values)
            if name:
                h.enums[name] = values
        elif kind == "RecordDecl" and name:
            fields = [(f["name"], f["type"]["qualType"]) for f in node.get("inner", []) if f["kind"] == "FieldDecl"]
            if node.get("completeDefinition"):
                h.structs[name] = fields
            else:
                h.structs.setdefault(name, None)
        elif kind == "TypedefDecl":
            h.typedefs[name] = node["type"].get("desugaredQualType", node["type"]["qualType"])
    macros = subprocess.run([CLANG, "-x", "c", "-E", "-dM", "-I", str(include), str(path)],
                            capture_output=True, text=True, check=True).stdout
    for line in macros.splitlines():
        m = re.match(r"#define (BIMPROJ_\w+) (.*)$", line)
        if m and (v := _macro_value(m.group(2))) is not None:
            h.macros[m.group(1)] = v
    return h


def _enum_value(const: Mapping[str, Any], before: Mapping[str, int]) -> int:
    """The value clang computed (ConstantExpr "value"), or previous + 1 without an initialiser."""
    for sub in const.get("inner", []):
        if "value" in sub:
            return int(sub["value"])
    return (list(before.values())[-1] + 1) if before else 0


@pytest.fixture(scope="module")
def header() -> Header:
    return parse_header(HEADER)


# ================================================================================= prototypes ===

_SCALARS: dict[str, Any] = {
    "int": ctypes.c_int, "unsigned int": ctypes.c_uint, "long": ctypes.c_long, "unsigned long": ctypes.c_ulong,
    "short": ctypes.c_short, "unsigned short": ctypes.c_ushort, "char": ctypes.c_char, "_Bool": ctypes.c_bool,
    "int8_t": ctypes.c_int8, "uint8_t": ctypes.c_uint8, "int16_t": ctypes.c_int16, "uint16_t": ctypes.c_uint16,
    "int32_t": ctypes.c_int32, "uint32_t": ctypes.c_uint32, "int64_t": ctypes.c_int64, "uint64_t": ctypes.c_uint64,
    "size_t": ctypes.c_size_t, "float": ctypes.c_float, "double": ctypes.c_double,
}
_POINTER = type(ctypes.POINTER(ctypes.c_int))
_CFUNC = type(ctypes.CFUNCTYPE(None))


def _name(t: Any) -> str:
    return "None" if t is None else getattr(t, "__name__", repr(t))


def _split_top(text: str) -> list[str]:
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "("
        depth -= ch == ")"
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return [s.strip() for s in [*out, cur] if s.strip() and s.strip() != "void"]


class _Matcher:
    """Whether a ctypes type is what a C type string (clang's qualType) calls for."""

    def __init__(self, h: Header) -> None:
        self.h = h
        self.handles: dict[Any, set[str]] = {}  # Python opaque Structure -> the C structs it stands for

    def _resolve(self, base: str) -> str:
        seen = 0
        while base in self.h.typedefs and base not in _SCALARS and seen < 8:
            base, seen = self.h.typedefs[base], seen + 1
        return base

    def check(self, c: str, py: Any, restype: bool = False) -> str | None:
        """None when ``py`` matches ``c``, else why not."""
        c = c.strip()
        fp = re.fullmatch(r"(.*)\(\*\)\((.*)\)", c)
        if fp:  # a callback
            if not isinstance(py, _CFUNC):
                return f"expected a CFUNCTYPE for {c}, got {_name(py)}"
            c_args, py_args = _split_top(fp.group(2)), getattr(py, "_argtypes_", ())
            if len(c_args) != len(py_args):
                return f"callback {c}: {len(py_args)} argtypes, C has {len(c_args)}"
            why = self.check(fp.group(1), getattr(py, "_restype_", None), restype=True)
            for a, pa in zip(c_args, py_args, strict=True):
                why = why or self.check(a, pa)
            return None if why is None else f"callback {c}: {why}"
        arr = re.fullmatch(r"(.*?)\s*\[(\d+)\]", c)
        if arr:  # a struct field of array type
            if not (isinstance(py, type) and issubclass(py, ctypes.Array)) or py._length_ != int(arr.group(2)):
                return f"expected an array {c}, got {_name(py)}"
            return self.check(arr.group(1), py._type_)
        parts = c.split("*")
        depth = len(parts) - 1
        base = " ".join(w for w in parts[0].split() if w not in ("const", "volatile", "restrict"))
        if depth == 0:
            return self._value(base, py, restype)
        resolved = self._resolve(base)
        if depth == 1 and base == "char":
            return None if py in (ctypes.c_char_p, ctypes.POINTER(ctypes.c_char)) else f"expected c_char_p for {c}, got {_name(py)}"
        if depth == 1 and base == "void":
            return None if py is ctypes.c_void_p else f"expected c_void_p for {c}, got {_name(py)}"
        if depth == 1 and resolved.startswith("struct "):
            sname = resolved.split()[1]
            fields = self.h.structs.get(sname)
            if fields is None:  # opaque handle: c_void_p, or a pointer to a field-less Structure
                if py is ctypes.c_void_p:
                    return None
                if isinstance(py, _POINTER) and issubclass(py._type_, ctypes.Structure):
                    if getattr(py._type_, "_fields_", None):
                        return f"{sname} is opaque in C, Python's {_name(py._type_)} has _fields_"
                    self.handles.setdefault(py._type_, set()).add(sname)
                    return None
                return f"expected c_void_p or POINTER(<opaque Structure>) for {c}, got {_name(py)}"
        if not isinstance(py, _POINTER):
            return f"expected a pointer for {c}, got {_name(py)}"
        inner = "*".join(parts[:-1])
        why = self.check(inner, py._type_)
        return None if why is None else f"{c}: {why}"

    def _value(self, base: str, py: Any, restype: bool) -> str | None:
        if base == "void":
            return None if (restype and py is None) else f"expected None (void) restype, got {_name(py)}"
        if base in _SCALARS:
            return None if py is _SCALARS[base] else f"expected {_name(_SCALARS[base])} for {base}, got {_name(py)}"
        resolved = self._resolve(base)
        if resolved.startswith("enum "):
            return None if py is ctypes.c_int else f"expected c_int for {base}, got {_name(py)}"
        if resolved in _SCALARS:
            return self._value(resolved, py, restype)
        if "(*)" in resolved:  # a typedef'd callback
            return self.check(resolved, py, restype)
        if resolved.startswith("struct "):
            sname = resolved.split()[1]
            fields = self.h.structs.get(sname)
            if fields is None:
                return f"struct {sname} is opaque: it cannot be passed by value"
            if not (isinstance(py, type) and issubclass(py, ctypes.Structure)):
                return f"expected a ctypes.Structure for struct {sname}, got {_name(py)}"
            return self.struct_fields(sname, fields, py)
        return f"no ctypes mapping for C type {base!r}"

    def struct_fields(self, sname: str, fields: list[tuple[str, str]], py: Any) -> str | None:
        py_fields = list(getattr(py, "_fields_", []))
        if [f[0] for f in py_fields] != [f[0] for f in fields]:
            return f"struct {sname} fields {[f[0] for f in fields]}, {_name(py)} has {[f[0] for f in py_fields]}"
        for (fname, ftype), pf in zip(fields, py_fields, strict=True):
            why = self.check(ftype, pf[1])
            if why:
                return f"struct {sname}.{fname}: {why}"
        return None


def prototype_drift(h: Header, declared: Mapping[str, tuple[Any, Iterable[Any]]]) -> list[str]:
    """Every declared prototype against the header: name, count, restype, each argtype, handles."""
    problems: list[str] = []
    m = _Matcher(h)
    for name, (restype, argtypes) in sorted(declared.items()):
        args = list(argtypes)
        if name not in h.functions:
            problems.append(f"{name}: declared in Python, not in bimproj.h")
            continue
        ret, params = h.functions[name]
        if len(args) != len(params):
            problems.append(f"{name}: {len(args)} argtypes, the header has {len(params)} parameters")
            continue
        why = m.check(ret, restype, restype=True)
        if why:
            problems.append(f"{name}: restype: {why}")
        for i, (c, py) in enumerate(zip(params, args, strict=True)):
            why = m.check(c, py)
            if why:
                problems.append(f"{name}: argument {i + 1}: {why}")
    for cls, snames in m.handles.items():
        if len(snames) > 1:
            problems.append(f"Python handle {cls.__module__}.{cls.__name__} stands for several C structs {sorted(snames)}")
    return problems


def binding_coverage(h: Header, declared: Iterable[str], not_bound: Mapping[str, str]) -> list[str]:
    """Each header function is declared or named in NOT_BOUND (and that list is not stale)."""
    declared = set(declared)
    problems = [f"{f}: in bimproj.h, neither declared in Python nor in NOT_BOUND"
                for f in sorted(h.functions) if f not in declared and f not in not_bound]
    problems += [f"{f}: in NOT_BOUND but declared in Python" for f in sorted(declared & set(not_bound))]
    problems += [f"{f}: in NOT_BOUND but not in bimproj.h" for f in sorted(set(not_bound) - set(h.functions))]
    return problems


def _import_binding_modules(markers: tuple[str, ...] = ("declare(",)) -> list[str]:
    """Import every module whose text has one of ``markers`` (by default: that declares a prototype,
    so that all declarations have run); return their names."""
    if str(PY_ROOTS["bimproj_sim"].parent) not in sys.path:
        sys.path.insert(0, str(PY_ROOTS["bimproj_sim"].parent))
    names = []
    for pkg, root in PY_ROOTS.items():
        for f in sorted(root.rglob("*.py")):
            if any(m in f.read_text() for m in markers):
                rel = f.relative_to(root).with_suffix("")
                names.append(".".join([pkg, *rel.parts]).removesuffix(".__init__"))
    for mod in names:
        importlib.import_module(mod)
    return names


@pytest.fixture(scope="module")
def native() -> Any:
    mods = _import_binding_modules()
    assert "bimproj._native" in mods and "bimproj.perception" in mods, mods
    from bimproj import _native

    return _native


def test_every_declared_prototype_matches_the_header(header: Header, native: Any) -> None:
    assert len(native.DECLARED) > 150, "the registry is nearly empty: did declare() stop recording?"
    assert prototype_drift(header, native.DECLARED) == []


def test_every_header_function_is_bound_or_named_unbound(header: Header, native: Any) -> None:
    assert binding_coverage(header, native.DECLARED, NOT_BOUND) == []


# ====================================================================================== enums ===


def enum_drift(c: Mapping[str, int], mirror: Mapping[str, int], *, renames: Mapping[str, str] | None = None,
               mirror_only: Iterable[str] = ()) -> list[str]:
    """A header enum (constant names with their prefix stripped) against one mirror's names and values.

    ``renames``: header name -> mirror name where they differ on purpose (ALIGN_OK is "ALIGNED");
    ``mirror_only``: the mirror's own extra values (LCM OUTCOME_FAILED), which must not take a header value."""
    renames = renames or {}
    problems = []
    for cname, v in c.items():
        mname = renames.get(cname, cname)
        if mname not in mirror:
            problems.append(f"{cname} = {v} has no mirror {mname}")
        elif mirror[mname] != v:
            problems.append(f"{mname} = {mirror[mname]}, the header's {cname} = {v}")
    mirrored = {renames.get(k, k) for k in c}
    extra = set(mirror_only)
    for mname, v in mirror.items():
        if mname in mirrored:
            continue
        if mname not in extra:
            problems.append(f"{mname} = {v} is not in the header")
        elif v in c.values():
            problems.append(f"{mname} = {v} (mirror only) takes a header value")
    return problems


def names_drift(c: Mapping[str, int], names: tuple[str, ...], count: int) -> list[str]:
    """An index enum (BIMPROJ_METRIC_* with its _COUNT) against Python's tuple of names by index.

    The Python name is the C one in lower case, possibly with a unit appended (worst_error_mm)."""
    problems = []
    if len(names) != count:
        problems.append(f"{len(names)} names, the header's count is {count}")
    for cname, i in c.items():
        if i >= len(names):
            problems.append(f"{cname} = {i} has no name")
        elif not re.fullmatch(re.escape(cname.lower()) + r"(_mm|_m|_deg|_s)?", names[i]):
            problems.append(f"index {i} is {names[i]!r}, the header's is {cname}")
    return problems


def _strip(consts: Mapping[str, int], prefix: str) -> dict[str, int]:
    return {k.removeprefix(prefix) if k.startswith(prefix) else k.removeprefix("BIMPROJ_"): v
            for k, v in consts.items()}


def _members(e: type[enum.Enum]) -> dict[str, int]:
    return {m.name: int(m.value) for m in e}


@dataclass(frozen=True)
class Mirror:
    """One header concept (a typedef'd enum, or constants by prefix) and one of its mirrors."""

    concept: str  # typedef'd enum name, or a constant/macro prefix ending in "_"
    prefix: str  # stripped from the header's constant names
    mirror: str  # "module:Name" (Python) or "lcm:file_t:PREFIX_"
    renames: tuple[tuple[str, str], ...] = ()
    mirror_only: tuple[str, ...] = ()


#: Every mirror of a header enum. A Python IntEnum or an LCM constant group that is not here must
#: be named in PYTHON_OWN / LCM_OWN.
MIRRORS = (
    Mirror("bimproj_status", "BIMPROJ_E_", "bimproj.errors:Status"),
    Mirror("bimproj_label", "BIMPROJ_LABEL_", "bimproj.sitemap:Label"),
    Mirror("bimproj_label", "BIMPROJ_LABEL_", "lcm:surface_t:LABEL_"),
    Mirror("BIMPROJ_ROLE_", "BIMPROJ_ROLE_", "bimproj.planning_core:Role"),
    Mirror("bimproj_object_status", "BIMPROJ_OBJECT_", "bimproj.planning_core:ObjectStatus"),
    Mirror("bimproj_reason", "BIMPROJ_REASON_", "bimproj.planning_core:Reason"),
    Mirror("bimproj_goals_outcome", "BIMPROJ_GOALS_", "bimproj.planning_core:Outcome"),
    Mirror("bimproj_plane_orientation", "BIMPROJ_PLANE_", "bimproj.perception:Orientation"),
    Mirror("bimproj_plane_orientation", "BIMPROJ_PLANE_", "lcm:map_plane_t:ORIENTATION_"),
    Mirror("bimproj_opening", "BIMPROJ_OPENING_", "bimproj.perception:OpeningType"),
    Mirror("bimproj_opening", "BIMPROJ_OPENING_", "lcm:plane_opening_t:TYPE_"),
    Mirror("bimproj_alignment_outcome", "BIMPROJ_ALIGN_", "bimproj.perception:Outcome", renames=(("OK", "ALIGNED"),)),
    Mirror("bimproj_alignment_outcome", "BIMPROJ_ALIGN_", "lcm:alignment_t:OUTCOME_", renames=(("OK", "ALIGNED"),),
           mirror_only=("FAILED",)),
    Mirror("bimproj_reloc_outcome", "BIMPROJ_RELOC_", "bimproj.relocalization:RelocOutcome"),
    Mirror("bimproj_reloc_outcome", "BIMPROJ_RELOC_", "lcm:relocalization_t:OUTCOME_", mirror_only=("FAILED",)),
    Mirror("bimproj_check_outcome", "BIMPROJ_CHECK_", "bimproj.camera_check:CheckOutcome"),
    Mirror("bimproj_check_outcome", "BIMPROJ_CHECK_", "lcm:layout_check_item_t:OUTCOME_"),
    Mirror("bimproj_mark_kind", "BIMPROJ_MARK_", "bimproj.render:MarkKind"),
    Mirror("bimproj_mark_kind", "BIMPROJ_MARK_", "lcm:mark_t:KIND_"),
    Mirror("bimproj_settings_component", "BIMPROJ_SETTINGS_", "bimproj.settings:Component"),
    Mirror("bimproj_setting_type", "BIMPROJ_SETTING_", "bimproj.settings:SettingType"),
)

#: Index enums (the stats / metrics arrays) and the Python tuple naming each index.
INDEX_MIRRORS = (
    ("BIMPROJ_LOCAL_MAP_STAT_", "bimproj.perception:STAT_NAMES"),
    ("BIMPROJ_METRIC_", "bimproj.perception:METRIC_NAMES"),
    ("BIMPROJ_RELOC_METRIC_", "bimproj.relocalization:METRIC_NAMES"),
    ("BIMPROJ_CHECK_METRIC_", "bimproj.camera_check:METRIC_NAMES"),
)

#: Single macros and their one Python copy.
MACRO_MIRRORS = (
    ("BIMPROJ_NO_ELEMENT", "bimproj.simcore:NO_ELEMENT"),
    ("BIMPROJ_ABI_VERSION", "bimproj._native:ABI_VERSION"),
)

#: Python enums of the bindings that mirror no header enum (their own concepts).
PYTHON_OWN: set[str] = set()

#: Header enums with no Python or LCM mirror, and why.
HEADER_ONLY = {
    "bimproj_zone_kind": "its only user, bimproj_alignment_zone_add, is daemon-only (NOT_BOUND)",
}

#: LCM constant groups (file:PREFIX_) that are the wire's own concepts, with no header enum.
LCM_OWN = {
    "alignment_t:TRIGGER_": "what started an alignment (command / auto): the daemon's",
    "camera_frame_t:ENCODING_": "image encodings on the wire",
    "projector_frame_t:ENCODING_": "image encodings on the wire",
    "command_ack_t:RESULT_": "the daemon's command answers",
    "run_goal_t:OUTCOME_": "the daemon's run book",
    "run_summary_t:OUTCOME_": "the daemon's run book",
    "status_t:STATE_": "the daemon's state machine",
}


def parse_lcm(text: str) -> tuple[str, dict[str, int]]:
    """The struct name and integer constants of one .lcm file."""
    name = re.search(r"\bstruct\s+(\w+)", text)
    text = re.sub(r"//[^\n]*|/\*.*?\*/", "", text, flags=re.S)
    consts = {m.group(1): int(m.group(2), 0)
              for m in re.finditer(r"\bconst\s+\w+\s+(\w+)\s*=\s*(-?(?:0[xX][0-9a-fA-F]+|\d+))\s*;", text)}
    return (name.group(1) if name else ""), consts


def lcm_constants(lcm_dir: Path = LCM_DIR) -> dict[str, dict[str, int]]:
    return dict(parse_lcm(f.read_text()) for f in sorted(lcm_dir.glob("*.lcm")))


def _group(consts: Mapping[str, int], prefix: str) -> dict[str, int]:
    return {k.removeprefix(prefix): v for k, v in consts.items() if k.startswith(prefix)}


def _py_object(spec: str) -> Any:
    mod, name = spec.split(":")
    return getattr(importlib.import_module(mod), name)


def concept_values(h: Header, concept: str, prefix: str) -> dict[str, int]:
    if concept in h.enums:
        return _strip(h.enums[concept], prefix)
    found = {k: v for k, v in {**h.constants, **h.macros}.items() if k.startswith(concept) and isinstance(v, int)}
    return _strip(found, prefix)


def mirror_drift(h: Header, mirrors: Iterable[Mirror], lcm: Mapping[str, Mapping[str, int]]) -> list[str]:
    problems = []
    for m in mirrors:
        c = concept_values(h, m.concept, m.prefix)
        if not c:
            problems.append(f"{m.concept}: not in the header (mirrored by {m.mirror})")
            continue
        if m.mirror.startswith("lcm:"):
            _, file, prefix = m.mirror.split(":")
            values = _group(lcm.get(file, {}), prefix)
        else:
            values = _members(_py_object(m.mirror))
        problems += [f"{m.mirror} vs {m.concept}: {p}"
                     for p in enum_drift(c, values, renames=dict(m.renames), mirror_only=m.mirror_only)]
    return problems


def test_every_enum_mirror_equals_the_header(header: Header, native: Any) -> None:
    assert mirror_drift(header, MIRRORS, lcm_constants()) == []


def test_error_classes_cover_every_status(header: Header, native: Any) -> None:
    from bimproj import errors

    by_status = errors._BY_STATUS
    for name, value in header.enums["bimproj_status"].items():
        if value == 0:
            continue
        assert value in by_status, f"{name} has no exception class"
        assert errors.error_for(value, "x").status == value
    assert sorted(by_status) == sorted(v for v in header.enums["bimproj_status"].values() if v)
    assert header.macros["BIMPROJ_LABEL_COUNT"] == len(_py_object("bimproj.sitemap:Label"))


def index_drift(h: Header, prefix: str, names: tuple[str, ...]) -> list[str]:
    consts = {k.removeprefix(prefix): v for k, v in h.constants.items() if k.startswith(prefix)}
    count = consts.pop("COUNT", None)
    if count is None:
        return [f"{prefix}COUNT not in the header"]
    return [f"{prefix}*: {p}" for p in names_drift(consts, names, count)]


def test_every_index_enum_has_its_python_names(header: Header, native: Any) -> None:
    problems = []
    for prefix, spec in INDEX_MIRRORS:
        problems += [f"{spec}: {p}" for p in index_drift(header, prefix, _py_object(spec))]
    for macro, spec in MACRO_MIRRORS:
        if header.macros.get(macro) != _py_object(spec):
            problems.append(f"{spec} = {_py_object(spec)!r}, the header's {macro} = {header.macros.get(macro)!r}")
    assert problems == []


#: The library's own names of enum values (its *_str functions) and the Python enum they name:
#: equal to the member name in lower case, words joined by the given separator.
C_NAMES = (
    ("bimproj_label_str", "bimproj.sitemap:Label", "_"),
    ("bimproj_check_outcome_str", "bimproj.camera_check:CheckOutcome", "_"),
    ("bimproj_reloc_outcome_str", "bimproj.relocalization:RelocOutcome", "_"),
    ("bimproj_reason_str", "bimproj.planning_core:Reason", " "),
)


def c_name_drift(lib: ctypes.CDLL, table: Iterable[tuple[str, Any, str]]) -> list[str]:
    """The library's value names (read through a private prototype: some are NOT_BOUND) against the
    Python members' names; one past the last member it must have none, so neither has a value more."""
    problems = []
    for fn, py_enum, sep in table:
        c_str = ctypes.CFUNCTYPE(ctypes.c_char_p, ctypes.c_int)((fn, lib))
        members = list(py_enum)
        for m in members:
            want = m.name.lower().replace("_", sep)
            if (c_str(int(m)) or b"").decode() != want:
                problems.append(f"{fn}({int(m)}) = {c_str(int(m))!r}, {py_enum.__name__}.{m.name} says {want!r}")
        if c_str(max(int(m) for m in members) + 1) is not None:
            problems.append(f"{fn} names a value past {py_enum.__name__}'s last")
    return problems


def test_the_c_names_of_enum_values_are_the_python_names(native: Any) -> None:
    problems = c_name_drift(native.lib, [(fn, _py_object(spec), sep) for fn, spec, sep in C_NAMES])
    status = _py_object("bimproj.errors:Status")
    for st in status:
        if native.status_str(int(st)) == native.status_str(max(status) + 1):
            problems.append(f"bimproj_status_str({int(st)}) is the unknown status's text")
    assert problems == []


def unmirrored(h: Header, py_enums: Iterable[str], lcm: Mapping[str, Mapping[str, int]]) -> list[str]:
    """Header enums without a mirror, Python enums and LCM constant groups that are neither a listed
    mirror nor their own concept: each new one is a decision to write down here."""
    concepts = {m.concept for m in MIRRORS}
    problems = [f"{e}: a header enum in neither MIRRORS nor HEADER_ONLY"
                for e in sorted(h.enums) if e not in concepts and e not in HEADER_ONLY]
    indexed = {prefix for prefix, _ in INDEX_MIRRORS}
    problems += [f"{c}: an index enum's count, not in INDEX_MIRRORS"
                 for c in sorted(h.constants) if c.endswith("_COUNT") and c.removesuffix("COUNT") not in indexed]
    listed = {m.mirror for m in MIRRORS}
    problems += [f"{e}: a Python enum of the bindings in neither MIRRORS nor PYTHON_OWN"
                 for e in sorted(py_enums) if e not in listed and e not in PYTHON_OWN]
    for file, consts in sorted(lcm.items()):
        for prefix in sorted({re.sub(r"_.*", "_", k) for k in consts}):
            group = f"{file}:{prefix}"
            if f"lcm:{group}" not in listed and group not in LCM_OWN:
                problems.append(f"{group}: LCM constants in neither MIRRORS nor LCM_OWN")
    return problems


def _binding_enums(modules: Iterable[str]) -> list[str]:
    out = []
    for mod in modules:
        m = importlib.import_module(mod)
        for name, obj in vars(m).items():
            if (isinstance(obj, type) and issubclass(obj, enum.IntEnum | enum.IntFlag)
                    and obj.__module__ == m.__name__ and obj not in (enum.IntEnum, enum.IntFlag)):
                out.append(f"{mod}:{name}")
    return out


def test_every_enum_and_lcm_constant_is_accounted_for(header: Header, native: Any) -> None:
    found = _binding_enums(_import_binding_modules(("enum.Int",)))
    assert "bimproj.errors:Status" in found and "bimproj.sitemap:Label" in found, found
    assert unmirrored(header, found, lcm_constants()) == []


def test_generated_lcm_python_carries_the_lcm_constants() -> None:
    """The generated classes the Python code names wire numbers from (msgs.constant_names) hold the
    .lcm files' constants: a stale BIMPROJ_LCMTYPES_DIR cannot hide a drift."""
    try:
        from bimproj import msgs
    except ImportError as e:
        pytest.skip(f"generated LCM types not found ({e})")
    for name, consts in lcm_constants().items():
        cls = msgs.TYPES[name]
        assert {k: getattr(cls, k, None) for k in consts} == consts, name
    assert msgs.constant_names("alignment_t", "OUTCOME_") == {0: "aligned", 1: "ambiguous", 2: "refused",
                                                              3: "insufficient", 4: "failed"}


# ======================================================================================== ABI ===


def elf_soname(path: Path) -> str | None:
    """DT_SONAME of a 64-bit little-endian ELF shared object (no binutils needed)."""
    data = path.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        return None
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    for sec in sections:
        if sec[1] == 6:  # SHT_DYNAMIC
            strtab = sections[sec[6]]
            for off in range(sec[4], sec[4] + sec[5], 16):
                tag, val = struct.unpack_from("<qQ", data, off)
                if tag == 14:  # DT_SONAME
                    s = strtab[4] + val
                    return data[s:data.index(b"\0", s)].decode()
                if tag == 0:
                    break
    return None


def abi_drift(h: Header, abi_version: int, soname: str | None, version: str, version_number: int) -> list[str]:
    problems = []
    if abi_version != h.macros["BIMPROJ_ABI_VERSION"]:
        problems.append(f"_native.ABI_VERSION = {abi_version}, BIMPROJ_ABI_VERSION = {h.macros['BIMPROJ_ABI_VERSION']}")
    if soname != f"libbimproj.so.{h.macros['BIMPROJ_ABI_VERSION']}":
        problems.append(f"the library's soname is {soname}, BIMPROJ_ABI_VERSION = {h.macros['BIMPROJ_ABI_VERSION']}")
    if version != h.macros["BIMPROJ_VERSION_STRING"]:
        problems.append(f"bimproj_version() = {version}, BIMPROJ_VERSION_STRING = {h.macros['BIMPROJ_VERSION_STRING']}")
    want = (int(h.macros["BIMPROJ_VERSION_MAJOR"]) << 16) | (int(h.macros["BIMPROJ_VERSION_MINOR"]) << 8) \
        | int(h.macros["BIMPROJ_VERSION_PATCH"])
    if version_number != want:
        problems.append(f"bimproj_version_number() = {version_number:#x}, the header's BIMPROJ_VERSION_* = {want:#x}")
    return problems


def test_abi_version_library_and_header_agree(header: Header, native: Any) -> None:
    path = native.library_path()
    assert path is not None, "cannot tell which file libbimproj was loaded from"
    assert abi_drift(header, native.ABI_VERSION, elf_soname(path), native.version(), native.version_number()) == []


# ============================================================================ negative checks ===


class _Fake(ctypes.Structure):
    pass


class _FakePt(ctypes.Structure):
    _fields_ = [("x", ctypes.c_double), ("id", ctypes.c_uint32), ("T", ctypes.c_double * 16)]


def test_the_checks_see_drift(header: Header, native: Any, tmp_path: Path) -> None:
    """Each comparison above reports a deliberately altered copy: the checks do look."""
    text = HEADER.read_text()
    edits = [  # (what is changed in the header, what the report must then say)
        ("bimproj_transform_validate(const double T[16], double tol)",
         "bimproj_transform_validate(const double T[16], float tol)", "bimproj_transform_validate: argument 2"),
        ("bimproj_site_map_load(bimproj_site_map* map, const char* path)",
         "bimproj_site_map_load(bimproj_site_map* map, const char* path, int flags)",
         "bimproj_site_map_load: 2 argtypes, the header has 3"),
        ("BIMPROJ_API uint32_t bimproj_version_number(void)", "BIMPROJ_API uint64_t bimproj_version_number(void)",
         "bimproj_version_number: restype"),
        ("bimproj_status bimproj_local_map_stats(const bimproj_local_map* map, uint64_t* out",
         "bimproj_status bimproj_local_map_stats(const bimproj_local_map* map, uint32_t* out",
         "bimproj_local_map_stats: argument 2"),
        ("BIMPROJ_API void bimproj_renderer_free(", "BIMPROJ_API void bimproj_renderer_freed(",
         "bimproj_renderer_free: declared in Python, not in bimproj.h"),
        ("BIMPROJ_LABEL_WALL = 1,", "BIMPROJ_LABEL_WALL = 11,", "bimproj.sitemap:Label vs bimproj_label: WALL = 1"),
        ("BIMPROJ_ALIGN_INSUFFICIENT = 3", "BIMPROJ_ALIGN_INSUFFICIENT = 3,\n    BIMPROJ_ALIGN_STALE = 4",
         "lcm:alignment_t:OUTCOME_ vs bimproj_alignment_outcome: FAILED = 4 (mirror only) takes a header value"),
        ("#define BIMPROJ_ROLE_OBSTACLE 2u", "#define BIMPROJ_ROLE_OBSTACLE 8u", "Role vs BIMPROJ_ROLE_: OBSTACLE = 2"),
        ("BIMPROJ_METRIC_ZONE_DISCARDED = 15,", "BIMPROJ_METRIC_ZONE_DISCARDED = 15,\n    BIMPROJ_METRIC_NEW = 16,",
         "BIMPROJ_METRIC_*: NEW = 16 has no name"),
        ("#define BIMPROJ_ABI_VERSION 0", "#define BIMPROJ_ABI_VERSION 1", "_native.ABI_VERSION = 0, BIMPROJ_ABI_VERSION = 1"),
        ("BIMPROJ_API const char* bimproj_version(void);",
         "BIMPROJ_API const char* bimproj_version(void);\nBIMPROJ_API int bimproj_brand_new(void);",
         "bimproj_brand_new: in bimproj.h, neither declared in Python nor in NOT_BOUND"),
    ]
    for old, new, _ in edits:
        assert old in text, f"the negative check's anchor is gone from bimproj.h: {old!r}"
        text = text.replace(old, new, 1)
    (tmp_path / "bimproj").mkdir()
    altered = tmp_path / "bimproj" / "bimproj.h"
    altered.write_text(text)
    h = parse_header(altered, tmp_path)
    lcm = lcm_constants()
    report = "\n".join(
        prototype_drift(h, native.DECLARED) + binding_coverage(h, native.DECLARED, NOT_BOUND)
        + mirror_drift(h, MIRRORS, lcm) + [p for prefix, spec in INDEX_MIRRORS for p in index_drift(h, prefix, _py_object(spec))]
        + abi_drift(h, native.ABI_VERSION, f"libbimproj.so.{native.ABI_VERSION}", native.version(), native.version_number()))
    for _, _, want in edits:
        assert want in report, f"not reported: {want}\n--- report:\n{report}"
    assert "bimproj_renderer_freed: in bimproj.h, neither declared" in report

    # A fake registry entry: a wrong type, a swapped handle, an undeclared name.
    reg = dict(native.DECLARED)
    restype, args = reg["bimproj_site_map_save"]
    reg["bimproj_site_map_save"] = (restype, (args[0], ctypes.POINTER(ctypes.c_char)))  # const char* -> char*: fine
    reg["bimproj_site_map_id"] = (restype, (args[0], ctypes.c_char_p, ctypes.c_uint32))  # size_t -> uint32
    pe = importlib.import_module("bimproj.perception")
    reg["bimproj_plane_set_clear"] = (restype, (pe._LMp,))  # the local map's handle class for a plane set
    reg["bimproj_not_there"] = (ctypes.c_int, ())
    reg["bimproj_transform_identity"] = (restype, (ctypes.c_void_p,))  # double* as void*
    report = "\n".join(prototype_drift(header, reg))
    assert "bimproj_site_map_save" not in report, report
    for want in ("bimproj_site_map_id: argument 3", "stands for several C structs ['bimproj_local_map', 'bimproj_plane_set']",
                 "bimproj_not_there: declared in Python, not in bimproj.h", "bimproj_transform_identity: argument 1"):
        if ctypes.sizeof(ctypes.c_uint32) == ctypes.sizeof(ctypes.c_size_t) and "site_map_id" in want:
            continue  # a 32-bit host: the two are one ctypes type
        assert want in report, f"not reported: {want}\n--- report:\n{report}"

    # Structures by value / by pointer, callbacks, opaque handles given fields.
    h2 = tmp_path / "bimproj" / "extra.h"
    h2.write_text("#include <stdint.h>\ntypedef struct pt { double x; uint32_t id; double T[16]; } pt;\n"
                  "typedef struct hidden hidden;\ntypedef void (*cb)(int, const char*, void*);\n"
                  "int use_pt(pt p, const pt* q);\nint on(cb f, void* user);\nint take(hidden* h);\n")
    hx = parse_header(h2, tmp_path)
    good_cb = ctypes.CFUNCTYPE(None, ctypes.c_int, ctypes.c_char_p, ctypes.c_void_p)
    assert prototype_drift(hx, {"use_pt": (ctypes.c_int, (_FakePt, ctypes.POINTER(_FakePt))),
                                "on": (ctypes.c_int, (good_cb, ctypes.c_void_p)),
                                "take": (ctypes.c_int, (ctypes.POINTER(_Fake),))}) == []

    class _Swapped(ctypes.Structure):
        _fields_ = [("id", ctypes.c_uint32), ("x", ctypes.c_double), ("T", ctypes.c_double * 16)]

    class _Short(ctypes.Structure):
        _fields_ = [("x", ctypes.c_double), ("id", ctypes.c_uint32), ("T", ctypes.c_double * 12)]

    bad_cb = ctypes.CFUNCTYPE(None, ctypes.c_int, ctypes.c_char_p)
    report = "\n".join(prototype_drift(hx, {"use_pt": (ctypes.c_int, (_Swapped, ctypes.POINTER(_Short))),
                                            "on": (ctypes.c_int, (bad_cb, ctypes.c_void_p)),
                                            "take": (ctypes.c_int, (ctypes.POINTER(_FakePt),))}))
    for want in ("use_pt: argument 1: struct pt fields ['x', 'id', 'T']", "use_pt: argument 2", "struct pt.T",
                 "on: argument 1: callback", "take: argument 1: hidden is opaque in C"):
        assert want in report, f"not reported: {want}\n--- report:\n{report}"

    # Mirrors: a changed .lcm text, a Python tuple of names out of order, an unlisted enum.
    lcm_text = (LCM_DIR / "relocalization_t.lcm").read_text().replace("OUTCOME_POOR_FIT = 2", "OUTCOME_POOR_FIT = 5")
    lcm = dict(lcm_constants())
    lcm["relocalization_t"] = parse_lcm(lcm_text)[1]
    lcm["new_t"] = {"MODE_A": 0}
    grown = dataclasses.replace(header, enums={**header.enums, "bimproj_new_kind": {"BIMPROJ_NEW_A": 0}},
                                constants={**header.constants, "BIMPROJ_NEW_STAT_COUNT": 1})
    report = "\n".join(mirror_drift(header, MIRRORS, lcm) + unmirrored(grown, ["bimproj.render:NewKind"], lcm))
    for want in ("bimproj_new_kind: a header enum in neither", "BIMPROJ_NEW_STAT_COUNT: an index enum's count",
                 "lcm:relocalization_t:OUTCOME_ vs bimproj_reloc_outcome: POOR_FIT = 5, the header's POOR_FIT = 2",
                 "bimproj.render:NewKind: a Python enum", "new_t:MODE_: LCM constants in neither"):
        assert want in report, f"not reported: {want}\n--- report:\n{report}"
    names = list(_py_object("bimproj.camera_check:METRIC_NAMES"))
    names[1], names[2] = names[2], names[1]
    report = "\n".join(index_drift(header, "BIMPROJ_CHECK_METRIC_", tuple(names)))
    assert "index 1 is 'not_found', the header's is FAILED" in report, report
    Label = enum.IntEnum("Label", {"OTHER": 0, "WALL": 1, "CEILING": 2})  # FLOOR = 2 lost
    report = "\n".join(c_name_drift(native.lib, [("bimproj_label_str", Label, "_")]))
    for want in ("bimproj_label_str(2) = b'floor', Label.CEILING says 'ceiling'", "names a value past Label's last"):
        assert want in report, report
    report = "\n".join(abi_drift(header, 0, "libbimproj.so.1", "0.1.1", 0x000101))
    for want in ("soname is libbimproj.so.1", "bimproj_version() = 0.1.1", "bimproj_version_number() = 0x101"):
        assert want in report, report
