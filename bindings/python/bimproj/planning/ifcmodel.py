# SPDX-License-Identifier: Apache-2.0
"""Open an IFC model and tessellate its elements once, in the bim frame (metres, world coordinates).

IfcOpenShell's geometry iterator already converts the file's length unit to metres (its
``convert-back-units`` setting stays off); ``unit_scale`` is still recorded because everything
read from attributes (storey elevations, placements) is in file units and must be scaled.
Vertices stay float64 end to end: georeferenced models sit hundreds of kilometres from the
origin, where float32 would lose centimetres.

Each :class:`Element` carries ``vertices`` (N, 3) float64 and ``triangles`` (M, 3) uint32 — the
form libcore's planning calls take per element.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt

from .errors import ModelFormatError, ModelNotFoundError, UnknownGuidError
from .ifccheck import header_schema, problems, scan

SUPPORTED_SCHEMAS = ("IFC2X3", "IFC4", "IFC4X3")
CACHE_FORMAT = 3  #: 3: the IfcSpaces' meshes apart (<stem>.spaces.npz), those that plans asked for


def _ifcopenshell() -> Any:
    import ifcopenshell  # imported lazily: ~0.3 s, and not every CLI command needs it

    return ifcopenshell


# --------------------------------------------------------------------------------------------
# Opening files


def check_model_path(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` looks like a complete IFC STEP file, without parsing it.

    Raises :class:`ModelNotFoundError` (missing/unreadable) or :class:`ModelFormatError`
    (not ISO-10303-21, zipped/XML IFC, or truncated: the ``END-ISO-10303-21;`` trailer is missing).
    """
    p = Path(path)
    if not p.exists():
        raise ModelNotFoundError(f"{p}: no such file")
    if not p.is_file():
        raise ModelNotFoundError(f"{p}: not a regular file")
    try:
        size = p.stat().st_size
        with open(p, "rb") as fh:
            head = fh.read(256)
            fh.seek(max(0, size - 1024))
            tail = fh.read()
    except OSError as e:
        raise ModelNotFoundError(f"{p}: cannot read: {e.strerror or e}") from None
    body = head.lstrip(b"\xef\xbb\xbf").lstrip()
    if not body.startswith(b"ISO-10303-21;"):
        if head.startswith(b"PK"):
            raise ModelFormatError(f"{p}: zipped IFC (ifcZIP) is not supported; unzip it first")
        if body.startswith(b"<"):
            raise ModelFormatError(f"{p}: ifcXML is not supported; export IFC-SPF (.ifc)")
        raise ModelFormatError(f"{p}: not an IFC file (no ISO-10303-21 header)")
    if b"END-ISO-10303-21;" not in tail:
        raise ModelFormatError(f"{p}: truncated IFC file (no END-ISO-10303-21; trailer)")
    return p


def open_ifc(path: str | os.PathLike[str]) -> Any:
    """Open and parse an IFC file; returns an ``ifcopenshell.file``. Errors as in check_model_path."""
    p = check_model_path(path)
    ios = _ifcopenshell()
    w = ios.ifcopenshell_wrapper
    # Parse through the wrapper and check good() ourselves: ifcopenshell.open() raises from inside
    # file.__init__, and the half-built object's __del__ then prints a KeyError at exit (0.8.4).
    # The file's own checks (ifccheck.scan: its text once over) run on a second thread while
    # IfcOpenShell parses, which releases the GIL: on the bench's tower the scan took 0.2 s of
    # an uncached plan on this 2-core VM, and the parse leaves the other core idle.
    with ThreadPoolExecutor(max_workers=1) as pool:
        scanned = pool.submit(scan, p)
        try:
            raw = w.open(str(p.absolute()))
        except Exception as e:
            msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise ModelFormatError(f"{p}: cannot parse IFC: {msg}") from None
        text_scan = scanned.result()
    status = raw.good()
    if not status:
        code = status.value()
        if code == w.file_open_status.UNSUPPORTED_SCHEMA:
            # read from the text: the wrapper's header object has no schema accessor in 0.8
            name = header_schema(p)
            why = (f"unsupported schema {name!r} (supported: {', '.join(SUPPORTED_SCHEMAS)})" if name
                   else "no FILE_SCHEMA in the header")
        else:
            why = {
                w.file_open_status.READ_ERROR: "cannot read the file",
                w.file_open_status.NO_HEADER: "no valid ISO-10303-21 header",
                w.file_open_status.INVALID_SYNTAX: "syntax error in the DATA section",
            }.get(code, "unknown parse error")
        raise ModelFormatError(f"{p}: cannot parse IFC: {why}")
    f = ios.file(raw)
    schema = str(f.schema).upper()
    if schema not in SUPPORTED_SCHEMAS:
        raise ModelFormatError(f"{p}: IFC schema {f.schema} is not supported ({', '.join(SUPPORTED_SCHEMAS)})")
    length_unit = _length_unit(f)
    bad = problems(p, f.wrapped_data.entity_names(), unit_scale(f) if length_unit is not None else None, text_scan)
    if bad is not None:  # refuse rather than plan part of a building without a word
        raise ModelFormatError(f"{p}: {bad}")
    if not f.by_type("IfcProject"):
        raise ModelFormatError(f"{p}: no IfcProject: not a complete IFC model")
    if length_unit is None:  # IFC defines no default: metres would be a guess, 1000x off for a mm model
        raise ModelFormatError(f"{p}: no length unit (the IfcProject's UnitsInContext has no LENGTHUNIT): "
                               "the scale of every coordinate would be a guess")
    return f


