# SPDX-License-Identifier: Apache-2.0
"""Issue 10's lab targets over five seeds (seed 1 is the shipped lab.yaml, run by test_autonomy.py
and test_sim.py; here seeds 2-5): `bimproj-sim run --operator run` with the real bimprojd, one
signed `run`, and the figures `make demo` prints must hold for each seed — alignment accepted with
no wrong plane and mean plane distance <= 3 cm, matched ratio >= 95 %, re-localisation within the
lab's thresholds, IoU >= 95 % and worst outline error <= 2 mm for each of the three objects. A
seed changes the LiDAR noise, the random map frame, the stop errors and the sway."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import SANITIZED, SLOWDOWN

ROOT = Path(__file__).resolve().parents[2]
# Under the sanitizer one seed: the others run the same code with other noise (statistics, not
# memory safety), and each run takes minutes there.
SEEDS = [2] if SANITIZED else [2, 3, 4, 5]
_runs: dict[int, dict[str, Any]] = {}


@pytest.fixture()
def lab_run(netns: str, bin_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Callable[[int], dict[str, Any]]:
    """report.json of the lab with a seed, run once per seed for both tests below."""

    def run(seed: int) -> dict[str, Any]:
        if seed not in _runs:
            d = tmp_path_factory.mktemp(f"lab_seed{seed}")
            sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
            sc.update(seed=seed, time_scale=0, time_limit_s=120)  # as fast as the host allows; lockstep: deterministic
            p = d / "lab.yaml"
            p.write_text(yaml.safe_dump(sc))
            cmd = netns + f"{bin_dir / 'bimproj-sim'} run {p} --out {d / 'o'} --daemon {bin_dir / 'bimprojd'} --operator run"
            r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True,
                               timeout=400 * SLOWDOWN)
            rep = json.loads((d / "o" / "report.json").read_text())
            assert r.returncode == 0 and rep["result"] == "ok", (r.returncode, rep["errors"], r.stderr[-2000:])
            _runs[seed] = rep
        return _runs[seed]

    return run


@pytest.mark.parametrize("seed", SEEDS)
def test_lab_targets_hold_for_the_seed(seed: int, lab_run: Any) -> None:
    rep = lab_run(seed)
    assert rep["thresholds"]["passed"], rep["thresholds"]["failed"]
    a = rep["alignment"]
    assert a["accepted"] and a["dist_mean_m"] <= 0.03 and a["matched_wrong"] == 0 and a["matched"] == a["matchable"], a
    assert rep["mission"]["run_summary"]["outcome_name"] == "complete", rep["mission"]["run_summary"]
    best: dict[str, dict[str, Any]] = {}
    for x in rep["projection"]:
        if x["name"] not in best or x["iou"] > best[x["name"]]["iou"]:
            best[x["name"]] = x
    assert set(best) == {"Socket 1", "Socket 2", "Grille"}, best
    for name, x in best.items():
        assert x["iou"] >= 0.95 and x["max_outline_err_mm"] <= 2.0, (name, x)


# Seed 5 was 8 of 9 (a corner sliver across the door jamb, 22 deg off the wall, on no BIM
# surface); the segmentation now drops slivers its larger neighbours explain.
@pytest.mark.parametrize("seed", SEEDS)
def test_lab_matched_ratio_is_95_percent_for_the_seed(seed: int, lab_run: Any) -> None:
    a = lab_run(seed)["alignment"]
    assert a["ratio"] >= 0.95, (a["matched"], a["detected"], a["matchable"])
