# SPDX-License-Identifier: Apache-2.0
"""Record a run with ``lcm-logger`` and replay its inputs into a fresh bimprojd (docs/record-replay.md).

bimprojd's decisions depend on the *order* of its inputs and on their utimes, not on wall time:
"now" is the newest LIDAR_SCAN / ODOMETRY utime, automatic alignment retries, run hold and
timeouts are message time. Two things are not: the gate's odometry freshness (wall clock) and
the replay window of signed commands (``auth_utime`` against the daemon's wall clock, each nonce
once). So a replay

- publishes only the daemon's inputs (LIDAR_SCAN, ODOMETRY, SITE_MAP, PLAN, CAMERA_FRAME), in log
  order; STATUS, ALIGNMENT and the rest are the recorded daemon's answers, kept in the log as the
  reference to compare against;
- re-signs each recorded COMMAND (same verb, args and goal) with a key the new daemon trusts,
  with a fresh ``auth_utime`` and nonce: the recorded ones are outside the replay window and
  their nonces spent, and authentication is not relaxed for a replay. Only the commands the
  recorded daemon authenticated (its COMMAND_ACK said accepted or refused) are re-signed; the
  others are sent as recorded, to be rejected again. Without a key the commands are left out
  and counted;
- by default paces the inputs in **lockstep**, as ``bimproj-sim`` does with ``--daemon``: after
  every ``step_s`` of message time it waits for a STATUS stamped at least at the last ODOMETRY
  sent (the daemon has handled everything up to then, in order; while an alignment or
  re-localisation runs on the worker STATUS.utime stays before the job's start, so this waits
  for the worker too), so a slow host or a busy worker never makes the daemon drop input (one
  LiDAR sweep is ~0.7 MB; a 4 MB receive buffer holds five), and odometry keeps arriving for
  the gate's freshness check. A command is sent
  once the daemon has caught up *and* reports the state the recorded daemon last reported
  before it: the operator sent it in answer to that state (e.g. ``goto`` after ALIGNED), and an
  alignment still on the worker must not turn an accepted ``goto`` into a refused one;
- or, with ``speed``, free-running at the recorded wall-clock pace times ``speed`` (what
  ``lcm-logplayer -s`` does); nothing waits for the daemon, so decisions can differ on a host
  slower than the recording one.
"""

from __future__ import annotations

import os
import select
import shutil
import signal
import subprocess
import sys
import time
import urllib.parse
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# Exit codes of `bimproj record` / `bimproj replay` beyond cli.py's 0/1/2/13.
EXIT_LOG_MISSING = 3  # no such file, a directory, unreadable
EXIT_NOT_A_LOG = 4  # not an LCM log file, or one with no events
EXIT_DIVERGED = 15  # the replayed daemon did not reach the state a recorded command was sent in

LOG_SYNC = b"\xed\xa1\xda\x01"  # every LCM log event starts with this sync word (big-endian)


class ReplayError(Exception):
    def __init__(self, code: int, text: str) -> None:
        super().__init__(text)
        self.code = code


def input_channels(robot_id: str = "") -> list[str]:
    """The daemon's inputs on the channels of the robot ``robot_id``."""
    from . import msgs

    c = msgs.channels.for_robot(robot_id)
    return [c.LIDAR_SCAN, c.ODOMETRY, c.SITE_MAP, c.PLAN, c.CAMERA_FRAME]


def check_local_url(url: str) -> None:
    """A replay publishes a robot's sensor data: refuse a udpm URL whose packets could leave this
    host (ttl above 0), where a real daemon might take them for its robot's."""
    p = urllib.parse.urlparse(url)
    if p.scheme == "udpm":
        ttl = urllib.parse.parse_qs(p.query).get("ttl", ["0"])[-1]
        if ttl != "0":
            raise ReplayError(2, f"{url}: ttl={ttl} would send the replay beyond this host; use ttl=0 "
                                 "(run the replay and its daemon in one network namespace)")