def _length_unit(f: Any) -> Any:
    """The project's length unit entity, or None when the file declares none."""
    for proj in f.by_type("IfcProject"):
        ua = getattr(proj, "UnitsInContext", None)
        for u in (getattr(ua, "Units", None) or ()) if ua is not None else ():
            if getattr(u, "UnitType", None) == "LENGTHUNIT":
                return u
    return None


def unit_scale(f: Any) -> float:
    """Metres per file length unit (e.g. 0.0254 for inches)."""
    import ifcopenshell.util.unit as uu

    return float(uu.calculate_unit_scale(f))


def file_sha256(path: str | os.PathLike[str]) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


_IS_A_CACHE: dict[tuple[str, str, str], bool] = {}


def class_is(schema: str, ifc_class: str, parent: str) -> bool:
    """True if ``ifc_class`` is ``parent`` or a subtype of it in ``schema`` (no file needed)."""
    key = (schema, ifc_class, parent)
    hit = _IS_A_CACHE.get(key)
    if hit is None:
        ios = _ifcopenshell()
        hit = False
        try:
            decl = ios.ifcopenshell_wrapper.schema_by_name(schema).declaration_by_name(ifc_class)
        except Exception:
            decl = None
        want = parent.lower()
        while decl is not None:
            if decl.name().lower() == want:
                hit = True
                break
            decl = decl.supertype()
        _IS_A_CACHE[key] = hit
    return hit


# --------------------------------------------------------------------------------------------
# Progress


class Progress:
    """A one-line progress bar on stderr, redrawn at most 10 times a second.

    ``enabled=None`` shows it only when stderr is a terminal, so logs and tests stay clean.
    """

    def __init__(self, label: str, total: int, enabled: bool | None = None, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.label, self.total, self.done = label, max(0, total), 0
        self.t0 = time.monotonic()
        self._last = 0.0

    def update(self, done: int) -> None:
        self.done = done
        now = time.monotonic()
        if self.enabled and now - self._last >= 0.1:
            self._last = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        tot = max(self.total, self.done, 1)
        width = 30
        fill = int(width * self.done / tot)
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] {self.done}/{tot} {now - self.t0:5.1f}s")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self._draw(time.monotonic())
            self.stream.write("\n")
            self.stream.flush()


# --------------------------------------------------------------------------------------------
# Elements


