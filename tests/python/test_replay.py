# SPDX-License-Identifier: Apache-2.0
"""Record and replay (issue 10 item 6, docs/record-replay.md).

A short real run is recorded with `bimproj record` (the real lcm-logger) inside a private network
namespace: the lab scenario, the sim with the real daemon (`bimproj-sim run --daemon`, lockstep),
8 s of sim time, in which the daemon aligns by itself and takes the sim's signed `goto g1`.
The recorded inputs are then replayed with `bimproj replay` into a fresh bimprojd (fresh state
dir, same config) in another namespace, recorded again, and the decisions of the two logs are
compared: alignment attempts (outcome, message time, T_bim_map), the command's answer, the
NAV_GOAL, and the state sequence.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from bimproj import replay
from conftest import ROOT, SLOWDOWN

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"


def _env() -> dict[str, str]:
    env = dict(os.environ)
    # This checkout's package, whatever the caller's cwd-relative PYTHONPATH was.
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "bindings" / "python")] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


BIMPROJ = f"{shlex.quote(sys.executable)} -m bimproj.cli"


def _record_cmd(log: Path) -> str:
    # lcm-logger must be listening before the daemon's first STATUS: wait for its file.
    return (f"{BIMPROJ} record --out {log} --lcm-url '{URL}' & R=$!; "
            f"for i in $(seq 50); do [ -e {log} ] && break; sleep 0.1; done; sleep 0.2; ")


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory, bin_dir: Path, netns: str) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("rec")
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
    sc.update(time_limit_s=8, time_scale=0)  # the daemon aligns at ~5 s and is sent `goto g1`
    (d / "s.yaml").write_text(yaml.safe_dump(sc))
    log = d / "run.lcmlog"
    # A forged `goto g1` (key id sim, wrong key) once the daemon has the site map: rejected in the
    # recording, so the replay must not re-sign it (re-signed, it would be refused instead).
    bad = d / "forged.keys"
    bad.write_text("sim " + "ab" * 32 + "\n")
    bad.chmod(0o600)
    forge = (f"( for i in $(seq 150); do {BIMPROJ} status --lcm-url '{URL}' --timeout 1 2>/dev/null | "
             f"grep -q '\"state_name\": \"MAPPING\"' && break; sleep 0.1; done; "
             f"{BIMPROJ} cmd goto g1 --key-file {bad} --key-id sim --lcm-url '{URL}'; echo forged_rc=$? ) & F=$!; ")
    cmd = (netns + _record_cmd(log) + forge
           + f"BIMPROJ_SIM_NETNS=1 {bin_dir / 'bimproj-sim'} run {d / 's.yaml'} --out {d / 'o'} --daemon {bin_dir / 'bimprojd'};"
           + " echo sim_rc=$?; wait $F; kill -INT $R; wait $R; echo rec_rc=$?")
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, env=_env(),
                       timeout=120 * SLOWDOWN)
    assert "sim_rc=4" in r.stdout and "rec_rc=0" in r.stdout and "forged_rc=0" in r.stdout, (r.stdout, r.stderr[-3000:])  # 4: time limit
    return log, d / "o" / "daemon"


def _replay_into_fresh_daemon(bin_dir: Path, netns: str, log: Path, daemon_dir: Path, work: Path,
                              replay_cmd: str, extra: str = "") -> tuple[subprocess.CompletedProcess[str], Path]:
    (work / "state").mkdir(parents=True)
    conf = work / "bimprojd.conf"
    lines = [ln for ln in (daemon_dir / "bimprojd.conf").read_text().splitlines() if not ln.startswith("state.dir")]
    conf.write_text("\n".join(lines + [f"state.dir = {work / 'state'}"] + ([extra] if extra else [])) + "\n")  # each key once
    out = work / "replay.lcmlog"
    cmd = (netns + _record_cmd(out)
           + f"{bin_dir / 'bimprojd'} --config {conf} 2>{work / 'bimprojd.log'} & D=$!; sleep 0.5; "
           + replay_cmd.format(log=log, url=URL, keys=daemon_dir / "keys")
           + "; echo replay_rc=$?; kill -TERM $D; wait $D; echo daemon_rc=$?; sleep 0.3; kill -INT $R; wait $R")
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, env=_env(),
                       timeout=90 * SLOWDOWN)
    assert "daemon_rc=0" in r.stdout, (r.stdout, r.stderr[-3000:])
    return r, out


def test_replay_into_a_fresh_daemon_reaches_the_same_decisions(recording, bin_dir: Path, netns: str, tmp_path: Path) -> None:
    log, daemon_dir = recording
    rec = replay.decisions(log)
    # The recording is a run worth replaying: aligned by itself, then a goto accepted.
    assert [a["outcome"] for a in rec["alignments"]] == [0] and rec["alignments"][0]["accepted"] == 1, rec["alignments"]
    # The forged goto rejected (2), then the sim's goto accepted (0).
    assert [(k["verb"], k["result"]) for k in rec["acks"]] == [("goto", 2), ("goto", 0)], rec["acks"]
    assert [s for s, _ in rec["states"]] == ["IDLE", "MAPPING", "ALIGNED", "NAVIGATING", "ALIGNED"], rec["states"]

    r, out = _replay_into_fresh_daemon(bin_dir, netns, log, daemon_dir, tmp_path,
                                       f"{BIMPROJ} replay {{log}} --lcm-url '{{url}}' --key-file {{keys}} --key-id sim --json")
    assert "replay_rc=0" in r.stdout, (r.stdout, r.stderr[-3000:])
    stats = json.loads(r.stdout.splitlines()[0])
    assert stats["commands_resigned"] == 1 and stats["commands_verbatim"] == 1 and stats["commands_skipped"] == 0, stats
    assert stats["published"]["BIMPROJ_LIDAR_SCAN"] == 80 and stats["published"]["BIMPROJ_ODOMETRY"] == 400, stats
    rep = replay.decisions(out)

    assert len(rep["alignments"]) == len(rec["alignments"]), rep["alignments"]
    for a, b in zip(rec["alignments"], rep["alignments"], strict=True):
        assert {k: v for k, v in a.items() if k != "T_bim_map"} == {k: v for k, v in b.items() if k != "T_bim_map"}
        assert max(abs(x - y) for x, y in zip(a["T_bim_map"], b["T_bim_map"], strict=True)) < 1e-9, (a, b)
    # The sim's command was re-signed and answered at the same message time with the same result;
    # the forged one, sent as recorded, was rejected again (when depends on the wall clock it was
    # sent at, not on message time).
    assert [(k["verb"], k["result"]) for k in rep["acks"]] == [(k["verb"], k["result"]) for k in rec["acks"]], rep["acks"]
    assert [k for k in rep["acks"] if k["result"] != 2] == [k for k in rec["acks"] if k["result"] != 2]
    assert len(rep["nav_goals"]) == len(rec["nav_goals"]) == 1
    assert max(abs(x - y) for x, y in zip(rec["nav_goals"][0]["pose"], rep["nav_goals"][0]["pose"], strict=True)) < 1e-9
    # Same states in the same order. STATUS samples the state on a wall-clock period (and at most
    # every 50 ms when it changes), so the message time it first *reports* a state at can differ by
    # a few odometry steps: the decisions' own times (ALIGNMENT, COMMAND_ACK) are compared exactly above.
    assert [s for s, _ in rep["states"]] == [s for s, _ in rec["states"]], (rec["states"], rep["states"])
    skew = [abs(a[1] - b[1]) * 1e-6 for a, b in zip(rec["states"], rep["states"], strict=True) if a[1] and b[1]]
    assert max(skew) <= 0.2, (rec["states"], rep["states"])
    print(f"\nreplay: {stats['wall_s']:.2f} s wall for {(stats['last_utime'] - stats['first_utime']) * 1e-6:.2f} s of "
          f"message time, {stats['waits']} lockstep waits ({stats['wait_s']:.2f} s); state report skew max {max(skew):.3f} s")


def test_logplayer_replays_the_inputs_but_the_recorded_command_is_refused(recording, bin_dir: Path, netns: str,
                                                                          tmp_path: Path) -> None:
    """The plain tool: lcm-logplayer replays the recorded inputs (at the recorded pace) and the
    daemon aligns from them; the recorded COMMAND, played back verbatim, is outside the replay
    window (and a spent nonce) and is rejected: it never moves the daemon."""
    log, daemon_dir = recording
    r, out = _replay_into_fresh_daemon(
        bin_dir, netns, log, daemon_dir, tmp_path,
        "lcm-logplayer -l '{url}' -e '^BIMPROJ_(LIDAR_SCAN|ODOMETRY|SITE_MAP|PLAN|COMMAND)$' {log}; sleep 1")
    assert "replay_rc=0" in r.stdout, (r.stdout, r.stderr[-3000:])
    rep, rec = replay.decisions(out), replay.decisions(log)
    assert [k["result"] for k in rep["acks"]] == [2, 2], rep["acks"]  # both RESULT_REJECTED
    assert "NAVIGATING" not in [s for s, _ in rep["states"]] and not rep["nav_goals"], rep
    assert "replay window" in (tmp_path / "bimprojd.log").read_text()
    assert [(a["outcome"], a["accepted"]) for a in rep["alignments"]] == [(a["outcome"], a["accepted"]) for a in rec["alignments"]]


def test_free_running_replay_at_the_recorded_pace(recording, bin_dir: Path, netns: str, tmp_path: Path) -> None:
    """`--speed 1`: no lockstep; the same messages and commands go out at the recorded pace and the
    daemon aligns the same. What happens to the goto is not asserted: free-running, it may arrive
    before the alignment has landed (docs/record-replay.md)."""
    log, daemon_dir = recording
    r, out = _replay_into_fresh_daemon(bin_dir, netns, log, daemon_dir, tmp_path,
                                       f"{BIMPROJ} replay {{log}} --speed 1 --lcm-url '{{url}}' --key-file {{keys}} --key-id sim --json")
    assert "replay_rc=0" in r.stdout, (r.stdout, r.stderr[-3000:])
    stats = json.loads(r.stdout.splitlines()[0])
    assert stats["waits"] == 1 and stats["commands_resigned"] == 1 and stats["commands_verbatim"] == 1, stats
    assert stats["published"]["BIMPROJ_LIDAR_SCAN"] == 80 and stats["published"]["BIMPROJ_ODOMETRY"] == 400, stats
    rep, rec = replay.decisions(out), replay.decisions(log)
    assert [(a["outcome"], a["accepted"]) for a in rep["alignments"]] == [(a["outcome"], a["accepted"]) for a in rec["alignments"]]
    print(f"\n--speed 1: {stats['wall_s']:.2f} s wall; acks {[(k['verb'], k['result']) for k in rep['acks']]}")


def test_a_daemon_that_decides_otherwise_is_reported_as_diverged(recording, bin_dir: Path, netns: str,
                                                                   tmp_path: Path) -> None:
    """A daemon configured without automatic alignment never reaches ALIGNED, the state the sim's
    goto was sent in: the replay says so (exit 15) instead of sending the goto into MAPPING."""
    log, daemon_dir = recording
    assert "align.auto" not in (daemon_dir / "bimprojd.conf").read_text()
    r, out = _replay_into_fresh_daemon(bin_dir, netns, log, daemon_dir, tmp_path,
                                       f"{BIMPROJ} replay {{log}} --timeout 3 --lcm-url '{{url}}' --key-file {{keys}} --key-id sim",
                                       extra="align.auto = 0")
    assert "replay_rc=15" in r.stdout, (r.stdout, r.stderr[-3000:])
    assert "replay diverged: the recorded 'goto g1' was sent in state ALIGNED; the replayed daemon is MAPPING" in r.stderr, r.stderr
    assert [k["result"] for k in replay.decisions(out)["acks"]] == [2]  # only the forged one went out


def test_a_torn_log_is_replayed_to_its_last_complete_event(recording, bin_dir: Path, netns: str, tmp_path: Path) -> None:
    log, daemon_dir = recording
    torn = tmp_path / "torn.lcmlog"
    with log.open("rb") as f:
        torn.write_bytes(f.read(log.stat().st_size // 3))  # cut inside an event (a sweep is 0.7 MB)
    r, _ = _replay_into_fresh_daemon(bin_dir, netns, torn, daemon_dir, tmp_path / "d",
                                     f"{BIMPROJ} replay {{log}} --lcm-url '{{url}}' --json")
    assert "replay_rc=0" in r.stdout, (r.stdout, r.stderr[-3000:])
    stats = json.loads(r.stdout.splitlines()[0])
    assert stats["truncated"] and 0 < stats["published"]["BIMPROJ_LIDAR_SCAN"] < 80, stats
    assert "ends inside an event" in r.stderr, r.stderr


@pytest.mark.parametrize("content,code,needle", [
    (None, 3, "no such file"),
    (b"", 4, "empty file, not an LCM log"),
    (b"PK\x03\x04 this is a zip, not a log" * 10, 4, "not an LCM log"),
    (replay.LOG_SYNC + b"\x00" * 10, 4, "no complete event"),
])
def test_replay_bad_log_is_one_line_and_its_exit_code(tmp_path: Path, content: bytes | None, code: int, needle: str) -> None:
    p = tmp_path / "x.lcmlog"
    if content is not None:
        p.write_bytes(content)
    r = subprocess.run([sys.executable, "-m", "bimproj.cli", "replay", str(p)], capture_output=True, text=True,
                       env=_env(), timeout=60)
    assert r.returncode == code, (r.returncode, r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1 and needle in r.stderr and r.stdout == "", r.stderr


def test_a_log_without_inputs_has_nothing_to_replay(tmp_path: Path, netns: str) -> None:
    import lcm
    from bimproj import msgs

    p = tmp_path / "status-only.lcmlog"
    w = lcm.EventLog(str(p), "w")
    w.write_event(1, msgs.channels.STATUS, msgs.TYPES["status_t"]().encode())
    w.close()
    # In a private namespace: the replay opens its LCM socket before it knows the log has no input.
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + f"{BIMPROJ} replay {p} --lcm-url '{URL}'"],
                       capture_output=True, text=True, env=_env(), timeout=60)
    assert r.returncode == 4 and "1 events but none on" in r.stderr and "nothing to replay" in r.stderr, r.stderr


def test_replay_refuses_a_url_that_leaves_the_host_and_a_missing_key(tmp_path: Path) -> None:
    p = tmp_path / "x.lcmlog"
    p.write_bytes(replay.LOG_SYNC + b"\x00" * 60)
    r = subprocess.run([sys.executable, "-m", "bimproj.cli", "replay", str(p), "--lcm-url", "udpm://239.255.76.67:7667?ttl=1"],
                       capture_output=True, text=True, env=_env(), timeout=60)
    assert r.returncode == 2 and "ttl=1 would send the replay beyond this host" in r.stderr, r.stderr
    r = subprocess.run([sys.executable, "-m", "bimproj.cli", "replay", str(p), "--key-file", str(tmp_path / "none")],
                       capture_output=True, text=True, env=_env(), timeout=60)
    assert r.returncode == 2 and "--key-file and --key-id are needed" in r.stderr, r.stderr
    r = subprocess.run([sys.executable, "-m", "bimproj.cli", "replay", str(p), "--step", "0"],
                       capture_output=True, text=True, env=_env(), timeout=60)
    assert r.returncode == 2 and "--step must be > 0" in r.stderr, r.stderr


def test_record_refuses_to_overwrite(tmp_path: Path) -> None:
    p = tmp_path / "x.lcmlog"
    p.write_bytes(b"keep")
    r = subprocess.run([sys.executable, "-m", "bimproj.cli", "record", "--out", str(p), "--duration", "1"],
                       capture_output=True, text=True, env=_env(), timeout=60)
    assert r.returncode == 1 and "exists (pass --force to overwrite)" in r.stderr, r.stderr
    assert p.read_bytes() == b"keep"
