# SPDX-License-Identifier: Apache-2.0
"""``bimproj plan``: from an IFC model and a selection to a plan directory (DESIGN.md §3).

Steps: load the tessellation (cached), select the projection objects from the 4D schedule (or
by task name / GUID), build the libbimproj planning :class:`~bimproj.planning_core.Scene`
(candidate bases by IFC class, every other physical element an obstacle), find bases, outlines
and marks, search navigation goals with the planner config, and write ``plan.json``
(schema: docs/plan.md), ``site.bpmap`` and ``plan.png``.

Re-planning is fast because everything that depends only on the model file is cached beside
the tessellation, keyed by the file's SHA-256: the tessellation itself (ifcmodel.py), the
site map (``*-sitemap-*.bpmap``) and the schedule (``*-schedule.json``). A cached run does not
parse the IFC file at all.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import math
import os
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import _native
from ..errors import BimprojError, OutOfRangeError
from ..planning_core import (
    Goal,
    GoalPlan,
    Outcome,
    PlanSettings,
    Polygon,
    ProjectionObject,
    Reason,
    Role,
    Scene,
    reason_str,
)
from ..sitemap import Label, SiteMap
from .config import ConfigError, PlannerConfig, load_config
from .errors import (
    EXIT_PARTIAL,
    NoBaseError,
    NoFreePoseError,
    NotServedError,
    PlanIncompleteError,
    PlanningError,
    library_detail,
)
from .floors import Floor, FloorIndex
from .ifcmodel import Element, IfcModel, Space, Storey, class_is, load_model
from .plan_png import Goal as PngGoal
from .plan_png import render_plan
from .plandir import PlanOutputError, check_target, write_plan_dir
from .schedule import ProductRef, Schedule, Selection, Task, product_in, read_schedule, schedule_json
from .sitemap_build import STRUCTURAL_CLASSES, SiteMapSettings, SurfaceRecord, build_site_map, label_face
from .zone import work_zone

PLAN_FORMAT = "bimproj-plan"
PLAN_VERSION = 1
SITEMAP_CACHE_FORMAT = 2  #: bump when the extraction rules change (cached maps are then rebuilt)
SCHEDULE_CACHE_FORMAT = 1

#: One sentence per rejection reason (plan.json ``explanation``).
REASON_TEXT = {
    "no_geometry": "the product has no body geometry in the model, so there is nothing to project",
    "no_base": "it touches no candidate base element (bases.candidate_classes) within bases.contact_tolerance "
               "(nor within bases.standoff_tolerance)",
    "colliding": "the robot footprint collides with an obstacle at every sample from which it could be viewed",
    "out of view": "no collision-free sample has a yaw that puts its whole outline inside the projector's field of view",
    "occluded": "from every sample that views it, another element blocks the line of sight",
    "too oblique": "every sample that sees it does so beyond search.max_incidence_deg (or from behind the surface)",
    "too far": "every sample that sees it is farther than the maximum projection distance",
    "not selected": "it is served only by samples that the goal set cover did not choose",
    "no_floor": "the model has no storey for it, and no slab, floor covering or space lies below it, so there is "
                "no floor for the robot to stand on",
}


# --------------------------------------------------------------------------------------------
# Caches beside the tessellation


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


class CachedSchedule(Schedule):
    """A :class:`Schedule` rebuilt from ``schedule_json`` data, without parsing the IFC file.

    ``product()`` (selection by GUID) answers from the tessellated elements and only opens the
    file for a GUID that has no geometry (to say whether it exists at all).
    """

    def __init__(self, data: dict[str, Any], model: IfcModel) -> None:  # noqa: D107 - no super().__init__: no file
        from .schedule import WorkSchedule

        self._file = None
        self._model = model
        self.tasks = {}
        for t in data["tasks"]:
            task = Task(t["guid"], t["name"], t["identification"],
                        dt.datetime.fromisoformat(t["start"]) if t["start"] else None,
                        dt.datetime.fromisoformat(t["finish"]) if t["finish"] else None,
                        t["date_source"], list(t["schedules"]), t["parent"] or "", list(t["children"]),
                        [ProductRef(**p) for p in t["products"]])
            self.tasks[task.guid] = task
        self.schedules = [WorkSchedule(w["guid"], w["name"], w["ifc_class"], tuple(w["tasks"])) for w in data["schedules"]]

    def product(self, guid: str) -> ProductRef:
        if guid in self._model:
            e = self._model.element(guid)
            return ProductRef(e.guid, e.ifc_class, e.name, e.type_class, e.type_name, e.storey)
        return product_in(self._model.file, guid)


def cached_schedule(model: IfcModel, cache_dir: Path | None) -> Schedule:
    """The model's schedule, from ``cache_dir`` when possible (written there otherwise)."""
    path = cache_dir / f"{model.sha256[:20]}-schedule.json" if cache_dir else None
    if path is not None and path.is_file():
        try:
            data = json.loads(path.read_text())
            if data.get("format") == SCHEDULE_CACHE_FORMAT and data.get("sha256") == model.sha256:
                return CachedSchedule(data["schedule"], model)
        except (OSError, ValueError, KeyError, TypeError):
            pass  # rebuilt below
    s = read_schedule(model.file)
    if path is not None:
        try:
            _atomic_write(path, json.dumps({"format": SCHEDULE_CACHE_FORMAT, "sha256": model.sha256,
                                            "schedule": schedule_json(s)}).encode())
        except OSError:
            pass
    return s


