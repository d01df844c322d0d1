# SPDX-License-Identifier: Apache-2.0
"""Runs inside ONE private network namespace (see test_robots.py): two robots side by side on one
bus, each a real bimprojd with its own bimproj-sim (`--operator run`, the lab), robot ids A and B,
both trusting the same operator key (as robots on one site do). Meanwhile this process captures
robot A's signed `run` on A's COMMAND channel and replays it, byte for byte, on robot B's: only
the robot id in the MAC keeps B from taking it. Prints one JSON line with what it saw."""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import lcm
from bimproj import msgs

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"


def scenario_two_robots(bin_dir: Path, work: Path, scenarios: dict[str, Path], timeout_s: float) -> None:
    key_file = work / "keys"
    fd = os.open(key_file, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write("ops " + os.urandom(32).hex() + "\n")
    ch = {r: msgs.channels.for_robot(r) for r in scenarios}
    lc = lcm.LCM(URL)
    captured: dict[str, bytes] = {}  # robot -> its operator's `run`, as sent
    acks: dict[str, list[Any]] = {r: [] for r in scenarios}
    status: dict[str, Any] = {}

    def on_command(robot: str) -> Any:
        def h(_c: str, data: bytes) -> None:
            m = msgs.TYPES["command_t"].decode(data)
            if m.verb == "run" and robot not in captured:
                captured[robot] = data
        return h

    for r in scenarios:
        lc.subscribe(ch[r].COMMAND, on_command(r))
        lc.subscribe(ch[r].COMMAND_ACK, lambda _c, d, r=r: acks[r].append(msgs.TYPES["command_ack_t"].decode(d)))
        lc.subscribe(ch[r].STATUS, lambda _c, d, r=r: status.__setitem__(r, msgs.TYPES["status_t"].decode(d)))
    sims = {}
    for r, sc in scenarios.items():
        out = work / r
        log = (work / f"sim-{r}.log").open("w")
        sims[r] = subprocess.Popen(
            [str(bin_dir / "bimproj-sim"), "run", str(sc), "--out", str(out), "--daemon", str(bin_dir / "bimprojd"),
             "--operator", "run", "--robot", r, "--in-netns", "--key-file", str(key_file), "--key-id", "ops"],
            stdout=log, stderr=subprocess.STDOUT)
    replayed_nonce = None
    cli_status: dict[str, Any] = {}
    cli_trigger: dict[str, Any] = {}
    end = time.monotonic() + timeout_s
    while any(p.poll() is None for p in sims.values()) and time.monotonic() < end:
        if select.select([lc.fileno()], [], [], 0.05)[0]:
            lc.handle()
        # A's `run`, captured on A's channel, replayed on B's once B's daemon is up (it answers).
        if replayed_nonce is None and "A" in captured and "B" in status:
            lc.publish(ch["B"].COMMAND, captured["A"])
            replayed_nonce = int(msgs.TYPES["command_t"].decode(captured["A"]).nonce)
        # The CLI addresses one robot (after B's answer to the replay is in: while a command line
        # runs, this process does not read the bus). `bimproj status --robot A` sees A's daemon;
        # `bimproj relocalize --robot A` during A's run is signed for A, answered by A, and refused
        # (a run is in progress), which changes nothing.
        replay_answered = replayed_nonce is not None and any(a.nonce == replayed_nonce for a in acks["B"])
        a_running = any(a.verb == "run" and a.result == a.RESULT_ACCEPTED for a in acks["A"])
        if replay_answered and a_running and not cli_status:
            r = subprocess.run([str(bin_dir / "bimproj"), "status", "--robot", "A", "--lcm-url", URL, "--timeout", "10"],
                               capture_output=True, text=True, timeout=60)
            cli_status = {"rc": r.returncode, "stdout": r.stdout, "stderr": r.stderr[-500:]}
            r = subprocess.run([str(bin_dir / "bimproj"), "relocalize", "--robot", "A", "--key-file", str(key_file),
                                "--key-id", "ops", "--lcm-url", URL, "--timeout", "10", "--json"],
                               capture_output=True, text=True, timeout=60)
            cli_trigger = {"rc": r.returncode, "stdout": r.stdout, "stderr": r.stderr[-500:]}
    for p in sims.values():
        if p.poll() is None:
            p.terminate()
            p.wait(timeout=30)
    t_end = time.monotonic() + 2
    while time.monotonic() < t_end:  # late acks
        if select.select([lc.fileno()], [], [], 0.05)[0]:
            lc.handle()
    replay_ack = next(({"result": int(a.result), "reason": a.reason} for a in acks["B"] if a.nonce == replayed_nonce), None)
    print(json.dumps({"rc": {r: p.returncode for r, p in sims.items()}, "replayed_nonce": replayed_nonce,
                      "replay_ack_on_B": replay_ack, "cli_status": cli_status, "cli_trigger": cli_trigger,
                      "acks": {r: [(a.verb, int(a.result), int(a.nonce)) for a in v] for r, v in acks.items()},
                      "captured": sorted(captured)}))
    sys.stdout.flush()
