# SPDX-License-Identifier: Apache-2.0
"""The real bimprojd under load, bad commands and SIGKILL (issue 13 items 2, 3, 6), measured.

Runs *inside* a private network namespace (the callers, tools/reliability.py and
tests/python/test_daemon_reliability.py, start it under ``unshare --net``): LCM multicast stays
on that namespace's loopback. Each subcommand starts the real bimprojd with the test rigs' setup
(tests/python/_daemon_rig.py), plays the robot and prints one JSON object on stdout:

- ``load``: a 20 Hz OS1-64 sweep (1024 x 64 = 65,536 points, the room of the rig ray-cast by
  libcore's LiDAR model, encoded like bimproj-sim) plus 100 Hz odometry and 2 Hz signed
  ``resend`` commands, for ``--seconds``, times ``--rate`` (2 = twice that). Counts what was
  published against what the daemon says it received (STATUS), its seq-gap drops and shed
  scans, the commands answered, peak RSS (VmHWM) and CPU per thread.
- ``probe``: bad commands of every kind against a running daemon, one at a time; counts the
  ones it accepted (COMMAND_ACK result ACCEPTED), which must be none; one good command first
  shows that an acceptance would have been seen.
- ``sigkill``: bimprojd under a small supervisor that does what the systemd unit does
  (Restart=on-failure, RestartSec, ExecStopPost=bimprojd --safe-state), SIGKILLed ``--kills``
  times at random points while odometry and scans flow; times kill -> first STATUS of the new
  process and kill -> back in the state it was in (ALIGNED from the saved alignment file, same
  T_bim_map, pose valid again).

Usage: daemon_reliability.py {load,probe,sigkill} BIN_DIR WORK_DIR [options]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import select
import signal
import statistics
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))
sys.path.insert(0, str(ROOT / "sim"))

import _daemon_rig as rig  # noqa: E402  (the setup, keys and room every daemon process test uses)
import lcm  # noqa: E402
import numpy as np  # noqa: E402
from bimproj import auth, msgs, simcore, transform  # noqa: E402

T, CH, URL, KEY = rig.T, rig.CH, rig.URL, rig.KEY
CLK_TCK = os.sysconf("SC_CLK_TCK")
NOMINAL_SCAN_HZ, NOMINAL_ODOM_HZ, COMMAND_HZ = 20.0, 100.0, 2.0
STAND = (2.0, 2.5, 0.0)  # the room rig's goal: the robot stands there, LiDAR 0.3 m up


# ------------------------------------------------------------------------------ helpers


def proc_cpu(pid: int) -> dict[str, float]:
    """CPU seconds (utime + stime) per thread of pid, keyed 'main' (tid == pid) or 'tid:comm'."""
    out: dict[str, float] = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            stat = (task / "stat").read_text()
            comm = (task / "comm").read_text().strip()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        cpu = (int(fields[11]) + int(fields[12])) / CLK_TCK
        out["main" if int(task.name) == pid else f"{task.name}:{comm}"] = cpu
    return out


def proc_status_kb(pid: int, key: str) -> int | None:
    for ln in Path(f"/proc/{pid}/status").read_text().splitlines():
        if ln.startswith(key + ":"):
            return int(ln.split()[1])
    return None


def udp_drops(pid: int) -> int | None:
    """Datagrams the kernel dropped on pid's UDP sockets (receive buffer full): /proc/net/udp's
    last column, for the socket inodes among pid's fds. Read in the namespace the sockets live in."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            m = re.fullmatch(r"socket:\[(\d+)\]", os.readlink(fd))
        except OSError:
            continue
        if m:
            inodes.add(m.group(1))
    total, found = 0, False
    for ln in Path("/proc/net/udp").read_text().splitlines()[1:]:
        f = ln.split()
        if len(f) >= 13 and f[9] in inodes:
            total += int(f[-1])
            found = True
    return total if found else None


