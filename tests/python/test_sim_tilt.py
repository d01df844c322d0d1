# SPDX-License-Identifier: Apache-2.0
"""The whole loop with a pitched stand (docs/plan.md "Tilt"): config/scenarios/lab_ceiling_light.yaml
with the real bimprojd — the planner serves the ceiling light only by pitching the body (a level
plan of the same scenario leaves it "too oblique"), the daemon sends the pitch in NAV_GOAL and
arrives only once the sim's robot holds it, re-localises the pitched stand on its static scan and
renders at that T_bim_projector; the sim films the light on the true ceiling and scores it."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import SLOWDOWN

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "sim"))


def test_ceiling_light_is_lit_from_a_pitched_stand(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab_ceiling_light.yaml").read_text())
    sc.update(time_scale=0, time_limit_s=120)  # as fast as the host allows; lockstep: deterministic
    p = tmp_path / "sc.yaml"
    p.write_text(yaml.safe_dump(sc))
    cmd = netns + f"{bin_dir / 'bimproj-sim'} run {p} --out {tmp_path / 'o'} --daemon {bin_dir / 'bimprojd'}"
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=600 * SLOWDOWN)
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    assert r.returncode == 0 and rep["result"] == "ok", (r.returncode, rep["errors"], r.stderr[-2000:])
    assert rep["thresholds"]["passed"], rep["thresholds"]["failed"]
    plan = json.loads((tmp_path / "o" / "plan" / "plan.json").read_text())
    light = next(i for i in plan["items"] if i["name"] == "Ceiling light")
    assert [b["label"] for b in light["bases"]] == ["ceiling"]
    goal = next(g for g in plan["goals"] if g["id"] == light["goal_id"])
    assert -math.radians(20) - 1e-9 <= goal["pitch"] < -math.radians(1), goal["pitch"]  # nose up
    scored = [x for x in rep["projection"] if x["guid"] == light["guid"]]
    assert scored and all(x["goal"] == goal["id"] and x["iou"] >= 0.95 and x["max_outline_err_mm"] <= 2.0
                          for x in scored), scored
    # The robot stood at that pitch (truth), and the daemon's re-localised pose measured it.
    acc = [e for e in rep["relocalization"] if e["goal"] == goal["id"] and e.get("accepted")]
    assert acc, rep["relocalization"]
    truth = json.loads((tmp_path / "o" / "truth.json").read_text())
    stands = [x for x in truth["relocalization"] if x["goal"] == goal["id"]]
    assert stands
    for x in stands:
        for key in ("T_bim_base", "T_bim_base_daemon"):
            pitch = math.asin(-x[key][2][0])  # R = Rz(yaw) Ry(pitch) (+ the standing sway, 0.3 deg)
            assert abs(pitch - goal["pitch"]) < math.radians(0.5), (key, math.degrees(pitch))


def test_sim_robot_pitches_at_the_goal_and_walks_level() -> None:
    """The legged base reaches the goal's position and yaw, then pitches its body (rate-limited,
    reporting the pitch rate); the goal is reached only at the pitch; it levels before walking on."""
    import numpy as np
    from bimproj import simcore, transform
    from bimproj_sim.robot import Robot, T_pitch

    rob = Robot(1.0, 1.0, 0.0, 0.6, math.radians(60), 0.0, 0.0, 0, 0, 1, np.random.default_rng(1))
    odo = simcore.Odometry(transform.from_xyz_rpy([1.0, 1.0, 0], [0, 0, 0]), 0.0, 0.0)
    T_map = rob.T_bim_base(0)

    def drive(steps: int) -> list[float]:
        nonlocal T_map
        T_prev, rates = rob.T_bim_base(0), []
        for _ in range(steps):
            rob.step(0.01, (T_map[0, 3], T_map[1, 3], math.atan2(T_map[1, 0], T_map[0, 0])))
            rates.append(rob.pitch_rate)
            T_cur = rob.T_bim_base(0)
            T_map = odo.update(T_prev, T_cur)
            T_prev = T_cur
            if rob.goal is not None and rob.goal.reached:
                break
        return rates

    assert rob.set_goal("g1", 2.0, 1.0, 0.0, np.eye(4), None, pitch=-0.3)
    rates = drive(2000)
    assert rob.goal.reached and abs(rob.pitch + 0.3) <= math.radians(0.05)
    # the odometry pose carries the pitch: the base pitched about its own y axis
    assert abs(T_pitch(T_map) + 0.3) <= math.radians(0.05) and abs(T_pitch(rob.T_bim_base(0)) + 0.3) < 1e-9
    assert min(rates) == pytest.approx(-rob.max_pitch_rate) and max(abs(r) for r in rates) <= rob.max_pitch_rate + 1e-9
    # not reached while still pitching: it needed >= 0.3 rad / 20 deg/s of steps at the goal
    assert sum(1 for r in rates if r != 0) >= int(0.3 / rob.max_pitch_rate / 0.01)
    # next goal: level first (no walking while pitched), then walk, then its own pitch (0)
    x0 = rob.x
    assert rob.set_goal("g2", 3.0, 1.0, 0.0, np.eye(4), None)
    drive(int(0.3 / rob.max_pitch_rate / 0.01) - 2)
    assert rob.x == x0 and rob.pitch < 0  # still levelling, not moved
    drive(3000)
    assert rob.goal.reached and abs(rob.pitch) <= rob.pitch_tol and abs(rob.x - 3.0) <= 0.011
