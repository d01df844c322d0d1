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
from pathlib import Path

import yaml
from conftest import SLOWDOWN

ROOT = Path(__file__).resolve().parents[2]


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
