# SPDX-License-Identifier: Apache-2.0
"""Runs inside a private network namespace (see test_autonomy.py): the real bimprojd driven by a
`run` and by the `bimproj` triggers over real LCM, with this process playing the robot in the
box room of _daemon_rig (resumed alignment, real re-localisation and EGL rendering)."""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path
from typing import Any

from _daemon_rig import (
    CH,
    KEY,
    SLOWDOWN,
    URL,
    Rig,
    T,
    command,
    describe,
    odometry,
    room_plan,
    room_site_map,
    room_sweep,
    scan,
    set_keys,
    write_saved_alignment,
    write_setup,
)


def two_goal_plan() -> Any:
    """g1: the room's good stand facing the east wall item; g2: a stand the robot never reaches."""
    p = room_plan("room-1")
    p.plan_id = "plan-run"
    g2 = T["goal_t"]()
    g2.id, g2.x, g2.y, g2.yaw, g2.score = "g2", 4.5, 1.0, 1.0, 2.0
    g2.item_guids, g2.num_items = ["ITEM1"], 1
    p.goals.append(g2)
    p.num_goals = 2
    return p


def trigger(bin_dir: Path, work: Path, *args: str, key_file: Path | None = None, url: str = URL,
            timeout: float = 5.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(bin_dir / "bimproj"), *args, "--key-file", str(key_file or work / "keys"), "--key-id", "ops",
                           "--lcm-url", url, "--timeout", str(timeout * SLOWDOWN)],
                          capture_output=True, text=True, timeout=60 * SLOWDOWN)


