# SPDX-License-Identifier: Apache-2.0
"""Several robots on one site network (issue #10 item 5, DESIGN.md §3): the robot id
(lcm.robot_id) prefixes every channel and is bound into every command's MAC. The process test runs
two daemons with two sims in ONE network namespace; the rest checks the id rule, the signer and the
command lines without a bus."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, SLOWDOWN

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "sim"))  # bimproj_sim, as test_sim.py does


def _lab(tmp_path: Path, name: str, seed: int) -> Path:
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
    sc.update(time_scale=0, time_limit_s=120, seed=seed)  # as fast as the host allows; lockstep keeps it deterministic
    p = tmp_path / f"lab-{name}.yaml"
    p.write_text(yaml.safe_dump(sc))
    return p


def test_two_robots_side_by_side_without_cross_talk(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    """Robots A and B (the lab, seeds 1 and 2), each bimprojd + bimproj-sim --operator run, share one
    bus and one operator key. Both complete their runs; each daemon received no more than its own
    robot's traffic; A's `run`, replayed on B's channel, is rejected by B for the robot binding."""
    scen = {"A": _lab(tmp_path, "A", 1), "B": _lab(tmp_path, "B", 2)}
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import _robots_rig as r; from pathlib import Path; "
            f"r.scenario_two_robots(Path({str(bin_dir)!r}), Path({str(tmp_path)!r}), "
            f"{{k: Path(v) for k, v in {({k: str(v) for k, v in scen.items()})!r}.items()}}, {400.0 * SLOWDOWN})")
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"exec {sys.executable} -c \"$0\"", code],
                       capture_output=True, text=True, timeout=600 * SLOWDOWN, env=dict(os.environ))
    logs = {k: (tmp_path / f"sim-{k}.log").read_text()[-1500:] if (tmp_path / f"sim-{k}.log").exists() else "" for k in scen}
    assert r.returncode == 0 and r.stdout.strip(), (r.returncode, r.stdout[-2000:], r.stderr[-3000:], logs)
    seen = json.loads(r.stdout.strip().splitlines()[-1])
    reps = {k: json.loads((tmp_path / k / "report.json").read_text()) for k in scen}
    for k, rep in reps.items():
        m = rep["mission"]
        assert seen["rc"][k] == 0 and rep["result"] == "ok", (k, seen["rc"], rep["result"], rep["errors"], logs[k])
        assert m["robot_id"] == k and m["run_summary"]["outcome_name"] == "complete", (k, m["run_summary"])
        assert m["run_summary"]["goals_projected"] == m["run_summary"]["num_goals"] == len(m["goals"]) >= 2
        assert {p["goal"] for p in rep["projection"]} == set(m["goals"]), rep["projection"]
        conf = (tmp_path / k / "daemon" / "bimprojd.conf").read_text()
        assert f"lcm.robot_id = {k}\n" in conf
        log = (tmp_path / k / "daemon" / "bimprojd.log").read_text()
        assert f"robot {k}," in log and log.count("command 'run' (key ops) accepted") == 1, log[-3000:]
        # No cross-talk: a daemon's received count is within its own robot's traffic (its sim's
        # sensor messages, the publisher's re-sends, its operator's commands). On shared channels
        # it would hold both robots' sensor traffic, about twice as much.
        own = sum(rep["messages"]["published"].values())
        publisher = 2 * (int(rep["timing"]["wall_time_s"] / 2) + 10)  # SITE_MAP + PLAN every 2 s, and slack
        got = rep["messages"]["daemon_last_status"]
        assert 0 < got["msgs_received"] <= own + publisher + 10, (k, got, own, publisher)
        other = sum(reps["B" if k == "A" else "A"]["messages"]["published"].values())
        assert got["msgs_received"] < own + other / 2, (k, got, own, other)
    # A's run, replayed on B's channel: B rejected it (robot binding), and it was B's only auth failure.
    assert seen["captured"] == ["A", "B"] and seen["replayed_nonce"] is not None, seen
    ack = seen["replay_ack_on_B"]
    assert ack is not None and ack["result"] == 2, seen  # RESULT_REJECTED
    assert "signed for a robot other than 'B'" in ack["reason"], ack
    assert reps["B"]["messages"]["daemon_last_status"]["cmds_rejected_auth"] == 1
    assert all(n != seen["replayed_nonce"] for v, _res, n in seen["acks"]["A"] if v != "run"), seen
    # `bimproj status --robot A` answered with A's STATUS; `bimproj relocalize --robot A` was signed
    # for A and answered by A: refused (exit 11) since A's run was in progress.
    cs = seen["cli_status"]
    assert cs and cs["rc"] == 0 and json.loads(cs["stdout"])["plan_id"], cs
    ct = seen["cli_trigger"]
    assert ct and ct["rc"] == 11 and json.loads(ct["stdout"])["result"] == "refused", ct
    assert "is in progress; send stop first" in json.loads(ct["stdout"])["reason"], ct
    assert reps["A"]["messages"]["daemon_last_status"]["cmds_rejected_auth"] == 0  # it authenticated


