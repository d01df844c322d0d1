# SPDX-License-Identifier: Apache-2.0
"""BIM-SLAM alignment in the real bimprojd (issue #5 item 5): each scenario in _align_rig.py
runs the daemon and an LCM client inside one private network namespace, so no packet can
leave the machine. The scenario's stdout (timings) is shown with `pytest -s` / -rP."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import SLOWDOWN

HERE = Path(__file__).resolve().parent

SCENARIOS = [
    "lab_aligns",
    "symmetric_room_is_ambiguous",
    "different_building_is_refused",
    "aligns_automatically",
    "bad_input",
    "sparse_map_right_or_not_claimed",
    "coverage_in_status",
    "zone_resolves_stacked_storeys",
    "hint_resolves_symmetric_room",
    "explores_to_coverage",
    "disambiguates_or_stops",
    "claim_guard_standing_still",
]


@pytest.mark.parametrize("name", SCENARIOS)
def test_daemon_align(name: str, netns: str, bin_dir: Path, tmp_path: Path) -> None:
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _align_rig as r; "
            f"from pathlib import Path; r.scenario_{name}(Path({str(bin_dir)!r}), Path({str(tmp_path)!r}))")
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                       capture_output=True, text=True, timeout=120 * SLOWDOWN)
    print(r.stdout)
    assert r.returncode == 0, f"scenario {name} failed:\n{r.stdout}\n{r.stderr}"
