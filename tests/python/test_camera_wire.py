# SPDX-License-Identifier: Apache-2.0
"""bimprojd's closed-loop camera check, wired (issue #9 item 5, docs/camera-check.md): the lab
scenario with the real daemon, its `camera.backend lcm` fed by the sim's camera filming the
daemon's own lit frames. The sim records every LAYOUT_CHECK in report.json (layout_checks).

The check camera rides on the projector head, so it sees errors between projector and camera
(lens, mount, renderer, display), not an error of the whole head. The injected error here is
therefore one of the projector's mount alone: the daemon believes T_base_projector 5 mm / 0.2 deg
off the sim's truth while its belief of where the CAMERA is stays true."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from bimproj import transform
from conftest import SLOWDOWN

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "sim"))

from bimproj_sim import scenario  # noqa: E402
from bimproj_sim.mission import xyz_rpy  # noqa: E402

LAB_GUIDS = 3  # two sockets and a grille (config/scenarios/lab.yaml)
# The sockets are 20 camera pixels across at 3-4 m with a centre cross through them: a profile of
# libcore's default +-12 px across one edge reaches the cross's parallel arm and the opposite edge
# (two lines: rejected), and Socket 1 came out "not found" (8 px: 8 of 28 samples found). At 6 px
# every lab item is found; an error of more than about 4 px (14 mm here) would not be.
CHECK = {"camera.backend": "lcm", "check.search_px": "6"}


def _run_lab(tmp_path: Path, bin_dir: Path, netns: str, daemon_config: dict[str, Any],
             operator: str = "") -> tuple[dict, str]:
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
    sc.update(time_scale=0, time_limit_s=60)
    sc["daemon"]["config"].update(daemon_config)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sc))
    cmd = netns + f"{bin_dir / 'bimproj-sim'} run {tmp_path / 's.yaml'} --out {tmp_path / 'o'} --daemon {bin_dir / 'bimprojd'}"
    if operator:
        cmd += f" --operator {operator}"
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=300 * SLOWDOWN)
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    log = (tmp_path / "o" / "daemon" / "bimprojd.log").read_text(errors="replace")
    assert r.returncode == 0 and rep["result"] == "ok", (r.returncode, rep["errors"], r.stderr[-2000:], log[-3000:])
    assert all(o["result"] == "projected" for o in rep["mission"]["outcomes"].values()), rep["mission"]
    return rep, log


def _first_checks(rep: dict) -> list[dict]:
    """The first LAYOUT_CHECK of every goal (later ones may see items the first one blanked)."""
    return [checks[0] for _g, checks in sorted(rep["layout_checks"].items())]


def test_lab_check_passes_every_item_with_the_true_mounts(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    rep, log = _run_lab(tmp_path, bin_dir, netns, CHECK)
    goals = set(rep["mission"]["outcomes"])
    assert set(rep["layout_checks"]) == goals, (rep["layout_checks"].keys(), goals)
    seen = set()
    for c in _first_checks(rep):
        assert c["failed"] == 0 and c["not_found"] == 0 and c["passed"] == len(c["items"]) >= 1, c
        assert 0 <= c["worst_error_mm"] < c["threshold_mm"] == 2.0, c
        for it in c["items"]:
            assert it["outcome"] == "passed" and it["measured"] and not it["blanked"], it
            assert it["max_error_mm"] < 2.0 and math.hypot(*it["offset_mm"]) < 1.0, it
            seen.add(it["guid"])
    assert len(seen) == LAB_GUIDS, seen
    # STATUS keeps the worst error of a check of the goal being served (while it is, so a goal the
    # run left before its check ended has none).
    for g, w in rep["status_check_worst_mm"].items():
        assert w in [c["worst_error_mm"] for c in rep["layout_checks"][g]], (g, w, rep["layout_checks"][g])
    assert not re.search(r"camera check at \S+ blanked", log) and "camera check #1 " in log, log[-3000:]


def _expected_offsets_mm(plan: dict, guid: str, k: int, P_frame: np.ndarray, P_light: np.ndarray,
                         u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Where the frame rendered for P_frame lands when cast from P_light, minus the outline, as the
    mean displacement of its vertices along the surface axes u, v [mm] (a rigid 2-D motion about its
    centroid: the check's offset)."""
    it = next(i for i in plan["items"] if i["guid"] == guid)
    o = it["outlines"][k]
    pl = next(b["plane"] for b in it["bases"] if b["guid"] == o["base_guid"])
    n, d = np.asarray(pl["normal"], float), float(pl["offset"])
    V = np.asarray(o["polygon"], float)
    dirs = (P_frame[:3, :3].T @ (V - P_frame[:3, 3]).T).T    # each vertex's ray in the projector
    rays = (P_light[:3, :3] @ dirs.T).T
    s = (d - n @ P_light[:3, 3]) / (rays @ n)
    L = P_light[:3, 3] + s[:, None] * rays
    D = (L - V).mean(axis=0)
    return np.array([D @ u, D @ v]) * 1e3