class ClassIndex:
    """IFC subtype checks for the classes of one model, cached as ``<sha>-classes.json``.

    Asking IfcOpenShell's schema is cheap, but importing IfcOpenShell costs ~0.3 s, which a
    cached re-plan must not pay; the model's few classes and their supertypes are stored once.
    """

    def __init__(self, model: IfcModel, cache_dir: Path | None) -> None:
        self.schema = model.schema
        classes = sorted({e.ifc_class for e in model.elements})
        path = cache_dir / f"{model.sha256[:20]}-classes.json" if cache_dir else None
        anc: dict[str, list[str]] | None = None
        if path is not None and path.is_file():
            try:
                d = json.loads(path.read_text())
                if d.get("schema") == self.schema and set(classes) <= set(d["ancestors"]):
                    anc = d["ancestors"]
            except (OSError, ValueError, KeyError, TypeError):
                anc = None
        if anc is None:
            anc = {c: self._walk(c) for c in classes}
            if path is not None:
                try:
                    _atomic_write(path, json.dumps({"schema": self.schema, "ancestors": anc}).encode())
                except OSError:
                    pass
        self._anc = {c: set(a) for c, a in anc.items()}

    def _walk(self, cls: str) -> list[str]:
        from .ifcmodel import _ifcopenshell

        out = [cls.lower()]
        try:
            decl = _ifcopenshell().ifcopenshell_wrapper.schema_by_name(self.schema).declaration_by_name(cls).supertype()
        except Exception:
            decl = None
        while decl is not None:
            out.append(decl.name().lower())
            decl = decl.supertype()
        return out

    def is_a(self, ifc_class: str, parent: str) -> bool:
        a = self._anc.get(ifc_class)
        if a is None:
            return class_is(self.schema, ifc_class, parent)
        return parent.lower() in a


@dataclass
class SiteMapInfo:
    site_map: SiteMap
    surfaces: list[SurfaceRecord]
    path: Path | None  #: the cached .bpmap (copied into the plan directory), or None
    from_cache: bool
    hidden: int  #: faces removed as hidden (sitemap_build rule)
    rejected: int


def _records_from_map(m: SiteMap) -> list[SurfaceRecord]:
    out = []
    for s in m:
        ends = list(s.ring_start[1:]) + [len(s.vertices)]
        rings = tuple(np.array(s.vertices[b:e]) for b, e in zip(s.ring_start, ends, strict=True))
        out.append(SurfaceRecord(s.guid, s.ifc_class, s.label, np.array(s.normal), float(s.offset), float(s.area), rings))
    return out


def cached_site_map(model: IfcModel, cache_dir: Path | None, settings: SiteMapSettings | None = None,
                    progress: bool | None = None) -> SiteMapInfo:
    """The model's site map, from ``cache_dir`` when possible (built and written there otherwise)."""
    s = settings or SiteMapSettings()
    key = hashlib.sha256(json.dumps({"format": SITEMAP_CACHE_FORMAT, **asdict(s)}, sort_keys=True,
                                    default=str).encode()).hexdigest()[:12]
    path = cache_dir / f"{model.sha256[:20]}-sitemap-{key}.bpmap" if cache_dir else None
    side = path.with_suffix(".json") if path else None
    if path is not None and side is not None and path.is_file() and side.is_file():
        try:
            meta = json.loads(side.read_text())
            if meta.get("sha256") == model.sha256:
                m = SiteMap.load(path)
                return SiteMapInfo(m, _records_from_map(m), path, True, int(meta["hidden"]), int(meta["rejected"]))
        except (OSError, ValueError, KeyError, BimprojError):
            pass
    b = build_site_map(model, s, progress=progress)
    hidden = len(getattr(b, "hidden", ()))
    if path is not None and side is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            b.site_map.save(path)
            _atomic_write(side, json.dumps({"sha256": model.sha256, "hidden": hidden, "rejected": len(b.rejected)}).encode())
        except (OSError, BimprojError):
            path = None
    return SiteMapInfo(b.site_map, b.surfaces, path, False, hidden, len(b.rejected))


# --------------------------------------------------------------------------------------------
# Planning


