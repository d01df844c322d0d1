# SPDX-License-Identifier: Apache-2.0
"""``bimproj publish``: a plan directory on LCM — SITE_MAP (site_map_t) and PLAN (plan_t).

A daemon may start after the planner, so the two messages are re-sent: periodically while
serving (``--serve SECONDS``) or until bimprojd's STATUS reports both ids
(``--repeat-until-acked``), and whenever a ``resend`` command_t arrives on COMMAND or, while
serving, a STATUS shows the daemon without this plan (a daemon that restarted: its interrupted
run resumes once the plan is back, daemon/README.md "Runs"). A resend
request is not authenticated (it only repeats public data the daemon checks anyway) but is
rate-limited to one re-send per ``RESEND_MIN_INTERVAL``.

Size: LCM fragments a UDP message into 64 kB datagrams and a single lost fragment loses the
whole message, so the site map's triangle mesh (optional for the daemon, which localises
against the planar surfaces) is left out when its encoded message would exceed
``max_mesh_bytes`` (default 8 MiB) or with ``--no-mesh``; the report says which. The
surfaces are always sent.
"""

from __future__ import annotations

import json
import math
import select
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BimprojError
from ..sitemap import SiteMap
from .errors import NotAckedError, PlanDirError

RESEND_MIN_INTERVAL = 0.5  #: [s] at most one re-send on request per this interval


@dataclass
class PublishOptions:
    dir: Path
    lcm_url: str = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
    repeat_until_acked: bool = False
    serve: float | None = None  #: [s]
    period: float = 2.0  #: re-send period [s]
    timeout: float = 30.0  #: --repeat-until-acked gives up after this [s]
    no_mesh: bool = False
    max_mesh_bytes: int = 8 << 20
    robot_id: str = ""  #: the robot the plan is for: its channels ID/BIMPROJ_* ("" = the bare names)


def load_plan_dir(d: Path) -> tuple[dict[str, Any], SiteMap]:
    """plan.json and site.bpmap of a plan directory (PlanDirError if missing or unreadable)."""
    pj, sm = d / "plan.json", d / "site.bpmap"
    for p in (pj, sm):
        if not p.is_file():
            raise PlanDirError(f"{d}: no {p.name} (write the directory with `bimproj plan`)")
    try:
        data = json.loads(pj.read_text())
    except (OSError, ValueError) as e:
        raise PlanDirError(f"{pj}: cannot read: {e}") from None
    if data.get("format") != "bimproj-plan":
        raise PlanDirError(f"{pj}: not a bimproj plan")
    try:
        site = SiteMap.load(sm)
    except BimprojError as e:
        raise PlanDirError(f"{sm}: {e}") from None
    if site.site_id != data.get("site_id"):
        raise PlanDirError(f"{d}: plan.json was made for site {data.get('site_id')}, site.bpmap is {site.site_id}")
    if not data.get("goals"):
        raise PlanDirError(f"{pj}: the plan has no goals (outcome {data.get('outcome')}): nothing to publish")
    if data.get("strict") and data.get("outcome") != "complete":
        n = len(data.get("rejected_objects") or ())
        raise PlanDirError(f"{pj}: planned with --strict and incomplete ({n} object(s) not served): nothing to publish")
    return data, site


def site_map_message(site: SiteMap, with_mesh: bool) -> Any:
    from .. import msgs

    T = msgs.TYPES
    m = T["site_map_t"]()
    m.site_id, m.source = site.site_id, site.source
    surfaces = []
    for s in site:
        w = T["surface_t"]()
        w.guid, w.ifc_class, w.label = s.guid, s.ifc_class, int(s.label)
        w.normal, w.offset = [float(x) for x in s.normal], float(s.offset)
        w.vertices = [[float(x) for x in p] for p in s.vertices]
        w.num_vertices = len(w.vertices)
        w.ring_start = [int(i) for i in s.ring_start]
        w.num_rings = len(w.ring_start)
        surfaces.append(w)
    m.surfaces, m.num_surfaces = surfaces, len(surfaces)
    mesh = site.mesh()
    if with_mesh and len(mesh.triangles):
        m.element_guids = list(mesh.element_guids)
        m.num_elements = len(m.element_guids)
        m.mesh.vertices = np.asarray(mesh.vertices, float).tolist()
        m.mesh.num_vertices = len(m.mesh.vertices)
        m.mesh.triangles = np.asarray(mesh.triangles, np.int64).tolist()
        m.mesh.num_triangles = len(m.mesh.triangles)
        if mesh.triangle_element is not None:
            m.mesh.triangle_element = [int(x) for x in mesh.triangle_element]
            m.mesh.num_triangle_element = len(m.mesh.triangle_element)
    return m