def open_log(path: str | os.PathLike[str]) -> Any:
    """lcm.EventLog of `path`, after checking it is a readable LCM log (the EventLog itself skips
    to the next sync word, so a file that is not a log reads as empty, silently)."""
    import lcm

    p = Path(path)
    if not p.exists():
        raise ReplayError(EXIT_LOG_MISSING, f"{p}: no such file")
    if not p.is_file():
        raise ReplayError(EXIT_LOG_MISSING, f"{p}: not a regular file")
    try:
        with p.open("rb") as f:
            head = f.read(4)
    except OSError as e:
        raise ReplayError(EXIT_LOG_MISSING, f"{p}: cannot read: {e.strerror or e}") from None
    if not head:
        raise ReplayError(EXIT_NOT_A_LOG, f"{p}: empty file, not an LCM log")
    if head != LOG_SYNC:
        raise ReplayError(EXIT_NOT_A_LOG, f"{p}: not an LCM log (no event sync word at its start)")
    return lcm.EventLog(str(p), "r")


@dataclass
class ReplayStats:
    events: int = 0  # events read from the log
    published: dict[str, int] = field(default_factory=dict)
    commands_resigned: int = 0
    commands_skipped: int = 0  # no key given
    commands_verbatim: int = 0  # not authenticated in the recording: sent as recorded, not re-signed
    waits: int = 0  # lockstep waits for the daemon
    wait_s: float = 0.0
    wall_s: float = 0.0
    first_utime: int = 0
    last_utime: int = 0  # last ODOMETRY / LIDAR_SCAN utime sent
    truncated: bool = False  # the log ends inside an event

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


