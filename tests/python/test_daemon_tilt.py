# SPDX-License-Identifier: Apache-2.0
"""bimprojd and the goal's body pitch (docs/plan.md "Tilt"): the real daemon over real LCM in a
private network namespace. The plan goal's pitch goes out in NAV_GOAL (pose and pitch tolerance),
and it is binding: odometry at the goal's position and yaw but level does not arrive, the same
pitched as asked does. A plan asking for a pitch no standing base reaches is refused.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from conftest import SLOWDOWN

HERE = Path(__file__).resolve().parent


def scenario_goal_pitch_is_binding(bin_dir: Path, work: Path) -> None:
    import math

    import _daemon_rig as r

    CH = r.CH

    def odometry(utime: int, x: float, y: float, yaw: float, pitch: float) -> Any:
        m = r.odometry(utime, x, y, yaw)
        cz, sz, cy, sy = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2)
        m.pose.orientation = [cz * cy, -sz * sy, cz * sy, sz * cy]  # Rz(yaw) * Ry(pitch)
        return m

    conf = r.write_setup(work)
    r.write_saved_alignment(work, "lab-1", 10.0, 5.0, math.pi / 2)
    rig = r.Rig(bin_dir, conf, work / "log")
    rig.wait(lambda s: s.state_name == "ALIGNED", what="resumed ALIGNED")
    # First a plan asking for more pitch than any standing base gives: refused whole.
    bad = r.plan("lab-1")
    bad.plan_id, bad.goals[0].pitch = "plan-steep", 1.2
    rej0 = rig.status.msgs_rejected
    rig.send(CH.PLAN, bad)
    s = rig.wait(lambda s: s.msgs_rejected > rej0, what="steep plan rejected")
    assert "pitch" in s.last_error and s.plan_id != "plan-steep", r.describe(s)
    p = r.plan("lab-1")
    p.goals[0].pitch = -0.3  # nose up 17 deg: a target above
    rig.send(CH.PLAN, p)
    rig.wait(lambda s: s.plan_id == "plan-1", what="plan")
    t = 5_000_000
    rig.send(CH.ODOMETRY, odometry(t, 0.0, 0.0, 0.0, 0.0))
    rig.send(CH.COMMAND, r.command("goto", "g1"))
    rig.wait(lambda s: s.state_name == "NAVIGATING", what="NAVIGATING")
    rig.pump(0.2)
    g = rig.nav_goals[-1]
    w, x, y, z = g.pose.orientation
    pitch = math.asin(max(-1.0, min(1.0, -2 * (x * z - w * y))))  # -R[2][0]
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    assert abs(pitch + 0.3) < 1e-9 and abs(yaw + math.pi / 2) < 1e-9, (pitch, yaw)
    assert g.pitch_tolerance == g.yaw_tolerance > 0
    # At the goal's (0, -2) and yaw, level, standing still: not arrived, however long.
    for _ in range(30):
        t += 50_000
        rig.send(CH.ODOMETRY, odometry(t, 0.0, -2.0, -math.pi / 2, 0.0))
        rig.pump(0.02)
    assert rig.status.state_name == "NAVIGATING", r.describe(rig.status)
    # The body pitched as the goal asks (within the tolerance): arrived.
    for _ in range(30):
        t += 50_000
        rig.send(CH.ODOMETRY, odometry(t, 0.0, -2.0, -math.pi / 2, -0.3 + 0.01))
        rig.pump(0.02)
    rig.wait(lambda s: s.state_name == "RELOCALIZING", what="arrival with the pitch")
    assert rig.terminate()[0] == 0


def test_goal_pitch_is_binding(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import test_daemon_tilt as t; "
            f"from pathlib import Path; t.scenario_goal_pitch_is_binding(Path({str(bin_dir)!r}), Path({str(tmp_path)!r}))")
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                       capture_output=True, text=True, timeout=120 * SLOWDOWN, env=dict(os.environ))
    assert r.returncode == 0, f"scenario failed:\n{r.stdout}\n{r.stderr}"