def os1_64_sweeps(n: int) -> list[simcore.Scan]:
    """n OS1-64 sweeps (1024 columns at 20 Hz: 65,536 points) of the rig's room from the stand."""
    v, t = [], []
    for _g, _l, _n, ring in rig.room_faces():
        b = len(v)
        v += ring
        t += [(b, b + 1, b + 2), (b, b + 2, b + 3)]
    rc = simcore.Raycaster(np.asarray(v, float), np.asarray(t, np.uint32), np.arange(len(t), dtype=np.uint32) // 2)
    lidar = simcore.Lidar("os1-64", columns=1024, rate_hz=20.0)
    pose = transform.from_xyz_rpy([STAND[0], STAND[1], 0.3], [0.0, 0.0, STAND[2]])
    return [lidar.scan(rc, pose, seed=k) for k in range(n)]


class Bus:
    """The robot's side: one LCM instance that publishes, one that listens to STATUS and COMMAND_ACK
    (a publish-only instance never starts LCM's receive thread, so it does not reassemble the
    scans it sends)."""

    def __init__(self, ch: Any = CH) -> None:
        self.ch = ch
        self.tx = lcm.LCM(URL)
        self.rx = lcm.LCM(URL)
        self.status: Any = None
        self.status_n = 0
        self.status_at: float | None = None
        self.status_gap_max = 0.0  # longest time between two STATUS (period 0.1 s): how long the loop stalled
        self.acks: dict[int, tuple[float, Any]] = {}
        self.rx.subscribe(ch.STATUS, self._on_status)
        self.rx.subscribe(ch.COMMAND_ACK, self._on_ack)

    def _on_status(self, _c: str, d: bytes) -> None:
        self.status = T["status_t"].decode(d)
        self.status_n += 1
        now = time.monotonic()
        if self.status_at is not None:
            self.status_gap_max = max(self.status_gap_max, now - self.status_at)
        self.status_at = now

    def _on_ack(self, _c: str, d: bytes) -> None:
        a = T["command_ack_t"].decode(d)
        self.acks.setdefault(a.nonce, (time.monotonic(), a))

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + max(0.0, seconds)
        while True:
            left = end - time.monotonic()
            r, _, _ = select.select([self.rx.fileno()], [], [], max(0.0, left))
            if r:
                self.rx.handle()
            elif left <= 0:
                return

    def wait(self, pred: Any, timeout: float, what: str, proc: subprocess.Popen[bytes] | None = None) -> Any:
        end = time.monotonic() + timeout * rig.SLOWDOWN
        while time.monotonic() < end:
            if proc is not None and proc.poll() is not None:
                raise RuntimeError(f"bimprojd exited (rc {proc.returncode}) while waiting for {what}")
            if self.status is not None and pred(self.status):
                return self.status
            self.pump(0.02)
        raise RuntimeError(f"timed out waiting for {what}; last status: {rig.describe(self.status)}")

    def send(self, channel: str, data: bytes) -> None:
        self.tx.publish(channel, data)


def setup_room(work: Path, extra_conf: str = "") -> Path:
    """The rig's daemon config, resuming an alignment to the room (as after a restart): ALIGNED
    at once, so the load runs against the state a working robot is in (local map growing,
    pose and gate evaluated on every odometry)."""
    conf = rig.write_setup(work)
    if extra_conf:
        rig.set_keys(conf, extra_conf)
    rig.write_saved_alignment(work, "room-1", 0.0, 0.0, 0.0)
    return conf


def odometry_bytes(utime: int) -> bytes:
    return rig.odometry(utime, STAND[0], STAND[1], STAND[2]).encode()


def pct(xs: list[float], q: float) -> float | None:
    if not xs:
        return None
    s = sorted(xs)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))]


# ------------------------------------------------------------------------------ load


