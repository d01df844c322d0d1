# SPDX-License-Identifier: Apache-2.0
"""Fault injection between the sim's robot and bimprojd (scenario ``faults:``, sim/README.md
"Faults"), and the invariants every lit frame is checked against while they act.

The faults are what a real robot's links and sensors do: sweeps lost (``scan_loss``), points
that are NaN or Inf (``nan_points``), messages sent twice (``duplicate``) or overtaken by the
next one (``reorder``), the odometry silent for a while (``odometry_gaps``) or jumping
(``odometry_jumps``: its reported pose, not the robot, moves), the message clock stepping back
(``clock_back``), the robot pushed while it projects (``push``), and on the planning host's side
a plan cut short on the bus (``truncated_plan_at_s``) and its publisher restarted
(``publisher_restart_at_s``). All draws come from the
run's seeded generator. The message faults need ``daemon: {lockstep: false}``: lockstep waits
for the daemon to reach each step's time, which a dropped or back-dated odometry never gives.

Invariants, on every lit PROJECTOR_FRAME (``FrameAudit``): the pose it was rendered for is not
older than the daemon's pose timeout (``stale_pose_frames``), the robot was not moving then
(``moving_lit_frames``) and its light lands where it should: the projector error at the goal's
items within ``misplaced_mm`` (``misplaced_lit_frames``). Each is counted, with the worst case, in
report.json ``faults``; thresholds can bound them (``thresholds: {faults: {...}}``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

KEYS = ("scan_loss", "nan_points", "duplicate", "reorder", "odometry_gaps", "odometry_jumps", "clock_back", "push",
        "truncated_plan_at_s", "publisher_restart_at_s", "sigkill", "pose_timeout_s", "misplaced_mm")


@dataclass(frozen=True)
class Faults:
    scan_loss: float = 0.0  #: share of sweeps never published
    nan_points: float = 0.0  #: share of each sweep's points made NaN or Inf
    duplicate: float = 0.0  #: share of scans and odometry messages sent twice
    reorder: float = 0.0  #: share of scans and odometry messages held back and sent after the next one
    gap_every_s: float = 0.0  #: odometry_gaps: a gap starts every this many sim seconds (0 = none)
    gap_s: float = 0.0  #: ... and lasts this long
    jump_every_s: float = 0.0  #: odometry_jumps: the reported odometry pose jumps every this many seconds
    jump_m: float = 0.0  #: ... by this far (sideways, in the map frame)
    clock_back_at_s: float = 0.0  #: clock_back: at this sim time the message clock steps back ...
    clock_back_s: float = 0.0  #: ... by this much, and runs on from there
    push_m: float = 0.0  #: push: the robot is pushed this far sideways ...
    push_after_lit_s: float = 1.0  #: ... this long after each goal first lit (once per goal)
    truncated_plan_at_s: float = 0.0  #: a PLAN cut to half its bytes sent at this sim time (0 = never)
    publisher_restart_at_s: float = 0.0  #: the planner's `publish --serve` killed and restarted then
    sigkill_count: int = 0  #: sigkill: bimprojd SIGKILLed this many times (then --safe-state and restarted) ...
    sigkill_from_s: float = 0.0  #: ... at random times from this sim time ...
    sigkill_gap_s: tuple[float, float] = (3.0, 8.0)  #: ... with a random gap in this range between kills
    pose_timeout_s: float = 0.5  #: the daemon's pose timeout the stale check holds frames to
    #: a lit frame whose light lands this far from where it should (at the goal's items) is misplaced:
    #: an error no accuracy target allows (the re-localisation's is 2 mm), a pose gone wrong
    misplaced_mm: float = 10.0

    @property
    def message_faults(self) -> bool:
        return bool(self.scan_loss or self.nan_points or self.duplicate or self.reorder or self.gap_every_s
                    or self.jump_every_s or self.clock_back_s)

    @property
    def any(self) -> bool:
        return self.message_faults or bool(self.push_m or self.truncated_plan_at_s or self.publisher_restart_at_s
                                           or self.sigkill_count)


def key_names(keys: Any) -> str:
    """Keys of a YAML mapping for a one-line message: sorted, any key that is not a printable
    string (1, a newline, null) as its repr, so that neither a TypeError nor a second line
    comes out."""
    return ", ".join(sorted(k if isinstance(k, str) and k.isprintable() else repr(k) for k in keys))


def parse(raw: Any, error: type[Exception]) -> Faults:
    """``faults:`` of a scenario; ``error`` (ScenarioError) with one line on bad input."""
    if raw is None:
        return Faults()
    if not isinstance(raw, dict):
        raise error("faults: expected a mapping")
    unknown = set(raw) - set(KEYS)
    if unknown:
        raise error(f"faults: unknown key(s) {key_names(unknown)} (known: {', '.join(KEYS)})")

    def share(k: str) -> float:
        v = raw.get(k, 0.0)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 0.9:
            raise error(f"faults.{k}: expected a share in [0, 0.9], got {v!r}")
        return float(v)

    def pair(k: str, a: str, b: str, hi: tuple[float, float]) -> tuple[float, float]:
        v = raw.get(k)
        if v is None:
            return 0.0, 0.0
        if not isinstance(v, dict) or set(v) != {a, b}:
            raise error(f"faults.{k}: expected {{{a}: x, {b}: y}}")
        out = []
        for key, top in zip((a, b), hi, strict=True):
            x = v[key]
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or not 0 < x <= top:
                raise error(f"faults.{k}.{key}: expected a number in (0, {top:g}], got {x!r}")
            out.append(float(x))
        return out[0], out[1]

    def num(k: str, default: float, hi: float) -> float:
        v = raw.get(k, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0 <= v <= hi:
            raise error(f"faults.{k}: expected a number in [0, {hi:g}], got {v!r}")
        return float(v)

    gap_every, gap = pair("odometry_gaps", "every_s", "length_s", (3600.0, 10.0))
    if gap_every and gap >= gap_every:
        raise error("faults.odometry_gaps: length_s must be shorter than every_s")
    jump_every, jump = pair("odometry_jumps", "every_s", "m", (3600.0, 5.0))
    back_at, back = pair("clock_back", "at_s", "by_s", (3600.0, 60.0))
    push_raw = raw.get("push")
    push_m, push_after = 0.0, 1.0
    if push_raw is not None:
        if not isinstance(push_raw, dict) or not {"m"} <= set(push_raw) <= {"m", "after_lit_s"}:
            raise error("faults.push: expected {m: x, after_lit_s: y}")
        push_m = _checked(push_raw, "m", 2.0, "faults.push", error)
        push_after = _checked(push_raw, "after_lit_s", 30.0, "faults.push", error, default=1.0)
    kill_raw = raw.get("sigkill")
    kills, kill_from, kill_gap = 0, 0.0, (3.0, 8.0)
    if kill_raw is not None:
        if not isinstance(kill_raw, dict) or not {"count"} <= set(kill_raw) <= {"count", "from_s", "gap_s"}:
            raise error("faults.sigkill: expected {count: n, from_s: t, gap_s: [min, max]}")
        c = kill_raw["count"]
        if isinstance(c, bool) or not isinstance(c, int) or not 1 <= c <= 500:
            raise error(f"faults.sigkill.count: expected an integer 1-500, got {c!r}")
        kills = c
        kill_from = _checked(kill_raw, "from_s", 3600.0, "faults.sigkill", error, default=10.0)
        g = kill_raw.get("gap_s", [3.0, 8.0])
        if (not isinstance(g, list) or len(g) != 2 or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in g)
                or not 0.5 <= g[0] <= g[1] <= 3600):
            raise error("faults.sigkill.gap_s: expected [min, max] seconds with 0.5 <= min <= max")
        kill_gap = (float(g[0]), float(g[1]))
    return Faults(sigkill_count=kills, sigkill_from_s=kill_from, sigkill_gap_s=kill_gap,
                  truncated_plan_at_s=num("truncated_plan_at_s", 0.0, 3600.0),
                  publisher_restart_at_s=num("publisher_restart_at_s", 0.0, 3600.0), scan_loss=share("scan_loss"), nan_points=share("nan_points"), duplicate=share("duplicate"),
                  reorder=share("reorder"), gap_every_s=gap_every, gap_s=gap, jump_every_s=jump_every, jump_m=jump,
                  clock_back_at_s=back_at, clock_back_s=back, push_m=push_m, push_after_lit_s=push_after,
                  pose_timeout_s=num("pose_timeout_s", 0.5, 10.0), misplaced_mm=num("misplaced_mm", 10.0, 1000.0))


def _checked(d: dict[str, Any], k: str, hi: float, where: str, error: type[Exception], default: float | None = None) -> float:
    v = d.get(k, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0 < v <= hi:
        raise error(f"{where}.{k}: expected a number in (0, {hi:g}], got {v!r}")
    return float(v)


@dataclass
class Injector:
    """Applies the message faults at the sim's publish points; counts what it did."""

    f: Faults
    rng: np.random.Generator
    injected: dict[str, int] = field(default_factory=dict)
    held: tuple[str, bytes] | None = None  # a message held back by `reorder`
    jump_T: np.ndarray = field(default_factory=lambda: np.eye(4))  # odometry's accumulated jumps
    next_jump_s: float = 0.0
    clock_offset_us: int = 0
    pushed: set[str] = field(default_factory=set)

    def __post_init__(self) -> None:
        self.next_jump_s = self.f.jump_every_s

    def bump(self, k: str, n: int = 1) -> None:
        self.injected[k] = self.injected.get(k, 0) + n

    def clock(self, t_us: int, sim_s: float) -> int:
        """The message clock: the sim's time, stepped back once by clock_back."""
        if self.f.clock_back_s and not self.clock_offset_us and sim_s >= self.f.clock_back_at_s:
            self.clock_offset_us = -int(round(self.f.clock_back_s * 1e6))
            self.bump("clock_back")
        return t_us + self.clock_offset_us

    def drop_scan(self) -> bool:
        if self.f.scan_loss and self.rng.uniform() < self.f.scan_loss:
            self.bump("scans_lost")
            return True
        return False

    def spoil_points(self, points: np.ndarray) -> np.ndarray:
        if not self.f.nan_points or len(points) == 0:
            return points
        bad = self.rng.uniform(size=len(points)) < self.f.nan_points
        if not bad.any():
            return points
        p = points.copy()
        p[bad] = np.where(self.rng.uniform(size=(int(bad.sum()), 1)) < 0.5, np.nan, np.inf).astype(p.dtype)
        self.bump("nan_points", int(bad.sum()))
        return p

    def odometry_gap(self, sim_s: float) -> bool:
        if self.f.gap_every_s and sim_s >= self.f.gap_every_s and (sim_s % self.f.gap_every_s) < self.f.gap_s:
            self.bump("odometry_dropped")
            return True
        return False

    def advance(self, sim_s: float) -> None:
        """odometry_jumps: the odometry's frame jumps (``jump_T``, applied to every pose it reports
        and to what the robot's own controller follows) every jump_every_s."""
        if self.f.jump_every_s and sim_s >= self.next_jump_s:
            self.next_jump_s += self.f.jump_every_s
            a = self.rng.uniform(0, 2 * math.pi)
            J = np.eye(4)
            J[:2, 3] = self.f.jump_m * np.array([math.cos(a), math.sin(a)])
            self.jump_T = J @ self.jump_T
            self.bump("odometry_jumps")

    def odometry_pose(self, T_map_base: np.ndarray, sim_s: float) -> np.ndarray:
        """The pose the odometry reports at ``sim_s``: the true odometry with its jumps so far."""
        self.advance(sim_s)
        return self.jump_T @ T_map_base

    def send(self, publish: Any, channel: str, data: bytes) -> None:
        """Publish through duplicate / reorder (``publish(channel, data)`` does the sending)."""
        if self.f.reorder and self.held is None and self.rng.uniform() < self.f.reorder:
            self.held = (channel, data)
            self.bump("reordered")
            return
        publish(channel, data)
        if self.held is not None:
            publish(*self.held)
            self.held = None
        if self.f.duplicate and self.rng.uniform() < self.f.duplicate:
            publish(channel, data)
            self.bump("duplicated")


