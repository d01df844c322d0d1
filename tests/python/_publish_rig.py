# SPDX-License-Identifier: Apache-2.0
"""Runs inside a private network namespace (see test_plan_cli.py): `bimproj publish` against a
Python LCM subscriber, and against the real bimprojd. Each scenario raises AssertionError on failure."""

from __future__ import annotations

import json
import select
import subprocess
import time
from pathlib import Path
from typing import Any

import lcm
from bimproj import auth, msgs

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
T = msgs.TYPES
CH = msgs.channels


class Listener:
    def __init__(self) -> None:
        self.lc = lcm.LCM(URL)
        self.got: dict[str, list[Any]] = {"site": [], "plan": [], "status": []}
        self.lc.subscribe(CH.SITE_MAP, lambda _c, d: self.got["site"].append((time.monotonic(), T["site_map_t"].decode(d))))
        self.lc.subscribe(CH.PLAN, lambda _c, d: self.got["plan"].append((time.monotonic(), T["plan_t"].decode(d))))
        self.lc.subscribe(CH.STATUS, lambda _c, d: self.got["status"].append(T["status_t"].decode(d)))

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            r, _, _ = select.select([self.lc.fileno()], [], [], left)
            if r:
                self.lc.handle()

    def wait(self, pred: Any, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return
            self.pump(0.05)
        raise AssertionError(f"timed out waiting for {what}")


def scenario_subscriber(bin_dir: Path, plan_dir: Path) -> None:
    plan = json.loads((plan_dir / "plan.json").read_text())
    ls = Listener()
    proc = subprocess.Popen([str(bin_dir / "bimproj"), "publish", str(plan_dir), "--lcm-url", URL, "--serve", "4",
                             "--period", "1.5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ls.wait(lambda: ls.got["site"] and ls.got["plan"], 5, "first site map and plan")
    t_first = ls.got["plan"][0][0]
    site, p = ls.got["site"][0][1], ls.got["plan"][0][1]
    assert site.site_id == plan["site_id"] and p.plan_id == plan["plan_id"] and p.site_id == plan["site_id"]
    assert p.num_goals == len(plan["goals"]) == 1 and p.goals[0].id == "g1"
    assert abs(p.goals[0].x - plan["goals"][0]["x"]) < 1e-12 and list(p.goals[0].item_guids) == plan["goals"][0]["items"]
    assert p.num_items == 3 and p.date == plan["date"]
    for it, want in zip(p.items, plan["items"], strict=True):
        assert it.guid == want["guid"] and it.num_outlines == len(want["outlines"]) >= 1
        o = it.outlines[0]
        assert o.base_guid == want["bases"][0]["guid"] and o.num_rings == 1
        assert [list(v) for v in o.vertices] == want["outlines"][0]["polygon"]
        assert [m.kind for m in it.marks] == [1, 2, 3] and it.marks[2].text == want["guid"]
    assert site.num_surfaces == plan["site_map"]["surfaces"] and site.mesh.num_triangles > 0
    assert site.num_elements == len(set(site.element_guids)) and site.mesh.num_triangle_element == site.mesh.num_triangles
    # a 'resend' request is answered at once, well before the next periodic send
    n = len(ls.got["plan"])
    ls.pump(0.2)
    req = auth.make_command("resend", [], key=bytes(32), key_id="ops")
    t_req = time.monotonic()
    ls.lc.publish(CH.COMMAND, req.encode())
    ls.wait(lambda: len(ls.got["plan"]) > n, 1.0, "re-send on request")
    assert ls.got["plan"][n][0] - t_req < 0.5 and ls.got["plan"][n][0] - t_first < 1.4
    # a STATUS from a daemon with another plan changes nothing; one from a daemon with no plan
    # (restarted) is answered at once (at most one per RESEND_MIN_INTERVAL = 0.5 s)
    ls.pump(0.55)
    n = len(ls.got["plan"])
    st = T["status_t"]()
    st.plan_id, st.site_id, st.state_name = "someone-else", "x", "ALIGNED"
    ls.lc.publish(CH.STATUS, st.encode())  # not counted in status_resends (checked below)
    ls.pump(0.1)
    n = len(ls.got["plan"])
    st.plan_id = ""
    t_req = time.monotonic()
    ls.lc.publish(CH.STATUS, st.encode())
    ls.wait(lambda: len(ls.got["plan"]) > n, 1.0, "re-send to a daemon without a plan")
    assert ls.got["plan"][n][0] - t_req < 0.5
    # periodic re-sends while serving (a daemon that starts late still gets them)
    out, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    rep = json.loads(out)
    assert rep["resend_requests"] == 1 and rep["status_resends"] == 1 and rep["sends"] >= 4 and rep["mesh"] == "included", rep
    ls.pump(0.1)
    assert len(ls.got["plan"]) == rep["sends"] and len(ls.got["site"]) == rep["sends"], (len(ls.got["plan"]), rep)


def scenario_daemon_acks(bin_dir: Path, plan_dir: Path, work: Path) -> None:
    import _daemon_rig as rig

    plan = json.loads((plan_dir / "plan.json").read_text())
    conf = rig.write_setup(work)
    log = work / "log"
    d = subprocess.Popen([str(bin_dir / "bimprojd"), "--config", str(conf)], stderr=log.open("ab"))
    try:
        r = subprocess.run([str(bin_dir / "bimproj"), "publish", str(plan_dir), "--lcm-url", URL, "--repeat-until-acked",
                            "--period", "0.5", "--timeout", "10"], capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, (r.stderr, log.read_text())
        rep = json.loads(r.stdout)
        assert rep["acked"] is True
        ls = Listener()
        ls.wait(lambda: any(s.site_id == plan["site_id"] and s.plan_id == plan["plan_id"] for s in ls.got["status"]), 5,
                "STATUS with the published ids")
        s = ls.got["status"][-1]
        assert s.state_name == "MAPPING" and s.msgs_rejected == 0, (s.state_name, s.msgs_rejected, s.last_error)
    finally:
        d.terminate()
        d.wait(timeout=10)
    # without a daemon nobody acknowledges: its own exit code, one line
    r = subprocess.run([str(bin_dir / "bimproj"), "publish", str(plan_dir), "--lcm-url", URL, "--repeat-until-acked",
                        "--period", "0.2", "--timeout", "1"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 10, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bimproj: error: no STATUS with site"), r.stderr