# --------------------------------------------------------------------------- without a bus


def test_robot_id_rule_and_channel_sets() -> None:
    from bimproj import msgs

    c = msgs.channels
    assert c.for_robot("").STATUS == c.STATUS == "BIMPROJ_STATUS"  # "" = today's names
    a = c.for_robot("site3-arm_2")
    assert a.STATUS == "site3-arm_2/BIMPROJ_STATUS" and a.TYPES["site3-arm_2/BIMPROJ_PLAN"] == "plan_t"
    assert set(a.TYPES.values()) == set(c.TYPES.values()) and len(a.TYPES) == len(c.TYPES)
    assert a.bare("site3-arm_2/BIMPROJ_ODOMETRY") == "BIMPROJ_ODOMETRY" and a.bare("B/BIMPROJ_ODOMETRY") is None
    longest = max(len(n) for n in c.TYPES)
    assert c.ROBOT_ID_MAX + 1 + longest <= 63  # LCM's channel-name limit
    for bad, why in (("a/b", "may only hold"), ("r 2", "may only hold"), ("x" * 17, "longer than 16"), ("ü", "may only hold"),
                     ("a\nb", "may only hold")):
        with pytest.raises(ValueError, match=why) as e:
            c.for_robot(bad)
        assert "\n" not in str(e.value)


def test_signature_binds_the_robot_id() -> None:
    from bimproj import auth

    key = bytes(range(32))
    bare = auth.make_command("run", key=key, key_id="ops", nonce=7, now_us=1)
    a = auth.make_command("run", key=key, key_id="ops", nonce=7, now_us=1, robot_id="A")
    assert auth.verify(bare, key) and not auth.verify(bare, key, "A")
    assert auth.verify(a, key, "A") and not auth.verify(a, key, "B") and not auth.verify(a, key)
    assert auth.canonical_bytes(a, "A") == b"bimproj-robot:A\n" + auth.canonical_bytes(bare)
    assert not auth.canonical_bytes(bare).startswith(b"bimproj-")  # the fingerprint comes first