def run_load(bin_dir: Path, work: Path, seconds: float, rate: float, max_queued: int | None,
             extra_conf: str = "") -> dict[str, Any]:
    from bimproj_sim.runner import encode_scan

    work.mkdir(parents=True, exist_ok=True)
    conf = setup_room(work, (f"input.max_queued_scans = {max_queued}\n" if max_queued else "") + extra_conf)
    sweeps = os1_64_sweeps(4)
    # Encoded once; each send patches utime and seq (lidar_scan_t: fingerprint, utime, seq, ...).
    frames = [bytearray(encode_scan(0, 0, "os1-64", s)) for s in sweeps]
    scan_bytes = len(frames[0])
    n_points = len(sweeps[0].range)
    bus = Bus()
    log = work / "bimprojd.log"
    proc = subprocess.Popen([str(bin_dir / "bimprojd"), "--config", str(conf)], stderr=log.open("ab"))
    try:
        bus.wait(lambda s: s.state_name == "ALIGNED", 10, "resumed ALIGNED", proc)
        bus.send(CH.SITE_MAP, rig.room_site_map("room-1").encode())
        bus.send(CH.PLAN, rig.room_plan("room-1").encode())
        s0 = bus.wait(lambda s: s.plan_id == "plan-room" and s.site_id == "room-1", 10, "site map and plan", proc)
        bus.pump(0.3)
        s0 = bus.status
        cpu0, kdrop0, bdrop0 = proc_cpu(proc.pid), udp_drops(proc.pid), udp_drops(os.getpid())
        bus.status_gap_max = 0.0

        scan_dt, odom_dt, cmd_dt = 1 / (NOMINAL_SCAN_HZ * rate), 1 / (NOMINAL_ODOM_HZ * rate), 1 / COMMAND_HZ
        t_msg0 = 100_000_000  # message time [us] at the start; advances with the wall clock
        sent = {"scans": 0, "odometry": 0, "commands": 0}
        cmd_sent_at: dict[int, float] = {}
        late_max = 0.0
        start = time.monotonic()
        next_scan, next_odom, next_cmd = start, start, start + cmd_dt / 2
        end = start + seconds
        seq = 0
        while True:
            now = time.monotonic()
            nxt = min(next_scan, next_odom, next_cmd)
            if nxt >= end:
                break
            if nxt > now:
                bus.pump(nxt - now)
                continue
            late_max = max(late_max, now - nxt)
            utime = t_msg0 + int((nxt - start) * 1e6)
            if nxt == next_odom:
                bus.send(CH.ODOMETRY, odometry_bytes(utime))
                sent["odometry"] += 1
                next_odom += odom_dt
            elif nxt == next_scan:
                seq += 1
                f = frames[seq % len(frames)]
                struct.pack_into(">qq", f, 8, utime, seq)
                bus.send(CH.LIDAR_SCAN, bytes(f))
                sent["scans"] += 1
                next_scan += scan_dt
            else:
                c = rig.command("resend")
                cmd_sent_at[c.nonce] = time.monotonic()
                bus.send(CH.COMMAND, c.encode())
                sent["commands"] += 1
                next_cmd += cmd_dt
        wall = time.monotonic() - start
        cpu1, kdrop1, bdrop1 = proc_cpu(proc.pid), udp_drops(proc.pid), udp_drops(os.getpid())
        status_gap_max = bus.status_gap_max
        # Drained: everything sent is either counted by the daemon or known lost once its
        # counters stop moving (a backlog is still being worked through right after the end).
        total = sum(sent.values())
        want = s0.msgs_received + total
        stable_since, last = time.monotonic(), bus.status.msgs_received
        deadline = time.monotonic() + 30 * rig.SLOWDOWN
        while time.monotonic() < deadline:
            bus.pump(0.1)
            st = bus.status
            if st.msgs_received != last:
                last, stable_since = st.msgs_received, time.monotonic()
            if st.msgs_received >= want and len([n for n in cmd_sent_at if n in bus.acks]) == len(cmd_sent_at):
                break
            if time.monotonic() - stable_since > 2.0 * rig.SLOWDOWN:
                break
        drain_s = time.monotonic() - start - wall
        bus.pump(0.3)
        s1 = bus.status
        hwm_kb = proc_status_kb(proc.pid, "VmHWM")
        rss_kb = proc_status_kb(proc.pid, "VmRSS")
        rc = proc.poll()
        if rc is None:
            proc.send_signal(signal.SIGTERM)
            rc = proc.wait(timeout=20 * rig.SLOWDOWN)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    received = s1.msgs_received - s0.msgs_received
    shed = int(getattr(s1, "scans_shed", 0)) - int(getattr(s0, "scans_shed", 0))
    dropped = s1.msgs_dropped - s0.msgs_dropped  # seq gaps (+ shed scans, status_t.lcm)
    scan_gaps = dropped - shed
    scans_received = sent["scans"] - scan_gaps
    acked = {n: bus.acks[n] for n in cmd_sent_at if n in bus.acks}
    lat = [acked[n][0] - cmd_sent_at[n] for n in acked]
    cmds_received = len(acked)
    cpu_threads = {k: round((cpu1.get(k, 0.0) - cpu0.get(k, 0.0)) / wall, 3) for k in cpu1}
    log_text = log.read_text(errors="replace")
    return {
        "rate_factor": rate,
        "duration_s": round(wall, 1),
        "scan_points": n_points,
        "scan_bytes": scan_bytes,
        "rates_hz": {"scans": round(sent["scans"] / wall, 2), "odometry": round(sent["odometry"] / wall, 2),
                     "commands": round(sent["commands"] / wall, 2)},
        "publisher_late_max_s": round(late_max, 4),
        "scans_sent": sent["scans"], "scans_received": scans_received,
        "scans_lost_before_daemon": scan_gaps,
        "odometry_sent": sent["odometry"], "odometry_received": received - scans_received - cmds_received,
        "commands_sent": sent["commands"], "commands_answered": cmds_received,
        "commands_lost": sent["commands"] - cmds_received,
        "command_ack_latency_s": {"p50": round(pct(lat, 0.5) or 0, 4), "max": round(max(lat), 4) if lat else None},
        "messages_sent": total, "messages_received": received,
        "lost_messages": total - received,
        "shed_scans": shed,
        "dropped_at_daemon": shed + total - received,  # shed by the rule + never seen
        "kernel_udp_drops": None if kdrop0 is None or kdrop1 is None else kdrop1 - kdrop0,
        "robot_side_udp_drops": None if bdrop0 is None or bdrop1 is None else bdrop1 - bdrop0,
        "status_gap_max_s": round(status_gap_max, 3),
        "msgs_rejected": s1.msgs_rejected - s0.msgs_rejected,
        "drain_s": round(drain_s, 2),
        "peak_rss_mb": round(hwm_kb / 1024, 1) if hwm_kb else None,
        "rss_end_mb": round(rss_kb / 1024, 1) if rss_kb else None,
        "cpu_per_core": {"threads": cpu_threads, "total": round(sum(cpu_threads.values()), 3),
                         "cores": os.cpu_count(),
                         "what": "CPU seconds (utime+stime, /proc/PID/task/*/stat) per wall second of the send phase: "
                                 "1.0 = one core busy; 'main' is the poll() loop"},
        "state_end": s1.state_name, "last_error": s1.last_error,
        "daemon_exit": rc,
        "shed_log_lines": len(re.findall(r"shedding", log_text)),
    }


