# SPDX-License-Identifier: Apache-2.0
"""``bimproj-sim run ... --daemon PATH``: the whole loop with the real bimprojd, as on site.

The sim (already inside its private network namespace, see __main__) then also plays the other
parties: it plans the run's model with ``bimproj plan`` (DIR/plan), starts bimprojd with a test
config written from the scenario (DIR/daemon: config, key file, state, log), keeps the plan on
the bus with ``bimproj publish --serve``, and acts as the operator (``--operator``):

- ``sim`` (default): once STATUS says ALIGNED it sends a signed ``goto`` for each plan goal in
  turn; a goal ends when its projection is scored or the daemon reports FAULT (then a signed
  ``stop``). The mission is over after the last goal.
- ``run``: one signed ``run`` once the daemon has the site map and the plan; the daemon takes
  every goal itself and the mission is over when its RUN_SUMMARY arrives.
- ``external`` (``--attach DIR``): the sim starts nothing and sends nothing. ``bimproj-sim setup``
  wrote DIR's configs, someone else planned, published and started bimprojd, and an operator
  process (``bimproj run``) drives it; the mission is over at the RUN_SUMMARY (tools/demo.sh).
"""

from __future__ import annotations

import math
import os
import secrets
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
from bimproj import auth, msgs, transform
from bimproj.planning.errors import EXIT_PARTIAL

KEY_ID = "sim"


def xyz_rpy(T: np.ndarray) -> list[float]:
    """x y z roll pitch yaw of T (the daemon's config form), checked by rebuilding T."""
    R = T[:3, :3]
    yaw = math.atan2(R[1, 0], R[0, 0])
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    v = [float(T[0, 3]), float(T[1, 3]), float(T[2, 3]), roll, pitch, yaw]
    if not np.allclose(transform.from_xyz_rpy(v[:3], v[3:]), T, atol=1e-9):
        raise ValueError("transform is not x-y-z roll-pitch-yaw (gimbal lock?)")
    return v


OPERATORS = ("sim", "run", "external")


