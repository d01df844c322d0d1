# SPDX-License-Identifier: Apache-2.0
"""The operator's triggers (``bimproj align | goto G | relocalize | project | blank | next | stop |
reset | run``): send one signed command to bimprojd and wait for its answer on COMMAND_ACK (matched
by the command's nonce); ``run`` then waits for the run's RUN_SUMMARY. The CLI in ``cli.py`` is a
thin layer over these functions.
"""

from __future__ import annotations

import select
import time
from dataclasses import dataclass, field
from typing import Any

from . import auth, msgs

#: Verbs the triggers send. ``cmd`` also knows ``resend`` (the publisher's verb).
VERBS = ("align", "goto", "relocalize", "project", "blank", "next", "stop", "reset", "run")


@dataclass
class Answer:
    """What came back for one command: ``ack`` is the decoded command_ack_t, or None on timeout."""

    verb: str
    nonce: int
    ack: Any = None
    waited_s: float = 0.0
    status: Any = None  # the newest STATUS seen while waiting, if any
    summary: Any = None  # run_summary_t for `run`, once it arrived
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def accepted(self) -> bool:
        return self.ack is not None and self.ack.result == self.ack.RESULT_ACCEPTED


class _Bus:
    """One LCM handle with the daemon's answers collected as they arrive."""

    def __init__(self, lcm_url: str, robot_id: str = "") -> None:
        import lcm

        self.ch = ch = msgs.channels.for_robot(robot_id)  # before LCM: a bad id changes nothing
        self.lc = lcm.LCM(lcm_url)
        self.acks: list[Any] = []
        self.summaries: list[Any] = []
        self.status: Any = None
        self.lc.subscribe(ch.COMMAND_ACK, lambda _c, d: self._add(self.acks, "command_ack_t", d))
        self.lc.subscribe(ch.RUN_SUMMARY, lambda _c, d: self._add(self.summaries, "run_summary_t", d))
        self.lc.subscribe(ch.STATUS, lambda _c, d: setattr(self, "status", self._decode("status_t", d) or self.status))

    @staticmethod
    def _decode(name: str, data: bytes) -> Any:
        try:
            return msgs.TYPES[name].decode(data)
        except Exception:  # a malformed message from the bus is ignored, never fatal
            return None

    def _add(self, into: list[Any], name: str, data: bytes) -> None:
        m = self._decode(name, data)
        if m is not None:
            into.append(m)

    def pump(self, until: float) -> bool:
        """Handles messages until the monotonic time `until`; False when it passed without any."""
        left = until - time.monotonic()
        if left <= 0:
            return False
        r, _, _ = select.select([self.lc.fileno()], [], [], min(left, 0.5))
        if r:
            self.lc.handle()
            return True
        return False


def send(lcm_url: str, verb: str, *, key: bytes, key_id: str, goal_id: str = "", args: list[str] | None = None,
         timeout_s: float = 5.0, summary_timeout_s: float | None = None, robot_id: str = "") -> Answer:
    """Sends ``verb`` signed with ``key`` for the robot ``robot_id`` ("" = a daemon without one) on
    that robot's COMMAND and waits up to ``timeout_s`` for its COMMAND_ACK. For an accepted ``run``
    and ``summary_timeout_s`` not None, also waits that long for its RUN_SUMMARY."""
    bus = _Bus(lcm_url, robot_id)
    cmd = auth.make_command(verb, args or [], key=key, key_id=key_id, goal_id=goal_id, robot_id=robot_id)
    t0 = time.monotonic()
    bus.lc.publish(bus.ch.COMMAND, cmd.encode())
    ans = Answer(verb, int(cmd.nonce))
    deadline = t0 + timeout_s
    while ans.ack is None and time.monotonic() < deadline:
        bus.pump(deadline)
        ans.ack = next((a for a in bus.acks if a.nonce == cmd.nonce), None)
    ans.waited_s = time.monotonic() - t0
    if ans.accepted and verb == "run" and summary_timeout_s is not None:
        run_id = ans.ack.run_id
        deadline = time.monotonic() + summary_timeout_s
        while ans.summary is None and time.monotonic() < deadline:
            bus.pump(deadline)
            ans.summary = next((s for s in bus.summaries if s.run_id == run_id), None)
        ans.waited_s = time.monotonic() - t0
    ans.status = bus.status
    return ans