# ------------------------------------------------------------------------------ command probe


def run_probe(bin_dir: Path, work: Path) -> dict[str, Any]:
    """Every kind of bad command, one at a time, against a daemon with robot id R1 (the MAC then
    covers the id). The verbs are ones the daemon accepts whenever they are authentic (stop,
    resend), so a bad command that got through would show as ACCEPTED; a good `stop` first, and
    once more at the end, shows that an acceptance is seen."""
    work.mkdir(parents=True, exist_ok=True)
    robot = "R1"
    conf = setup_room(work, f"lcm.robot_id = {robot}\n")
    ch = msgs.channels.for_robot(robot)
    bus = Bus(ch)
    log = work / "bimprojd.log"
    proc = subprocess.Popen([str(bin_dir / "bimprojd"), "--config", str(conf)], stderr=log.open("ab"))
    results: list[dict[str, Any]] = []

    def signed(verb: str = "stop", *, key: bytes = KEY, key_id: str = "ops", robot_id: str = robot, **kw: Any) -> Any:
        return auth.make_command(verb, kw.pop("args", []), key=key, key_id=key_id, robot_id=robot_id, **kw)

    def probe(kind: str, data: bytes, nonce: int | None, expect: str) -> None:
        """Sends data on COMMAND; the outcome is the ACK for its nonce, or (for what cannot be
        decoded, so has no nonce to answer) the daemon's count of rejected messages."""
        before = bus.status
        if nonce is not None:
            bus.acks.pop(nonce, None)  # a replay carries a nonce already answered: wait for the new answer
        bus.send(ch.COMMAND, data)
        end = time.monotonic() + 5 * rig.SLOWDOWN
        outcome, reason = "no answer", ""
        while time.monotonic() < end:
            bus.pump(0.02)
            if proc.poll() is not None:
                outcome, reason = "daemon died", f"rc {proc.returncode}"
                break
            if nonce is not None and nonce in bus.acks:
                a = bus.acks[nonce][1]
                outcome = {a.RESULT_ACCEPTED: "accepted", a.RESULT_REFUSED: "refused", a.RESULT_REJECTED: "rejected"}[a.result]
                reason = a.reason
                break
            st = bus.status
            if st.msgs_received > before.msgs_received and st.msgs_rejected > before.msgs_rejected and nonce is None:
                outcome, reason = "rejected before decoding", st.last_error
                break
        results.append({"probe": kind, "outcome": outcome, "expected": expect, "reason": reason[:200],
                        "control": kind.startswith("good ")})

    try:
        bus.wait(lambda s: s.state_name == "ALIGNED", 10, "resumed ALIGNED", proc)
        good = signed()
        probe("good stop (control)", good.encode(), good.nonce, "accepted")

        c = signed()
        c.mac = [0] * 32
        probe("unsigned (MAC all zero)", c.encode(), c.nonce, "rejected")
        c = signed(key=bytes(reversed(KEY)))
        probe("signed with another key", c.encode(), c.nonce, "rejected")
        c = signed(key_id="intruder")
        probe("unknown key id", c.encode(), c.nonce, "rejected")
        c = signed()
        c.mac = [((b + 1) if b < 127 else -128) if i == 7 else b for i, b in enumerate(c.mac)]
        probe("bad MAC (one byte changed)", c.encode(), c.nonce, "rejected")
        c = signed("stop")
        c.verb = "blank"  # changed after signing
        probe("tampered verb after signing", c.encode(), c.nonce, "rejected")
        c = signed("goto", goal_id="g1")
        c.goal_id = "g2"
        probe("tampered goal after signing", c.encode(), c.nonce, "rejected")
        probe("replayed (the first good stop's bytes again)", good.encode(), good.nonce, "rejected")
        c = signed(nonce=good.nonce)
        probe("replayed nonce, fresh signature", c.encode(), c.nonce, "rejected")
        c = signed(now_us=int((time.time() - 60) * 1e6))
        probe("stale timestamp (60 s old)", c.encode(), c.nonce, "rejected")
        c = signed(now_us=int((time.time() + 60) * 1e6))
        probe("future timestamp (60 s ahead)", c.encode(), c.nonce, "rejected")
        c = signed(robot_id="R2")
        probe("signed for robot R2", c.encode(), c.nonce, "rejected")
        c = signed(robot_id="")
        probe("signed for no robot id", c.encode(), c.nonce, "rejected")
        c = signed("self-destruct")
        probe("unknown command name (signed)", c.encode(), c.nonce, "refused")
        c = signed("goto", goal_id="no-such-goal")
        probe("goto an unknown goal (signed)", c.encode(), c.nonce, "refused")
        raw = signed().encode()
        probe("truncated (last 5 bytes cut)", raw[:-5], None, "rejected before decoding")
        probe("truncated to the fingerprint", raw[:8], None, "rejected before decoding")
        probe("garbage bytes", bytes(random.Random(5).randrange(256) for _ in range(300)), None,
              "rejected before decoding")
        probe("another type on COMMAND (odometry_t)", odometry_bytes(1_000_000), None, "rejected before decoding")
        probe("trailing bytes after a good command", signed().encode() + b"\0" * 4, None, "rejected before decoding")
        hostile = bytearray(signed().encode())
        verb_len = struct.unpack(">I", hostile[16:20])[0]
        struct.pack_into(">i", hostile, 20 + verb_len, 1_000_000)  # num_args
        probe("hostile num_args (1,000,000)", bytes(hostile), None, "rejected before decoding")
        c = signed(goal_id="g" * 20000)
        probe("oversize (20 kB goal id, signed)", c.encode(), None, "rejected before decoding")
        c = signed(args=[f"k{i}=v" for i in range(40)])
        probe("too many args (40, signed)", c.encode(), None, "rejected before decoding")
        c = signed("stop" + "p" * 100)
        probe("oversize verb (104 chars, signed)", c.encode(), None, "rejected before decoding")
        good2 = signed()
        probe("good stop again (control)", good2.encode(), good2.nonce, "accepted")
        st = bus.status
        alive = proc.poll() is None
        rc = None
        if alive:
            proc.send_signal(signal.SIGTERM)
            rc = proc.wait(timeout=20 * rig.SLOWDOWN)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    bad = [r for r in results if not r["control"]]
    return {
        "robot_id": robot,
        "probes": len(bad),
        "accepted_bad_commands": sum(r["outcome"] == "accepted" for r in bad),
        "unexpected": [r for r in results if r["outcome"] != r["expected"]],
        "controls_accepted": sum(r["outcome"] == "accepted" for r in results if r["control"]),
        "cmds_rejected_auth": st.cmds_rejected_auth, "msgs_rejected": st.msgs_rejected,
        "state_end": st.state_name, "daemon_alive_to_the_end": alive, "daemon_exit": rc,
        "results": results,
    }


