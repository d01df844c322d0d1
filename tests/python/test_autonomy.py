# SPDX-License-Identifier: Apache-2.0
"""Autonomy (issue #10): the daemon's `run`, the `bimproj` triggers and `make demo`'s script, as
processes with the real binaries over real LCM inside private network namespaces (DESIGN.md §7.2-3)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import yaml
from conftest import BUILD, ROOT, SLOWDOWN

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "sim"))  # bimproj_sim, as test_sim.py does


def _scenario(netns: str, name: str, bin_dir: Path, work: Path, timeout: float = 180) -> subprocess.CompletedProcess[str]:
    """Runs _autonomy_rig.scenario_<name> in a private network namespace; fails with its output."""
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _autonomy_rig as r; from pathlib import Path; "
            f"r.scenario_{name}(Path({str(bin_dir)!r}), Path({str(work)!r}))")
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                       capture_output=True, text=True, timeout=timeout * SLOWDOWN, env=dict(os.environ))
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    return r


def test_run_retries_a_failed_goal_and_the_triggers_exit_codes(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    _scenario(netns, "run_retries_a_failed_goal_and_cli_exit_codes", bin_dir, tmp_path)


def test_alignment_runs_off_the_poll_loop(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    r = _scenario(netns, "alignment_runs_off_the_loop", bin_dir, tmp_path)
    print(r.stdout)


def _fast_lab(tmp_path: Path) -> Path:
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
    sc.update(time_scale=0, time_limit_s=120)  # as fast as the host allows; lockstep keeps it deterministic
    p = tmp_path / "lab.yaml"
    p.write_text(yaml.safe_dump(sc))
    return p


def _check_lab_run(rep: dict, operator: str) -> None:
    m = rep["mission"]
    assert rep["result"] == "ok" and m["operator"] == operator, (rep["result"], rep["errors"])
    s = m["run_summary"]
    assert s["outcome_name"] == "complete" and s["goals_projected"] == s["num_goals"] == len(m["goals"]) >= 2, s
    for g in s["goals"]:
        assert g["outcome_name"] == "projected" and g["attempts"] == 1 and g["lit_s"] >= 3.0, g
        # Computation from arrival to light (DESIGN issue #10: <= 1 s per goal) on this 2-core VM.
        assert 0 < g["compute_s"] < 1.0 and g["arrival_to_light_s"] > 0, g
    for gid, o in m["outcomes"].items():
        assert o["result"] == "projected" and o["compute_s"] == next(g["compute_s"] for g in s["goals"] if g["goal_id"] == gid)
    assert {p["goal"] for p in rep["projection"]} == set(m["goals"]), rep["projection"]
    assert {p["name"] for p in rep["projection"]} == {"Socket 1", "Socket 2", "Grille"}
    assert rep["alignment"]["ratio"] >= 0.95 and rep["alignment"]["dist_mean_m"] <= 0.03, rep["alignment"]


def test_sim_operator_run_takes_the_lab_through_every_goal(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    """`bimproj-sim run lab --daemon bimprojd --operator run`: one signed `run`, the daemon does the rest;
    every goal is lit (and scored by the sim) and the run summary is in report.json."""
    cmd = netns + (f"{bin_dir / 'bimproj-sim'} run {_fast_lab(tmp_path)} --out {tmp_path / 'o'} "
                   f"--daemon {bin_dir / 'bimprojd'} --operator run")
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=400 * SLOWDOWN)
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    assert r.returncode == 0, (r.returncode, rep["errors"], r.stderr[-2000:])
    _check_lab_run(rep, "run")
    log = (tmp_path / "o" / "daemon" / "bimprojd.log").read_text()
    assert "command 'run' (key sim) accepted" in log and "complete: " in log, log[-3000:]


def test_demo_script_runs_the_lab_as_separate_processes(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    """tools/demo.sh (`make demo`) with the lab at full speed: plan, publish, bimprojd, the sim
    attached and `bimproj run`, each its own process; Table 1 and the IoU table printed beside the
    paper's figures, report.json in the sim's format under OUT. With ROBOT=lab-1 every program
    addresses that robot id (channels lab-1/BIMPROJ_*, `bimproj run --robot lab-1`, docs/robots.md);
    the bare names are the other lab runs' (test_sim_operator_run_...)."""
    out = tmp_path / "demo"
    env = dict(os.environ, BUILD=str(BUILD), OUT=str(out), ROBOT="lab-1")
    r = subprocess.run([str(ROOT / "tools" / "demo.sh"), str(_fast_lab(tmp_path))], capture_output=True, text=True,
                       timeout=400 * SLOWDOWN, env=env)
    assert r.returncode == 0, (r.returncode, r.stdout[-3000:], r.stderr[-3000:])
    rep = json.loads((out / "report.json").read_text())
    _check_lab_run(rep, "external")
    assert (out / "report.md").is_file() and (out / "plan" / "plan.json").is_file()
    assert "lcm.robot_id = lab-1\n" in (out / "daemon" / "bimprojd.conf").read_text()
    assert json.loads((out / "run_summary.json").read_text())["summary"]["outcome_name"] == "complete"
    assert "Table 1" in r.stdout and "89.45 %" in r.stdout and "12.51 cm" in r.stdout and "98.98 %" in r.stdout, r.stdout
    assert "matched ratio" in r.stdout and "Grille" in r.stdout, r.stdout