class Mission:
    def __init__(self, sc: Any, out: Path, daemon: Path, model_path: Path, operator: str = "sim",
                 key: tuple[str, bytes] | None = None) -> None:
        """`key`: (key id, key) the operator signs with and the daemon trusts; None = a fresh random
        one. Robots on one site share the operator's key, and only the robot id in the MAC keeps a
        command for one from being taken by another (lcm.robot_id)."""
        if operator not in OPERATORS:
            raise ValueError(f"operator must be one of {', '.join(OPERATORS)}")
        self.sc, self.out, self.daemon, self.model_path = sc, out, daemon, model_path
        self.operator = operator
        self.bin = daemon.parent
        self.dir = out / "daemon"
        self.key_id, self.key = key if key is not None else (KEY_ID, secrets.token_bytes(32))
        self.robot_id: str = getattr(sc, "robot_id", "")
        self.ch = msgs.channels.for_robot(self.robot_id)
        self.sent_run = False
        self.run_nonce: int | None = None  # of the `run` this operator sent: only its answer counts
        self.summary: Any = None  # run_summary_t, operator run / external
        self.run_refused: str | None = None
        self.goals: list[str] = []
        self.current: int = -1  # index into goals of the goal sent last
        self.sent_stop = False
        self.sent_at = 0.0
        self.projecting_since: float | None = None
        self.goal_timeout_s = 120.0  # sim seconds from goto to an outcome
        self.outcomes: dict[str, dict[str, Any]] = {}
        self.procs: list[subprocess.Popen[bytes]] = []
        self.plan_rc: int | None = None
        self.rejected: list[dict[str, Any]] = []  # plan.json rejected_objects: not served, so not run
        self.errors: list[str] = []
        self.over = False
        self.site_map: Any = None

    # ------------------------------------------------------------------ set-up
    def config_text(self) -> str:
        sc = self.sc
        K = sc.projector.K
        lines = [
            f"lcm.url = {sc.lcm_url}",
            *([f"lcm.robot_id = {self.robot_id}"] if self.robot_id else []),
            # Lockstep waits for a STATUS at each step: a short period keeps the waits short.
            f"status.period_s = {0.05 if sc.lockstep else 0.5}",
            f"auth.key_file = {self.dir / 'keys'}",
            f"state.dir = {self.dir / 'state'}",
            "robot.T_base_lidar = " + " ".join(f"{x:.9g}" for x in xyz_rpy(sc.T_base_lidar)),
            "robot.T_base_projector = " + " ".join(f"{x:.9g}" for x in xyz_rpy(sc.T_base_projector)),
            f"display.width = {sc.projector.width}", f"display.height = {sc.projector.height}",
            f"projector.intrinsics = {K[0, 0]:.9g} {K[1, 1]:.9g} {K[0, 2]:.9g} {K[1, 2]:.9g}",
            # The lens the sim's light model uses: the daemon pre-distorts its frames for it.
            "projector.distortion = " + " ".join(f"{x:.9g}" for x in sc.projector.distortion),
            "display.frame_rate_hz = 2",
            # This robot's own limits, as a deployment would configure them: arrival within its stop
            # error, and "stationary" above its standing sway (peak vertical speed of the z sway).
            f"nav.position_tolerance_m = {sc.stop_error_m + 0.02:.4f}",
            f"nav.yaw_tolerance_rad = {math.radians(sc.stop_error_deg + 0.5):.5f}",
            f"safety.stationary_linear_mps = {max(0.02, 1.5 * 2 * math.pi * 1.3 * sc.sway_hz * sc.sway_m):.4f}",
            # A run lights each stand this long (sim time) before the next: long enough for the
            # sim to cast and score a lit frame at the 2 Hz frame rate, short enough to keep runs short.
            "run.hold_s = 3.0",
        ]
        # The scenario's own settings win: each replaces the sim's line of the same key in place
        # (bimprojd refuses a key set twice), new keys go last.
        own = dict(sc.daemon_config)
        out = []
        for ln in lines:
            k = ln.split("=", 1)[0].strip()
            out.append(f"{k} = {own.pop(k)}" if k in own else ln)
        out += [f"{k} = {v}" for k, v in own.items()]
        return "\n".join(out + [""])

    def planner_config_text(self) -> str:
        """The planner's view of this robot: the scenario's projector (size, K, distortion) and its
        mount. With the shipped defaults (st-1080p, 15 deg up) the planner would choose stands for a
        wider lens than the sim's, and the items would fall off the edge of the real frame."""
        sc = self.sc
        K, T = sc.projector.K, sc.T_base_projector
        z = T[:3, 2]  # optical axis in the base frame
        pitch_up = math.degrees(math.asin(max(-1.0, min(1.0, float(z[2])))))
        yaw = math.degrees(math.atan2(float(z[1]), float(z[0])))
        profile = self.out / "projector.yaml"
        profile.write_text(
            f"name: {sc.name}-projector\nresolution: [{sc.projector.width}, {sc.projector.height}]\n"
            f"K: [{float(K[0, 0])!r}, {float(K[1, 1])!r}, {float(K[0, 2])!r}, {float(K[1, 2])!r}]\n"
            f"distortion: [{', '.join(repr(float(x)) for x in sc.projector.distortion)}]\n"
            # The sim's light model has no focus or brightness falloff: its throw limit is the
            # scene's, not a lens's (the hall's far socket is planned from 5-7 m).
            "min_throw: 0.5\nmax_throw: 8.0\n")
        return (f"projector: {profile}\nrobot:\n  projector_mount:\n"
                f"    xyz: [{float(T[0, 3])!r}, {float(T[1, 3])!r}, {float(T[2, 3])!r}]\n    yaw_deg: {float(yaw)!r}\n    pitch_up_deg: {float(pitch_up)!r}\n")

    def plan_command(self) -> list[str]:
        """The ``bimproj plan`` command line for this scenario (written to DIR/plan)."""
        cmd = [str(self.bin / "bimproj"), "plan", str(self.model_path), "--out", str(self.out / "plan"),
               "--config", str(self.out / "planner.yaml")]
        if self.sc.date is not None:
            cmd += ["--date", self.sc.date.isoformat()]
        for g in self.sc.guids:
            cmd += ["--guid", g]
        return cmd

    def write_setup(self) -> dict[str, Any]:
        """The planner's and the daemon's configuration for this scenario, the key file and the state
        directory, under the output directory (``bimproj-sim setup`` prints the result). Raises
        RuntimeError when bimprojd refuses the config."""
        (self.out / "planner.yaml").write_text(self.planner_config_text())
        # A run starts from nothing: an --out directory used before must not hand this daemon the
        # last run's saved alignment or run book (another site map, another plan).
        shutil.rmtree(self.dir / "state", ignore_errors=True)
        (self.dir / "state").mkdir(parents=True, exist_ok=True)
        keys = self.dir / "keys"
        fd = os.open(keys, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{self.key_id} {self.key.hex()}\n")
        conf = self.dir / "bimprojd.conf"
        conf.write_text(self.config_text())
        chk = subprocess.run([str(self.daemon), "--config", str(conf), "--check-config"], capture_output=True, text=True)
        if chk.returncode != 0:
            raise RuntimeError(f"bimprojd --check-config: {(chk.stderr.strip().splitlines() or ['?'])[-1]}")
        return {"out": str(self.out), "model": str(self.model_path), "plan_dir": str(self.out / "plan"),
                "plan_command": self.plan_command(), "planner_config": str(self.out / "planner.yaml"),
                "daemon_config": str(conf), "key_file": str(keys), "key_id": self.key_id, "lcm_url": self.sc.lcm_url,
                "robot_id": self.robot_id,
                "daemon_log": str(self.dir / "bimprojd.log")}

    def load_plan(self) -> None:
        """The plan's goals and the site map the daemon gets (the planner's, after hidden-face removal):
        ALIGNMENT's surface indices refer to it."""
        import json

        from bimproj import SiteMap

        plan_dir = self.out / "plan"
        plan = json.loads((plan_dir / "plan.json").read_text())
        self.site_map = SiteMap.load(plan_dir / "site.bpmap")
        self.goals = [g["id"] for g in plan.get("goals", [])]
        self.rejected = [{k: o.get(k) for k in ("guid", "name", "ifc_class", "reason")}
                         for o in plan.get("rejected_objects", [])]

    def start(self) -> None:
        """Plan, write the daemon's config, start bimprojd and the publisher (none of it when the
        operator is external: the set-up is someone else's). Raises RuntimeError."""
        if self.operator == "external":
            try:
                self.load_plan()
            except (OSError, ValueError) as e:
                raise RuntimeError(f"--attach: no plan in {self.out / 'plan'} ({e}); run `bimproj plan` first") from None
            return
        self.write_setup()
        r = subprocess.run(self.plan_command(), capture_output=True, text=True, timeout=300)
        (self.out / "plan.log").write_text(r.stdout + r.stderr)
        self.plan_rc = r.returncode
        # A partial plan (docs/plan.md exit 11) is run for the objects it serves; plan.json lists the rest.
        if r.returncode not in (0, EXIT_PARTIAL):
            last = (r.stderr.strip().splitlines() or ["?"])[-1]
            raise RuntimeError(f"bimproj plan failed ({r.returncode}): {last}")
        self.load_plan()
        conf = self.dir / "bimprojd.conf"
        log = (self.dir / "bimprojd.log").open("wb")  # this run's log only
        self.procs.append(subprocess.Popen([str(self.daemon), "--config", str(conf)], stderr=log, stdout=log))
        self.procs.append(self._start_publisher("wb"))

    def _start_publisher(self, mode: str) -> subprocess.Popen[bytes]:
        plog = (self.out / "publish.log").open(mode)
        return subprocess.Popen(
            [str(self.bin / "bimproj"), "publish", str(self.out / "plan"), "--lcm-url", self.sc.lcm_url,
             "--serve", str(int(self.sc.time_limit_s * 2 + 600)), "--period", "2",
             *(["--robot", self.robot_id] if self.robot_id else [])], stdout=plog, stderr=plog)

    def kill_daemon(self) -> None:
        """faults.sigkill: SIGKILL bimprojd, then what its systemd unit does: ExecStopPost
        (`bimprojd --safe-state`: outputs dark, a black frame) and Restart=always (a new daemon on
        the same config and state directory, which resumes the saved alignment and run)."""
        conf = self.dir / "bimprojd.conf"
        self.procs[0].kill()
        self.procs[0].wait()
        with (self.dir / "bimprojd.log").open("ab") as log:
            log.write(b"--- sim: SIGKILL, bimprojd --safe-state, restart ---\n")
            log.flush()
            subprocess.run([str(self.daemon), "--config", str(conf), "--safe-state"], stdout=log, stderr=log, timeout=30)
        log = (self.dir / "bimprojd.log").open("ab")
        self.procs[0] = subprocess.Popen([str(self.daemon), "--config", str(conf)], stderr=log, stdout=log)

    def restart_publisher(self) -> None:
        """faults.publisher_restart: the planning host's publisher killed and started again."""
        if len(self.procs) < 2:
            return
        self.procs[1].kill()
        self.procs[1].wait()
        self.procs[1] = self._start_publisher("ab")

    def stop(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()

    def alive(self) -> str | None:
        """None while bimprojd runs, else why not."""
        if self.procs and self.procs[0].poll() is not None:
            return f"bimprojd exited with status {self.procs[0].returncode} (see {self.dir / 'bimprojd.log'})"
        return None

    # ------------------------------------------------------------------ operator
    def command(self, lc: Any, verb: str, goal: str = "") -> Any:
        cmd = auth.make_command(verb, [], key=self.key, key_id=self.key_id, goal_id=goal, robot_id=self.robot_id)
        lc.publish(self.ch.COMMAND, cmd.encode())
        return cmd

    def on_summary(self, m: Any, projected: set[str]) -> None:
        """RUN_SUMMARY (operator run / external): the daemon's outcome per goal, with the sim's own
        verdict beside it (a goal counts as projected only when the sim also scored a lit frame)."""
        if self.operator == "sim" or self.summary is not None:
            return
        from bimproj import triggers

        self.summary = m
        for g in m.goals:
            name = triggers.GOAL_OUTCOMES.get(g.outcome, "?")
            result = name
            if name == "projected" and g.goal_id not in projected:
                result = "projected, but no lit frame scored"
            self.outcomes[g.goal_id] = {
                "result": result, "daemon_outcome": name, "reason": g.reason, "attempts": g.attempts,
                "arrival_to_light_s": g.arrival_to_light_s if g.lit_utime else None,
                "compute_s": g.compute_s if g.lit_utime else None,
                "relocalize_s": g.relocalize_s if g.lit_utime else None, "render_s": g.render_s if g.lit_utime else None}
        self.over = True

    def on_status(self, lc: Any, m: Any, projected: set[str], sim_s: float) -> None:
        S = msgs.TYPES["status_t"]
        if self.over:
            return
        if self.operator == "external":
            return
        if self.operator == "run":
            # One `run` once the daemon holds the site map and the plan; it does the rest.
            if not self.sent_run and m.site_id and m.plan_id and m.state in (S.STATE_MAPPING, S.STATE_ALIGNED):
                self.run_nonce = int(self.command(lc, "run").nonce)
                self.sent_run, self.sent_at = True, sim_s
            return
        if self.current >= 0:
            g = self.goals[self.current]
            if g not in self.outcomes:
                if m.state == S.STATE_PROJECTING and self.projecting_since is None:
                    self.projecting_since = sim_s
                if g in projected:
                    self.outcomes[g] = {"result": "projected", "t_s": sim_s}
                elif m.state == S.STATE_FAULT:
                    self.outcomes[g] = {"result": "fault", "t_s": sim_s, "last_error": m.last_error}
                elif m.state == S.STATE_ALIGNED and m.goal_id != g and sim_s - self.sent_at > 15:
                    self.outcomes[g] = {"result": "not started", "t_s": sim_s, "last_error": m.last_error}
                elif self.projecting_since is not None and sim_s - self.projecting_since > 15:
                    self.outcomes[g] = {"result": "projecting, but no lit frame scored", "t_s": sim_s}
                elif sim_s - self.sent_at > self.goal_timeout_s:
                    self.outcomes[g] = {"result": f"timeout in state {m.state_name}", "t_s": sim_s,
                                        "last_error": m.last_error}
                else:
                    return
            if not self.sent_stop:
                self.command(lc, "stop")
                self.sent_stop = True
                return
            if m.state not in (S.STATE_ALIGNED, S.STATE_MAPPING, S.STATE_IDLE):
                return
            if self.current + 1 >= len(self.goals):
                self.over = True
                return
        if m.state == S.STATE_ALIGNED and self.current + 1 < len(self.goals):
            self.current += 1
            self.sent_stop, self.sent_at, self.projecting_since = False, sim_s, None
            self.command(lc, "goto", self.goals[self.current])
        elif not self.goals and m.state == S.STATE_ALIGNED:
            self.over = True

    def on_ack(self, m: Any) -> None:
        """COMMAND_ACK: a refused `run` ends the mission (nothing else will happen). Only the answer to
        this operator's own `run` (its nonce) counts: someone else's command refused on this robot's
        channel (a replay, another operator) says nothing about ours."""
        if (self.operator == "run" and m.verb == "run" and m.nonce == self.run_nonce and m.result != m.RESULT_ACCEPTED
                and self.run_refused is None):
            self.run_refused = m.reason
            self.errors.append(f"run refused by bimprojd: {m.reason}")
            self.over = True

    def report(self) -> dict[str, Any]:
        from bimproj import triggers

        return {"daemon": str(self.daemon), "operator": self.operator, "robot_id": self.robot_id, "plan_dir": str(self.out / "plan"),
                "goals": self.goals, "plan_exit": self.plan_rc, "not_served": self.rejected,
                "outcomes": self.outcomes, "daemon_log": str(self.dir / "bimprojd.log"),
                "run_summary": triggers.summary_to_dict(self.summary) if self.summary is not None else None,
                "errors": self.errors}


def reexec_in_netns(argv: list[str]) -> int:
    """Run this same command again inside a fresh network namespace whose only interface is a
    multicast-capable loopback (DESIGN.md §7): nothing the daemon or the sim sends can leave."""
    prelude = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec \"$@\""
    env = {**os.environ, "BIMPROJ_SIM_NETNS": "1"}
    try:
        return subprocess.call(["unshare", "--net", "sh", "-c", prelude, "sh", sys.executable, "-m", "bimproj_sim", *argv],
                               env=env)
    except FileNotFoundError:
        print("bimproj-sim: --daemon needs unshare(1) for its private network namespace", file=sys.stderr)
        return 2
