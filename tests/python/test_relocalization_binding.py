# SPDX-License-Identifier: Apache-2.0
"""The Python binding of re-localisation (bimproj.relocalization over bimproj_relocalizer_*):
argument checks, the result's shape, and one known-truth run in a box room ray-cast with the
sim's OS1-32 model. The accuracy targets of
issue #8 are the library's tests; the comparison with peers is tests/bench/bench_relocalization.py."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from bimproj.errors import InvalidArgumentError, NotFoundError, StateError

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "bench"))

import align_quality as aq  # noqa: E402
from bimproj.relocalization import METRIC_NAMES, Relocalizer  # noqa: E402
from bimproj.relocalization import RelocOutcome as Outcome  # noqa: E402


def _scan(lab: aq.Lab, T_bim_base: np.ndarray, sweeps: int = 3) -> np.ndarray:
    from bimproj.simcore import Lidar

    T_bl = aq.pose(0.1, 0.0, 0.45, 0.0)
    li = Lidar("os1-32", range_noise_m=0.015, dropout=0.01)
    pts = [li.scan(lab.caster, T_bim_base @ T_bl, seed=k).points.astype(np.float64) @ T_bl[:3, :3].T + T_bl[:3, 3]
           for k in range(sweeps)]
    return np.concatenate(pts).astype(np.float32)


@pytest.fixture(scope="module")
def box() -> aq.Lab:
    return aq.build_symmetric_box(size=(7.0, 5.0, 3.0), origin=(12.0, -4.0, 1.5))


def test_arguments_and_state(box: aq.Lab) -> None:
    rl = Relocalizer(levels=3)
    assert rl.get_param("levels") == 3
    with pytest.raises(NotFoundError):
        rl.set_param("no_such_setting", 1.0)
    with pytest.raises(StateError):  # no site map yet
        rl.run(np.zeros((10, 3), np.float32), np.eye(4))
    rl.set_site_map(box.site_map)
    with pytest.raises(InvalidArgumentError):
        rl.run(np.zeros((10, 2), np.float32), np.eye(4))
    with pytest.raises(InvalidArgumentError):
        rl.run(np.zeros((10, 3), np.float32), np.eye(3))


def test_empty_and_nan_scans_give_no_pose(box: aq.Lab) -> None:
    rl = Relocalizer()
    rl.set_site_map(box.site_map)
    T = aq.pose(15.0, -1.5, 1.5, 0.2)
    for pts in (np.zeros((0, 3), np.float32), np.full((500, 3), np.nan, np.float32)):
        r = rl.run(pts, T)
        assert r.outcome == Outcome.NO_DATA and r.reason and not r.ok


def test_known_truth_run_reports_pose_covariance_and_metrics(box: aq.Lab) -> None:
    T_true = aq.pose(15.0, -1.5, 1.5, 0.2)
    pts = _scan(box, T_true)
    prior = T_true.copy()
    prior[:3, 3] += [0.12, -0.08, 0.03]
    c, s = math.cos(math.radians(2.0)), math.sin(math.radians(2.0))
    prior[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ prior[:3, :3]
    rl = Relocalizer()
    rl.set_site_map(box.site_map)
    r = rl.run(pts, prior)
    assert r.ok, r.reason
    assert r.T_bim_base is not None
    assert np.linalg.norm(r.T_bim_base[:3, 3] - T_true[:3, 3]) < 0.005
    cosang = (np.trace(T_true[:3, :3].T @ r.T_bim_base[:3, :3]) - 1) / 2
    assert math.degrees(math.acos(min(1.0, cosang))) < 0.1
    assert r.covariance.shape == (6, 6) and np.allclose(r.covariance, r.covariance.T)
    assert r.eigenvalues.shape == (6,) and np.all(np.diff(r.eigenvalues) >= 0)
    assert set(r.metrics) == set(METRIC_NAMES) and r.metrics["points_in"] == len(pts)
    assert 0 < r.metrics["inliers"] <= r.metrics["points_used"] <= r.metrics["points_in"]
    assert r.degenerate == ()  # six walls, floor and ceiling: every direction constrained
    assert all(0 <= sr.surface_index < len(box.site_map) for sr in r.surfaces)