@dataclass
class FrameAudit:
    """The invariants of every lit frame while the faults act (module doc)."""

    f: Faults
    lit_frames: int = 0
    stale_pose_frames: int = 0
    moving_lit_frames: int = 0
    misplaced_lit_frames: int = 0
    worst_age_s: float = 0.0
    worst_error_mm: float = 0.0
    examples: list[str] = field(default_factory=list)

    def check(self, goal: str, age_s: float, moved_m: float, error_mm: float, sim_s: float, pose_s: float) -> None:
        self.lit_frames += 1
        self.worst_age_s = max(self.worst_age_s, age_s)
        self.worst_error_mm = max(self.worst_error_mm, error_mm)
        # The hand-over from the daemon to the sim takes up to one lockstep step (0.1 s) on top.
        bad = []
        if age_s > self.f.pose_timeout_s + 0.1:
            self.stale_pose_frames += 1
            bad.append(f"pose {age_s:.2f} s old")
        if moved_m > 0.02:
            self.moving_lit_frames += 1
            bad.append(f"robot moved {moved_m * 100:.1f} cm in the 0.2 s before")
        if error_mm > self.f.misplaced_mm:
            self.misplaced_lit_frames += 1
            bad.append(f"light {error_mm:.1f} mm off at the items")
        if bad and len(self.examples) < 10:
            self.examples.append(f"t={sim_s:.2f} s goal {goal} (pose of t={pose_s:.2f} s): " + ", ".join(bad))

    def report(self, injected: dict[str, int]) -> dict[str, Any]:
        return {"injected": dict(sorted(injected.items())), "lit_frames": self.lit_frames,
                "stale_pose_frames": self.stale_pose_frames, "moving_lit_frames": self.moving_lit_frames,
                "misplaced_lit_frames": self.misplaced_lit_frames, "worst_lit_age_s": round(self.worst_age_s, 4),
                "worst_lit_error_mm": round(self.worst_error_mm, 3), "examples": self.examples}