class _Daemon:
    """The replayed daemon as seen through its STATUS."""

    def __init__(self, lc: Any, robot_id: str = "") -> None:
        from . import msgs

        self.lc = lc
        self.utime = -1
        self.state = ""
        self.status_t = msgs.TYPES["status_t"]
        lc.subscribe(msgs.channels.for_robot(robot_id).STATUS, self._on_status)

    def _on_status(self, _channel: str, data: bytes) -> None:
        try:
            s = self.status_t.decode(data)
        except Exception:  # not ours to judge; the daemon's STATUS is checked elsewhere
            return
        self.utime = max(self.utime, int(s.utime))
        self.state = s.state_name

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if select.select([self.lc.fileno()], [], [], max(0.0, left))[0]:
                self.lc.handle()
            elif left <= 0:
                return

    def wait(self, pred: Callable[[], bool], timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while not pred():
            if time.monotonic() > end:
                return False
            self.pump(0.02)
        return True


def _authentic_nonces(path: str | os.PathLike[str], robot_id: str = "") -> set[int]:
    """Nonces of the commands the recorded daemon authenticated (COMMAND_ACK accepted or
    refused); a separate pass, since an answer is logged after its command."""
    from . import msgs

    ack_t = msgs.TYPES["command_ack_t"]
    out: set[int] = set()
    log = open_log(path)
    while (e := _read(log)) is not None:
        if e.channel == msgs.channels.for_robot(robot_id).COMMAND_ACK:
            try:
                a = ack_t.decode(e.data)
            except Exception:
                continue
            if a.result in (a.RESULT_ACCEPTED, a.RESULT_REFUSED):
                out.add(int(a.nonce))
    log.close()
    return out


def _read(log: Any) -> Any:
    try:
        return log.read_next_event()
    except Exception:  # a torn event: the end of what can be read
        return None


def _utime(data: bytes) -> int:
    # Every bimproj message starts with int64 utime after LCM's 8-byte fingerprint.
    return int.from_bytes(data[8:16], "big", signed=True) if len(data) >= 16 else 0


def replay(path: str | os.PathLike[str], url: str, *, key: tuple[str, bytes] | None = None,
           speed: float | None = None, step_s: float = 0.1, timeout_s: float = 30.0,
           channels: list[str] | None = None, progress: Callable[[str], None] | None = None,
           robot_id: str = "") -> ReplayStats:
    """Publish the inputs recorded in `path` on `url` (see the module docstring), for the robot
    ``robot_id``: the log's channels of that robot go out as recorded (the same names), and its
    commands are re-signed for it. Raises
    ReplayError (with its exit code) on a bad log, a daemon that does not keep up (13) or one
    that does not reach the state a recorded command was sent in (EXIT_DIVERGED)."""
    import lcm

    from . import auth, msgs

    check_local_url(url)
    c = msgs.channels.for_robot(robot_id)  # a bad id fails before the log or the bus is touched
    log = open_log(path)
    size = log.size()
    # The first event before any socket is opened: a file with no complete event never touches the bus.
    pending = _read(log)
    if pending is None:
        raise ReplayError(EXIT_NOT_A_LOG, f"{path}: not an LCM log (no complete event)")
    chans = set(channels if channels is not None else input_channels(robot_id))
    authentic = _authentic_nonces(path, robot_id) if key is not None else set()
    clock = {c.LIDAR_SCAN, c.ODOMETRY}
    lc = lcm.LCM(url)
    d = _Daemon(lc, robot_id)
    st = ReplayStats()
    t0 = time.monotonic()
    first_ts: int | None = None
    last_wait_utime = -1
    last_odom = -1
    recorded_state = ""  # the recorded daemon's state in its last STATUS so far
    say = progress or (lambda _s: None)

    def catch_up(u: int, what: str) -> None:
        w0 = time.monotonic()
        if not d.wait(lambda: d.utime >= u, timeout_s):
            have = "no STATUS" if d.utime < 0 else f"its last STATUS is at utime {d.utime}"
            raise ReplayError(13, f"bimprojd did not reach utime {u} ({what}) within {timeout_s:g} s on {url} ({have})")
        st.waits += 1
        st.wait_s += time.monotonic() - w0

    end_of_last = 0
    while True:
        e, pending = (pending, None) if pending is not None else (_read(log), None)
        if e is None:
            break
        end_of_last = log.tell()
        st.events += 1
        ch, data = e.channel, bytes(e.data)
        if ch == c.STATUS:
            try:
                recorded_state = msgs.TYPES["status_t"].decode(data).state_name
            except Exception:
                pass
            continue
        if ch != c.COMMAND and ch not in chans:
            continue
        if speed is not None:
            first_ts = e.timestamp if first_ts is None else first_ts
            lag = (e.timestamp - first_ts) * 1e-6 / speed - (time.monotonic() - t0)
            if lag > 0:
                d.pump(lag)
        if ch == c.COMMAND:
            try:
                rec = msgs.TYPES["command_t"].decode(data)
            except Exception:
                continue  # a garbage COMMAND was recorded; the daemon rejected it then too
            if key is None:
                st.commands_skipped += 1
                continue
            if int(rec.nonce) not in authentic:
                # The recorded daemon rejected it (bad MAC, unknown key, stale) or never answered:
                # re-signing would make the replay accept what the run did not. Sent as recorded,
                # it is rejected (again).
                lc.publish(ch, data)
                st.commands_verbatim += 1
                continue
            if speed is None:
                if last_odom >= 0:
                    catch_up(last_odom, f"before the recorded '{rec.verb}'")
                what = f"{rec.verb} {rec.goal_id}".strip()
                want: str = recorded_state

                def in_recorded_state(want: str = want) -> bool:
                    return d.state == want

                if recorded_state and not d.wait(in_recorded_state, timeout_s):
                    raise ReplayError(EXIT_DIVERGED, f"replay diverged: the recorded '{what}' "
                                      f"was sent in state {recorded_state}; the replayed daemon is {d.state or 'silent'} "
                                      f"after {timeout_s:g} s")
            cmd = auth.make_command(rec.verb, list(rec.args), key=key[1], key_id=key[0], goal_id=rec.goal_id,
                                    robot_id=robot_id)
            lc.publish(ch, cmd.encode())
            st.commands_resigned += 1
            say(f"command '{rec.verb}' re-signed and sent")
            continue
        lc.publish(ch, data)
        st.published[ch] = st.published.get(ch, 0) + 1
        if ch in clock:
            u = _utime(data)
            st.first_utime = st.first_utime or u
            st.last_utime = max(st.last_utime, u)
            if ch == c.ODOMETRY:
                last_odom = u
                if speed is None and (last_wait_utime < 0 or u - last_wait_utime >= step_s * 1e6):
                    last_wait_utime = u
                    catch_up(u, "lockstep")
        # Let the daemon's STATUS in while we publish (and keep its socket from filling ours).
        d.pump(0)
    # The EventLog reads a torn last event (the logger killed mid-write) as the end, silently:
    # bytes after the last complete event say so.
    st.truncated = end_of_last < size
    if not st.published and not st.commands_resigned and not st.commands_skipped:
        raise ReplayError(EXIT_NOT_A_LOG, f"{path}: {st.events} events but none on {', '.join(sorted(chans))} "
                                          "or COMMAND: nothing to replay")
    log.close()
    if last_odom >= 0:
        catch_up(last_odom, "end of log")
    st.wall_s = time.monotonic() - t0
    return st


# ------------------------------------------------------------------------------ record


def default_record_regex(robot_id: str = "") -> str:
    """Everything bimproj says on the bus for the robot ``robot_id``: the inputs a replay needs and
    the daemon's answers (STATUS, ALIGNMENT, ...) to compare the replay against. LCM's own
    LCM_SELF_TEST and other robots' channels are left out (lcm-logger matches the whole name)."""
    from . import msgs

    return msgs.channels.for_robot(robot_id).prefix + "BIMPROJ_.*"


def record(out: str | os.PathLike[str], url: str, *, regex: str | None = None, duration_s: float | None = None,
           force: bool = False, logger: str = "lcm-logger", robot_id: str = "") -> int:
    """Run lcm-logger on `url` into `out` until SIGINT/SIGTERM or `duration_s`; 0, or 1 when it failed.
    lcm-logger 1.4.0 (Debian 12) has no short `-l`: the URL goes as --lcm-url=."""
    exe = shutil.which(logger)
    if exe is None:
        raise ReplayError(1, f"{logger} not found: install it (Debian: apt-get install liblcm-bin)")
    p = Path(out)
    if p.exists() and not force:
        raise ReplayError(1, f"{p}: exists (pass --force to overwrite)")
    if not p.parent.is_dir():
        raise ReplayError(1, f"{p.parent}: no such directory")
    try:
        default = default_record_regex(robot_id)
    except ValueError as e:
        raise ReplayError(2, str(e)) from None
    argv = [exe, "-q", "-f", f"--lcm-url={url}", f"--channel={regex or default}", str(p)]
    proc = subprocess.Popen(argv)

    def stop(_sig: int, _frame: Any) -> None:
        proc.send_signal(signal.SIGINT)  # lcm-logger flushes and closes the file on SIGINT

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            rc = proc.wait(timeout=duration_s)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)
            rc = proc.wait()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    # Stopped by us with SIGINT: lcm-logger exits 0 then; a start-up failure is its own code.
    if rc != 0:
        print(f"bimproj: error: lcm-logger exited with {rc}", file=sys.stderr)
        return 1
    return 0