_MARK_KIND = {"cross": 1, "label": 2, "element_id": 3}


def plan_message(data: dict[str, Any]) -> Any:
    from .. import msgs

    T = msgs.TYPES
    p = T["plan_t"]()
    p.plan_id, p.site_id, p.date = data["plan_id"], data["site_id"], data.get("date") or ""
    goals = []
    for g in data["goals"]:
        m = T["goal_t"]()
        m.id, m.x, m.y, m.yaw, m.score = g["id"], float(g["x"]), float(g["y"]), float(g["yaw"]), float(g["score"])
        m.item_guids = list(g["items"])
        m.num_items = len(m.item_guids)
        # plans written before goals carried their storey stood on one floor, "z"
        m.storey_guid, m.floor_z = str(g.get("storey_guid") or ""), float(g.get("floor_z", g.get("z", 0.0)))
        m.pitch = float(g.get("pitch", 0.0))  # plans written before the tilt stood level
        goals.append(m)
    p.goals, p.num_goals = goals, len(goals)
    items = []
    for it in data["items"]:
        if not it["outlines"]:
            continue  # no base: nothing the daemon could draw (listed in plan.json rejected_objects)
        planes = {b["guid"]: b["plane"] for b in it["bases"]}
        li = T["layout_item_t"]()
        li.guid, li.name, li.ifc_class = it["guid"], it["name"], it["ifc_class"]
        outs = []
        for o in it["outlines"]:
            w = T["outline_t"]()
            w.base_guid = o["base_guid"]
            pl = planes[o["base_guid"]]
            w.normal, w.offset = [float(x) for x in pl["normal"]], float(pl["offset"])
            rings = [o["polygon"], *o["holes"]]
            w.vertices = [[float(x) for x in v] for r in rings for v in r]
            w.num_vertices = len(w.vertices)
            starts, k = [], 0
            for r in rings:
                starts.append(k)
                k += len(r)
            w.ring_start, w.num_rings = starts, len(starts)
            outs.append(w)
        li.outlines, li.num_outlines = outs, len(outs)
        marks = []
        for mk in it["marks"]:
            w = T["mark_t"]()
            w.kind = _MARK_KIND[mk["kind"]]
            w.position, w.direction = [float(x) for x in mk["position"]], [float(x) for x in mk["direction"]]
            w.size, w.text = float(mk["size"]), mk["text"]
            marks.append(w)
        li.marks, li.num_marks = marks, len(marks)
        items.append(li)
    p.items, p.num_items = items, len(items)
    # plans written before the work zone have none: the daemon then searches the whole site
    zone = data.get("zone") or {}
    p.zone_margin = float(zone.get("margin", 0.0))
    regions = []
    for r in zone.get("regions", []):
        z = T["zone_region_t"]()
        z.kind, z.guid, z.name, z.storey_guid = r["kind"], r["guid"], r["name"], r["storey_guid"]
        z.floor_z = float(r["floor_z"])
        z.xy = [[float(x), float(y)] for x, y in r["polygon"]]
        z.num_vertices = len(z.xy)
        regions.append(z)
    p.zone, p.num_zone = regions, len(regions)
    return p


