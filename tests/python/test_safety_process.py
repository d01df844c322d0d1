# SPDX-License-Identifier: Apache-2.0
"""The projector's safety rules as process tests (DESIGN.md §5, §7.2; issues #9 and #10): the real
bimprojd over real LCM in a private network namespace, its real gpiod back end over the libgpiod
test double (tests/gpio_double/), one tour of the state machine (_safety_rig.py) shared by every
test here. The tour asserts as it goes; these tests judge what it recorded: every transition
seen on STATUS, and the time from each darkening event to the first black frame. A second
fixture runs the real bimproj-sim as the robot and judges every frame it saw lit."""

from __future__ import annotations

import json
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from conftest import BUILD, ROOT, SLOWDOWN

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import _safety_rig as sr  # noqa: E402

DOUBLE = BUILD / "lib" / "libbimproj_gpiod_double.so"


@pytest.fixture(scope="module")
def tour(netns: str, bin_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    assert DOUBLE.is_file(), f"build first: {DOUBLE} missing"
    work = tmp_path_factory.mktemp("safety")
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _safety_rig as r; from pathlib import Path; "
            f"r.scenario_tour(Path({str(bin_dir)!r}), Path({str(work)!r}), Path({str(DOUBLE)!r}))")
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                       capture_output=True, text=True, timeout=300 * SLOWDOWN, env=dict(os.environ))
    p = work / "results.json"
    res = json.loads(p.read_text()) if p.exists() else {}
    res["rc"], res["out"], res["err"] = r.returncode, r.stdout, r.stderr
    return res


def test_tour_passes_every_step(tour: dict[str, Any]) -> None:
    assert tour["rc"] == 0, f"{tour['out']}\n{tour['err'][-6000:]}"
    print(f"tour {tour['wall_s']:.1f} s; event to first black frame, medians [ms]: {tour['latency_median_ms']}; "
          f"SIGKILL to --safe-state done {tour['sigkill_to_safe_state_s']:.2f} s")


def _seen(tour: dict[str, Any]) -> set[tuple[str, str]]:
    return {(a, b) for life in tour.get("lifetimes", []) for a, b in zip(life["states"], life["states"][1:], strict=False)}


def test_every_transition_is_seen_on_status(tour: dict[str, Any]) -> None:
    missing = set(sr.TRANSITIONS) - _seen(tour)
    assert not missing, f"transitions never seen on STATUS: {sorted(missing)}"


def test_every_transition_the_daemon_made_is_listed(tour: dict[str, Any]) -> None:
    logged = {(a, b) for life in tour["lifetimes"] for a, b, _why in life["logged"]}
    assert logged, "no transitions in the daemon's logs"
    unlisted = logged - set(sr.TRANSITIONS) - set(sr.UNREACHABLE)
    assert not unlisted, f"transitions the daemon made that TRANSITIONS does not list: {sorted(unlisted)}"
    # ... and STATUS showed no pair the daemon did not make (no state skipped on the bus).
    assert _seen(tour) <= set(sr.TRANSITIONS) | {(a, b) for a, b in logged}, sorted(_seen(tour) - logged)


def test_the_transition_list_covers_every_state() -> None:
    from bimproj import msgs

    wire = {k[len("STATE_"):] for k in dir(msgs.TYPES["status_t"]) if k.startswith("STATE_")}
    src = (ROOT / "daemon" / "src" / "state.cpp").read_text()
    named = set(re.findall(r'case State::k\w+: return "(\w+)";', src))
    listed = {s for pair in list(sr.TRANSITIONS) + list(sr.UNREACHABLE) for s in pair} - {"START"}
    assert wire == named == listed, (wire, named, listed)
    # Every state is entered and left by some transition the tour takes.
    assert {b for _, b in sr.TRANSITIONS} == listed == {a for a, _ in sr.TRANSITIONS} - {"START"}, sorted(sr.TRANSITIONS)