def test_sim_run_operator_sends_one_signed_run_and_ends_at_the_summary() -> None:
    from types import SimpleNamespace

    from bimproj import auth, msgs
    from bimproj_sim import mission, scenario

    S = msgs.TYPES["status_t"]
    sent: list[object] = []
    lc = SimpleNamespace(publish=lambda ch, data: sent.append(msgs.TYPES["command_t"].decode(data)))
    sc = scenario.load(ROOT / "config" / "scenarios" / "lab.yaml")
    m = mission.Mission(sc, Path("/nonexistent"), Path("/bin/true"), Path("/nonexistent"), operator="run")
    m.goals = ["g1", "g2"]

    def st(state: int, site: str = "s", plan: str = "p") -> SimpleNamespace:
        return SimpleNamespace(state=state, goal_id="", last_error="", state_name=str(state), site_id=site, plan_id=plan)

    m.on_status(lc, st(S.STATE_MAPPING, plan=""), set(), 0.5)
    assert sent == []  # not before the daemon holds the plan
    m.on_status(lc, st(S.STATE_MAPPING), set(), 1.0)
    m.on_status(lc, st(S.STATE_NAVIGATING), set(), 2.0)
    m.on_status(lc, st(S.STATE_ALIGNED), set(), 3.0)
    assert len(sent) == 1 and sent[0].verb == "run" and auth.verify(sent[0], m.key), sent
    R, G = msgs.TYPES["run_summary_t"], msgs.TYPES["run_goal_t"]
    s = R()
    s.outcome, s.run_id = R.OUTCOME_PARTIAL, sent[0].nonce
    for gid, o, lit in (("g1", G.OUTCOME_PROJECTED, 5), ("g2", G.OUTCOME_FAILED, 0)):
        g = G()
        g.goal_id, g.outcome, g.lit_utime, g.attempts, g.compute_s = gid, o, lit, 1 if lit else 2, 0.2 if lit else 0.0
        g.reason = "" if lit else "not lit within run.goal_timeout_s"
        s.goals.append(g)
    s.num_goals = 2
    m.on_summary(s, {"g1"})
    assert m.over and m.outcomes["g1"]["result"] == "projected" and m.outcomes["g1"]["compute_s"] == 0.2
    assert m.outcomes["g2"] == {"result": "failed", "daemon_outcome": "failed", "reason": "not lit within run.goal_timeout_s",
                                "attempts": 2, "arrival_to_light_s": None, "compute_s": None, "relocalize_s": None,
                                "render_s": None}
    assert m.report()["run_summary"]["outcome_name"] == "partial"
    from bimproj import triggers

    text = triggers.summary_table(s).splitlines()
    assert text[0] == f"run {s.run_id}: partial, 0 of 2 goals projected" and text[1].split()[:3] == ["goal", "outcome", "tries"]
    assert text[2].split()[:3] == ["g1", "projected", "1"] and text[3].split()[:3] == ["g2", "failed", "2"], text
    assert text[3].endswith("not lit within run.goal_timeout_s"), text
    # A daemon projecting a goal the sim never saw lit is not counted as projected by the sim.
    m2 = mission.Mission(sc, Path("/nonexistent"), Path("/bin/true"), Path("/nonexistent"), operator="run")
    m2.on_summary(s, set())
    assert m2.outcomes["g1"]["result"] == "projected, but no lit frame scored"


def test_run_resumes_after_sigkill(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    _scenario(netns, "run_resumes_after_sigkill", bin_dir, tmp_path, timeout=240)