@dataclass
class PlanRequest:
    model: Path
    out_dir: Path
    date: dt.date | None = None
    task_names: tuple[str, ...] = ()
    guids: tuple[str, ...] = ()
    config: Path | None = None
    cache_dir: Path | None = None
    progress: bool | None = None
    png: bool = True
    strict: bool = False  #: all or nothing: a partial plan is PlanIncompleteError and publish refuses it


@dataclass
class PlanResult:
    data: dict[str, Any]  #: what plan.json holds
    out_dir: Path
    timing: dict[str, float] = field(default_factory=dict)  #: [s] per step
    exit_error: PlanningError | None = None  #: for the CLI after writing: partial (EXIT_PARTIAL) or --strict

    @property
    def plan_id(self) -> str:
        return str(self.data["plan_id"])


def _ring_area_vec(r: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    c = r - r.mean(axis=0)
    return 0.5 * np.cross(c, np.roll(c, -1, axis=0)).sum(axis=0)


def outline_json(poly: Polygon, normal: npt.NDArray[np.float64], base_guid: str) -> list[dict[str, Any]]:
    """libcore rings (outer CCW about the normal, each followed by its holes) as outline entries."""
    out: list[dict[str, Any]] = []
    for r in poly.rings():
        area = float(_ring_area_vec(r) @ normal)
        pts = [[float(x) for x in p] for p in r]
        if area > 0 or not out:
            out.append({"base_guid": base_guid, "polygon": pts, "holes": [], "area": area})
        else:
            out[-1]["holes"].append(pts)
            out[-1]["area"] += area
    for o in out:
        o["area"] = round(o["area"], 9)
    return out


def _base_label(model: IfcModel, idx: ClassIndex, e: Element | None, normal: npt.NDArray[np.float64], z: float) -> str:
    if e is None:
        return "other"
    kind = None
    for cls, k in STRUCTURAL_CLASSES.items():
        if idx.is_a(e.ifc_class, cls):
            kind = k
            break
    if kind is None:
        return "other"
    lab = label_face(kind, e, normal, z, [s.elevation for s in model.storeys], SiteMapSettings())
    if lab == Label.OTHER and kind == "wall":
        return "wall"
    return lab.name.lower()


def _vec(a: Any) -> list[float]:
    return [float(x) for x in a]


def build_scene(model: IfcModel, objects: list[Element], cfg: PlannerConfig,
                idx: ClassIndex | None = None) -> tuple[Scene, list[dict[str, str]]]:
    """The planning scene: ``objects`` as PROJECTION, candidates by class, other physical elements as obstacles."""
    sc = Scene()
    proj = {e.guid for e in objects}
    skipped: list[dict[str, str]] = []
    # Projection objects first: the scene's origin is its first element's centre, and the
    # objects are where precision matters.
    order = list(objects) + [e for e in model.elements if e.guid not in proj]
    cand_cls, ign_cls = cfg.candidate_classes, cfg.ignore_classes
    idx = idx or ClassIndex(model, None)
    role_of: dict[str, int] = {}  # per class, not per element: a model has few classes
    for e in order:
        if e.guid in proj:
            role = int(Role.PROJECTION)
        else:
            hit = role_of.get(e.ifc_class)
            if hit is None:
                hit = 0
                if any(idx.is_a(e.ifc_class, c) for c in cand_cls):
                    hit |= int(Role.CANDIDATE)
                if not any(idx.is_a(e.ifc_class, c) for c in ign_cls):
                    hit |= int(Role.OBSTACLE)
                role_of[e.ifc_class] = hit
            role = hit
            if role == 0:
                continue
        try:
            sc.add_element(e.guid, e.ifc_class, e.vertices, e.triangles, role)
        except BimprojError as err:  # degenerate meshes (all zero-area): not usable by FCL
            skipped.append({"guid": e.guid, "ifc_class": e.ifc_class, "reason": str(err)})
    return sc, skipped


def select_products(model: IfcModel, cache_dir: Path | None, req: PlanRequest) -> tuple[Selection, Schedule | None]:
    if req.date is None and not req.task_names:
        # GUIDs alone: no schedule needed (and no IFC parse on a cached model)
        prods = []
        for g in req.guids:
            if g in model:
                e = model.element(g)
                prods.append(ProductRef(e.guid, e.ifc_class, e.name, e.type_class, e.type_name, e.storey))
            else:
                prods.append(product_in(model.file, g))
        return Selection((), tuple(dict.fromkeys(prods))), None
    s = cached_schedule(model, cache_dir)
    return s.select(req.date, req.task_names, req.guids), s


def _describe(objs: list[dict[str, Any]], limit: int = 3) -> str:
    def one(o: dict[str, Any]) -> str:
        typ = f" ({o['type_class']} {o.get('type_name') or ''!r})" if o.get("type_class") else ""
        return f"{o['ifc_class']} {o['name'] or '(unnamed)'!r}{typ} [{o['guid']}]"

    shown = ", ".join(one(o) for o in objs[:limit])
    return shown + (f" and {len(objs) - limit} more" if len(objs) > limit else "")


@dataclass
class FloorRun:
    """One goal search: the objects of one storey standing on one floor height."""

    storey: Storey | None
    floor: Floor  #: the floor of every object in ``members``
    found: list[ProjectionObject]  #: the storey scene's objects (all of its storey)
    members: set[str]  #: GUIDs of the objects standing on this floor
    gp: GoalPlan
    stand_triangles: int = 0  #: faces of the floor the robot may stand on (0: anywhere in the region)
    goals: list[tuple[Goal, list[str]]] = field(default_factory=list)  #: kept goals, with their member GUIDs


def _storey_key(st: Storey | None) -> tuple[float, str]:
    return (st.elevation, st.guid) if st is not None else (-math.inf, "")


def _find_bases(scene: Scene, cfg: PlannerConfig, st: PlanSettings) -> list[ProjectionObject]:
    found = scene.find_bases(st)
    standoff = cfg.raw["bases"]["standoff_tolerance"]
    if standoff is not None and any(not o.bases for o in found) and float(standoff) > st["contact_tolerance"]:
        st["contact_tolerance"] = float(standoff)  # second pass (planner.yaml bases.standoff_tolerance)
        found = scene.find_bases(st)
    return found


def _obj_desc(e: Element) -> str:
    return f"{e.ifc_class} {e.name or '(unnamed)'!r} [{e.guid}]"


def _where(st: Storey | None, fl: Floor) -> str:
    return f"storey {st.name or st.guid!r}, floor z = {fl.z:.3f} m" if st is not None else f"floor z = {fl.z:.3f} m"


def plan(req: PlanRequest) -> PlanResult:
    """Run the whole planner and write the plan directory. Raises the planning errors of
    bimproj.planning.errors (each with its CLI exit code); for a partial plan the files are
    written first and ``exit_error`` is set instead of raising (EXIT_PARTIAL, or with
    ``req.strict`` PlanIncompleteError)."""
    timing: dict[str, float] = {}
    t0 = time.perf_counter()
    cfg = load_config(req.config)
    timing["config"] = time.perf_counter() - t0
    check_target(req.out_dir)  # before minutes of tessellation, not after: --out is a file, read-only, ...

    t = time.perf_counter()
    model = load_model(req.model, cache_dir=req.cache_dir, progress=req.progress)
    timing["load_model"] = time.perf_counter() - t

    t = time.perf_counter()
    sel, _ = select_products(model, req.cache_dir, req)
    timing["select"] = time.perf_counter() - t

    t = time.perf_counter()
    try:
        site = cached_site_map(model, req.cache_dir, progress=req.progress)
    except PlanningError:
        raise
    except BimprojError as err:
        raise PlanningError(f"{model.path.name}: site map: {library_detail(err)}") from None
    timing["site_map"] = time.perf_counter() - t

    objects: list[Element] = []
    rejected_objects: list[dict[str, Any]] = []
    for p in sel.products:
        if p.guid in model:
            objects.append(model.element(p.guid))
        else:
            rejected_objects.append({"guid": p.guid, "name": p.name, "ifc_class": p.ifc_class, "reason": "no_geometry",
                                     "explanation": REASON_TEXT["no_geometry"]})
    if not objects:
        raise NoBaseError(f"nothing to lay out: none of the {len(rejected_objects)} selected product(s) has geometry "
                          f"({_describe(rejected_objects)})")

    # One scene per storey: its objects are the PROJECTION elements, every other element is
    # as in build_scene (the other storeys' objects are left out: they are not built either).
    t = time.perf_counter()
    idx = ClassIndex(model, req.cache_dir)
    floors = FloorIndex(model, idx.is_a, cfg.floor_settings, spaces=())
    by_storey: dict[tuple[float, str], tuple[Storey | None, list[Element]]] = {}
    for e in objects:
        st_e = floors.storey_of(e)
        by_storey.setdefault(_storey_key(st_e), (st_e, []))[1].append(e)
    groups = [by_storey[k] for k in sorted(by_storey)]
    # The rooms that floors and the work zone look in: those of the planned storeys, those in no
    # storey and the objects' own (every space when an object has no storey).
    spaces = model.spaces_of(None if any(g[0] is None for g in groups) else [g[0].guid for g in groups if g[0]],
                             [e.space_guid for e in objects if e.space_guid])
    floors.use_spaces(spaces)
    timing["spaces"] = time.perf_counter() - t  # with the class and floor indexes
    timing["scene"] = 0.0
    timing["bases"] = 0.0
    timing["goals"] = 0.0
    skipped: list[dict[str, str]] = []
    found_all: dict[str, ProjectionObject] = {}
    floor_of: dict[str, Floor] = {}
    runs: list[FloorRun] = []
    st = cfg.plan_settings()
    fixed_z = cfg.raw["search"]["floor_z"]
    for storey, members in groups:
        t = time.perf_counter()
        scene, sk = build_scene(model, members, cfg, idx)
        known = {x["guid"] for x in skipped}  # every scene skips the same elements, plus its own objects
        skipped += [{**x, "reason": _lib_text(x["reason"])} for x in sk if x["guid"] not in known]
        timing["scene"] += time.perf_counter() - t
        t = time.perf_counter()
        st = cfg.plan_settings()
        try:
            found = _find_bases(scene, cfg, st)
        except BimprojError as err:
            names = ", ".join(_obj_desc(e) for e in members[:3]) + (" ..." if len(members) > 3 else "")
            raise PlanningError(f"base search for {names}: {library_detail(err)}") from None
        timing["bases"] += time.perf_counter() - t
        per_floor: dict[float, list[str]] = {}
        floor_at: dict[float, Floor] = {}
        for o in found:
            found_all[o.guid] = o
            if not o.bases:
                continue
            e = model.element(o.guid)
            if fixed_z is not None:
                fl: Floor | None = Floor(float(fixed_z), "config", "", storey.guid if storey else "",
                                         storey.name if storey else "")
            else:
                fl = floors.floor(e, [b.normal for b in o.bases])
            if fl is None:
                continue
            floor_of[o.guid] = fl
            key = round(fl.z, 3)  # one goal search per floor height (mm: split levels are cm apart)
            per_floor.setdefault(key, []).append(o.guid)
            floor_at.setdefault(key, fl)
        for key in sorted(per_floor):
            fl = floor_at[key]
            t = time.perf_counter()
            st["floor_z"] = fl.z
            area = floors.stand_area(fl, storey) if fixed_z is None else np.zeros((0, 3, 2))
            scene.set_stand_area(area)
            try:
                gp = scene.plan_goals(st)  # st as the bases were found (plan_goals reuses them)
            except OutOfRangeError as err:  # the only one bad settings cause: the grid is too fine
                g = cfg.raw["search"]
                raise ConfigError(f"search.grid_resolution = {g['grid_resolution']} m: on {_where(storey, fl)}: "
                                  f"{library_detail(err)} (search.max_samples = {g['max_samples']})") from None
            except BimprojError as err:
                raise PlanningError(f"goal search on {_where(storey, fl)}: {library_detail(err)}") from None
            timing["goals"] += time.perf_counter() - t
            members_f = set(per_floor[key])
            run = FloorRun(storey, fl, found, members_f, gp, len(area))
            for g in gp.goals:
                mine = [found[k].guid for k in g.objects if found[k].guid in members_f]
                if mine:  # a split-level storey: the stand serves this floor's objects only
                    run.goals.append((g, mine))
            runs.append(run)
    by_guid = found_all
    missing = [e for e in objects if e.guid not in by_guid]  # degenerate object meshes (skipped above)
    for e in missing:
        why = next((s["reason"] for s in skipped if s["guid"] == e.guid), "not added to the scene")
        rejected_objects.append({"guid": e.guid, "name": e.name, "ifc_class": e.ifc_class, "reason": "no_geometry",
                                 "explanation": f"{REASON_TEXT['no_geometry']} ({why})"})
    no_base = [o for o in by_guid.values() if not o.bases]
    for o in no_base:
        e = model.element(o.guid)
        contacts = list(o.contacts)
        rejected_objects.append({
            "guid": o.guid, "name": e.name, "ifc_class": e.ifc_class, "type_class": e.type_class,
            "type_name": e.type_name, "reason": "no_base",
            "explanation": REASON_TEXT["no_base"] + (f"; it touches {', '.join(contacts)} but along no face" if contacts else ""),
            "contacts": contacts,
        })
    with_base = [o for o in by_guid.values() if o.bases]
    if not with_base:
        n_cand = sum(1 for e in model.elements if any(idx.is_a(e.ifc_class, c) for c in cfg.candidate_classes))
        why = (f"the model has no candidate base element ({', '.join(cfg.candidate_classes[:4])}, ...)" if n_cand == 0
               else f"they touch none of the {n_cand} candidate elements within "
                    f"{st['contact_tolerance'] * 1000:g} mm")
        nb = [r for r in rejected_objects if r["reason"] == "no_base"]
        raise NoBaseError(f"no base surface for any of the {len(by_guid)} selected object(s): {why} "
                          f"({_describe(nb)})")
    for o in with_base:
        if o.guid not in floor_of:
            e = model.element(o.guid)
            rejected_objects.append({"guid": o.guid, "name": e.name, "ifc_class": e.ifc_class, "reason": "no_floor",
                                     "explanation": REASON_TEXT["no_floor"]})
    if not runs:
        nf = [r for r in rejected_objects if r["reason"] == "no_floor"]
        raise NoBaseError(f"no floor for any of the {len(with_base)} object(s) with a base: the model has no storey, "
                          f"and no slab, floor covering or space lies below them ({_describe(nf)})")

    t = time.perf_counter()
    data = plan_json(model, cfg, sel, req, runs, floor_of, by_guid, rejected_objects, site, skipped, idx, st,
                     spaces=spaces)
    out = req.out_dir

    def fill(tmp: Path) -> None:
        (tmp / "plan.json").write_bytes((json.dumps(data, indent=1) + "\n").encode())
        if site.path is not None:
            shutil.copyfile(site.path, tmp / "site.bpmap")
        else:
            try:
                site.site_map.save(tmp / "site.bpmap")
            except BimprojError as err:
                raise PlanOutputError(f"{out / 'site.bpmap'}: cannot write: {library_detail(err)}") from None
        timing["write"] = time.perf_counter() - t
        if req.png:
            t_png = time.perf_counter()
            write_png(tmp / "plan.png", site.surfaces, objects, runs, cfg)
            timing["png"] = time.perf_counter() - t_png

    write_plan_dir(out, fill)  # the whole directory or nothing: the previous plan stays on any failure
    timing["total"] = time.perf_counter() - t0
    res = PlanResult(data, out, timing)

    n_items = len(sel.products)
    unserved = list(data["rejected_objects"])
    if not data["goals"]:
        if all(r.gp.outcome is Outcome.NO_FREE_SAMPLE for r in runs):
            n = sum(len(r.gp.samples) for r in runs)
            raise NoFreePoseError(f"the robot footprint fits nowhere: all {n} samples of the feasible region "
                                  f"collide (footprint {_fp_size(cfg)}, see {out / 'plan.png'})")
        reasons = sorted({r["reason"] for r in unserved if r["reason"] not in ("no_base", "no_geometry")})
        n_planned = sum(len(r.members) for r in runs)
        named = [r for r in unserved if r["reason"] not in ("no_base", "no_geometry")]
        raise NotServedError(f"no collision-free stand pose serves any of the {n_planned} object(s) "
                             f"({', '.join(reasons) or 'see plan.json'}: {_describe(named)}; "
                             f"details in {out / 'plan.json'})")
    if unserved:
        shown = "; ".join(f"{r['guid']}: {r['reason']}" for r in unserved[:3]) + (" ..." if len(unserved) > 3 else "")
        what = f"{len(unserved)} of {n_items} object(s) not served ({shown})"
        if req.strict:
            res.exit_error = PlanIncompleteError(f"plan incomplete (--strict): {what}; not publishable")
        else:
            res.exit_error = PlanPartialWarning(f"partial plan: {what}; the {len(data['goals'])} goal(s) serve the rest")
    return res


def _lib_text(msg: str) -> str:
    """A stored library message without its leading status name (library_detail for text)."""
    for code in range(1, 13):
        name = (_native.status_str(code) or b"").decode()
        if name and msg.startswith(name + ":"):
            return msg[len(name) + 1:].strip()
    return msg


class PlanPartialWarning(PlanningError):
    """The plan serves some objects and is written and publishable; the rest are in rejected_objects."""

    exit_code = EXIT_PARTIAL


def _fp_size(cfg: PlannerConfig) -> str:
    fp = np.asarray(cfg.raw["robot"]["footprint"], float)
    ext = fp.max(axis=0) - fp.min(axis=0)
    return f"{ext[0]:.2f} x {ext[1]:.2f} m"


def plan_json(model: IfcModel, cfg: PlannerConfig, sel: Selection, req: PlanRequest, runs: list[FloorRun],
              floor_of: dict[str, Floor], found: dict[str, ProjectionObject], rejected_objects: list[dict[str, Any]],
              site: SiteMapInfo, skipped: list[dict[str, str]], idx: ClassIndex, st: Any,
              spaces: list[Space] | None = None) -> dict[str, Any]:
    """The plan.json document (schema in docs/plan.md); ``spaces`` as work_zone takes them."""
    mk = cfg.raw["marks"]
    # goal ids in travel order: storey by storey (lowest first), floor by floor, libcore's order within
    goal_id: dict[tuple[int, int], str] = {}
    for ri, r in enumerate(runs):
        for gi in range(len(r.goals)):
            goal_id[(ri, gi)] = f"g{len(goal_id) + 1}"
    run_of: dict[str, int] = {g: ri for ri, r in enumerate(runs) for g in r.members}
    served_by: dict[str, str] = {}
    for ri, r in enumerate(runs):
        for gi, (_g, mine) in enumerate(r.goals):
            for guid in mine:
                served_by[guid] = goal_id[(ri, gi)]
    items = []
    for p in sel.products:
        o = found.get(p.guid)
        e = model.element(p.guid) if p.guid in model else None
        fl = floor_of.get(p.guid)
        item: dict[str, Any] = {
            "guid": p.guid, "name": p.name, "ifc_class": p.ifc_class, "type_class": p.type_class,
            "type_name": p.type_name, "storey": p.storey, "status": "ok", "goal_id": None,
            "floor": fl.as_json() if fl is not None else None,
            "bases": [], "outlines": [], "marks": [], "at_frame_edge": False,
        }
        if o is None:
            item["status"] = "no_geometry"
        elif not o.bases:
            item["status"] = "no_base"
        elif fl is None:
            item["status"] = "no_floor"
        else:
            r = runs[run_of[p.guid]]
            item["goal_id"] = served_by.get(p.guid)
            if item["goal_id"] is not None and o.index < len(r.gp.object_at_edge):
                item["at_frame_edge"] = bool(r.gp.object_at_edge[o.index])
            if item["goal_id"] is None:
                reason = int(r.gp.object_reason[o.index]) if o.index < len(r.gp.object_reason) else int(Reason.OK)
                item["status"] = reason_str(reason).replace(" ", "_") if reason != Reason.OK else "not_selected"
        if o is not None:
            text = (e.name if e is not None and e.name else None) or p.type_name or p.ifc_class
            for b in o.bases:
                be = model.element(b.guid) if b.guid in model else None
                z = float(b.outline.vertices[:, 2].mean()) if len(b.outline.vertices) else float("nan")
                item["bases"].append({
                    "guid": b.guid, "name": be.name if be else "", "ifc_class": b.label,
                    "label": _base_label(model, idx, be, b.normal, z),
                    "plane": {"normal": _vec(b.normal), "offset": float(b.offset)},
                    "distance": float(b.distance), "overlap_area": float(b.overlap_area),
                })
                item["outlines"] += outline_json(b.outline, b.normal, b.guid)
                m = b.marks
                item["marks"] += [
                    {"kind": "cross", "base_guid": b.guid, "position": _vec(m.centre), "direction": _vec(m.text_dir),
                     "up": _vec(m.text_up), "size": float(mk["cross_size"]), "text": ""},
                    {"kind": "label", "base_guid": b.guid, "position": _vec(m.label_anchor), "direction": _vec(m.text_dir),
                     "up": _vec(m.text_up), "size": float(mk["text_height"]), "text": text},
                    {"kind": "element_id", "base_guid": b.guid, "position": _vec(m.id_anchor),
                     "direction": _vec(m.text_dir), "up": _vec(m.text_up), "size": float(mk["text_height"]),
                     "text": p.guid},
                ]
        items.append(item)
    # objects with a base and a floor that no goal serves: why (furthest check passed anywhere)
    for it in items:
        if it["status"] not in ("ok", "no_base", "no_geometry", "no_floor"):
            key = it["status"].replace("_", " ")
            rejected_objects.append({"guid": it["guid"], "name": it["name"], "ifc_class": it["ifc_class"],
                                     "reason": key, "explanation": REASON_TEXT.get(key, key)})
    goals = []
    floors_json = []
    samples: list[dict[str, Any]] = []
    counts: dict[str, int] = {}
    region: list[dict[str, Any]] = []
    for ri, r in enumerate(runs):
        fl = r.floor
        sg, sn = (r.storey.guid, r.storey.name) if r.storey is not None else ("", "")
        ids = []
        for gi, (g, mine) in enumerate(r.goals):
            ident = goal_id[(ri, gi)]
            ids.append(ident)
            goals.append({"id": ident, "x": g.x, "y": g.y, "yaw": g.yaw, "z": fl.z, "floor_z": fl.z,
                          "storey": sn, "storey_guid": sg, "items": mine, "score": g.score,
                          "T_bim_projector": _T_bim_projector(g.x, g.y, fl.z, g.yaw, cfg, g.pitch).round(9).tolist(),
                          "pitch": g.pitch})
        floors_json.append({"storey": sn, "storey_guid": sg,
                            "elevation": r.storey.elevation if r.storey is not None else None,
                            "floor_z": fl.z, "source": fl.source, "guid": fl.guid,
                            "stand_area_triangles": r.stand_triangles,
                            "items": sorted(r.members), "goals": ids,
                            "outcome": _OUTCOME[r.gp.outcome], "message": r.gp.message})
        names = [o.guid for o in r.found]
        gp = r.gp
        kept = {id(g): goal_id[(ri, gi)] for gi, (g, _m) in enumerate(r.goals)}
        for i in range(len(gp.samples)):
            x, y, yaw = (float(v) for v in gp.samples[i])
            status = reason_str(int(gp.sample_status[i]))
            counts[status] = counts.get(status, 0) + 1
            gi_lib = int(gp.sample_goal[i])
            gid: str | None = None
            if gi_lib >= 0:
                g = gp.goals[gi_lib]
                gid = kept.get(id(g))
            rec: dict[str, Any] = {"x": x, "y": y, "yaw": None if math.isnan(yaw) else yaw, "status": status,
                                   "goal_id": gid, "floor": ri}
            if status != "colliding":
                rec["objects"] = {names[k]: reason_str(int(gp.sample_object_reason[i, k]))
                                  for k in range(len(names)) if names[k] in r.members}
            samples.append(rec)
        region += [{"polygon": [[float(p[0]), float(p[1])] for p in ring], "floor": ri} for ring in gp.region.rings()]
    n_sel = len(sel.products)
    n_served = len(served_by)
    if n_served == n_sel and not rejected_objects:
        outcome = "complete"
    elif n_served:
        outcome = "partial"
    elif runs and all(r.gp.outcome is Outcome.NO_FREE_SAMPLE for r in runs):
        outcome = "no_free_sample"
    elif runs:
        outcome = "none_served"
    else:
        outcome = "no_targets"
    zone = work_zone(model, goals, items, float(cfg.raw["zone"]["margin"]), spaces)
    site_id = site.site_map.site_id  # once: libbimproj hashes the whole map for it
    body = {
        "site_id": site_id,
        "date": req.date.isoformat() if req.date else None,
        "items": items, "goals": goals,
        "zone": zone,  # the daemon holds its alignment to it: another zone is another plan
    }
    plan_id = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:16]
    return {
        "format": PLAN_FORMAT, "version": PLAN_VERSION, "plan_id": plan_id, "site_id": site_id,
        "frame": "bim", "units": {"length": "m", "angle": "rad"},
        "created": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "model": {"file": model.path.name, "path": str(model.path.resolve()), "sha256": model.sha256,
                  "schema": model.schema, "unit_scale": model.unit_scale, "elements": len(model)},
        "selection": {"date": body["date"], "task_names": list(req.task_names), "guids": list(req.guids),
                      "tasks": [{"guid": t.guid, "name": t.name, "start": t.start.isoformat() if t.start else None,
                                 "finish": t.finish.isoformat() if t.finish else None} for t in sel.tasks]},
        "date": body["date"], "outcome": outcome, "strict": req.strict,
        "message": "; ".join(f"{_where(r.storey, r.floor)}: {r.gp.message}" for r in runs) if len(runs) > 1
        else runs[0].gp.message,
        "floor_z": runs[0].floor.z, "floors": floors_json,
        "items": items, "goals": goals, "zone": zone,
        "rejected_objects": rejected_objects,
        "samples": {"count": len(samples), "by_status": counts, "list": samples},
        "region": region,
        "site_map": {"file": "site.bpmap", "surfaces": len(site.site_map), "hidden_faces_removed": site.hidden,
                     "from_cache": site.from_cache},
        "skipped_elements": skipped,
        "settings": {**cfg.as_dict(), "libbimproj": {k: (None if isinstance(v, float) and math.isnan(v) else v)
                                                     for k, v in st.as_dict().items()}},
    }