# ------------------------------------------------------------------------------ compare


def decisions(path: str | os.PathLike[str], robot_id: str = "") -> dict[str, Any]:
    """The daemon's decisions in a recorded log, to compare a replay with its recording: the state
    sequence (each change with the STATUS utime it was first reported at, i.e. message time), every
    ALIGNMENT attempt (outcome, acceptance, T_bim_map), the NAV_GOALs and the COMMAND_ACK results."""
    from . import msgs

    T, c = msgs.TYPES, msgs.channels.for_robot(robot_id)
    out: dict[str, Any] = {"states": [], "alignments": [], "nav_goals": [], "acks": []}
    log = open_log(path)
    while True:
        try:
            e = log.read_next_event()
        except Exception:
            break
        if e is None:
            break
        try:
            if e.channel == c.STATUS:
                s = T["status_t"].decode(e.data)
                if not out["states"] or out["states"][-1][0] != s.state_name:
                    out["states"].append([s.state_name, int(s.utime)])
            elif e.channel == c.ALIGNMENT:
                a = T["alignment_t"].decode(e.data)
                out["alignments"].append({
                    "utime": int(a.utime), "attempt": int(a.attempt), "trigger": int(a.trigger), "outcome": int(a.outcome),
                    "accepted": int(a.accepted), "reason": a.reason, "score": float(a.score),
                    "T_bim_map": list(a.T_bim_map.position) + list(a.T_bim_map.orientation) if a.has_best else None})
            elif e.channel == c.NAV_GOAL:
                g = T["nav_goal_t"].decode(e.data)
                out["nav_goals"].append({"goal_id": g.goal_id, "cancel": int(g.cancel),
                                         "pose": list(g.pose.position) + list(g.pose.orientation)})
            elif e.channel == c.COMMAND_ACK:
                k = T["command_ack_t"].decode(e.data)
                out["acks"].append({"verb": k.verb, "goal_id": k.goal_id, "result": int(k.result), "utime": int(k.utime)})
        except Exception:  # a message that does not decode is not a decision
            continue
    log.close()
    return out
