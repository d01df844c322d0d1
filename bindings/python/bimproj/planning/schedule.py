# SPDX-License-Identifier: Apache-2.0
"""The 4D schedule: work schedules, tasks, their dates and the products they build (DESIGN.md §3.1).

Dates of a task: ScheduleStart/ScheduleFinish, else EarlyStart/EarlyFinish (per field), else
start + ScheduleDuration; a summary task without dates spans its children (IfcRelNests).
Products: IfcRelAssignsToProduct (task -> the product it makes) and IfcRelAssignsToProcess
(products the task operates on; groups are expanded). IFC2X3 keeps task dates in an
IfcScheduleTimeControl assigned by IfcRelAssignsTasks; both forms are read.

A task is *active* on a day when start.date() <= day <= finish.date(). Selecting by date takes the
innermost active tasks: a summary task whose children are active that day is represented by them,
so a day of "Wall #1" does not pull in the other walls of its "Walls" summary task.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from .errors import NoTasksOnDateError, SelectionError, UnknownGuidError, UnknownTaskError
from .ifcmodel import element_meta


@dataclass(frozen=True)
class ProductRef:
    """A product linked to a task (or selected by GUID)."""

    guid: str
    ifc_class: str
    name: str
    type_class: str
    type_name: str
    storey: str


@dataclass
class Task:
    guid: str
    name: str
    identification: str
    start: dt.datetime | None
    finish: dt.datetime | None
    date_source: str  #: "schedule", "early", "duration", "children" or "" (no dates)
    schedules: list[str] = field(default_factory=list)  #: GUIDs of the work schedules it belongs to
    parent: str = ""  #: GUID of the summary task nesting it
    children: list[str] = field(default_factory=list)
    products: list[ProductRef] = field(default_factory=list)  #: directly assigned

    @property
    def is_summary(self) -> bool:
        return bool(self.children)

    def active_on(self, day: dt.date) -> bool:
        if self.start is None:
            return False
        finish = self.finish or self.start
        return self.start.date() <= day <= finish.date()


@dataclass(frozen=True)
class WorkSchedule:
    guid: str
    name: str
    ifc_class: str  #: IfcWorkSchedule (or IfcWorkPlan)
    tasks: tuple[str, ...]  #: GUIDs of its root tasks


@dataclass(frozen=True)
class Selection:
    """What to lay out: the tasks chosen and the union of their products (plus explicit GUIDs)."""

    tasks: tuple[Task, ...]
    products: tuple[ProductRef, ...]


def _to_datetime(v: Any) -> dt.datetime | None:
    if v is None:
        return None
    import ifcopenshell.util.date as ud

    try:
        d = ud.ifc2datetime(v)
    except Exception:
        return None
    if isinstance(d, dt.datetime):
        return d
    if isinstance(d, dt.date):
        return dt.datetime(d.year, d.month, d.day)
    return None


def _to_duration(v: Any) -> Any:
    if v is None:
        return None
    import ifcopenshell.util.date as ud

    try:
        d = ud.ifc2datetime(v)
    except Exception:
        return None
    return None if isinstance(d, (dt.date, dt.datetime)) else d


def _task_time(task: Any) -> Any:
    tt = getattr(task, "TaskTime", None)  # IFC4
    if tt is not None:
        return tt
    for rel in getattr(task, "HasAssignments", ()) or ():  # IFC2X3: IfcRelAssignsTasks
        if rel.is_a("IfcRelAssignsTasks") and getattr(rel, "TimeForTask", None) is not None:
            return rel.TimeForTask
    return None


def _dates(task: Any) -> tuple[dt.datetime | None, dt.datetime | None, str]:
    tt = _task_time(task)
    if tt is None:
        return None, None, ""
    s_sched, f_sched = _to_datetime(getattr(tt, "ScheduleStart", None)), _to_datetime(getattr(tt, "ScheduleFinish", None))
    s_early, f_early = _to_datetime(getattr(tt, "EarlyStart", None)), _to_datetime(getattr(tt, "EarlyFinish", None))
    start = s_sched or s_early
    finish = f_sched or f_early
    source = "schedule" if (s_sched or f_sched) else ("early" if (s_early or f_early) else "")
    if start is not None and finish is None:
        dur = _to_duration(getattr(tt, "ScheduleDuration", None))
        if dur is not None:
            try:
                finish = start + dur
                source = source or "duration"
            except (TypeError, OverflowError):
                finish = None
    return start, finish, source


def _expand(obj: Any, depth: int = 0) -> list[Any]:
    """Products behind an assignment: a product itself, or the members of a group/system."""
    if obj.is_a("IfcProduct"):
        return [obj]
    out: list[Any] = []
    if obj.is_a("IfcGroup") and depth < 8:
        for rel in getattr(obj, "IsGroupedBy", ()) or ():
            for o in rel.RelatedObjects:
                out.extend(_expand(o, depth + 1))
    return out


def _product_ref(p: Any) -> ProductRef:
    m = element_meta(p)
    return ProductRef(m["guid"], m["ifc_class"], m["name"], m["type_class"], m["type_name"], m["storey"])


class Schedule:
    """Every task of an IFC file with its dates, nesting, schedules and products."""

    def __init__(self, f: Any) -> None:
        self._file = f
        self.tasks: dict[str, Task] = {}
        procs = f.by_type("IfcTask")
        for t in procs:
            start, finish, src = _dates(t)
            self.tasks[str(t.GlobalId)] = Task(
                str(t.GlobalId), str(t.Name or ""), str(getattr(t, "Identification", None) or getattr(t, "TaskId", None) or ""),
                start, finish, src,
            )
        for t in procs:
            me = self.tasks[str(t.GlobalId)]
            for rel in getattr(t, "IsNestedBy", ()) or ():
                for c in rel.RelatedObjects:
                    if c.is_a("IfcTask") and str(c.GlobalId) in self.tasks:
                        me.children.append(str(c.GlobalId))
                        self.tasks[str(c.GlobalId)].parent = me.guid
            seen: set[str] = set()
            for rel in getattr(t, "HasAssignments", ()) or ():
                if rel.is_a("IfcRelAssignsToProduct") and rel.RelatingProduct is not None:
                    for p in _expand(rel.RelatingProduct):
                        if str(p.GlobalId) not in seen:
                            seen.add(str(p.GlobalId))
                            me.products.append(_product_ref(p))
            for rel in getattr(t, "OperatesOn", ()) or ():  # IfcRelAssignsToProcess
                for o in rel.RelatedObjects:
                    for p in _expand(o):
                        if str(p.GlobalId) not in seen:
                            seen.add(str(p.GlobalId))
                            me.products.append(_product_ref(p))
        for root in [t for t in self.tasks.values() if not t.parent]:
            self._span_from_children(root, 0)
        self.schedules: list[WorkSchedule] = []
        for ws in list(f.by_type("IfcWorkSchedule")) + list(f.by_type("IfcWorkPlan")):
            roots: list[str] = []
            for rel in getattr(ws, "Controls", ()) or ():
                roots += [str(o.GlobalId) for o in rel.RelatedObjects if o.is_a("IfcTask")]
            self.schedules.append(WorkSchedule(str(ws.GlobalId), str(ws.Name or ""), ws.is_a(), tuple(roots)))
            for r in roots:
                self._mark_schedule(r, str(ws.GlobalId), 0)

    def _span_from_children(self, t: Task, depth: int) -> None:
        if depth > 64:
            return
        for c in t.children:
            self._span_from_children(self.tasks[c], depth + 1)
        if t.children and (t.start is None or t.finish is None):
            kids = [self.tasks[c] for c in t.children]
            starts = [k.start for k in kids if k.start is not None]
            finishes = [k.finish or k.start for k in kids if k.start is not None]
            if starts:
                if t.start is None:
                    t.start = min(starts)
                if t.finish is None:
                    t.finish = max(f for f in finishes if f is not None)
                t.date_source = t.date_source or "children"

    def _mark_schedule(self, guid: str, ws: str, depth: int) -> None:
        t = self.tasks.get(guid)
        if t is None or depth > 64 or ws in t.schedules:
            return
        t.schedules.append(ws)
        for c in t.children:
            self._mark_schedule(c, ws, depth + 1)

    def __len__(self) -> int:
        return len(self.tasks)

    def span(self) -> tuple[dt.date, dt.date] | None:
        days = [t.start for t in self.tasks.values() if t.start] + [t.finish for t in self.tasks.values() if t.finish]
        return (min(days).date(), max(days).date()) if days else None

    def tasks_active_on(self, day: dt.date) -> list[Task]:
        """Every task active on ``day`` (summary and leaf), in file order."""
        return [t for t in self.tasks.values() if t.active_on(day)]

    def all_products(self, task: Task) -> list[ProductRef]:
        """The task's own products and those of every task nested below it."""
        out: dict[str, ProductRef] = {}
        stack, seen = [task.guid], set()
        while stack:
            g = stack.pop()
            if g in seen:
                continue
            seen.add(g)
            t = self.tasks[g]
            for p in t.products:
                out.setdefault(p.guid, p)
            stack.extend(reversed(t.children))
        return list(out.values())

    def select(self, day: dt.date | None = None, task_names: Sequence[str] = (), guids: Sequence[str] = ()) -> Selection:
        """The projection objects of a day, of named tasks and of explicit GUIDs (their union).

        Raises NoTasksOnDateError, UnknownTaskError or UnknownGuidError (all SelectionError).
        """
        tasks: dict[str, Task] = {}
        products: dict[str, ProductRef] = {}
        if day is not None:
            active = self.tasks_active_on(day)
            if not active:
                span = self.span()
                where = f"tasks span {span[0]}..{span[1]}" if span else "the model has no dated IfcTask"
                raise NoTasksOnDateError(f"no task is active on {day.isoformat()} ({where})")
            active_ids = {t.guid for t in active}
            for t in active:
                if any(c in active_ids for c in t.children):
                    continue  # represented by its active children
                tasks[t.guid] = t
                for p in t.products:
                    products.setdefault(p.guid, p)
        for name in task_names:
            hits = [t for t in self.tasks.values() if t.name == name] or \
                   [t for t in self.tasks.values() if t.name.casefold() == name.casefold()]
            if not hits:
                names = sorted({t.name for t in self.tasks.values()})
                shown = ", ".join(repr(n) for n in names[:8]) + (", ..." if len(names) > 8 else "")
                raise UnknownTaskError(f"no task named {name!r} (tasks: {shown or 'none'})")
            for t in hits:
                tasks[t.guid] = t
                for p in self.all_products(t):
                    products.setdefault(p.guid, p)
        for g in guids:
            products.setdefault(g, self.product(g))
        if (day is not None or task_names) and not products:
            raise SelectionError("the selected tasks have no products assigned (IfcRelAssignsToProduct/ToProcess)")
        return Selection(tuple(tasks.values()), tuple(products.values()))

    def product(self, guid: str) -> ProductRef:
        """The product with GlobalId ``guid``; UnknownGuidError if none (or not a product)."""
        return product_in(self._file, guid)