# ------------------------------------------------------------------------------ SIGKILL loop


def unit_restart_sec() -> float:
    """RestartSec of the shipped unit (config/systemd/bimprojd.service.in): the supervisor waits as long."""
    m = re.search(r"^RestartSec=(\d+(?:\.\d+)?)s?$", (ROOT / "config/systemd/bimprojd.service.in").read_text(), re.M)
    return float(m.group(1)) if m else 0.0


class Supervisor:
    """What systemd does for the unit (Type=notify, Restart=on-failure, RestartSec=,
    ExecStopPost=bimprojd --safe-state, WatchdogSec=5s), no more: starts bimprojd with a
    NOTIFY_SOCKET of its own and WATCHDOG_USEC, and after the process dies runs --safe-state,
    waits restart_sec and starts it again."""

    def __init__(self, bin_dir: Path, conf: Path, log: Path, restart_sec: float) -> None:
        import socket

        self.cmd = [str(bin_dir / "bimprojd"), "--config", str(conf)]
        self.log = log
        self.restart_sec = restart_sec
        path = str(log.parent / "notify.sock")
        if os.path.exists(path):
            os.unlink(path)
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(path)
        self.sock.setblocking(False)
        self.env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="5000000")
        self.proc: subprocess.Popen[bytes] | None = None
        self.ready_at: float | None = None
        self.watchdog_at: float | None = None
        self.watchdog_gap_max = 0.0
        self.safe_state_s: list[float] = []

    def start(self) -> float:
        self.ready_at = self.watchdog_at = None
        t = time.monotonic()
        self.proc = subprocess.Popen(self.cmd, stderr=self.log.open("ab"), env=self.env)
        return t

    def poll_notify(self) -> None:
        while True:
            try:
                d = self.sock.recv(4096).decode(errors="replace")
            except BlockingIOError:
                return
            now = time.monotonic()
            if "READY=1" in d and self.ready_at is None:
                self.ready_at = now
            if "WATCHDOG=1" in d:
                if self.watchdog_at is not None:
                    self.watchdog_gap_max = max(self.watchdog_gap_max, now - self.watchdog_at)
                self.watchdog_at = now

    def after_death(self) -> None:
        """ExecStopPost, then RestartSec."""
        t = time.monotonic()
        subprocess.run(self.cmd + ["--safe-state"], capture_output=True, timeout=30 * rig.SLOWDOWN, env=self.env)
        self.safe_state_s.append(time.monotonic() - t)
        time.sleep(self.restart_sec)


