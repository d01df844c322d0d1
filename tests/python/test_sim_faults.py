# SPDX-License-Identifier: Apache-2.0
"""The sim's fault injection and lit-frame audit (sim/bimproj_sim/faults.py, sim/README.md
"Faults"): the scenario block is validated in one line, each fault does what it says with the
run's seed, and the audit counts exactly the frames that break an invariant. The process-level
run (lab_faults.yaml against bimprojd) is `make scenarios` / test_sim_faults_process below."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "sim"))

from bimproj_sim import faults, scenario  # noqa: E402


class Bad(ValueError):
    pass


@pytest.mark.parametrize("raw,needle", [
    ([1], "faults: expected a mapping"),
    ({"scan_los": 0.3}, "faults: unknown key(s) scan_los"),
    ({"scan_loss": 0.95}, "faults.scan_loss: expected a share in [0, 0.9]"),
    ({"reorder": True}, "faults.reorder: expected a share"),
    ({"odometry_gaps": {"every_s": 5}}, "faults.odometry_gaps: expected {every_s: x, length_s: y}"),
    ({"odometry_gaps": {"every_s": 5, "length_s": 6}}, "length_s must be shorter than every_s"),
    ({"odometry_jumps": {"every_s": 5, "m": float("nan")}}, "faults.odometry_jumps.m: expected a number"),
    ({"clock_back": {"at_s": 5, "by_s": 0}}, "faults.clock_back.by_s: expected a number in (0, 60]"),
    ({"push": {"after_lit_s": 1}}, "faults.push: expected {m: x, after_lit_s: y}"),
    ({"push": {"m": 3}}, "faults.push.m: expected a number in (0, 2]"),
    ({"misplaced_mm": -1}, "faults.misplaced_mm: expected a number in [0, 1000]"),
    ({"truncated_plan_at_s": "soon"}, "faults.truncated_plan_at_s: expected a number in [0, 3600]"),
    ({"sigkill": {"count": 0}}, "faults.sigkill.count: expected an integer 1-500"),
    ({"sigkill": {"count": 5, "gap_s": [0.1, 2]}}, "faults.sigkill.gap_s: expected [min, max] seconds"),
    ({"sigkill": {"every_s": 5}}, "faults.sigkill: expected {count: n, from_s: t, gap_s: [min, max]}"),
])
def test_bad_faults_are_one_line(raw: object, needle: str) -> None:
    with pytest.raises(Bad) as e:
        faults.parse(raw, Bad)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_message_faults_need_lockstep_off(tmp_path: Path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text("model: {generate: lab}\nfaults: {scan_loss: 0.3}\n")
    with pytest.raises(scenario.ScenarioError, match="need daemon: {lockstep: false}"):
        scenario.load(p)
    p.write_text("model: {generate: lab}\nfaults: {push: {m: 0.5}}\n")  # a push works in lockstep
    assert scenario.load(p).faults.push_m == 0.5
    p.write_text("model: {generate: lab}\ndaemon: {lockstep: false, operator: drive}\n")
    with pytest.raises(scenario.ScenarioError, match="daemon.operator: expected sim or run"):
        scenario.load(p)
    sc = scenario.load(ROOT / "config" / "scenarios" / "lab_faults.yaml")
    assert sc.operator == "run" and not sc.lockstep and sc.faults.scan_loss == 0.3 and sc.faults.any
    assert sc.faults.truncated_plan_at_s == 20 and sc.faults.publisher_restart_at_s == 30


def test_injector_does_what_each_fault_says() -> None:
    f = faults.parse({"scan_loss": 0.3, "nan_points": 0.1, "duplicate": 0.2, "reorder": 0.2,
                      "odometry_gaps": {"every_s": 10, "length_s": 1}, "odometry_jumps": {"every_s": 5, "m": 0.3},
                      "clock_back": {"at_s": 20, "by_s": 2}}, Bad)
    inj = faults.Injector(f, np.random.default_rng(3))
    lost = sum(inj.drop_scan() for _ in range(2000))
    assert 0.25 < lost / 2000 < 0.35 and inj.injected["scans_lost"] == lost
    pts = np.zeros((10_000, 3), np.float32)
    bad = ~np.isfinite(inj.spoil_points(pts)).all(axis=1)
    assert 0.08 < bad.mean() < 0.12 and np.isfinite(pts).all()  # a copy: the sweep itself is kept
    # Gaps: [10, 11) s, [20, 21) s, ...; none before the first period.
    assert [inj.odometry_gap(s) for s in (0.5, 9.9, 10.2, 10.9, 11.1, 20.5)] == [False, False, True, True, False, True]
    # Jumps: 0.3 m each, every 5 s, accumulated into the reported pose only.
    T = np.eye(4)
    assert np.allclose(inj.odometry_pose(T, 1.0), T)
    J1 = inj.odometry_pose(T, 5.0)
    assert math.isclose(np.linalg.norm(J1[:3, 3]), 0.3, rel_tol=1e-9)
    assert np.allclose(inj.odometry_pose(T, 6.0), J1) and inj.injected["odometry_jumps"] == 1
    # The clock steps back once, at 20 s, and runs on from there.
    assert inj.clock(1_000_000, 19.9) == 1_000_000
    assert inj.clock(1_000_000, 20.0) == -1_000_000 and inj.clock(3_000_000, 22.0) == 1_000_000
    assert inj.injected["clock_back"] == 1
    # Duplicate / reorder: every message still goes out, some twice, some after their successor.
    sent: list[bytes] = []
    for k in range(1000):
        inj.send(lambda _c, d: sent.append(d), "C", k.to_bytes(2, "big"))
    order = [int.from_bytes(d, "big") for d in sent]
    assert set(order) >= set(range(999)) and len(order) > 1000
    assert inj.injected["duplicated"] > 100 and inj.injected["reordered"] > 100
    assert any(b < a for a, b in zip(order, order[1:], strict=False))


def test_audit_counts_each_broken_invariant() -> None:
    a = faults.FrameAudit(faults.Faults())
    a.check("g1", 0.05, 0.001, 1.0, 10.0, 9.95)   # fine
    a.check("g1", 0.65, 0.001, 1.0, 11.0, 10.35)  # stale (0.5 s + 0.1 s hand-over)
    a.check("g1", 0.05, 0.05, 1.0, 12.0, 11.95)   # robot moving
    a.check("g2", 0.05, 0.0, 303.0, 13.0, 12.95)  # light 30 cm off
    r = a.report({"pushes": 1})
    assert (r["lit_frames"], r["stale_pose_frames"], r["moving_lit_frames"], r["misplaced_lit_frames"]) == (4, 1, 1, 1)
    assert r["worst_lit_error_mm"] == 303.0 and r["worst_lit_age_s"] == 0.65 and len(r["examples"]) == 3
    assert "light 303.0 mm off at the items" in r["examples"][2] and r["injected"] == {"pushes": 1}
