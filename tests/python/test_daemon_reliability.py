# SPDX-License-Identifier: Apache-2.0
"""Issue 13 items 2, 3 and 6, short: the real bimprojd under OS1-64 load, bad commands and
SIGKILL (tools/daemon_reliability.py, which `make reliability` runs at full length), each run in
a private network namespace. Only invariants are asserted; the figures (rates, RSS, CPU,
recovery times) depend on this shared machine and go to `make reliability`'s report."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from conftest import ROOT, SLOWDOWN

TOOL = ROOT / "tools" / "daemon_reliability.py"


def _run(netns: str, bin_dir: Path, work: Path, *args: str, timeout: float) -> dict:
    r = subprocess.run(["unshare", "--net", "sh", "-c", netns + 'exec "$@"', "sh", sys.executable, str(TOOL), args[0],
                        str(bin_dir), str(work), *args[1:]],
                       capture_output=True, text=True, timeout=timeout * SLOWDOWN, env=dict(os.environ))
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    out = json.loads(r.stdout.strip().splitlines()[-1])
    print(json.dumps(out, indent=1))
    return out


def test_nominal_load_loses_nothing_and_2x_never_loses_a_command(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    # 10 s each of full OS1-64 sweeps (65,536 points, 1.4 MB), at half the rate (10 Hz sweeps,
    # 50 Hz odometry; under the sanitizer, 6x slower, an eighth). Why not the full rate: the loss
    # this machine shows at 20 Hz is the kernel's, not the daemon's: the socket's 4 MB receive buffer
    # (net.core.rmem_max) holds 0.14 s of 20 Hz sweeps, and on this shared 2-core VM at load 5-9 the
    # daemon's process is sometimes not scheduled for longer (`make reliability`, 120 s at 20 Hz: a
    # 0.5 s stall, 61 datagrams dropped by the kernel). Half the rate doubles what a stall may last.
    rate = 0.5 if SLOWDOWN == 1 else 0.125
    nom = _run(netns, bin_dir, tmp_path / "1x", "load", "--seconds", "10", "--rate", str(rate), timeout=120)
    assert nom["scan_points"] == 65536 and nom["scans_sent"] >= 150 * rate and nom["daemon_exit"] == 0, nom
    assert nom["lost_messages"] == 0 and nom["scans_received"] == nom["scans_sent"], nom
    assert nom["kernel_udp_drops"] == 0, nom
    assert nom["odometry_received"] == nom["odometry_sent"] and nom["commands_lost"] == 0, nom
    assert nom["msgs_rejected"] == 0 and nom["state_end"] == "ALIGNED", nom
    assert nom["peak_rss_mb"] and nom["cpu_per_core"]["threads"]["main"] > 0, nom
    # The 2x (40 Hz sweeps, 200 Hz odometry), with a map that makes every sweep cost more
    # (1 cm voxels, scan-to-map ICP) and an inbox of 2 sweeps, so that the loop falls behind: the
    # daemon loses no command (a datagram the kernel dropped on the full socket buffer, counted in
    # kernel_udp_drops, never reached it: then the command's loss is the kernel's), and what the
    # rule shed STATUS counts and the log says.
    x2 = _run(netns, bin_dir, tmp_path / "2x", "load", "--seconds", "10", "--rate", str(4 * rate), "--max-queued-scans", "2",
              "--conf", "map.icp = 1;map.voxel_size_m = 0.01", timeout=120)
    assert x2["commands_sent"] >= 15, x2
    assert x2["commands_lost"] == 0 or x2["kernel_udp_drops"] > 0, x2
    assert x2["daemon_exit"] == 0 and x2["msgs_rejected"] == 0, x2
    assert 0 <= x2["shed_scans"] <= x2["scans_received"] <= x2["scans_sent"], x2
    assert (x2["shed_log_lines"] > 0) == (x2["shed_scans"] > 0), x2


def test_no_bad_command_is_accepted(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    p = _run(netns, bin_dir, tmp_path, "probe", timeout=120)
    assert p["controls_accepted"] == 2, p  # a good command is seen accepted, before and after
    assert p["accepted_bad_commands"] == 0 and p["probes"] >= 20, p
    assert p["unexpected"] == [], p["unexpected"]
    assert p["daemon_alive_to_the_end"] and p["daemon_exit"] == 0 and p["state_end"] == "ALIGNED", p
    kinds = {r["probe"] for r in p["results"]}
    for k in ("unsigned (MAC all zero)", "signed with another key", "bad MAC (one byte changed)",
              "replayed (the first good stop's bytes again)", "stale timestamp (60 s old)", "signed for robot R2",
              "truncated (last 5 bytes cut)", "unknown command name (signed)", "oversize (20 kB goal id, signed)"):
        assert k in kinds, k


def test_sigkill_restarts_back_to_the_saved_alignment(netns: str, bin_dir: Path, tmp_path: Path) -> None:
    # RestartSec 0 here (the unit's 2 s only adds a wait); make reliability uses the unit's.
    k = _run(netns, bin_dir, tmp_path, "sigkill", "--kills", "5", "--restart-sec", "0", timeout=180)
    assert k["kills"] == 5 and k["daemon_exit"] == 0 and k["state_end"] == "ALIGNED", k
    assert k["kill_to_back_s"]["max"] is not None and k["kill_to_first_status_s"]["max"] is not None, k
    assert k["kill_to_back_s"]["p50"] >= k["kill_to_first_status_s"]["p50"] > 0, k
