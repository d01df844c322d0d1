# SPDX-License-Identifier: Apache-2.0
"""Runs inside a private network namespace (see test_daemon_process.py): starts the real
bimprojd, talks to it over real LCM with the Python lcm package, and checks what it says.

Every scenario is a function ``scenario_<name>(bin_dir, work_dir)`` that raises
AssertionError on failure; the test runs it with ``python -c`` under ``unshare --net``.
"""

from __future__ import annotations

import atexit
import io
import math
import os
import select
import signal
import struct
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import lcm
from bimproj import auth, msgs

# Under `make test SANITIZE=1` (conftest.SLOWDOWN, read the same way: this runs in its own
# process) every wall-clock wait here is this many times longer.
SLOWDOWN = 6 if os.environ.get("BIMPROJ_SANITIZE") == "1" or "libasan" in os.environ.get("LD_PRELOAD", "") else 1

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
KEY = bytes(range(32))
T = msgs.TYPES
CH = msgs.channels


def write_setup(work: Path, *, key_mode: int = 0o600) -> Path:
    (work / "state").mkdir(exist_ok=True)
    keys = work / "keys"
    keys.write_text("ops " + KEY.hex() + "\n")
    keys.chmod(key_mode)
    conf = work / "bimprojd.conf"
    conf.write_text(
        f"lcm.url = {URL}\n"
        "status.period_s = 0.1\n"
        f"auth.key_file = {keys}\n"
        f"state.dir = {work / 'state'}\n"
        "display.width = 32\ndisplay.height = 24\ndisplay.frame_rate_hz = 20\n"
        "nav.arrival_hold_s = 0.3\nreloc.sweeps = 2\n"
    )
    return conf


def set_keys(conf: Path, text: str) -> None:
    """Sets `key = value` lines in conf: a key already there is replaced in place (bimprojd refuses
    a key set twice), others are appended."""
    new = dict(ln.split("=", 1) for ln in text.splitlines() if ln.strip())
    new = {k.strip(): v.strip() for k, v in new.items()}
    out = []
    for ln in conf.read_text().splitlines():
        k = ln.split("=", 1)[0].strip()
        out.append(f"{k} = {new.pop(k)}" if k in new else ln)
    conf.write_text("\n".join(out + [f"{k} = {v}" for k, v in new.items()]) + "\n")