@pytest.mark.parametrize("event", ["interlock", "interlock_power_line", "interlock_blank_line", "stale_pose", "motion",
                                   "blank_command", "navigating", "relocalize_command", "alignment_dropped", "sigterm"])
def test_black_within_one_frame_period(tour: dict[str, Any], event: str) -> None:
    """The median of each event's samples within one frame period (display.frame_rate_hz) plus the
    bus tolerance; every sample within the load allowance, and black on the daemon's next frame
    (at most one lit frame after the event, the one on its way when it arrived)."""
    lat = tour.get("latency_s", {}).get(event)
    assert lat, f"{event}: not measured"
    limit = tour["frame_period_s"] + tour["bus_tolerance_s"]
    lit = tour["lit_frames_after_event"].get(event)
    print(f"{event}: median {statistics.median(lat) * 1e3:.1f} ms, max {max(lat) * 1e3:.1f} ms of {len(lat)} "
          f"(limit {limit * 1e3:.0f} ms = frame period + bus tolerance); lit frames after the event: {lit}")
    assert statistics.median(lat) <= limit, lat
    assert max(lat) <= tour["frame_period_s"] + tour["load_allowance_s"], lat
    if lit is not None:
        assert max(lit) <= 1, lit


@pytest.mark.parametrize("check", ["interlock_power_off", "interlock_blank_asserted", "interlock_status",
                                   "dark_while_interlock_open", "dark_after_close_while_stale", "power_back_after_close",
                                   "lit_again_when_rules_hold", "dark_while_navigating", "stale_status", "dark_while_moving",
                                   "failed_reloc_dark", "sigterm_last_frame_black", "sigterm_gpio_dark",
                                   "safe_state_gpio_dark", "safe_state_black_frame", "resumed_without_a_person",
                                   "dark_after_restart", "lit_only_after_fresh_reloc"])
def test_safety_check(tour: dict[str, Any], check: str) -> None:
    assert tour.get("checks", {}).get(check) is True, f"{check}: {'failed' if check in tour.get('checks', {}) else 'not reached'}"


@pytest.fixture(scope="module")
def sim_run(netns: str, bin_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    assert DOUBLE.is_file(), f"build first: {DOUBLE} missing"
    work = tmp_path_factory.mktemp("safety-sim")
    scenario = ROOT / "config" / "scenarios" / "symmetric_room.yaml"  # two stands, a generated model: ~1.5 min
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _safety_rig as r; from pathlib import Path; "
            f"r.scenario_sim_run(Path({str(bin_dir)!r}), Path({str(work)!r}), Path({str(DOUBLE)!r}), Path({str(scenario)!r}))")
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                       capture_output=True, text=True, timeout=600 * SLOWDOWN, env=dict(os.environ))
    p = work / "sim_results.json"
    res = json.loads(p.read_text()) if p.exists() else {}
    res["rc"], res["out"], res["err"] = r.returncode, r.stdout, r.stderr
    return res


def test_with_the_real_sim_lit_only_when_projecting_and_stationary(sim_run: dict[str, Any]) -> None:
    """bimproj-sim as the robot (lockstep), `bimproj run` as the operator: every lit frame while
    PROJECTING and for a pose the sim reported stationary, dark while navigating; the lines dark after."""
    assert sim_run["rc"] == 0, f"{sim_run['out']}\n{sim_run['err'][-6000:]}"
    print(f"sim run {sim_run['wall_s']:.0f} s: {sim_run['lit_frames']} lit and {sim_run['dark_frames']} black frames, "
          f"states {sim_run['states']}")
    assert not sim_run["violations"] and sim_run["gpio_dark_at_end"]


def test_with_the_real_sim_every_transition_is_listed(sim_run: dict[str, Any]) -> None:
    logged = {(a, b) for a, b, why in sim_run.get("logged", []) if why != "resumed from saved state"}
    assert logged, "no transitions in the daemon's log"
    assert logged <= set(sr.TRANSITIONS), sorted(logged - set(sr.TRANSITIONS))