def watch_status(lcm_url: str, timeout_s: float, on_status: Any, changes_only: bool = True, robot_id: str = "") -> int:
    """Calls ``on_status(status_t)`` for each STATUS of the robot ``robot_id`` (only those that
    differ from the previous one in more than time and counters when ``changes_only``) until
    ``timeout_s`` (<= 0: forever). Returns how many STATUS messages arrived."""
    bus = _Bus(lcm_url, robot_id)
    seen, last_key = 0, None
    end = time.monotonic() + timeout_s if timeout_s > 0 else float("inf")
    last = None
    while time.monotonic() < end:
        bus.pump(min(end, time.monotonic() + 1.0))
        s = bus.status
        if s is None or s is last:
            continue
        last = s
        seen += 1
        key = (s.state_name, s.goal_id, s.plan_id, s.site_id, s.projector_lit, s.reloc_ok, s.last_error, s.pose_valid)
        if not changes_only or key != last_key:
            on_status(s)
        last_key = key
    return seen


def msg_to_dict(m: Any) -> Any:
    """A decoded LCM message as plain JSON-able values (nested structs and lists included)."""
    if hasattr(m, "__slots__"):
        return {k: msg_to_dict(getattr(m, k)) for k in m.__slots__}
    if isinstance(m, (list, tuple)):
        return [msg_to_dict(x) for x in m]
    if isinstance(m, bytes):
        return m.hex()
    return m


GOAL_OUTCOMES = msgs.constant_names("run_goal_t", "OUTCOME_", " ")  # projected, failed, skipped, not run
RUN_OUTCOMES = msgs.constant_names("run_summary_t", "OUTCOME_")  # complete, partial, stopped, aborted


def summary_to_dict(s: Any) -> dict[str, Any]:
    """run_summary_t as JSON: outcome names beside the codes, times in seconds after the run's start."""
    d = msg_to_dict(s)
    d["outcome_name"] = RUN_OUTCOMES.get(s.outcome, "?")
    t0 = s.start_utime
    for g, m in zip(d["goals"], s.goals, strict=True):
        g["outcome_name"] = GOAL_OUTCOMES.get(m.outcome, "?")
        for k in ("goto", "arrival", "relocalized", "lit", "done"):
            u = getattr(m, f"{k}_utime")
            g[f"{k}_at_s"] = round((u - t0) * 1e-6, 3) if u else None
    return d


def summary_table(s: Any) -> str:
    """The run summary as a text table for people."""
    lines = [f"run {s.run_id}: {RUN_OUTCOMES.get(s.outcome, '?')}, {s.goals_projected} of {s.num_goals} goals projected"
             + (f" ({s.reason})" if s.reason else "")
             + (f"; resumed across {s.restarts} daemon restart(s)" if s.restarts else ""),
             f"{'goal':<8} {'outcome':<10} {'tries':>5} {'arrive s':>9} {'lit s':>7} {'arr->lit s':>10} "
             f"{'compute s':>9} {'reloc RMS mm':>12}  reason"]
    t0 = s.start_utime
    for g in s.goals:
        def at(u: int) -> str:
            return f"{(u - t0) * 1e-6:.1f}" if u else "-"
        lit = g.lit_utime != 0
        lines.append(f"{g.goal_id:<8} {GOAL_OUTCOMES.get(g.outcome, '?'):<10} {g.attempts:>5} {at(g.arrival_utime):>9} "
                     f"{at(g.lit_utime):>7} {(f'{g.arrival_to_light_s:.3f}' if lit else '-'):>10} "
                     f"{(f'{g.compute_s:.3f}' if lit else '-'):>9} {(f'{g.reloc_rms * 1e3:.2f}' if lit else '-'):>12}  {g.reason}")
    return "\n".join(lines)