class Rig:
    def __init__(self, bin_dir: Path, conf: Path, log: Path) -> None:
        self.lc = lcm.LCM(URL)
        self.status: Any = None
        self.frames: list[Any] = []
        self.nav_goals: list[Any] = []
        self.lc.subscribe(CH.STATUS, lambda _c, d: setattr(self, "status", T["status_t"].decode(d)))
        self.lc.subscribe(CH.PROJECTOR_FRAME, lambda _c, d: self.frames.append(T["projector_frame_t"].decode(d)))
        self.lc.subscribe(CH.NAV_GOAL, lambda _c, d: self.nav_goals.append(T["nav_goal_t"].decode(d)))
        self.log = log
        self.proc = subprocess.Popen([str(bin_dir / "bimprojd"), "--config", str(conf)], stderr=log.open("ab"))
        # A scenario that fails leaves its daemon running, and the daemon holds the test's stdout
        # pipe: without this the test would wait for its timeout instead of reporting the failure.
        atexit.register(self._kill_if_running)
        self.wait(lambda s: True, what="first STATUS")

    def _kill_if_running(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            r, _, _ = select.select([self.lc.fileno()], [], [], left)
            if r:
                self.lc.handle()

    def wait(self, pred: Callable[[Any], bool], timeout: float = 5.0, what: str = "") -> Any:
        end = time.monotonic() + timeout * SLOWDOWN
        while time.monotonic() < end:
            assert self.proc.poll() is None, f"bimprojd died (rc {self.proc.returncode}):\n{self.log.read_text()}"
            if self.status is not None and pred(self.status):
                return self.status
            self.pump(0.05)
        raise AssertionError(f"timed out waiting for {what}; last status: {describe(self.status)}\n{self.log.read_text()}")

    def send(self, channel: str, msg: Any) -> None:
        self.lc.publish(channel, msg if isinstance(msg, bytes) else msg.encode())

    def terminate(self) -> tuple[int, float]:
        t0 = time.monotonic()
        self.proc.send_signal(signal.SIGTERM)
        rc = self.proc.wait(timeout=10 * SLOWDOWN)
        return rc, time.monotonic() - t0


def describe(s: Any) -> str:
    if s is None:
        return "none"
    return (f"state={s.state_name} site={s.site_id} goal={s.goal_id} lit={s.projector_lit} rx={s.msgs_received} "
            f"rej={s.msgs_rejected} drop={s.msgs_dropped} auth_rej={s.cmds_rejected_auth} err={s.last_error!r}")


def scan(seq: int, utime: int, points: list[tuple[float, float, float]] | None = None) -> Any:
    m = T["lidar_scan_t"]()
    m.utime, m.seq, m.frame, m.sensor = utime, seq, "lidar", "os1-32"
    m.points = points if points is not None else [(1.0, 2.0, 0.5), (3.0, -1.0, 1.5), (2.0, 2.0, 2.0)]
    m.num_points = len(m.points)
    return m


def odometry(utime: int, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, v: float = 0.0) -> Any:
    m = T["odometry_t"]()
    m.utime, m.frame, m.child_frame = utime, "map", "base"
    m.pose.position = [x, y, 0.0]
    m.pose.orientation = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    m.linear_velocity = [v, 0.0, 0.0]
    return m


def command(verb: str, goal: str = "", *, key: bytes = KEY, key_id: str = "ops", **kw: Any) -> Any:
    return auth.make_command(verb, [], key=key, key_id=key_id, goal_id=goal, **kw)


def site_map(site_id: str) -> Any:
    m = T["site_map_t"]()
    m.site_id, m.source = site_id, "lab.ifc"
    s = T["surface_t"]()
    s.guid, s.ifc_class, s.label = "W1", "IfcWall", s.LABEL_WALL
    s.normal, s.offset = [1.0, 0.0, 0.0], 0.0
    s.vertices = [(0.0, 0.0, 0.0), (0.0, 5.0, 0.0), (0.0, 5.0, 3.0), (0.0, 0.0, 3.0)]
    s.num_vertices, s.ring_start, s.num_rings = 4, [0], 1
    m.surfaces, m.num_surfaces = [s], 1
    return m


def plan(site_id: str) -> Any:
    p = T["plan_t"]()
    p.plan_id, p.site_id, p.date = "plan-1", site_id, "2026-12-13"
    g = T["goal_t"]()
    g.id, g.x, g.y, g.yaw, g.score = "g1", 12.0, 5.0, 0.0, 1.0
    p.goals, p.num_goals = [g], 1
    return p


def frame_is_black_png(f: Any) -> bool:
    from PIL import Image

    img = Image.open(io.BytesIO(bytes(f.data)))
    return img.size == (f.width, f.height) and img.getextrema() == (0, 0)


# ------------------------------------------------------------------------------ scenarios


def scenario_status_bad_input_sigterm(bin_dir: Path, work: Path) -> None:
    rig = Rig(bin_dir, write_setup(work), work / "log")
    s = rig.wait(lambda s: s.state_name == "IDLE")
    assert s.msgs_rejected == 0 and s.last_error == "" and s.projector_lit == 0
    # Garbage, a hostile point count, a NaN pose, a truncated site map, wrong type on a channel.
    rig.send(CH.LIDAR_SCAN, b"\x00" * 40)
    hostile = bytearray(scan(1, 1_000_000).encode())
    off = 8 + 16 + 4 + len("lidar") + 1 + 4 + len("os1-32") + 1
    hostile[off:off + 4] = struct.pack(">i", 1_000_000_000)
    rig.send(CH.LIDAR_SCAN, bytes(hostile))
    rig.wait(lambda s: "num_points = 1000000000 exceeds the limit" in s.last_error, what="hostile count rejected")
    rig.send(CH.ODOMETRY, odometry(1_000_000, x=float("nan")))
    rig.wait(lambda s: s.last_error == "BIMPROJ_ODOMETRY: non-finite pose or twist", what="NaN odometry rejected")
    rig.send(CH.SITE_MAP, site_map("lab-1").encode()[:-7])
    rig.send(CH.PLAN, odometry(1).encode())
    s = rig.wait(lambda s: s.msgs_rejected >= 5, what="5 rejections")
    assert s.msgs_rejected == 5, describe(s)
    assert "fingerprint mismatch" in s.last_error, describe(s)
    # Good scans with NaN points are used (points dropped); sequence gaps count as drops.
    nan_scan = scan(10, 1_100_000, [(float("nan"), 0.0, 0.0), (1.0, 1.0, 1.0)])
    for m in (nan_scan, scan(11, 1_200_000), scan(14, 1_300_000)):
        rig.send(CH.LIDAR_SCAN, m)
    s = rig.wait(lambda s: s.msgs_dropped == 2 and s.msgs_received >= 8, what="seq gap counted")
    assert s.msgs_rejected == 5, describe(s)
    # An all-NaN scan is a bad message, not a crash.
    rig.send(CH.LIDAR_SCAN, scan(15, 1_400_000, [(float("nan"),) * 3]))
    rig.wait(lambda s: s.last_error == "BIMPROJ_LIDAR_SCAN: no finite points", what="all-NaN scan rejected")
    # A valid site map moves IDLE -> MAPPING.
    rig.send(CH.SITE_MAP, site_map("lab-1"))
    rig.wait(lambda s: s.state_name == "MAPPING" and s.site_id == "lab-1", what="MAPPING")
    rc, dt = rig.terminate()
    assert rc == 0, rc
    assert dt < 3.0, dt
    log = (work / "log").read_text()
    assert "signal 15: shutting down" in log and "stopped" in log, log


def scenario_auth(bin_dir: Path, work: Path) -> None:
    rig = Rig(bin_dir, write_setup(work), work / "log")
    rig.wait(lambda s: s.state_name == "IDLE")
    unsigned = T["command_t"]()
    unsigned.verb, unsigned.key_id, unsigned.auth_utime = "stop", "ops", int(time.time() * 1e6)
    rig.send(CH.COMMAND, unsigned)
    rig.wait(lambda s: s.cmds_rejected_auth == 1 and "bad MAC" in s.last_error, what="unsigned rejected")
    rig.send(CH.COMMAND, command("stop", key=b"\x01" * 32))
    rig.wait(lambda s: s.cmds_rejected_auth == 2 and "bad MAC" in s.last_error, what="wrong key rejected")
    rig.send(CH.COMMAND, command("stop", key_id="intruder"))
    rig.wait(lambda s: s.cmds_rejected_auth == 3 and "unknown key id 'intruder'" in s.last_error, what="unknown key")
    rig.send(CH.COMMAND, command("stop", now_us=int((time.time() - 60) * 1e6)))
    rig.wait(lambda s: s.cmds_rejected_auth == 4 and "replay window" in s.last_error, what="stale rejected")
    good = command("align")
    rig.send(CH.COMMAND, good)
    rig.wait(lambda s: "align' refused: no site map received yet" in s.last_error, what="align refused")
    rig.send(CH.COMMAND, good)  # the same bytes again: a replay
    s = rig.wait(lambda s: s.cmds_rejected_auth == 5, what="replay rejected")
    assert "already used" in s.last_error, describe(s)
    assert s.msgs_rejected == 0, describe(s)
    # 300 unsigned commands over ~3 s whose verb and key id carry a forged journal line: each is
    # counted, the log gets at most a line a second, and never a line the sender wrote.
    base = s.cmds_rejected_auth + s.msgs_rejected
    for k in range(300):
        forged = T["command_t"]()
        forged.verb, forged.key_id = "stop\n<0>bimprojd: FORGED emergency", "ops\n<0>FORGED"
        forged.auth_utime = int(time.time() * 1e6) + k
        rig.send(CH.COMMAND, forged)
        rig.pump(0.01)
    s = rig.wait(lambda s: s.cmds_rejected_auth + s.msgs_rejected >= base + 290, what="flood counted")
    time.sleep(1.1)
    rig.send(CH.COMMAND, forged)  # the next report, after the flood's last second
    rig.wait(lambda s: s.cmds_rejected_auth + s.msgs_rejected > base + 290, what="one more rejection")
    time.sleep(0.3)
    lines = (work / "log").read_text(errors="replace").splitlines()
    assert not [ln for ln in lines if ln.startswith("<0>") or ln.startswith("FORGED")], lines[-5:]
    flood = [ln for ln in lines if "FORGED" in ln]
    assert flood and all("stop\\x0a<0>bimprojd: FORGED" in ln for ln in flood), flood[:3]
    assert 1 <= len(flood) <= 6, f"{len(flood)} log lines for 300 rejected commands"
    assert rig.terminate()[0] == 0


def scenario_goto_before_alignment_via_cli(bin_dir: Path, work: Path) -> None:
    conf = write_setup(work)
    rig = Rig(bin_dir, conf, work / "log")
    rig.send(CH.SITE_MAP, site_map("lab-1"))
    rig.send(CH.PLAN, plan("lab-1"))
    rig.wait(lambda s: s.state_name == "MAPPING" and s.plan_id == "plan-1", what="map and plan")
    r = subprocess.run([str(bin_dir / "bimproj"), "cmd", "goto", "g1", "--key-file", str(work / "keys"),
                        "--key-id", "ops", "--lcm-url", URL], capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 0, r.stderr
    s = rig.wait(lambda s: "refused" in s.last_error, what="goto refused")
    assert s.last_error == "command 'goto g1' refused: not aligned to the BIM yet (state MAPPING); send align first", s.last_error
    assert s.cmds_rejected_auth == 0 and s.state_name == "MAPPING" and not rig.nav_goals
    # `bimproj status` prints one STATUS as JSON.
    r = subprocess.run([str(bin_dir / "bimproj"), "status", "--lcm-url", URL], capture_output=True, text=True, timeout=30 * SLOWDOWN)
    assert r.returncode == 0, r.stderr
    import json

    st = json.loads(r.stdout)
    assert st["state_name"] == "MAPPING" and st["plan_id"] == "plan-1" and "refused" in st["last_error"]
    assert rig.terminate()[0] == 0


def write_saved_alignment(work: Path, site_id: str, tx: float, ty: float, yaw: float) -> None:
    c, s = math.cos(yaw), math.sin(yaw)
    T_bim_map = [c, -s, 0, tx, s, c, 0, ty, 0, 0, 1, 0, 0, 0, 0, 1]
    (work / "state" / "alignment.state").write_text(
        "bimprojd-alignment 1\nsite_id " + site_id + "\nscore 17.6\nutime 0\nT_bim_map "
        + " ".join(repr(float(v)) for v in T_bim_map) + "\n")


def scenario_pose_valid_needs_accepted_odometry(bin_dir: Path, work: Path) -> None:
    """STATUS claims a pose only while odometry is being accepted: rejected odometry (finite but
    absurd, NaN covariance) for longer than safety.odometry_timeout_s takes pose_valid to 0."""
    conf = write_setup(work)
    write_saved_alignment(work, "lab-1", 10.0, 5.0, 0.0)
    rig = Rig(bin_dir, conf, work / "log")
    rig.wait(lambda s: s.state_name == "ALIGNED", what="resumed ALIGNED")
    t = 1_000_000
    rig.send(CH.ODOMETRY, odometry(t))
    rig.wait(lambda s: s.pose_valid == 1, what="pose valid")
    rej0 = rig.status.msgs_rejected
    for k in range(12):  # 1.2 s of odometry that is all refused (limit 0.5 s)
        t += 100_000
        bad = odometry(t, x=1e308) if k % 2 else odometry(t)
        if not k % 2:
            bad.pose_covariance = [float("nan")] * 36
        rig.send(CH.ODOMETRY, bad)
        rig.pump(0.1)
    s = rig.wait(lambda s: s.pose_valid == 0 and s.msgs_rejected >= rej0 + 12, what="pose no longer valid")
    assert "position beyond 100 km" in s.last_error or "non-finite covariance" in s.last_error, describe(s)
    t += 100_000
    rig.send(CH.ODOMETRY, odometry(t))
    rig.wait(lambda s: s.pose_valid == 1, what="pose valid again")
    assert rig.terminate()[0] == 0


def scenario_resume_goto_dark(bin_dir: Path, work: Path) -> None:
    conf = write_setup(work)
    # T_bim_map: map origin at bim (10, 5), map x along bim y (yaw 90 deg).
    write_saved_alignment(work, "lab-1", 10.0, 5.0, math.pi / 2)
    rig = Rig(bin_dir, conf, work / "log")
    s = rig.wait(lambda s: s.state_name == "ALIGNED", what="resumed ALIGNED")
    assert s.site_id == "lab-1" and abs(s.T_bim_map.position[0] - 10.0) < 1e-9, describe(s)
    rig.send(CH.PLAN, plan("lab-1"))
    rig.wait(lambda s: s.plan_id == "plan-1", what="plan")
    t = 5_000_000
    rig.send(CH.ODOMETRY, odometry(t))
    rig.send(CH.COMMAND, command("goto", "g1"))
    s = rig.wait(lambda s: s.state_name == "NAVIGATING", what="NAVIGATING")
    assert s.goal_id == "g1" and s.pose_valid == 1
    rig.pump(0.2)
    assert rig.nav_goals, "no NAV_GOAL"
    g = rig.nav_goals[-1]
    # bim goal (12, 5, yaw 0) -> map: p_map = R(-90 deg) (p_bim - (10, 5)) = (0, -2), yaw -90 deg.
    assert g.goal_id == "g1" and g.cancel == 0
    assert abs(g.pose.position[0] - 0.0) < 1e-9 and abs(g.pose.position[1] + 2.0) < 1e-9, g.pose.position
    gyaw = 2 * math.atan2(g.pose.orientation[3], g.pose.orientation[0])
    assert abs(gyaw + math.pi / 2) < 1e-9, gyaw
    # Drive there; moving odometry does not arrive, standing still at the goal for the hold time does.
    for i in range(5):
        t += 50_000
        rig.send(CH.ODOMETRY, odometry(t, 0.0, -2.0 * i / 4, -math.pi / 2, v=0.5))
        rig.pump(0.02)
    assert rig.status.state_name == "NAVIGATING"
    for _ in range(12):
        t += 50_000
        rig.send(CH.ODOMETRY, odometry(t, 0.01, -2.0, -math.pi / 2))
        rig.pump(0.02)
    rig.wait(lambda s: s.state_name == "RELOCALIZING", what="arrival")
    # Stale odometry: scans run 5 s ahead of the last pose. The static scan is collected and
    # handed to the localizer; resumed from saved state there is no site map to register it
    # to, which no second scan can change: FAULT at once, and dark throughout.
    for k in range(2):
        rig.send(CH.LIDAR_SCAN, scan(100 + k, t + 5_000_000 + k * 100_000))
        rig.pump(0.05)
    s = rig.wait(lambda s: s.state_name == "FAULT", what="FAULT after re-localisation")
    assert s.last_error.startswith("re-localisation failed: no site map"), s.last_error
    assert s.reloc_ok == 0
    rig.pump(0.3)
    assert len(rig.frames) >= 5, len(rig.frames)
    assert all(f.lit == 0 for f in rig.frames)
    assert all(f.width == 32 and f.height == 24 and frame_is_black_png(f) for f in rig.frames[-3:])
    assert rig.status.projector_lit == 0
    # stop leaves FAULT (back to ALIGNED) without a nav goal to cancel.
    rig.send(CH.COMMAND, command("stop"))
    rig.wait(lambda s: s.state_name == "ALIGNED" and s.goal_id == "", what="stop -> ALIGNED")
    n_frames = len(rig.frames)
    rc, dt = rig.terminate()
    assert rc == 0 and dt < 3.0, (rc, dt)
    rig.pump(0.2)
    assert len(rig.frames) > n_frames and rig.frames[-1].lit == 0, "no black frame on shutdown"

    # Restart: the saved alignment is resumed without a person; a different site map drops it.
    rig2 = Rig(bin_dir, conf, work / "log")
    s = rig2.wait(lambda s: s.state_name == "ALIGNED", what="resumed after restart")
    assert s.site_id == "lab-1"
    rig2.send(CH.SITE_MAP, site_map("lab-1"))
    rig2.pump(0.3)
    assert rig2.status.state_name == "ALIGNED", describe(rig2.status)
    rig2.send(CH.SITE_MAP, site_map("other-site"))
    s = rig2.wait(lambda s: s.state_name == "MAPPING", what="alignment dropped for another site")
    assert s.site_id == "other-site"
    assert rig2.terminate()[0] == 0


def scenario_refuses_open_key_file(bin_dir: Path, work: Path) -> None:
    conf = write_setup(work, key_mode=0o644)
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf)], capture_output=True, text=True, timeout=10 * SLOWDOWN)
    assert r.returncode == 4, (r.returncode, r.stderr)
    keys = work / "keys"
    assert f"auth key file {keys} has mode 0644: group/others may read it; keys must be root-only" in r.stderr, r.stderr