_OUTCOME = {Outcome.COMPLETE: "complete", Outcome.PARTIAL: "partial", Outcome.NONE_SERVED: "none_served",
            Outcome.NO_FREE_SAMPLE: "no_free_sample", Outcome.NO_TARGETS: "no_targets"}


def T_bim_base(x: float, y: float, z: float, yaw: float, pitch: float = 0.0) -> npt.NDArray[np.float64]:
    """The stand pose: T(x, y, z) · Rz(yaw) · Ry(pitch), the body pitched about base y through the
    base origin (positive = nose down), as libbimproj's goal search and the robot's odometry have it."""
    c, s = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], float)
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]], float)
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry
    T[:3, 3] = [x, y, z]
    return T


def _T_bim_projector(x: float, y: float, z: float, yaw: float, cfg: PlannerConfig,
                     pitch: float = 0.0) -> npt.NDArray[np.float64]:
    """Paper eq. 1 at the planned pose: T_bim_projector = T_bim_base * T_base_projector."""
    return T_bim_base(x, y, z, yaw, pitch) @ cfg.T_base_projector


def write_png(path: Path, surfaces: list[SurfaceRecord], objects: list[Element], runs: list[FloorRun],
              cfg: PlannerConfig) -> None:
    """plan.png: every storey's samples and goals over one floor plan (the region of the first)."""
    rings = runs[0].gp.region.rings() if runs else []
    region = rings[0][:, :2].tolist() if rings and len(rings[0]) >= 3 else None
    samples = [(float(x), float(y), reason_str(int(s))) for r in runs
               for (x, y, _), s in zip(r.gp.samples.tolist(), r.gp.sample_status.tolist(), strict=True)]
    goals = [PngGoal(g.x, g.y, g.yaw, cfg.projector.hfov, min(3.0, cfg.max_distance)) for r in runs for g, _m in r.goals]
    img = render_plan(surfaces, objects, region=region, samples=samples, goals=goals, legend=True)
    img.save(path)


__all__ = ["PlanRequest", "PlanResult", "plan", "plan_json", "cached_site_map", "cached_schedule", "build_scene",
           "ClassIndex", "REASON_TEXT"]