def product_in(f: Any, guid: str) -> ProductRef:
    """The product with GlobalId ``guid`` in IFC file ``f``; UnknownGuidError if none (or not a product)."""
    try:
        e = f.by_guid(guid)
    except RuntimeError:
        e = None
    if e is None:
        raise UnknownGuidError(f"no product has GlobalId {guid!r}")
    if not e.is_a("IfcProduct"):
        raise UnknownGuidError(f"GlobalId {guid!r} is an {e.is_a()}, not a product")
    return _product_ref(e)


def read_schedule(f: Any) -> Schedule:
    return Schedule(f)


def _iso(d: dt.datetime | None) -> str | None:
    return d.isoformat() if d is not None else None


def schedule_json(s: Schedule, tasks: Iterable[Task] | None = None) -> dict[str, Any]:
    """The schedule as plain JSON data (what ``bimproj tasks --json`` prints)."""
    chosen = list(tasks) if tasks is not None else list(s.tasks.values())
    return {
        "schedules": [{"guid": w.guid, "name": w.name, "ifc_class": w.ifc_class, "tasks": list(w.tasks)} for w in s.schedules],
        "tasks": [
            {
                "guid": t.guid, "name": t.name, "identification": t.identification,
                "start": _iso(t.start), "finish": _iso(t.finish), "date_source": t.date_source,
                "schedules": t.schedules, "parent": t.parent or None, "children": t.children,
                "products": [p.__dict__ for p in t.products],
            }
            for t in chosen
        ],
    }