# A 6 x 5 x 3 m box room: four walls, floor and ceiling as site-map surfaces (normals into the
# room) and as the mesh the renderer occludes with and the LiDAR is cast against.
ROOM = (6.0, 5.0, 3.0)


def room_faces() -> list[tuple[str, int, list[float], list[tuple[float, float, float]]]]:
    X, Y, Z = ROOM
    W, F, C = T["surface_t"].LABEL_WALL, T["surface_t"].LABEL_FLOOR, T["surface_t"].LABEL_CEILING
    return [("WALL_W", W, [1, 0, 0], [(0, 0, 0), (0, Y, 0), (0, Y, Z), (0, 0, Z)]),
            ("WALL_E", W, [-1, 0, 0], [(X, 0, 0), (X, 0, Z), (X, Y, Z), (X, Y, 0)]),
            ("WALL_S", W, [0, 1, 0], [(0, 0, 0), (0, 0, Z), (X, 0, Z), (X, 0, 0)]),
            ("WALL_N", W, [0, -1, 0], [(0, Y, 0), (X, Y, 0), (X, Y, Z), (0, Y, Z)]),
            ("FLOOR", F, [0, 0, 1], [(0, 0, 0), (X, 0, 0), (X, Y, 0), (0, Y, 0)]),
            ("CEILING", C, [0, 0, -1], [(0, 0, Z), (0, Y, Z), (X, Y, Z), (X, 0, Z)])]


