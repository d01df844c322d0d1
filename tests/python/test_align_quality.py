# SPDX-License-Identifier: Apache-2.0
"""Alignment honesty on realistic scans (issue #5 follow-up): a few fast, seeded runs of the
harness in tests/bench/align_quality.py (the sim's OS1-32 model ray-cast on the lab site map
from labmodel -> sitemap_build, drifting odometry, random T_bim_map) and the sparse single
sweep that the S margin alone got confidently wrong. The full table: tests/bench/bench_align_quality.py."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bimproj.errors import NotFiniteError, OutOfRangeError
from bimproj.perception import Alignment, LocalMap, Outcome, PlaneSet

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "bench"))
sys.path.insert(0, str(HERE))

import _room_synth as rs  # noqa: E402
import align_quality as aq  # noqa: E402


@pytest.fixture(scope="module")
def lab() -> aq.Lab:
    return aq.build_lab()


def test_lab_single_and_few_sweeps_align_to_table1_targets(lab: aq.Lab) -> None:
    for seed in (3, 4):
        for a in aq.run_case(lab, aq.POSES["corner-ne"], seed, (1, 5)):
            assert a.outcome == "ALIGNED", (seed, a.sweeps, a.reason)
            assert a.err_m < 0.05 and a.err_deg < 0.5, (a.err_m, a.err_deg)
            assert a.matched_ratio >= 0.95 and a.dist_mean_m <= 0.03, (a.matched_ratio, a.dist_mean_m)
            # the truth's contradicted area is small; the 180-degree twin was refuted by the openings
            assert a.conflict_m2 < 0.5 and a.runner_up_conflict_m2 - a.conflict_m2 >= 0.5, a


def test_bare_symmetric_box_is_never_claimed() -> None:
    box = aq.build_symmetric_box()
    for seed in (5, 6):
        for a in aq.run_case(box, aq.POSES["centre"], seed, (1, 5)):
            assert a.outcome == "AMBIGUOUS", (seed, a.sweeps, a.outcome, a.reason)


def test_furniture_does_not_refuse_the_lab() -> None:
    lab = aq.build_lab(clutter=True)
    for a in aq.run_case(lab, aq.POSES["near-door"], 7, (1, 5), sigma=0.02, dropout=0.05):
        assert a.outcome == "ALIGNED", (a.sweeps, a.reason)
        assert a.err_m < 0.05 and a.err_deg < 0.5


def _sparse_sweep(truth_seed: int, seed: int) -> tuple[PlaneSet, Any, Any]:
    """The daemon test's sparse case: one 15k-point sweep sampled on the synthetic lab room."""
    room = rs.lab_room()
    sm = rs.site_map([room])
    r0 = np.random.default_rng(truth_seed)
    T_bim_map = rs.pose(room.origin[0] + r0.uniform(-20, 20), room.origin[1] + r0.uniform(-20, 20),
                        r0.uniform(-0.5, 0.5), r0.uniform(-math.pi, math.pi))
    rng = np.random.default_rng(seed)
    pts_bim = rs.surface_points(sm, 400.0, rng, None)
    T_base_lidar = rs.pose(0.1, 0.0, 0.45, 0.05)
    T_bim_base = rs.pose(*room.to_bim(room.length * 0.4, room.width * 0.5, 0.0)[:2], room.floor_z, room.yaw + 0.4)
    lm = LocalMap(voxel_size=0.05)
    lm.set_extrinsics(T_base_lidar)
    T_map_base = np.linalg.inv(T_bim_map) @ T_bim_base
    lm.add_odometry(1_000_000, T_map_base)
    lm.add_scan(1_000_000, rs.sweep(pts_bim, T_bim_base @ T_base_lidar, 15000, 0.02, rng))
    ps = PlaneSet()
    ps.segment_local_map(lm)
    return ps, sm, T_bim_map


def test_sparse_single_sweep_is_right_or_not_claimed() -> None:
    ps, sm, truth = _sparse_sweep(21, 22)
    # Deciding on S and its margin alone (verify = 0, the paper's rule) this exact sweep gives a
    # confident 180-degree-wrong pose: the case the verification exists for.
    old = Alignment(verify=0).run(ps, sm)
    assert old.aligned
    d, ang = rs.transform_error(old.T_bim_map, truth)
    assert math.degrees(ang) > 170, (d, math.degrees(ang))
    for ts in (21, 101, 102, 103, 104):
        ps, sm, truth = _sparse_sweep(ts, ts + 1)
        r = Alignment().run(ps, sm)
        if r.aligned:
            d, ang = rs.transform_error(r.T_bim_map, truth)
            assert d < 0.05 and ang < math.radians(0.5), (ts, d, math.degrees(ang))
            assert r.metrics["runner_up_conflict"] - r.metrics["conflict"] >= 0.5
        else:
            assert r.outcome in (Outcome.AMBIGUOUS, Outcome.REFUSED, Outcome.INSUFFICIENT), r.outcome


@pytest.mark.parametrize("name,value,error", [
    ("verify", 2.0, OutOfRangeError), ("verify_distance", 0.0, OutOfRangeError), ("min_support", 1.5, OutOfRangeError),
    ("ambiguity_ratio", -0.1, OutOfRangeError), ("verify_full", 1.0, OutOfRangeError),
    ("verify", float("nan"), NotFiniteError), ("verify_edge", float("inf"), NotFiniteError),
])
def test_verification_settings_reject_bad_values(name: str, value: float, error: type[Exception]) -> None:
    al = Alignment()
    before = al.get_param(name)
    with pytest.raises(error):
        al.set_param(name, value)
    assert al.get_param(name) == before