def _mount_error_config() -> tuple[np.ndarray, dict[str, str]]:
    """The injected error: Delta in the projector's frame (x right, z along the optical axis), 5 mm
    sideways and 0.2 deg about the optical axis. Not about y: that would move the light 12 mm more
    at 3.5 m, beyond what check.search_px 6 (above) can find."""
    sc = scenario.load(ROOT / "config" / "scenarios" / "lab.yaml")
    Delta = transform.from_xyz_rpy([0.005, 0.0, 0.0], [0.0, 0.0, math.radians(0.2)])
    T_bp_daemon = sc.T_base_projector @ Delta                        # the daemon's (wrong) projector mount
    T_pc_daemon = np.linalg.inv(Delta) @ sc.T_projector_camera      # so that its camera stays where it truly is
    assert np.allclose(T_bp_daemon @ T_pc_daemon, sc.T_base_projector @ sc.T_projector_camera)
    return Delta, {**CHECK,
                   "robot.T_base_projector": " ".join(f"{x:.12g}" for x in xyz_rpy(T_bp_daemon)),
                   "camera.T_projector_camera": " ".join(f"{x:.12g}" for x in xyz_rpy(T_pc_daemon))}


def _landing_max_mm(plan: dict, guid: str, k: int, P_frame: np.ndarray, P_light: np.ndarray) -> float:
    """The worst distance of an outline's vertices from where the frame rendered for P_frame puts
    their light when cast from P_light [mm]."""
    it = next(i for i in plan["items"] if i["guid"] == guid)
    o = it["outlines"][k]
    pl = next(b["plane"] for b in it["bases"] if b["guid"] == o["base_guid"])
    n, d = np.asarray(pl["normal"], float), float(pl["offset"])
    V = np.asarray(o["polygon"], float)
    rays = (P_light[:3, :3] @ (P_frame[:3, :3].T @ (V - P_frame[:3, 3]).T)).T
    s = (d - n @ P_light[:3, 3]) / (rays @ n)
    return float(np.linalg.norm(P_light[:3, 3] + s[:, None] * rays - V, axis=1).max() * 1e3)