def room_site_map(site_id: str) -> Any:
    m = T["site_map_t"]()
    m.site_id, m.source = site_id, "room.ifc"
    verts: list[tuple[float, float, float]] = []
    tris: list[tuple[int, int, int]] = []
    for guid, label, n, ring in room_faces():
        s = T["surface_t"]()
        s.guid, s.ifc_class, s.label = guid, "IfcSlab" if label != T["surface_t"].LABEL_WALL else "IfcWall", label
        s.normal, s.offset = [float(x) for x in n], float(sum(a * b for a, b in zip(n, ring[0], strict=True)))
        s.vertices = [tuple(float(x) for x in p) for p in ring]
        s.num_vertices, s.ring_start, s.num_rings = 4, [0], 1
        m.surfaces.append(s)
        b = len(verts)
        verts += s.vertices
        tris += [(b, b + 1, b + 2), (b, b + 2, b + 3)]
        m.element_guids.append(guid)
    m.num_surfaces, m.num_elements = len(m.surfaces), len(m.element_guids)
    m.mesh.vertices, m.mesh.num_vertices = verts, len(verts)
    m.mesh.triangles, m.mesh.num_triangles = tris, len(tris)
    m.mesh.triangle_element = [k // 2 for k in range(len(tris))]
    m.mesh.num_triangle_element = len(tris)
    return m


def room_plan(site_id: str) -> Any:
    """One goal facing the east wall from (2, 2.5) and one 1 m square item on that wall at projector height."""
    p = T["plan_t"]()
    p.plan_id, p.site_id, p.date = "plan-room", site_id, "2026-12-16"
    g = T["goal_t"]()
    g.id, g.x, g.y, g.yaw, g.score = "g1", 2.0, 2.5, 0.0, 1.0
    g.item_guids, g.num_items = ["ITEM1"], 1
    p.goals, p.num_goals = [g], 1
    it = T["layout_item_t"]()
    it.guid, it.name, it.ifc_class = "ITEM1", "Panel", "IfcPlate"
    o = T["outline_t"]()
    o.base_guid, o.normal, o.offset = "WALL_E", [-1.0, 0.0, 0.0], -ROOM[0]
    o.vertices = [(ROOM[0], 3.0, 0.0), (ROOM[0], 2.0, 0.0), (ROOM[0], 2.0, 1.0), (ROOM[0], 3.0, 1.0)]
    o.num_vertices, o.ring_start, o.num_rings = 4, [0], 1
    it.outlines, it.num_outlines = [o], 1
    mk = T["mark_t"]()
    mk.kind, mk.position, mk.direction, mk.size = mk.KIND_CROSS, [ROOM[0], 2.5, 0.5], [0.0, -1.0, 0.0], 0.2
    it.marks, it.num_marks = [mk], 1
    p.items, p.num_items = [it], 1
    return p


def room_sweep(seed: int) -> list[tuple[float, float, float]]:
    """One OS1-32 sweep (lidar frame, robot at the goal, lidar 0.3 m above the base) of the room."""
    import numpy as np
    from bimproj import simcore, transform

    v, t = [], []
    for _g, _l, _n, ring in room_faces():
        b = len(v)
        v += ring
        t += [(b, b + 1, b + 2), (b, b + 2, b + 3)]
    rc = simcore.Raycaster(np.asarray(v, float), np.asarray(t, np.uint32), np.arange(len(t), dtype=np.uint32) // 2)
    lidar = simcore.Lidar("os1-32", columns=512, rate_hz=10.0, range_noise_m=0.005)
    s = lidar.scan(rc, transform.from_xyz_rpy([2.0, 2.5, 0.3], [0.0, 0.0, 0.0]), seed=seed)
    return [tuple(float(x) for x in p) for p in s.points]


def scenario_lit_only_projecting_then_black_at_once(bin_dir: Path, work: Path) -> None:
    """The whole projector path over real LCM: resumed alignment, SITE_MAP with a mesh, PLAN, goto, arrival,
    a static scan the real localizer re-localises: only then lit frames, with the goal's layout drawn by the
    real EGL renderer. Then stale odometry and motion: a black frame within one frame period (50 ms)."""
    import numpy as np
    from PIL import Image

    conf = write_setup(work)
    # A 64 x 48 projector looking along the base x axis, 0.5 m up.
    set_keys(conf, "display.width = 64\ndisplay.height = 48\nprojector.intrinsics = 40 40 31.5 23.5\n"
                   "robot.T_base_projector = 0 0 0.5 -1.5707963267948966 0 -1.5707963267948966\n")
    write_saved_alignment(work, "room-1", 0.0, 0.0, 0.0)
    rig = Rig(bin_dir, conf, work / "log")
    rig.send(CH.SITE_MAP, room_site_map("room-1"))
    rig.send(CH.PLAN, room_plan("room-1"))
    rig.wait(lambda s: s.state_name == "ALIGNED" and s.plan_id == "plan-room", what="ALIGNED with the plan")
    t = 10_000_000
    rig.send(CH.COMMAND, command("goto", "g1"))
    rig.wait(lambda s: s.state_name == "NAVIGATING", what="NAVIGATING")

    def stand(seconds: float, v: float = 0.0) -> None:  # odometry at 50 Hz, standing at the goal
        nonlocal t
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            t += 20_000
            rig.send(CH.ODOMETRY, odometry(t, 2.0, 2.5, 0.0, v=v))
            rig.pump(0.02)

    stand(0.6)
    rig.wait(lambda s: s.state_name == "RELOCALIZING", what="arrival")
    assert all(f.lit == 0 for f in rig.frames), "lit before PROJECTING"
    for k in range(2):
        rig.send(CH.LIDAR_SCAN, scan(200 + k, t, room_sweep(k)))
        stand(0.15)
    end = time.monotonic() + 10 * SLOWDOWN
    while time.monotonic() < end and not (rig.status and rig.status.state_name == "PROJECTING" and rig.status.projector_lit):
        stand(0.1)
    assert rig.status.state_name == "PROJECTING" and rig.status.projector_lit == 1, describe(rig.status)
    stand(0.3)
    lit = [f for f in rig.frames if f.lit]
    assert lit, "no lit frame in PROJECTING"
    img = np.asarray(Image.open(io.BytesIO(bytes(lit[-1].data))))
    # The 1 m square 4 m ahead spans 10 px about the image centre (fx 40): its outline and cross are lit.
    # Anti-aliased: a line widened to one pixel that runs between pixel centres lights two at half.
    assert img.shape == (48, 64) and img.max() >= 120, (img.shape, img.max())
    ys, xs = np.nonzero(img > 127)
    assert 24 <= xs.min() and xs.max() <= 39 and 16 <= ys.min() and ys.max() <= 31, (xs.min(), xs.max(), ys.min(), ys.max())
    assert img[22:26, 30:34].max() >= 120, "no centre cross"
    assert img[0:10, :].max() == 0, "light outside the layout"
    assert list(lit[-1].distortion) == [0.0] * 5 and abs(lit[-1].K[0] - 40) < 1e-12

    # Stale pose: odometry stops. Dark after safety.odometry_timeout_s (0.5 s) plus at most one frame.
    n0, t_stop = len(rig.frames), time.monotonic()
    while time.monotonic() - t_stop < 1.0 * SLOWDOWN and not any(f.lit == 0 for f in rig.frames[n0:]):
        rig.pump(0.005)
    dt = time.monotonic() - t_stop
    assert any(f.lit == 0 for f in rig.frames[n0:]), "no black frame after the odometry stopped"
    assert dt <= 0.5 + 0.05 + 0.1 * SLOWDOWN, dt
    assert frame_is_black_png(next(f for f in rig.frames[n0:] if f.lit == 0))
    stand(0.3)  # odometry back, same pose: lit again without re-localising
    assert rig.frames[-1].lit == 1 and rig.status.projector_lit == 1, describe(rig.status)

    # Motion: the first odometry that moves darkens at once (no waiting for the frame timer).
    t += 20_000
    t_move, sent = t, time.monotonic()
    rig.send(CH.ODOMETRY, odometry(t, 2.0, 2.5, 0.0, v=0.3))
    n0 = len(rig.frames)
    while time.monotonic() - sent < 1.0 * SLOWDOWN and not any(f.utime >= t_move for f in rig.frames[n0:]):
        rig.pump(0.002)
    dt = time.monotonic() - sent
    after = [f for f in rig.frames[n0:] if f.utime >= t_move]
    assert after and after[0].lit == 0 and frame_is_black_png(after[0]), "no black frame on motion"
    assert dt <= 0.05 + 0.05 * SLOWDOWN, dt
    stand(0.2, v=0.3)
    assert all(f.lit == 0 for f in rig.frames if f.utime >= t_move), "lit while moving"
    assert rig.status.state_name == "RELOCALIZING" and rig.status.projector_lit == 0, describe(rig.status)
    assert rig.terminate()[0] == 0


def camera_frame(seq: int, utime: int, w: int = 8, h: int = 6, *, num_bytes: int | None = None) -> Any:
    m = T["camera_frame_t"]()
    m.utime, m.seq, m.width, m.height = utime, seq, w, h
    m.K = [400.0, 0.0, (w - 1) / 2, 0.0, 400.0, (h - 1) / 2, 0.0, 0.0, 1.0]
    m.distortion = [0.0] * 5
    m.T_projector_camera.position = [0.05, 0.0, 0.0]
    m.T_projector_camera.orientation = [1.0, 0.0, 0.0, 0.0]
    m.encoding = m.ENCODING_GRAY8
    m.data = bytes(range(w * h)) if num_bytes is None else bytes(num_bytes)
    m.num_bytes = len(m.data)
    return m


def light_up(bin_dir: Path, work: Path, extra_conf: str = "") -> tuple[Rig, Callable[..., None], Callable[[], None]]:
    """The room of scenario_lit_only_projecting_then_black_at_once, up to lit frames in PROJECTING.
    Returns the rig, stand(seconds, v=0) (odometry at 50 Hz at the goal) and relocalize() (the two
    static sweeps of a stand, then odometry until lit)."""
    conf = write_setup(work)
    set_keys(conf, "display.width = 64\ndisplay.height = 48\nprojector.intrinsics = 40 40 31.5 23.5\n"
             "robot.T_base_projector = 0 0 0.5 -1.5707963267948966 0 -1.5707963267948966\n" + extra_conf)
    write_saved_alignment(work, "room-1", 0.0, 0.0, 0.0)
    rig = Rig(bin_dir, conf, work / "log")
    rig.send(CH.SITE_MAP, room_site_map("room-1"))
    rig.send(CH.PLAN, room_plan("room-1"))
    rig.wait(lambda s: s.state_name == "ALIGNED" and s.plan_id == "plan-room", what="ALIGNED with the plan")
    clock = {"t": 10_000_000, "seq": 300}
    rig.send(CH.COMMAND, command("goto", "g1"))
    rig.wait(lambda s: s.state_name == "NAVIGATING", what="NAVIGATING")

    def stand(seconds: float, v: float = 0.0) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            clock["t"] += 20_000
            rig.send(CH.ODOMETRY, odometry(clock["t"], 2.0, 2.5, 0.0, v=v))
            rig.pump(0.02)

    def relocalize() -> None:
        rig.wait(lambda s: s.state_name == "RELOCALIZING", what="RELOCALIZING")
        for k in range(2):
            clock["seq"] += 1
            rig.send(CH.LIDAR_SCAN, scan(clock["seq"], clock["t"], room_sweep(k)))
            stand(0.15)
        end = time.monotonic() + 10 * SLOWDOWN
        while time.monotonic() < end and not (rig.status.state_name == "PROJECTING" and rig.status.projector_lit):
            stand(0.1)
        assert rig.status.state_name == "PROJECTING" and rig.status.projector_lit == 1, describe(rig.status)
        stand(0.2)
        assert rig.frames[-1].lit == 1, "no lit frame in PROJECTING"

    stand(0.6)
    relocalize()
    return rig, stand, relocalize


def scenario_pose_jump_without_twist_voids_the_stand(bin_dir: Path, work: Path) -> None:
    """An odometry pose that moves while its twist says stationary (a push whose one fast message
    was lost, an odometry jump): beyond reloc.max_creep_m (3 cm) it voids the re-localisation,
    the projector goes dark and a new static scan is collected; a settling creep below it does not."""
    rig, stand, relocalize = light_up(bin_dir, work)
    t = {"t": 0}

    def hold(seconds: float, x: float, y: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            t["t"] = max(t["t"], rig.status.utime) + 20_000
            rig.send(CH.ODOMETRY, odometry(t["t"], x, y, 0.0, v=0.0))
            rig.pump(0.02)

    # Creep: 1 cm in small steps, the twist zero: stays lit.
    for k in range(1, 6):
        hold(0.1, 2.0, 2.5 + 0.002 * k)
    assert rig.status.state_name == "PROJECTING" and rig.status.projector_lit == 1, describe(rig.status)
    # A 5 cm jump with a zero twist: dark, re-localising, and why in the log.
    n0 = len(rig.frames)
    hold(0.3, 2.0, 2.56)
    assert rig.status.state_name == "RELOCALIZING" and rig.status.projector_lit == 0, describe(rig.status)
    assert all(f.lit == 0 for f in rig.frames[n0 + 1:]), "lit after the pose jumped"
    assert "odometry pose moved" in rig.log.read_text() and "pose moved while projecting" in rig.log.read_text()
    assert rig.terminate()[0] == 0


def scenario_blank_command_and_sigterm_black_at_once_lcm_camera(bin_dir: Path, work: Path) -> None:
    """The gate's other closing paths with a lit projector: the `blank` command and SIGTERM each put a
    black frame out within one frame period (50 ms at 20 Hz). On the way, camera.backend = lcm takes
    the sim's CAMERA_FRAME and counts a malformed one as a rejected message."""
    rig, stand, relocalize = light_up(bin_dir, work, "camera.backend = lcm\n")
    rej0 = rig.status.msgs_rejected
    rig.send(CH.CAMERA_FRAME, camera_frame(1, int(time.time() * 1e6)))
    rig.send(CH.CAMERA_FRAME, camera_frame(2, int(time.time() * 1e6), num_bytes=7))
    s = rig.wait(lambda s: s.msgs_rejected == rej0 + 1, what="bad CAMERA_FRAME rejected")
    assert s.last_error == "BIMPROJ_CAMERA_FRAME: num_bytes 7 does not match 8x6 GRAY8", s.last_error
    stand(0.1)
    assert "camera lcm: first frame 8x6" in rig.log.read_text(), rig.log.read_text()
    assert rig.status.projector_lit == 1, describe(rig.status)

    # blank: dark before the next frame tick.
    n0, sent = len(rig.frames), time.monotonic()
    rig.send(CH.COMMAND, command("blank"))
    while time.monotonic() - sent < 1.0 * SLOWDOWN and not any(f.lit == 0 for f in rig.frames[n0:]):
        rig.pump(0.002)
    dt = time.monotonic() - sent
    after = rig.frames[n0:]
    first_dark = next(i for i, f in enumerate(after) if f.lit == 0)
    assert frame_is_black_png(after[first_dark]), "blank frame not black"
    assert dt <= 0.05 + 0.05 * SLOWDOWN, dt
    stand(0.2)
    assert all(f.lit == 0 for f in rig.frames[n0 + first_dark:]), "lit after blank"
    assert rig.status.state_name == "ALIGNED" and rig.status.projector_lit == 0, describe(rig.status)

    # project again at the same stand: re-localised afresh, lit again; then SIGTERM.
    rig.send(CH.COMMAND, command("project"))
    relocalize()
    n0 = len(rig.frames)
    rc, dt = rig.terminate()
    assert rc == 0 and dt < 3.0, (rc, dt)
    rig.pump(0.2)
    tail = rig.frames[n0:]
    assert tail and tail[-1].lit == 0 and frame_is_black_png(tail[-1]), "no black frame on SIGTERM"