def test_cli_and_sim_refuse_a_bad_robot_id(bin_dir: Path, tmp_path: Path) -> None:
    for argv in (["status", "--robot", "a/b"], ["publish", str(tmp_path), "--robot", "x" * 17],
                 ["stop", "--robot", "r 2", "--key-file", "/nonexistent", "--key-id", "k"], ["record", "--out", "x", "--robot", "!"]):
        r = subprocess.run([str(bin_dir / "bimproj"), *argv], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and "robot id" in r.stderr and r.stdout == "", (argv, r.returncode, r.stderr)
    env = dict(os.environ, BIMPROJ_ROBOT_ID="no/slash")
    r = subprocess.run([str(bin_dir / "bimproj"), "status", "--timeout", "0.1"], capture_output=True, text=True, timeout=60,
                       env=env)
    assert r.returncode == 2 and r.stderr.strip() == "bimproj: error: $BIMPROJ_ROBOT_ID: robot id 'no/slash' may only hold A-Z a-z 0-9 _ -", r.stderr
    out = tmp_path / "o"
    r = subprocess.run([str(bin_dir / "bimproj-sim"), "run", str(ROOT / "config" / "scenarios" / "lab.yaml"), "--out", str(out),
                        "--robot", "bad id"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--robot: robot id 'bad id' may only hold" in r.stderr and not out.exists(), r.stderr
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
    sc["robot_id"] = "x" * 20
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(sc))
    r = subprocess.run([str(bin_dir / "bimproj-sim"), "check", str(p)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "robot_id: robot id" in r.stderr and "longer than 16" in r.stderr, r.stderr


def test_sim_mission_configures_and_signs_for_its_robot(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from bimproj import auth, msgs
    from bimproj_sim import mission, scenario

    sc = scenario.load(ROOT / "config" / "scenarios" / "lab.yaml")
    sc.robot_id = "A"
    m = mission.Mission(sc, tmp_path, Path("/bin/true"), Path("/nonexistent"), operator="run", key=("ops", bytes(32)))
    assert "lcm.robot_id = A\n" in m.config_text()
    sent: list[tuple[str, object]] = []
    lc = SimpleNamespace(publish=lambda ch, data: sent.append((ch, msgs.TYPES["command_t"].decode(data))))
    S = msgs.TYPES["status_t"]
    m.on_status(lc, SimpleNamespace(state=S.STATE_ALIGNED, site_id="s", plan_id="p"), set(), 1.0)
    assert [c for c, _ in sent] == ["A/BIMPROJ_COMMAND"] and auth.verify(sent[0][1], bytes(32), "A")
    # Another command's refusal on this robot's channel (a replay) does not end the mission.
    A = msgs.TYPES["command_ack_t"]
    other = A()
    other.verb, other.result, other.nonce, other.reason = "run", A.RESULT_REJECTED, sent[0][1].nonce + 1, "bad MAC"
    m.on_ack(other)
    assert not m.over and m.run_refused is None
    own = A()
    own.verb, own.result, own.nonce, own.reason = "run", A.RESULT_REFUSED, sent[0][1].nonce, "no plan"
    m.on_ack(own)
    assert m.over and m.run_refused == "no plan"


def test_record_and_replay_take_one_robot_of_a_shared_bus(bin_dir: Path, netns: str, tmp_path: Path) -> None:
    import lcm
    from bimproj import msgs, replay

    assert replay.default_record_regex() == "BIMPROJ_.*" and replay.default_record_regex("A") == "A/BIMPROJ_.*"
    assert replay.input_channels("A") == [f"A/{c}" for c in replay.input_channels()]
    p = tmp_path / "shared.lcmlog"
    w = lcm.EventLog(str(p), "w")
    for i, ch in enumerate(("A/BIMPROJ_PLAN", "BIMPROJ_PLAN", "B/BIMPROJ_PLAN", "A/BIMPROJ_SITE_MAP")):
        w.write_event(i, ch, msgs.TYPES[msgs.channels.TYPES[ch.split("/")[-1]]]().encode())
    w.close()
    url = "udpm://239.255.76.67:7667?ttl=0"
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"{bin_dir / 'bimproj'} replay {p} --lcm-url '{url}' "
                        "--robot A --speed 100 --json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["published"] == {"A/BIMPROJ_PLAN": 1, "A/BIMPROJ_SITE_MAP": 1}, r.stdout


def test_programs_use_their_robots_channel_set() -> None:
    """The daemon, the package and the sim name channels through their robot's set (ch_.STATUS,
    self.ch.STATUS, for_robot(id)), never the bare constants: a bare name ignores lcm.robot_id and
    talks to the robot without an id (or to nobody). Catches code merged from before robot ids."""
    import re

    bare_cpp = re.compile(r"bimproj::channels::(?!for_robot\b|valid_robot_id\b|Set\b|ROBOT_)[A-Z][A-Z_]+")
    bare_py = re.compile(r"msgs\.channels\.(?!for_robot\b|validate_robot_id\b|TYPES\b|ROBOT_|NAMES\b)[A-Z][A-Z_]+")
    found = []
    for pat, files in ((bare_cpp, [*(ROOT / "daemon" / "src").glob("*.cpp"), *(ROOT / "daemon" / "src").glob("*.hpp")]),
                       (bare_py, [*(ROOT / "bindings" / "python" / "bimproj").rglob("*.py"), *(ROOT / "sim").rglob("*.py")])):
        for f in files:
            for n, line in enumerate(f.read_text().splitlines(), 1):
                if pat.search(line.split("#")[0] if f.suffix == ".py" else line.split("//")[0]):
                    found.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "\n".join(found)