@dataclass(frozen=True)
class TessellationSettings:
    """How elements are tessellated. Everything here except ``num_threads`` keys the cache."""

    cut_openings: bool = True  #: subtract IfcOpeningElements (doors/windows leave holes in walls)
    weld_vertices: bool = True  #: shared vertices per element, so faces can be merged by edges
    exclude_classes: tuple[str, ...] = (  #: not physical, or not needed by planning
        "IfcOpeningElement", "IfcSpace", "IfcSite", "IfcAnnotation", "IfcGrid",
        "IfcVirtualElement", "IfcExternalSpatialElement",
    )
    num_threads: int = 0  #: geometry threads; 0 = os.cpu_count()

    def key(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("num_threads")
        d["exclude_classes"] = sorted(d["exclude_classes"])
        return d


@dataclass(frozen=True)
class Storey:
    guid: str
    name: str
    elevation: float  #: world z of the storey placement [m] (bim frame)


@dataclass(frozen=True, eq=False)
class Element:
    """One tessellated IFC element. Geometry in the bim frame [m]."""

    guid: str
    ifc_class: str
    name: str
    predefined_type: str  #: e.g. "FLOOR", "CEILING" ("" if none)
    type_class: str  #: class of the type object, e.g. "IfcOutletType" ("" if untyped)
    type_name: str  #: name of the type object
    storey_guid: str  #: the containing IfcBuildingStorey ("" if none)
    storey: str  #: its name
    vertices: npt.NDArray[np.float64] = field(repr=False)  #: (N, 3) bim [m]
    triangles: npt.NDArray[np.uint32] = field(repr=False)  #: (M, 3) indices into vertices
    space_guid: str = ""  #: the IfcSpace it is contained in ("" if none, or contained in the storey itself)

    @property
    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Axis-aligned box (min, max) in the bim frame [m]."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def meta(self) -> dict[str, str]:
        return {k: getattr(self, k) for k in
                ("guid", "ifc_class", "name", "predefined_type", "type_class", "type_name", "storey_guid", "storey",
                 "space_guid")}


@dataclass(frozen=True, eq=False)
class Space:
    """One IfcSpace: the volume of a room, for the floor of items with no slab below (floors.py)."""

    guid: str
    name: str
    storey_guid: str  #: the IfcBuildingStorey it belongs to ("" if none)
    vertices: npt.NDArray[np.float64] = field(repr=False)  #: (N, 3) bim [m]
    triangles: npt.NDArray[np.uint32] = field(repr=False)  #: (M, 3)

    def meta(self) -> dict[str, str]:
        return {"guid": self.guid, "name": self.name, "storey_guid": self.storey_guid}


_UNSET = object()


def _storey_of(el: Any, container: Any = _UNSET, container_of: Any = None, aggregate_of: Any = None) -> Any:
    """The storey of ``el``; ``container``: its ue.get_container when the caller has it already;
    ``container_of``, ``aggregate_of``: stand-ins for ue.get_container and ue.get_aggregate (the
    bulk reader's, same answers)."""
    import ifcopenshell.util.element as ue

    get_container = container_of or ue.get_container
    get_aggregate = aggregate_of or ue.get_aggregate
    cur = el
    for step in range(16):  # containment/aggregation chains are short; the bound guards cycles
        if cur is None:
            return None
        if cur.is_a("IfcBuildingStorey"):
            return cur
        nxt = container if step == 0 and container is not _UNSET else get_container(cur)
        if nxt is None:
            nxt = get_aggregate(cur)
        if nxt is None and cur.is_a("IfcElement"):
            # doors and windows may only be related through the opening they fill
            for rel in getattr(cur, "FillsVoids", ()) or ():
                for vrel in getattr(rel.RelatingOpeningElement, "VoidsElements", ()) or ():
                    nxt = vrel.RelatingBuildingElement
        cur = nxt
    return None


def element_meta(el: Any) -> dict[str, str]:
    """GUID, class, name, predefined type, type object, storey and space of an IFC product."""
    import ifcopenshell.util.element as ue

    t = ue.get_type(el)
    c = ue.get_container(el)  # once: both the storey walk and the space start from it
    st = _storey_of(el, c)
    pt = ue.get_predefined_type(el)
    sp = c if c is not None and c.is_a("IfcSpace") else None  # the IfcSpace it is contained in
    return {
        "guid": str(el.GlobalId),
        "ifc_class": el.is_a(),
        "name": str(el.Name or ""),
        "predefined_type": str(pt or ""),
        "type_class": t.is_a() if t is not None else "",
        "type_name": str(t.Name or "") if t is not None else "",
        "storey_guid": str(st.GlobalId) if st is not None else "",
        "storey": str(st.Name or "") if st is not None else "",
        "space_guid": str(sp.GlobalId) if sp is not None else "",
    }


def _type_predefined(t: Any) -> Any:
    """What ue.get_predefined_type takes from an element's type object ``t`` (it comes first):
    its PredefinedType, USERDEFINED meaning its custom ElementType / ProcessType; None when the
    type gives none (or NOTDEFINED) and the element's own PredefinedType / ObjectType decide."""
    pt = getattr(t, "PredefinedType", None)
    if pt == "USERDEFINED" or not pt:
        pt = getattr(t, "ElementType", ...)
        if pt is ...:
            pt = getattr(t, "ProcessType", None)
    return pt if pt and pt != "NOTDEFINED" else None


class MetaReader:
    """:func:`element_meta` for every element of one file, with the same answers.

    element_meta asks IfcOpenShell per element for its type (an inverse lookup, twice: once more
    for the predefined type) and its container (another), then walks to the storey: 0.59-0.96 s
    for the 1,253 products of the bench's 125-storey tower on this 2-core VM (shared, load ~10),
    against 0.11 s here. Here the containment and type relations are read once, by type
    (``file.by_type``), each container's storey and each type object's class, name and
    predefined type are worked out once, not once per element, and attributes are read by index."""

    def __init__(self, f: Any) -> None:
        self._schema = str(f.schema).upper()
        # ContainedInStructure[0] / IsTypedBy[0] (IFC2X3: the first IfcRelDefinesByType of
        # IsDefinedBy): the first relation naming the element, in file order, as the inverses list them
        self._contained: dict[int, Any] = {}
        for rel in f.by_type("IfcRelContainedInSpatialStructure"):
            st = rel.RelatingStructure
            for e in rel.RelatedElements or ():
                self._contained.setdefault(e.id(), st)
        # Decomposes[0] as ue.get_aggregate reads it: the relating object of the first
        # decomposition naming the object (IFC2X3: aggregates and nests share that inverse, and a
        # nest there is no aggregate); a space's storey is its aggregate, looked up for each space.
        self._aggregate: dict[int, Any] = {}
        for rel in f.by_type("IfcRelDecomposes" if self._schema == "IFC2X3" else "IfcRelAggregates"):
            parent = rel.RelatingObject if rel.is_a("IfcRelAggregates") else None
            for o in rel.RelatedObjects or ():
                self._aggregate.setdefault(o.id(), parent)
        self._typed: dict[int, Any] = {}
        self._typed_by = "IsDefinedBy" if self._schema == "IFC2X3" else "IsTypedBy"
        for rel in f.by_type("IfcRelDefinesByType"):
            t = rel.RelatingType
            for o in rel.RelatedObjects or ():
                self._typed.setdefault(o.id(), t)
        self._inverses: dict[str, frozenset[str]] = {}  # class -> names of its inverse attributes
        self._arg: dict[tuple[str, str], Any] = {}  # (class, attribute) -> its index, None if it has none
        self._container: dict[int, Any] = {}  # id -> ue.get_container
        self._storey: dict[int, tuple[str, str, str]] = {}  # container id -> storey GlobalId, Name; space GlobalId
        self._type: dict[int, tuple[str, str, Any]] = {}  # type id -> class, Name, _type_predefined

    def _has_inverse(self, cls: str, name: str) -> bool:
        """Whether ``cls`` has the inverse attribute ``name``: ue reads relations through them
        (an IFC2X3 IfcPort may be listed in a containment yet has no ContainedInStructure)."""
        inv = self._inverses.get(cls)
        if inv is None:
            try:
                decl = _ifcopenshell().ifcopenshell_wrapper.schema_by_name(self._schema).declaration_by_name(cls)
                inv = frozenset(a.name() for a in decl.all_inverse_attributes())
            except Exception:
                inv = frozenset()
            self._inverses[cls] = inv
        return name in inv

    def container(self, el: Any) -> Any:
        """ue.get_container(el): the direct spatial container, else that of its parent
        (aggregate, nest, filled opening, voided element)."""
        i = el.id()
        if i in self._container:
            return self._container[i]
        c = self._contained.get(i, _UNSET) if self._has_inverse(el.is_a(), "ContainedInStructure") else _UNSET
        if c is _UNSET:
            import ifcopenshell.util.element as ue

            self._container[i] = None  # a cycle of parents ends here instead of recursing forever
            parent = self.aggregate(el) or ue.get_nest(el) or ue.get_filled_void(el) or ue.get_voided_element(el)
            c = self.container(parent) if parent else None
        self._container[i] = c
        return c

    def aggregate(self, el: Any) -> Any:
        """ue.get_aggregate(el)."""
        return self._aggregate.get(el.id())

    def _attr(self, el: Any, cls: str, name: str) -> Any:
        """getattr(el, name, None) for an attribute holding a string or an enumeration, read by
        its index: entity_instance.__getattr__ looks the name up on every call (23 us for three
        attributes on this VM, 3 us by index)."""
        idx = self._arg.get((cls, name), _UNSET)
        if idx is _UNSET:
            try:
                idx = el.wrapped_data.get_argument_index(name)
            except Exception:
                idx = None
            if idx is not None and not 0 <= idx < len(el.wrapped_data):
                idx = None  # the class has no such attribute (the index is then 255)
            self._arg[(cls, name)] = idx
        return None if idx is None else el.wrapped_data.get_argument(idx)

    def storey_of(self, el: Any) -> Any:
        """:func:`_storey_of` with this reader's containers."""
        return _storey_of(el, container_of=self.container, aggregate_of=self.aggregate)

    def meta(self, el: Any) -> dict[str, str]:
        """element_meta(el)."""
        cls = el.is_a()
        schema = self._schema
        if class_is(schema, cls, "IfcTypeObject"):  # as ue.get_type
            t = el
        else:
            t = self._typed.get(el.id()) if self._has_inverse(cls, self._typed_by) else None
        c = self.container(el)
        if c is None or class_is(schema, cls, "IfcBuildingStorey"):
            st = _storey_of(el, c, self.container, self.aggregate)
            sg, sn = (str(st.GlobalId), str(st.Name or "")) if st is not None else ("", "")
            sp = str(c.GlobalId) if c is not None and c.is_a("IfcSpace") else ""
        else:
            # walked from the container on (el is no storey): the same for every element in it
            hit = self._storey.get(c.id())
            if hit is None:
                st = _storey_of(el, c, self.container, self.aggregate)
                sg, sn = (str(st.GlobalId), str(st.Name or "")) if st is not None else ("", "")
                hit = self._storey[c.id()] = (sg, sn, str(c.GlobalId) if c.is_a("IfcSpace") else "")
            sg, sn, sp = hit
        if t is not None:
            ti = self._type.get(t.id())
            if ti is None:
                ti = self._type[t.id()] = (t.is_a(), str(t.Name or ""), _type_predefined(t))
            tcls, tname, pt = ti
        else:
            tcls, tname, pt = "", "", None
        if pt is None:  # none from the type: the element's own
            pt = self._attr(el, cls, "PredefinedType")
            if pt == "USERDEFINED" or not pt:
                pt = self._attr(el, cls, "ObjectType")
        return {
            "guid": str(self._attr(el, cls, "GlobalId")),
            "ifc_class": cls,
            "name": str(self._attr(el, cls, "Name") or ""),
            "predefined_type": str(pt or ""),
            "type_class": tcls,
            "type_name": tname,
            "storey_guid": sg,
            "storey": sn,
            "space_guid": sp,
        }


def _local_placements() -> Any:
    """ifcopenshell.util.placement.get_local_placement with each placement's matrix computed once:
    every storey sits in the building's placement, which sits in the site's, and the library
    walks that chain again for each of them (0.19 s for the 125 storeys of the bench's tower on
    this 2-core VM under load, 0.06 s with the memo)."""
    import ifcopenshell.util.placement as up

    memo: dict[int, Any] = {}

    def get(pl: Any) -> Any:
        if pl is None:
            return np.eye(4)
        hit = memo.get(pl.id())
        if hit is None:
            rel_to = pl.PlacementRelTo
            parent = np.eye(4) if rel_to is None else get(rel_to)
            hit = memo[pl.id()] = np.dot(parent, up.get_axis2placement(pl.RelativePlacement))
        return hit

    return get


def storeys_of(f: Any, scale: float) -> list[Storey]:
    placement = _local_placements()
    out = []
    for st in f.by_type("IfcBuildingStorey"):
        if st.ObjectPlacement is not None:
            z = float(placement(st.ObjectPlacement)[2, 3]) * scale
        else:
            z = float(st.Elevation or 0.0) * scale
        out.append(Storey(str(st.GlobalId), str(st.Name or ""), z))
    out.sort(key=lambda s: s.elevation)
    return out


# --------------------------------------------------------------------------------------------
# The model


class IfcModel:
    """A tessellated IFC model. Build with :func:`load_model`."""

    def __init__(self, path: Path, sha256: str, schema: str, scale: float, storeys: list[Storey],
                 elements: list[Element], settings: TessellationSettings, from_cache: bool,
                 tessellation_seconds: float, ifc_file: Any = None, spaces: list[Space] | None = None,
                 space_refs: list[dict[str, str]] | None = None, space_cache: Path | None = None) -> None:
        self.path = path
        self.sha256 = sha256
        self.schema = schema
        self.unit_scale = scale  #: metres per file length unit
        self.storeys = storeys
        self.elements = elements
        self.settings = settings
        self.from_cache = from_cache  #: True when the tessellation came from the cache
        self.tessellation_seconds = tessellation_seconds  #: wall time of the tessellation itself [s]
        self._by_guid = {e.guid: e for e in elements}
        self._file = ifc_file
        # The IfcSpaces: every one's GUID, name and storey from the element pass, their meshes
        # only when a plan asks for them (spaces_of): a plan needs the rooms of its own storeys,
        # and tessellating every space of the bench's 125-storey tower in the element pass made
        # the uncached plan tessellate an eighth more shapes than the geometry iterator peer.
        given = {sp.guid: sp for sp in spaces or ()}
        self.space_refs = space_refs if space_refs is not None else [sp.meta() for sp in spaces or ()]
        self._space: dict[str, Space | None] = dict(given)  #: tessellated so far (None: no mesh)
        self._space_cache = space_cache  #: <stem>.spaces.npz, or None (no cache)
        self._space_cache_loaded = space_cache is None

    @property
    def spaces(self) -> list[Space]:
        """Every IfcSpace with geometry (not elements: not physical), by GUID; tessellated on first use."""
        return self.spaces_of(None)

    def spaces_of(self, storey_guids: Iterable[str] | None, guids: Iterable[str] = ()) -> list[Space]:
        """The IfcSpaces with geometry of the storeys ``storey_guids`` (None: every storey), those
        in no storey, and ``guids``, by GUID. Spaces not tessellated yet are, in one iterator pass
        (parsing the file when the model came from the cache), and added to the cache."""
        st = None if storey_guids is None else set(storey_guids)
        extra = set(guids)
        want = [r["guid"] for r in self.space_refs
                if st is None or not r["storey_guid"] or r["storey_guid"] in st or r["guid"] in extra]
        missing = [g for g in want if g not in self._space]
        if missing and not self._space_cache_loaded:
            self._space_cache_loaded = True
            assert self._space_cache is not None
            self._space.update({g: sp for g, sp in _space_cache_read(self._space_cache).items() if g not in self._space})
            missing = [g for g in want if g not in self._space]
        if missing:
            got = {sp.guid: sp for sp in tessellate_spaces(self.file, self.settings, missing, self.space_refs)}
            for g in missing:
                self._space[g] = got.get(g)  # None: it has no usable mesh; not asked for again
            if self._space_cache is not None:
                try:
                    _space_cache_write(self._space_cache, self._space)
                except OSError:
                    pass  # a read-only cache only costs time on the next run
        return [sp for g in want if (sp := self._space[g]) is not None]

    @property
    def file(self) -> Any:
        """The parsed ``ifcopenshell.file`` (opened on first use when loaded from the cache)."""
        if self._file is None:
            self._file = open_ifc(self.path)
        return self._file

    def __len__(self) -> int:
        return len(self.elements)

    def __iter__(self) -> Iterator[Element]:
        return iter(self.elements)

    def __contains__(self, guid: object) -> bool:
        return guid in self._by_guid

    def element(self, guid: str) -> Element:
        """The tessellated element with GlobalId ``guid``; :class:`UnknownGuidError` if none."""
        try:
            return self._by_guid[guid]
        except KeyError:
            raise UnknownGuidError(f"{self.path.name}: no element with geometry has GlobalId {guid}") from None

    def of_class(self, *classes: str) -> list[Element]:
        """Elements whose class is one of ``classes`` or a subtype (e.g. IfcWall covers IfcWallStandardCase)."""
        return [e for e in self.elements if any(class_is(self.schema, e.ifc_class, c) for c in classes)]

    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        lo = np.min([e.vertices.min(axis=0) for e in self.elements], axis=0)
        hi = np.max([e.vertices.max(axis=0) for e in self.elements], axis=0)
        return lo, hi


def _geom_settings(settings: TessellationSettings) -> Any:
    import ifcopenshell.geom as geom

    s = geom.settings()
    s.set("use-world-coords", True)
    s.set("weld-vertices", settings.weld_vertices)
    s.set("disable-opening-subtractions", not settings.cut_openings)
    return s


def _meshes(it: Any, f: Any) -> Iterator[tuple[Any, npt.NDArray[np.float64], npt.NDArray[np.uint32]]]:
    """(entity, vertices, triangles) of every shape an initialised geometry iterator yields,
    skipping empty or non-finite meshes."""
    while True:
        sh = it.get()
        v = np.asarray(sh.geometry.verts, dtype=np.float64).reshape(-1, 3)
        t = np.asarray(sh.geometry.faces, dtype=np.uint32).reshape(-1, 3)
        if v.size and t.size and np.isfinite(v).all():
            yield f.by_id(sh.id), v, t
        if not it.next():
            return


def _has_shapes(f: Any, excl: Sequence[str], bar: Progress) -> bool:
    """Whether any product not of the classes ``excl`` has a representation; when ``bar`` is
    shown, it is given their count as its total. Only the bar needs the count: testing every
    product's representation cost 0.13 s of an uncached plan of the bench's 1,001-element tower
    (this 2-core VM, under load), so without a bar the test stops at the first product found."""
    shaped = (p for p in f.by_type("IfcProduct") if p.Representation is not None and not any(p.is_a(c) for c in excl))
    if bar.enabled:
        bar.total = sum(1 for _ in shaped)
        return bar.total > 0
    return next(shaped, None) is not None


def tessellate(f: Any, settings: TessellationSettings, progress: bool | None = None,
               label: str = "tessellating", meta: MetaReader | None = None) -> list[Element]:
    """Run the multi-core geometry iterator once over every product not excluded (IfcSpace is
    excluded by default: the spaces are tessellated apart, only those a plan needs)."""
    import ifcopenshell.geom as geom

    threads = settings.num_threads or os.cpu_count() or 1
    excl = [c for c in settings.exclude_classes if _schema_has(f, c)]
    bar = Progress(label, 0, progress)
    out: list[Element] = []
    if not _has_shapes(f, excl, bar):
        bar.close()
        return out
    it = geom.iterator(_geom_settings(settings), f, threads, exclude=excl) if excl else \
        geom.iterator(_geom_settings(settings), f, threads)
    try:
        ok = bool(it.initialize())
    except Exception as e:
        raise ModelFormatError(f"geometry iterator failed: {str(e).strip().splitlines()[0] if str(e).strip() else e}") from None
    meta = meta or MetaReader(f)
    for el, v, t in _meshes(it, f) if ok else ():
        out.append(Element(vertices=v, triangles=t, **meta.meta(el)))
        bar.update(len(out))
    bar.close()
    out.sort(key=lambda e: e.guid)  # thread completion order is not deterministic
    return out


def space_refs(f: Any, meta: MetaReader | None = None) -> list[dict[str, str]]:
    """Space.meta() of every IfcSpace with a representation, by GUID, without its geometry."""
    if not _schema_has(f, "IfcSpace"):
        return []
    meta = meta or MetaReader(f)
    out = []
    for sp in f.by_type("IfcSpace"):
        if sp.Representation is not None:
            st = meta.storey_of(sp)
            out.append({"guid": str(sp.GlobalId), "name": str(sp.Name or ""),
                        "storey_guid": str(st.GlobalId) if st is not None else ""})
    out.sort(key=lambda r: r["guid"])
    return out


#: Up to this many spaces are tessellated one by one (geom.create_shape), more in an iterator
#: pass: the iterator's start-up alone took 0.3-0.7 s on the bench's 125-storey tower (2-core
#: VM, load 10-15), one space 0.02 s. Both give the same meshes (test_planning_ifc).
SPACES_ONE_BY_ONE = 16


def _space_meshes(f: Any, settings: TessellationSettings, spaces: list[Any]
                  ) -> Iterator[tuple[Any, npt.NDArray[np.float64], npt.NDArray[np.uint32]]]:
    """(space, vertices, triangles) of the ``spaces`` that tessellate, as :func:`_meshes`."""
    import ifcopenshell.geom as geom

    gs = _geom_settings(settings)
    if len(spaces) > SPACES_ONE_BY_ONE:
        it = geom.iterator(gs, f, settings.num_threads or os.cpu_count() or 1, include=spaces)
        try:
            ok = bool(it.initialize())
        except Exception:
            return  # spaces only refine floors; a model whose spaces do not tessellate still plans
        yield from _meshes(it, f) if ok else ()
        return
    for sp in spaces:
        try:
            sh: Any = geom.create_shape(gs, sp)  # a TriangulationElement with these settings
        except Exception:
            continue  # as the iterator, which leaves out a shape it cannot build
        v = np.asarray(sh.geometry.verts, dtype=np.float64).reshape(-1, 3)
        t = np.asarray(sh.geometry.faces, dtype=np.uint32).reshape(-1, 3)
        if v.size and t.size and np.isfinite(v).all():
            yield sp, v, t


def tessellate_spaces(f: Any, settings: TessellationSettings, guids: Iterable[str] | None = None,
                      refs: Sequence[dict[str, str]] | None = None) -> list[Space]:
    """The IfcSpaces with a body (``guids``: only these), tessellated apart from the elements: a
    space is no obstacle or base, only the room an item is in, whose bottom is its floor when no
    slab is modelled, and the work zone's footprint. With the geometry settings of the elements:
    a space's mesh is the same whichever other shapes share its pass. ``refs``: the spaces'
    :func:`space_refs` when the caller has them (their names and storeys are not read again)."""
    spaces = [s for s in f.by_type("IfcSpace") if s.Representation is not None] if _schema_has(f, "IfcSpace") else []
    if guids is not None:
        want = set(guids)
        spaces = [s for s in spaces if str(s.GlobalId) in want]
    if not spaces:
        return []
    known = {r["guid"]: r for r in refs or ()}
    meta = MetaReader(f) if any(str(s.GlobalId) not in known for s in spaces) else None
    out = []
    for sp, v, t in _space_meshes(f, settings, spaces):
        r = known.get(str(sp.GlobalId))
        if r is None:
            assert meta is not None
            st = meta.storey_of(sp)
            r = {"guid": str(sp.GlobalId), "name": str(sp.Name or ""),
                 "storey_guid": str(st.GlobalId) if st is not None else ""}
        out.append(Space(vertices=v, triangles=t, **r))
    out.sort(key=lambda s: s.guid)
    return out


def _schema_has(f: Any, cls: str) -> bool:
    try:
        f.wrapped_data.schema.declaration_by_name(cls)
        return True
    except Exception:
        try:
            return class_is(str(f.schema).upper(), cls, cls)
        except Exception:
            return False


# --------------------------------------------------------------------------------------------
# Cache: <dir>/<sha256[:20]>-<settings[:12]>.{json,npz}; both written atomically (json last).


def _ifcopenshell_version() -> str:
    """The installed IfcOpenShell version without importing it (the import alone costs ~0.3 s,
    which a cached re-plan must not pay), read from its dist-info folder's name as pip writes it
    ({name}-{version}.dist-info): importing importlib.metadata to ask took 0.13-0.25 s of every
    plan on this 2-core VM (load 10-15)."""
    for d in sys.path:
        try:
            names = os.listdir(d or ".")
        except OSError:
            continue
        for n in names:
            if n.startswith("ifcopenshell-") and n.endswith(".dist-info"):
                return n[len("ifcopenshell-"):-len(".dist-info")]
        if "ifcopenshell" in names:
            break  # the package found first, without its dist-info beside it: ask importlib.metadata
    try:
        import importlib.metadata as md

        return md.version("ifcopenshell")
    except Exception:
        return str(_ifcopenshell().version)


def _cache_stem(cache_dir: Path, sha: str, settings: TessellationSettings) -> Path:
    key = json.dumps({"format": CACHE_FORMAT, "ifcopenshell": _ifcopenshell_version(), **settings.key()}, sort_keys=True)
    return cache_dir / f"{sha[:20]}-{hashlib.sha256(key.encode()).hexdigest()[:12]}"


def _cache_write(stem: Path, model: IfcModel) -> None:
    stem.parent.mkdir(parents=True, exist_ok=True)
    nv = np.cumsum([0] + [len(e.vertices) for e in model.elements])
    nt = np.cumsum([0] + [len(e.triangles) for e in model.elements])
    verts = np.concatenate([e.vertices for e in model.elements]) if model.elements else np.zeros((0, 3))
    tris = np.concatenate([e.triangles for e in model.elements]) if model.elements else np.zeros((0, 3), np.uint32)
    tmp_npz = stem.with_name(stem.name + f".{os.getpid()}.tmp.npz")
    np.savez(tmp_npz, vertices=verts, triangles=tris, vertex_offsets=nv, triangle_offsets=nt)
    os.replace(tmp_npz, stem.with_suffix(".npz"))
    index = {
        "format": CACHE_FORMAT, "sha256": model.sha256, "schema": model.schema, "unit_scale": model.unit_scale,
        "settings": model.settings.key(), "tessellation_seconds": model.tessellation_seconds,
        "storeys": [asdict(s) for s in model.storeys], "elements": [e.meta() for e in model.elements],
        "spaces": model.space_refs,
    }
    tmp_json = stem.with_name(stem.name + f".{os.getpid()}.tmp.json")
    tmp_json.write_text(json.dumps(index))
    os.replace(tmp_json, stem.with_suffix(".json"))


def _space_cache_path(stem: Path) -> Path:
    return stem.with_name(stem.name + ".spaces.npz")


def _space_cache_write(path: Path, spaces: dict[str, Space | None]) -> None:
    """Every space tessellated so far (None: tried, no mesh) in one file, written atomically.
    Two plans adding spaces at once: the last one's file stays, the other's spaces are
    tessellated again when next needed."""
    done = sorted(spaces)
    meshes = [sp for g in done if (sp := spaces[g]) is not None]
    nv = np.cumsum([0] + [len(sp.vertices) for sp in meshes])
    nt = np.cumsum([0] + [len(sp.triangles) for sp in meshes])
    verts = np.concatenate([sp.vertices for sp in meshes]) if meshes else np.zeros((0, 3))
    tris = np.concatenate([sp.triangles for sp in meshes]) if meshes else np.zeros((0, 3), np.uint32)
    index = json.dumps({"done": done, "meshes": [sp.meta() for sp in meshes]})
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp.npz")
    np.savez(tmp, index=np.array(index), vertices=verts, triangles=tris, vertex_offsets=nv, triangle_offsets=nt)
    os.replace(tmp, path)


def _space_cache_read(path: Path) -> dict[str, Space | None]:
    """The spaces of :func:`_space_cache_write`; empty when absent or unusable."""
    try:
        with np.load(path) as z:
            index = json.loads(str(z["index"]))
            verts, tris = z["vertices"], z["triangles"]
            nv, nt = z["vertex_offsets"], z["triangle_offsets"]
        metas = index["meshes"]
        if len(nv) != len(metas) + 1 or len(nt) != len(metas) + 1:
            return {}
        out: dict[str, Space | None] = {str(g): None for g in index["done"]}
        for i, m in enumerate(metas):
            out[m["guid"]] = Space(vertices=verts[nv[i]:nv[i + 1]], triangles=tris[nt[i]:nt[i + 1]], **m)
        return out
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def _cache_read(stem: Path, path: Path, sha: str, settings: TessellationSettings) -> IfcModel | None:
    """The cached model, or None when absent or unusable (then we simply re-tessellate)."""
    try:
        index = json.loads(stem.with_suffix(".json").read_text())
        if index.get("format") != CACHE_FORMAT or index.get("sha256") != sha or index.get("settings") != settings.key():
            return None
        with np.load(stem.with_suffix(".npz")) as z:
            verts, tris = z["vertices"], z["triangles"]
            nv, nt = z["vertex_offsets"], z["triangle_offsets"]
        metas = index["elements"]
        refs = [{"guid": str(r["guid"]), "name": str(r["name"]), "storey_guid": str(r["storey_guid"])}
                for r in index["spaces"]]
        if len(nv) != len(metas) + 1 or len(nt) != len(metas) + 1:
            return None
        elements = [
            Element(vertices=verts[nv[i]:nv[i + 1]], triangles=tris[nt[i]:nt[i + 1]], **m)
            for i, m in enumerate(metas)
        ]
        storeys = [Storey(**s) for s in index["storeys"]]
        return IfcModel(path, sha, index["schema"], float(index["unit_scale"]), storeys, elements, settings,
                        True, float(index["tessellation_seconds"]), space_refs=refs,
                        space_cache=_space_cache_path(stem))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def default_cache_dir() -> Path:
    """``$BIMPROJ_CACHE_DIR``, else ``$XDG_CACHE_HOME/bimproj/tessellation`` (``~/.cache`` by default)."""
    env = os.environ.get("BIMPROJ_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "bimproj" / "tessellation"


def load_model(path: str | os.PathLike[str], *, settings: TessellationSettings | None = None,
               cache_dir: str | os.PathLike[str] | None = None, progress: bool | None = None) -> IfcModel:
    """Open ``path`` and tessellate it, or take the tessellation from ``cache_dir``.

    ``cache_dir=None`` disables the cache. The cache is keyed by the file's SHA-256, the
    tessellation settings and the IfcOpenShell version, so an edited model is re-tessellated.
    """
    settings = settings or TessellationSettings()
    p = check_model_path(path)
    sha = file_sha256(p)
    stem = _cache_stem(Path(cache_dir), sha, settings) if cache_dir is not None else None
    if stem is not None:
        cached = _cache_read(stem, p, sha, settings)
        if cached is not None:
            return cached
    f = open_ifc(p)
    scale = unit_scale(f)
    t0 = time.perf_counter()
    meta = MetaReader(f)
    try:
        elements = tessellate(f, settings, progress, label=f"tessellating {p.name}", meta=meta)
    except ModelFormatError as e:  # the iterator's own words, with the file they are about
        raise ModelFormatError(f"{p}: {e}") from None
    dt = time.perf_counter() - t0
    model = IfcModel(p, sha, str(f.schema).upper(), scale, storeys_of(f, scale), elements, settings, False, dt, f,
                     space_refs=space_refs(f, meta),
                     space_cache=_space_cache_path(stem) if stem is not None else None)
    if stem is not None:
        try:
            _space_cache_path(stem).unlink(missing_ok=True)  # of an index that did not read back
            _cache_write(stem, model)
        except OSError:
            pass  # a read-only cache only costs time on the next run
    return model


def iter_meshes(elements: Iterable[Element]) -> Iterator[tuple[str, npt.NDArray[np.float64], npt.NDArray[np.uint32]]]:
    """(guid, vertices, triangles) per element: the form libcore's planning calls take."""
    for e in elements:
        yield e.guid, e.vertices, e.triangles