class Robot:
    """Stands at the room's g1 pose: odometry at 50 Hz and a room sweep every 0.1 s of message time."""

    def __init__(self, rig: Rig) -> None:
        self.rig, self.t, self.seq = rig, 10_000_000, 0
        self.sweeps = [room_sweep(k) for k in range(2)]

    def step(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.t += 20_000
            if self.t % 100_000 == 0:
                self.seq += 1
                self.rig.send(CH.LIDAR_SCAN, scan(self.seq, self.t, self.sweeps[self.seq % 2]))
            self.rig.send(CH.ODOMETRY, odometry(self.t, 2.0, 2.5, 0.0))
            self.rig.pump(0.01)


def scenario_run_retries_a_failed_goal_and_cli_exit_codes(bin_dir: Path, work: Path) -> None:
    conf = write_setup(work)
    set_keys(conf, "display.width = 64\ndisplay.height = 48\nprojector.intrinsics = 40 40 31.5 23.5\n"
                   "robot.T_base_projector = 0 0 0.5 -1.5707963267948966 0 -1.5707963267948966\n"
                   "run.hold_s = 0.5\nrun.goal_timeout_s = 1.5\n")
    write_saved_alignment(work, "room-1", 0.0, 0.0, 0.0)
    rig = Rig(bin_dir, conf, work / "log")
    summaries: list[Any] = []
    rig.lc.subscribe(CH.RUN_SUMMARY, lambda _c, d: summaries.append(T["run_summary_t"].decode(d)))
    rig.send(CH.SITE_MAP, room_site_map("room-1"))
    rig.send(CH.PLAN, two_goal_plan())
    rig.wait(lambda s: s.state_name == "ALIGNED" and s.plan_id == "plan-run", what="ALIGNED with the plan")
    robot = Robot(rig)
    robot.step(0.2)

    # Exit codes: refused (11) with the daemon's reason, rejected (12), bad input (2), timeout (13).
    r = trigger(bin_dir, work, "goto", "nope")
    assert r.returncode == 11, (r.returncode, r.stderr)
    assert "goto nope: refused: plan plan-run has no goal 'nope'" in r.stderr, r.stderr
    r = trigger(bin_dir, work, "next", "--json")
    assert r.returncode == 11 and json.loads(r.stdout)["reason"] == "no run in progress", (r.returncode, r.stdout)
    wrong = work / "wrong-keys"
    wrong.write_text("ops " + bytes(reversed(KEY)).hex() + "\n")
    wrong.chmod(0o600)
    r = trigger(bin_dir, work, "stop", key_file=wrong)
    assert r.returncode == 12 and "rejected" in r.stderr and "bad MAC" in r.stderr, (r.returncode, r.stderr)
    r = trigger(bin_dir, work, "goto", " ")
    assert r.returncode == 2 and "goto needs a GOAL" in r.stderr, (r.returncode, r.stderr)
    r = trigger(bin_dir, work, "stop", url="udpm://239.255.76.67:7699?ttl=0", timeout=0.5)
    assert r.returncode == 13 and "no answer from bimprojd" in r.stderr, (r.returncode, r.stderr)
    r = trigger(bin_dir, work, "stop")
    assert r.returncode == 0 and r.stdout.startswith("stop: accepted (state ALIGNED"), (r.returncode, r.stdout, r.stderr)

    # The run: g1 is projected, g2 is never reached and fails, is retried once at the end and fails
    # again. `bimproj run` prints the summary as JSON and exits 14 (not every goal projected).
    env = dict(os.environ)
    run = subprocess.Popen([str(bin_dir / "bimproj"), "run", "--key-file", str(work / "keys"), "--key-id", "ops",
                            "--lcm-url", URL, "--json", "--timeout", str(5 * SLOWDOWN), "--run-timeout", str(60 * SLOWDOWN)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    # Every STATUS, not a sample of them: a stand is lit for only run.hold_s = 0.5 s.
    lit_goals: set[str] = set()
    lit_navigating: list[Any] = []

    def on_status(_c: str, d: bytes) -> None:
        st = T["status_t"].decode(d)
        if st.projector_lit:
            lit_goals.add(st.goal_id)
            if st.state_name != "PROJECTING":
                lit_navigating.append(describe(st))

    sub = rig.lc.subscribe(CH.STATUS, on_status)
    deadline = time.monotonic() + 60 * SLOWDOWN
    while not summaries and time.monotonic() < deadline:
        robot.step(0.1)
    rig.lc.unsubscribe(sub)
    assert not lit_navigating, lit_navigating
    assert summaries, f"no RUN_SUMMARY; {describe(rig.status)}\n{(work / 'log').read_text()}"
    out, err = run.communicate(timeout=30 * SLOWDOWN)
    assert run.returncode == 14, (run.returncode, out, err)
    s = summaries[0]
    G = T["run_goal_t"]
    assert s.outcome == s.OUTCOME_PARTIAL and s.goals_projected == 1 and s.num_goals == 2, s
    g1, g2 = s.goals
    assert g1.goal_id == "g1" and g1.outcome == G.OUTCOME_PROJECTED and g1.attempts == 1 and g1.reason == ""
    assert 0 < g1.arrival_utime <= g1.relocalized_utime <= g1.lit_utime < g1.done_utime, g1
    assert g1.lit_s >= 0.5 and 0 < g1.compute_s < 1.0 and g1.relocalize_s > 0 and g1.render_s > 0, g1
    assert abs(g1.compute_s - g1.relocalize_s - g1.render_s) < 1e-9 and g1.reloc_rms < 0.01, g1
    assert g2.goal_id == "g2" and g2.outcome == G.OUTCOME_FAILED and g2.attempts == 2, g2
    assert g2.reason.startswith("not lit within run.goal_timeout_s (state NAVIGATING)"), g2.reason
    assert g2.lit_utime == 0 and g2.arrival_utime == 0, g2
    assert lit_goals == {"g1"}, lit_goals
    d = json.loads(out)
    assert d["result"] == "accepted" and d["run_id"] == s.run_id and d["summary"]["outcome_name"] == "partial", d
    assert [g["outcome_name"] for g in d["summary"]["goals"]] == ["projected", "failed"], d
    assert "run" in err and "1 of 2 goals projected" in err, err
    st = rig.wait(lambda s: s.state_name == "ALIGNED" and s.goal_id == "" and not s.projector_lit, what="ALIGNED after the run")
    assert st.projector_lit == 0
    log = (work / "log").read_text()
    assert "run " in log and "goal g2 (attempt 2)" in log and "partial: 1 of 2 goals projected" in log, log

    # A second run: the manual verbs are refused while it runs; `next` ends the lit g1 at once
    # (message time stands still while the trigger runs, so the hold cannot end it first); stop
    # ends the run at g2 with a STOPPED summary, g2 not run.
    rig.send(CH.COMMAND, command("run"))
    rig.wait(lambda s: s.state_name in ("NAVIGATING", "RELOCALIZING", "PROJECTING"), what="second run started")
    r = trigger(bin_dir, work, "goto", "g1")
    assert r.returncode == 11 and "is in progress; send stop first" in r.stderr, r.stderr
    deadline = time.monotonic() + 30 * SLOWDOWN
    while not (rig.status.projector_lit and rig.status.goal_id == "g1") and time.monotonic() < deadline:
        robot.step(0.02)
    assert rig.status.projector_lit, describe(rig.status)
    r = trigger(bin_dir, work, "next")
    assert r.returncode == 0, (r.returncode, r.stderr)
    rig.wait(lambda s: s.goal_id == "g2" and s.state_name == "NAVIGATING", what="next goal after next")
    r = trigger(bin_dir, work, "relocalize")
    assert r.returncode == 11 and "is in progress" in r.stderr, r.stderr
    r = trigger(bin_dir, work, "stop")
    assert r.returncode == 0, r.stderr
    robot.step(0.3)
    last = summaries[-1]
    assert len(summaries) == 2 and last.outcome == last.OUTCOME_STOPPED and last.reason == "stop command", last
    assert [g.outcome for g in last.goals] == [G.OUTCOME_PROJECTED, G.OUTCOME_NOT_RUN], last
    assert last.goals[0].done_utime - last.goals[0].lit_utime < 500_000, last.goals[0]  # before run.hold_s
    assert rig.status.state_name == "ALIGNED" and rig.status.projector_lit == 0, describe(rig.status)
    # Outside a run: relocalize needs a stand, reset clears the last error; status --watch prints changes.
    r = trigger(bin_dir, work, "relocalize")
    assert r.returncode == 11 and "not at a stand (state ALIGNED)" in r.stderr, r.stderr
    r = trigger(bin_dir, work, "reset")
    assert r.returncode == 0, r.stderr
    rig.wait(lambda s: s.last_error == "", what="reset clears last_error")
    w = subprocess.run([str(bin_dir / "bimproj"), "status", "--watch", "--timeout", "1", "--lcm-url", URL],
                       capture_output=True, text=True, timeout=30 * SLOWDOWN)
    lines = [json.loads(x) for x in w.stdout.splitlines()]
    assert w.returncode == 0 and lines and lines[0]["state_name"] == "ALIGNED", (w.returncode, w.stdout, w.stderr)
    assert rig.terminate()[0] == 0


def room_points(n: int, seed: int) -> Any:
    """n points uniformly on the box room's six faces, in the LiDAR frame of a robot standing at
    (2, 2.5) facing +x (LiDAR 0.3 m above the base): a dense local map without ray casting."""
    import numpy as np

    rng = np.random.default_rng(seed)
    X, Y, Z = 6.0, 5.0, 3.0
    face = rng.integers(0, 6, n)
    u, v = rng.random(n), rng.random(n)
    p = np.empty((n, 3))
    p[:, 0] = np.select([face == 0, face == 1], [0.0, X], u * X)
    p[:, 1] = np.select([face == 2, face == 3, face <= 1], [0.0, Y, u * Y], v * Y)
    p[:, 2] = np.select([face == 4, face == 5], [0.0, Z], v * Z)
    return (p - np.array([2.0, 2.5, 0.3])).astype(np.float32)


def scenario_alignment_runs_off_the_loop(bin_dir: Path, work: Path) -> None:
    """An alignment of a ~1M-point local map (1 cm voxels) runs on the worker thread: STATUS keeps
    its period and another command is answered while it runs; the align command's own answer comes
    when the alignment has ended. Prints the measured figures."""
    import sys
    from types import SimpleNamespace

    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "sim"))
    from bimproj_sim.runner import encode_scan

    conf = write_setup(work)
    set_keys(conf, "align.auto = 0\nmap.voxel_size_m = 0.01\nmap.max_points = 2000000\n")
    rig = Rig(bin_dir, conf, work / "log")
    acks: list[tuple[float, Any]] = []
    rig.lc.subscribe(CH.COMMAND_ACK, lambda _c, d: acks.append((time.monotonic(), T["command_ack_t"].decode(d))))
    alignments: list[Any] = []
    rig.lc.subscribe(CH.ALIGNMENT, lambda _c, d: alignments.append(T["alignment_t"].decode(d)))
    status_times: list[float] = []
    rig.lc.subscribe(CH.STATUS, lambda _c, d: status_times.append(time.monotonic()))
    rig.send(CH.SITE_MAP, room_site_map("room-1"))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    t = 10_000_000
    for k in range(12):  # 12 x 100k points, paced so that no sweep is lost in the socket buffer
        t += 100_000
        rig.send(CH.ODOMETRY, odometry(t, 2.0, 2.5, 0.0))
        pts = room_points(100_000, k)
        n = len(pts)
        sc = SimpleNamespace(range=np.zeros(n), points=pts, intensity=np.zeros(n, np.float32),
                             ring=np.zeros(n, np.int16), time_offset_us=np.zeros(n, np.int32))
        rig.send(CH.LIDAR_SCAN, encode_scan(t, k, "os1-32", sc))
        rig.pump(0.4 * SLOWDOWN)
    rig.send(CH.ODOMETRY, odometry(t + 20_000, 2.0, 2.5, 0.0))
    rig.pump(0.5)
    align = command("align")
    t_sent = time.monotonic()
    rig.send(CH.COMMAND, align)
    rig.pump(0.005)
    other = command("resend")
    t_other = time.monotonic()
    rig.send(CH.COMMAND, other)
    end = time.monotonic() + 60 * SLOWDOWN
    while time.monotonic() < end and not any(a.nonce == align.nonce for _, a in acks):
        rig.pump(0.01)
    t_align_ack = next((ts for ts, a in acks if a.nonce == align.nonce), None)
    t_other_ack = next((ts for ts, a in acks if a.nonce == other.nonce), None)
    assert t_align_ack is not None and t_other_ack is not None, (acks, (work / "log").read_text()[-2000:])
    assert alignments, "no ALIGNMENT"
    a = alignments[-1]
    took = a.segment_time + a.align_time
    gaps = np.diff([ts for ts in status_times if t_sent - 0.2 <= ts <= t_align_ack + 0.05])
    max_gap = float(gaps.max()) if len(gaps) else float("inf")
    print(f"alignment of {a.map_points} map points (outcome {a.outcome}, {a.num_planes} planes): {took:.3f} s (segment {a.segment_time:.3f} s); "
          f"align answered after {t_align_ack - t_sent:.3f} s, resend after {t_other_ack - t_other:.3f} s; "
          f"largest STATUS gap meanwhile {max_gap:.3f} s (period 0.1 s)")
    assert a.map_points >= 500_000, a.map_points
    # The loop did not wait: the other command, sent while the alignment ran, was answered before
    # it ended (a blocked loop answers commands in order), and STATUS kept its 0.1 s period. The
    # order tells only if the alignment outlasts the resend's round trip (~1 ms on loopback) by a
    # wide margin; how long it takes beyond that depends on the machine (0.14-0.4 s seen on the
    # 2-core CI VM), so the margin asked for is the resend's own send delay plus 40 ms.
    assert took >= (t_other - t_sent) + 0.04, f"alignment took only {took:.3f} s: nothing to measure"
    assert t_other_ack < t_align_ack and t_other_ack - t_other < 0.1 + 0.05 * SLOWDOWN, (t_other_ack - t_other, took)
    assert max_gap < 0.1 + 0.1 * SLOWDOWN, (max_gap, took)
    assert t_align_ack - t_sent >= 0.9 * took, (t_align_ack - t_sent, took)
    assert rig.terminate()[0] == 0


def scenario_run_resumes_after_sigkill(bin_dir: Path, work: Path) -> None:
    """A run cut by SIGKILL goes on in the restarted daemon once its plan is back (the planner's
    `publish --serve` re-sends it): the goals done before the kill keep their outcome, the goal cut
    short is taken again without counting the cut attempt, RUN_SUMMARY has the same run id and says
    one restart. A second kill followed by another plan ends the saved run as aborted, with why."""
    import signal

    conf = write_setup(work)
    set_keys(conf, "display.width = 64\ndisplay.height = 48\nprojector.intrinsics = 40 40 31.5 23.5\n"
                   "robot.T_base_projector = 0 0 0.5 -1.5707963267948966 0 -1.5707963267948966\n"
                   "run.hold_s = 0.5\nrun.goal_timeout_s = 1.5\n")
    write_saved_alignment(work, "room-1", 0.0, 0.0, 0.0)
    run_state = work / "state" / "run.state"

    def start() -> tuple[Rig, list[Any], list[Any]]:
        rig = Rig(bin_dir, conf, work / "log")
        summaries: list[Any] = []
        acks: list[Any] = []
        rig.lc.subscribe(CH.RUN_SUMMARY, lambda _c, d: summaries.append(T["run_summary_t"].decode(d)))
        rig.lc.subscribe(CH.COMMAND_ACK, lambda _c, d: acks.append(T["command_ack_t"].decode(d)))
        rig.send(CH.SITE_MAP, room_site_map("room-1"))
        rig.send(CH.PLAN, two_goal_plan())
        rig.wait(lambda s: s.state_name == "ALIGNED" and s.plan_id == "plan-run", what="ALIGNED with the plan")
        return rig, summaries, acks

    rig, summaries, acks = start()
    robot = Robot(rig)
    robot.step(0.2)
    run = command("run")
    rig.send(CH.COMMAND, run)
    deadline = time.monotonic() + 30 * SLOWDOWN
    # g1 is projected for run.hold_s, then the robot is sent to g2 (which it never reaches).
    while not (rig.status and rig.status.goal_id == "g2" and rig.status.state_name == "NAVIGATING"):
        assert time.monotonic() < deadline, f"never went on to g2; {describe(rig.status)}\n{(work / 'log').read_text()}"
        robot.step(0.05)
    ack = next(a for a in acks if a.nonce == run.nonce)
    assert ack.result == ack.RESULT_ACCEPTED and ack.run_id > 0, ack
    assert run_state.is_file() and not summaries
    rig.proc.send_signal(signal.SIGKILL)
    rig.proc.wait(timeout=10 * SLOWDOWN)

    rig, summaries, acks = start()  # the planner's publisher re-sends site map and plan
    robot.rig = rig
    deadline = time.monotonic() + 60 * SLOWDOWN
    while not summaries:
        assert time.monotonic() < deadline, f"no RUN_SUMMARY after the restart; {describe(rig.status)}\n{(work / 'log').read_text()}"
        robot.step(0.1)
    s = summaries[0]
    G = T["run_goal_t"]
    log = (work / "log").read_text()
    assert f"run {ack.run_id} of plan plan-run was interrupted at goal g2" in log, log[-3000:]
    assert f"run {ack.run_id} resumed after a restart (1 so far): goal again: g2" in log, log[-3000:]
    assert s.run_id == ack.run_id and s.restarts == 1 and s.outcome == s.OUTCOME_PARTIAL, s
    g1, g2 = s.goals
    assert g1.goal_id == "g1" and g1.outcome == G.OUTCOME_PROJECTED and g1.attempts == 1 and g1.lit_s >= 0.5, g1
    # g2's attempt cut by the kill does not count: two full attempts after the restart.
    assert g2.goal_id == "g2" and g2.outcome == G.OUTCOME_FAILED and g2.attempts == 2, g2
    assert not run_state.exists(), "the ended run's book is still on disk"

    # Killed again in a new run; this time another plan arrives: the saved run is ended, not mixed.
    run2 = command("run")
    rig.send(CH.COMMAND, run2)
    deadline = time.monotonic() + 30 * SLOWDOWN
    while not run_state.is_file():
        assert time.monotonic() < deadline, "the second run wrote no run book"
        robot.step(0.05)
    robot.step(0.3)
    rig.proc.send_signal(signal.SIGKILL)
    rig.proc.wait(timeout=10 * SLOWDOWN)
    rig = Rig(bin_dir, conf, work / "log")
    summaries = []
    rig.lc.subscribe(CH.RUN_SUMMARY, lambda _c, d: summaries.append(T["run_summary_t"].decode(d)))
    other = room_plan("room-1")
    other.plan_id = "plan-other"
    rig.send(CH.SITE_MAP, room_site_map("room-1"))
    rig.send(CH.PLAN, other)
    rig.wait(lambda st: st.plan_id == "plan-other", what="the other plan")
    rig.pump(0.3)
    assert len(summaries) == 1, summaries
    s = summaries[0]
    assert s.run_id != ack.run_id and s.plan_id == "plan-run" and s.outcome == s.OUTCOME_ABORTED, s
    assert s.reason == "not resumed after a restart: plan plan-other arrived instead of the interrupted run's plan plan-run", s.reason
    assert not run_state.exists()
    assert rig.terminate()[0] == 0