def lab_alignment(bin_dir: Path, work: Path) -> tuple[Path, Any]:
    """A real alignment first (the lab room of _align_rig: sweeps, `align`, ALIGNED), so the state
    file the restarts resume from is the one the daemon itself wrote."""
    import _align_rig as ar
    import _room_synth as rs

    conf = ar.setup(work)
    room = rs.lab_room()
    sm = rs.site_map([room])
    r = ar.AlignRig(bin_dir, conf, work / "align.log")
    r.send(CH.SITE_MAP, rs.site_map_message(sm))
    r.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    truth = ar.random_T_bim_map(7, room.origin)
    t = ar.drive(r, room, truth, seed=11)
    a, _ = ar.align_and_wait(r)
    if not (a.outcome == a.OUTCOME_ALIGNED and a.accepted == 1):
        raise RuntimeError(f"lab alignment failed: {a.reason}")
    s = r.wait(lambda s: s.state_name == "ALIGNED", what="ALIGNED")
    r.terminate()
    if not (work / "state" / "alignment.state").is_file():
        raise RuntimeError("the daemon saved no alignment.state")
    return conf, (s.site_id, tuple(s.T_bim_map.position), tuple(s.T_bim_map.orientation), t)


def run_sigkill(bin_dir: Path, work: Path, kills: int, seed: int, restart_sec: float | None) -> dict[str, Any]:
    work.mkdir(parents=True, exist_ok=True)
    conf, (site, pos, quat, t_msg) = lab_alignment(bin_dir, work)
    rs_sec = unit_restart_sec() if restart_sec is None else restart_sec
    sup = Supervisor(bin_dir, conf, work / "bimprojd.log", rs_sec)
    bus = Bus()
    rng = random.Random(seed)
    sweep = rig.scan(0, 0, [tuple(float(x) for x in p) for p in np.random.default_rng(3).uniform(-4, 4, (2000, 3))])
    clock = {"t": t_msg + 1_000_000, "seq": 1000, "next_scan": 0.0}

    def feed(seconds: float) -> None:
        """The robot stand-in: odometry at 100 Hz and a 2,000-point sweep at 10 Hz, standing still."""
        end = time.monotonic() + seconds
        while True:
            now = time.monotonic()
            if now >= end:
                return
            clock["t"] += 10_000
            bus.send(CH.ODOMETRY, rig.odometry(clock["t"], 1.0, 1.0, 0.3).encode())
            if now >= clock["next_scan"]:
                clock["seq"] += 1
                sweep.seq, sweep.utime = clock["seq"], clock["t"]
                bus.send(CH.LIDAR_SCAN, sweep.encode())
                clock["next_scan"] = now + 0.1
            sup.poll_notify()
            bus.pump(min(0.01, end - now))

    def recovered(s: Any) -> bool:
        return (s.state_name == "ALIGNED" and s.site_id == site and s.pose_valid == 1
                and tuple(s.T_bim_map.position) == pos and tuple(s.T_bim_map.orientation) == quat)

    rows: list[dict[str, float | None]] = []
    try:
        t_exec = sup.start()
        for k in range(kills + 1):
            # The new process's first STATUS, then back where it was; the next kill lands at a
            # random point of its steady state (0-1.5 s after it is back: mid-sweep, mid-STATUS...).
            first = back = None
            hold = rng.uniform(0.0, 1.5)
            deadline = time.monotonic() + 30 * rig.SLOWDOWN
            while True:
                feed(0.005)
                now = time.monotonic()
                if sup.proc.poll() is not None:
                    raise RuntimeError(f"bimprojd exited by itself (rc {sup.proc.returncode})")
                if bus.status is not None and first is None:
                    first = now
                if bus.status is not None and back is None and recovered(bus.status):
                    back = now
                if back is not None and (k == kills or now - back >= hold):
                    break
                if now > deadline:
                    raise RuntimeError(f"not back in ALIGNED after kill {k}: {rig.describe(bus.status)}")
            if rows:
                r = rows[-1]
                r.update(first_status_s=first - r["killed"], back_s=back - r["killed"],
                         exec_to_first_status_s=first - t_exec,
                         exec_to_ready_s=None if sup.ready_at is None else sup.ready_at - t_exec)
            if k == kills:
                break
            killed = time.monotonic()
            rows.append({"killed": killed, "after_back_s": killed - back})
            os.kill(sup.proc.pid, signal.SIGKILL)
            sup.proc.wait()
            feed(0.02)  # what the dead process sent is taken before the new one starts
            bus.status = None
            sup.after_death()
            t_exec = sup.start()
        st = bus.status
        sup.proc.send_signal(signal.SIGTERM)
        rc = sup.proc.wait(timeout=20 * rig.SLOWDOWN)
    finally:
        if sup.proc is not None and sup.proc.poll() is None:
            sup.proc.kill()
            sup.proc.wait()

    def stats(key: str) -> dict[str, float | None]:
        xs = [float(r[key]) for r in rows if r.get(key) is not None]  # type: ignore[arg-type]
        return {"p50": round(statistics.median(xs), 3) if xs else None, "max": round(max(xs), 3) if xs else None}

    return {
        "kills": len(rows),
        "restart_sec": rs_sec,
        "kill_to_first_status_s": stats("first_status_s"),
        "kill_to_back_s": stats("back_s"),
        "exec_to_first_status_s": stats("exec_to_first_status_s"),
        "exec_to_ready_s": stats("exec_to_ready_s"),
        "safe_state_s": {"p50": round(statistics.median(sup.safe_state_s), 3), "max": round(max(sup.safe_state_s), 3)},
        "watchdog_gap_max_s": round(sup.watchdog_gap_max, 3),
        "back_means": "STATUS of the new process: ALIGNED, the same site and T_bim_map (bit for bit) as the "
                      "alignment the daemon saved, pose_valid 1 (odometry accepted again)",
        "state_end": st.state_name if st else None, "daemon_exit": rc,
    }


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["load", "probe", "sigkill"])
    ap.add_argument("bin_dir", type=Path)
    ap.add_argument("work", type=Path)
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--rate", type=float, default=1.0)
    ap.add_argument("--max-queued-scans", type=int, default=None)
    ap.add_argument("--conf", default="", help="extra bimprojd config lines, ';'-separated")
    ap.add_argument("--kills", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--restart-sec", type=float, default=None, help="default: the unit's RestartSec")
    a = ap.parse_args()
    if a.what == "load":
        out = run_load(a.bin_dir, a.work, a.seconds, a.rate, a.max_queued_scans, a.conf.replace(";", "\n"))
    elif a.what == "probe":
        out = run_probe(a.bin_dir, a.work)
    else:
        out = run_sigkill(a.bin_dir, a.work, a.kills, a.seed, a.restart_sec)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