class Publisher:
    """Holds the two messages and sends them (utime = now) on an ``lcm.LCM``."""

    def __init__(self, opts: PublishOptions) -> None:
        import lcm

        from .. import msgs

        self.opts = opts
        self.channels = msgs.channels.for_robot(opts.robot_id)  # a bad id fails before anything is read or sent
        self.data, site = load_plan_dir(opts.dir)
        self.site_msg = site_map_message(site, with_mesh=not opts.no_mesh)
        self.mesh = "omitted (--no-mesh)" if opts.no_mesh else "included"
        size = len(self.site_msg.encode())
        if not opts.no_mesh and self.site_msg.mesh.num_triangles and size > opts.max_mesh_bytes:
            full = size
            self.site_msg = site_map_message(site, with_mesh=False)
            self.mesh = f"omitted: {full} bytes with the mesh exceed --max-mesh-bytes {opts.max_mesh_bytes}"
        elif not self.site_msg.mesh.num_triangles and not opts.no_mesh:
            self.mesh = "none in the site map"
        self.plan_msg = plan_message(self.data)
        self.site_bytes = len(self.site_msg.encode())
        self.plan_bytes = len(self.plan_msg.encode())
        self.command_t, self.status_t = msgs.TYPES["command_t"], msgs.TYPES["status_t"]
        self.lc = lcm.LCM(opts.lcm_url)
        self.sends = 0
        self.resend_requests = 0
        self.status_resends = 0
        self.bad_commands = 0
        self.acked = False
        self._last_resend = -math.inf
        self._want_resend = False

    def send(self) -> None:
        now = int(time.time() * 1e6)
        self.site_msg.utime = now
        self.plan_msg.utime = now
        # site map first: the daemon checks a plan against the site it has
        self.lc.publish(self.channels.SITE_MAP, self.site_msg.encode())
        self.lc.publish(self.channels.PLAN, self.plan_msg.encode())
        self.sends += 1

    def _on_command(self, _ch: str, data: bytes) -> None:
        try:
            c = self.command_t.decode(data)
        except Exception:
            self.bad_commands += 1
            return
        if c.verb == "resend":
            self.resend_requests += 1
            self._want_resend = True

    def _on_status(self, _ch: str, data: bytes) -> None:
        try:
            s = self.status_t.decode(data)
        except Exception:
            return
        if s.site_id == self.site_msg.site_id and s.plan_id == self.plan_msg.plan_id:
            self.acked = True
        elif self.opts.serve and not s.plan_id:
            # A daemon with no plan at all (just started): only that, so that serving never
            # fights a plan someone else gave the daemon since.
            self.status_resends += 1
            self._want_resend = True

    def run(self) -> None:
        o = self.opts
        self.lc.subscribe(self.channels.COMMAND, self._on_command)
        if o.repeat_until_acked or o.serve:
            self.lc.subscribe(self.channels.STATUS, self._on_status)
        self.send()
        if not o.repeat_until_acked and not o.serve:
            return
        t0 = time.monotonic()
        end = t0 + (o.timeout if o.repeat_until_acked else float(o.serve or 0.0))
        next_send = t0 + o.period
        while not (o.repeat_until_acked and self.acked):
            now = time.monotonic()
            if now >= end:
                break
            if self._want_resend and now - self._last_resend >= RESEND_MIN_INTERVAL:
                self._want_resend = False
                self._last_resend = now
                self.send()
                next_send = now + o.period
            elif now >= next_send:
                self.send()
                next_send = now + o.period
            wait = max(0.0, min(end, next_send) - time.monotonic())
            if self._want_resend:
                wait = min(wait, max(0.0, self._last_resend + RESEND_MIN_INTERVAL - time.monotonic()))
            r, _, _ = select.select([self.lc.fileno()], [], [], wait)
            if r:
                self.lc.handle()

    def report(self) -> dict[str, Any]:
        return {
            "dir": str(self.opts.dir), "lcm_url": self.opts.lcm_url, "robot_id": self.opts.robot_id, "site_id": self.site_msg.site_id,
            "plan_id": self.plan_msg.plan_id, "site_map_bytes": self.site_bytes, "plan_bytes": self.plan_bytes,
            "surfaces": self.site_msg.num_surfaces, "mesh": self.mesh, "mesh_triangles": self.site_msg.mesh.num_triangles,
            "goals": self.plan_msg.num_goals, "items": self.plan_msg.num_items, "sends": self.sends,
            "resend_requests": self.resend_requests, "status_resends": self.status_resends, "bad_commands": self.bad_commands,
            **({"acked": self.acked} if self.opts.repeat_until_acked else {}),
        }


def publish(opts: PublishOptions) -> dict[str, Any]:
    """Send (and re-send) a plan directory; returns a report. NotAckedError when
    ``repeat_until_acked`` and the daemon never reported both ids within ``timeout``."""
    pub = Publisher(opts)
    pub.run()
    rep = pub.report()
    if opts.repeat_until_acked and not pub.acked:
        who = f" from robot {opts.robot_id}" if opts.robot_id else ""
        raise NotAckedError(f"no STATUS{who} with site {rep['site_id']} and plan {rep['plan_id']} within {opts.timeout:g} s "
                            f"on {opts.lcm_url} ({pub.sends} sends)")
    return rep