def test_projector_mount_error_is_measured_within_1mm_and_blanked(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    Delta, conf = _mount_error_config()
    # Only measured and blanked: the refinement is published, not applied (the next test applies it).
    rep, log = _run_lab(tmp_path, bin_dir, netns, {**conf, "check.refine_apply": "0"})
    plan = json.loads((tmp_path / "o" / "plan" / "plan.json").read_text())
    checks = _first_checks(rep)
    assert len(checks) == len(rep["mission"]["outcomes"]) >= 1, rep["layout_checks"]
    seen = set()
    for c in checks:
        P_frame = np.asarray(c["T_bim_projector"], float)
        # The check's world is the daemon's: its camera at P_frame * T_pc_daemon, i.e. the light leaves
        # from P_frame * Delta^-1 as far as it can tell (a re-localisation error is common to both).
        P_light = P_frame @ np.linalg.inv(Delta)
        assert c["failed"] == len(c["items"]) >= 1 and c["items_blanked"] >= 1, c
        for it in c["items"]:
            assert it["outcome"] == "failed" and it["measured"] and it["blanked"], it
            assert it["max_error_mm"] > 2.0, it
            exp = _expected_offsets_mm(plan, it["guid"], it["outline_index"], P_frame, P_light,
                                       np.asarray(it["axis_u"]), np.asarray(it["axis_v"]))
            got = np.asarray(it["offset_mm"])
            # The injected error is there to be seen (its translation and rotation partly cancel on
            # Socket 2: 2.05 mm there, 8.8 mm on the grille in the run that landed this test).
            assert np.linalg.norm(exp) > 1.5, (it, exp)
            assert np.linalg.norm(got - exp) < 1.0, (it["guid"], got, exp)
            seen.add(it["guid"])
        assert c["refined"] and not c["refinement_applied"], c
    assert len(seen) == LAB_GUIDS, seen
    assert re.search(r"camera check at \S+ blanked \d item", log), log[-3000:]


def test_projector_mount_error_is_refined_away_and_the_items_pass(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    """check.refine_apply (default 1): the first check of each goal measures the injected error, its
    refinement becomes the goal's projector correction C, the frame is drawn again at
    T_bim_base * T_base_projector * C, and the check of that frame passes every item. The daemon's
    own `run` (run.hold_s 3 s at each goal): the sim's operator moves on at the first scored frame,
    before the frame at the refined pose has been filmed."""
    Delta, conf = _mount_error_config()
    rep, log = _run_lab(tmp_path, bin_dir, netns, conf, operator="run")
    plan = json.loads((tmp_path / "o" / "plan" / "plan.json").read_text())
    assert set(rep["layout_checks"]) == set(rep["mission"]["outcomes"]), rep["layout_checks"].keys()
    seen, figures = set(), []
    for g, checks in sorted(rep["layout_checks"].items()):
        first = checks[0]
        assert not first["frame_corrected"] and first["failed"] == len(first["items"]) >= 1, first
        assert first["refinement_applied"] and first["refinement_note"].startswith("applied"), first
        assert first["worst_after_mm"] <= 1.0, first
        # Drawn again at the refined pose rather than blanked.
        assert first["items_blanked"] == 0 and not any(it["blanked"] for it in first["items"]), first
        for it in first["items"]:
            assert 0 <= it["predicted_mm"] <= 1.0, it
        after = [c for c in checks if c["frame_corrected"]]
        assert after, (g, [(c["frame_corrected"], c["passed"], c["failed"]) for c in checks])
        c = after[0]
        C = np.asarray(c["T_projector_correction"], float)
        P_frame = np.asarray(c["T_bim_projector"], float)
        # The light leaves the true projector: the frame's pose without C, with the mount's error.
        P_light = P_frame @ np.linalg.inv(C) @ np.linalg.inv(Delta)
        assert c["passed"] == len(c["items"]) >= 1 and c["failed"] == 0 and c["not_found"] == 0, c
        assert 0 <= c["worst_error_mm"] <= 1.0, c
        assert "checked at the refined pose" in c["refinement_note"] and not c["refinement_applied"], c
        for it in c["items"]:
            assert it["outcome"] == "passed" and not it["blanked"], it
            got = np.asarray(it["offset_mm"])
            # The geometry's own figure: where the refined frame's light lands, against the outline.
            exp = _expected_offsets_mm(plan, it["guid"], it["outline_index"], P_frame, P_light,
                                       np.asarray(it["axis_u"]), np.asarray(it["axis_v"]))
            assert np.linalg.norm(got) <= 1.0 and np.linalg.norm(exp) <= 1.0, (it, exp)
            assert np.linalg.norm(got - exp) < 1.0, (it["guid"], got, exp)
            before = _landing_max_mm(plan, it["guid"], it["outline_index"], P_frame @ np.linalg.inv(C), P_light)
            landing = _landing_max_mm(plan, it["guid"], it["outline_index"], P_frame, P_light)
            assert before > 2.0 and landing <= 1.0, (it["guid"], before, landing)
            seen.add(it["guid"])
            figures.append((g, it["guid"], round(before, 2), round(landing, 2), round(float(np.linalg.norm(got)), 2),
                            round(it["max_error_mm"], 2)))
        # What the correction recovered of the injected error: C against Delta^-1, the truth.
        E = C @ Delta
        figures.append((g, "pose residual mm / deg", round(float(np.linalg.norm(E[:3, 3]) * 1e3), 2),
                        round(float(np.degrees(np.arccos(np.clip((np.trace(E[:3, :3]) - 1) / 2, -1, 1)))), 3)))
        assert not any(it["blanked"] for cc in checks for it in cc["items"]), checks
    print("refinement (goal, item, worst vertex landing mm before -> after, measured offset mm, worst point mm):",
          figures)
    assert len(seen) == LAB_GUIDS, seen
    assert "drawn at the refined pose and checked again" in log and not re.search(r"blanked \d item", log), log[-3000:]


def test_camera_none_runs_no_check_and_says_so(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    rep, log = _run_lab(tmp_path, bin_dir, netns, {"camera.backend": "none"})
    assert rep["layout_checks"] == {}, rep["layout_checks"]
    assert rep["status_check_worst_mm"] == {}, rep["status_check_worst_mm"]
    assert "camera.backend none: lit frames are not checked by camera" in log, log[:3000]
    assert "without a camera check: camera.backend none" in log, log[-3000:]
    assert log.count("without a camera check") == 1, "said once, not per goal or frame"


def test_a_refinement_beyond_its_limits_is_not_applied_and_says_why(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    """The same mount error with check.refine_max_mm 1: the 3.5-5 mm refinement is refused, nothing is
    drawn at it, the failed items are blanked and LAYOUT_CHECK says why."""
    _Delta, conf = _mount_error_config()
    rep, log = _run_lab(tmp_path, bin_dir, netns, {**conf, "check.refine_max_mm": "1"})
    for c in _first_checks(rep):
        assert c["failed"] == len(c["items"]) >= 1 and not c["refined"] and not c["refinement_applied"], c
        assert c["refinement_note"].startswith("no refined pose (the refinement would move the projector"), c
        assert "beyond its limits" in c["refinement_note"] and c["items_blanked"] >= 1, c
        assert all(it["blanked"] and it["predicted_mm"] == -1 for it in c["items"]), c["items"]
    assert not any(c["frame_corrected"] for cs in rep["layout_checks"].values() for c in cs), rep["layout_checks"]
    assert "refinement not applied: no refined pose" in log and re.search(r"blanked \d item", log), log[-3000:]
