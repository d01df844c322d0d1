# SPDX-License-Identifier: Apache-2.0
"""Shared fixtures: where the build put its programs, and a private network namespace runner."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("BIMPROJ_BUILD_DIR", ROOT / "build"))
BIN = BUILD / "bin"
# Real IFC models from authoring tools (third-party files with their own terms, not in the
# repository): BIMPROJ_IFC_DIR, else the folder beside the checkout. Without them the tests that
# use them skip, and the run's summary says how many and why (pytest_terminal_summary below).
SHARED_IFC = Path(os.environ.get("BIMPROJ_IFC_DIR", ROOT.parent / "shared" / "data" / "ifc"))
# The shipped real-model scenarios name their model `${BIMPROJ_IFC_DIR}/...` (config/scenarios):
# the folder found above is the one they load from.
if SHARED_IFC.is_dir():
    os.environ.setdefault("BIMPROJ_IFC_DIR", str(SHARED_IFC))


def shipped_scenarios() -> list[Path]:
    """config/scenarios/*.yaml, less those whose paths name an environment variable that is not
    set (a real-model scenario without the models): they cannot load, and say so when run."""
    from bimproj_sim.scenario import unset_variables

    return [p for p in sorted((ROOT / "config" / "scenarios").glob("*.yaml")) if not unset_variables(p)]


# `make test SANITIZE=1`: tools/run-tests.sh sets BIMPROJ_SANITIZE=1 (and preloads libasan, which
# also marks a run started by hand). Every native call is then several times slower: process
# tests scale their wall-clock budgets by SLOWDOWN instead of failing on time, and tests whose
# only point is time or statistics over many repetitions are skipped or shrunk (each says why).
SANITIZED = os.environ.get("BIMPROJ_SANITIZE") == "1" or "libasan" in os.environ.get("LD_PRELOAD", "")
SLOWDOWN = 6 if SANITIZED else 1
#: Under the sanitizer no single test may take longer than this [s] ($BIMPROJ_TEST_TIMEOUT):
#: one hung process test must not hold the whole suite (issue 13: it had not ended after 48 min).
SANITIZED_TEST_LIMIT_S = int(os.environ.get("BIMPROJ_TEST_TIMEOUT", "900"))

# Run a shell snippet in a fresh network namespace whose only interface is a multicast-capable
# loopback: LCM traffic of the test can never leave the machine (DESIGN.md §7).
NETNS_PRELUDE = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && "


def netns_available() -> bool:
    if not shutil.which("unshare") or not shutil.which("ip"):
        return False
    r = subprocess.run(["unshare", "--net", "sh", "-c", NETNS_PRELUDE + "true"], capture_output=True)
    return r.returncode == 0


@pytest.fixture(scope="session")
def bin_dir() -> Path:
    assert (BIN / "bimprojd").exists(), f"build first: {BIN}/bimprojd missing"
    return BIN


@pytest.fixture(scope="session")
def netns() -> str:
    if not netns_available():
        pytest.fail("cannot create a private network namespace (need root or user namespaces, and iproute2)")
    return NETNS_PRELUDE


_REAL_MODEL_SKIP = "real IFC models not found at"


@pytest.fixture(scope="session")
def shared_ifc() -> Path:
    if not SHARED_IFC.is_dir():
        pytest.skip(f"{_REAL_MODEL_SKIP} {SHARED_IFC} (set BIMPROJ_IFC_DIR)")
    return SHARED_IFC


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """One line at the end of the run when real-model tests did not run, so a green run on a
    machine without the models does not read as if they had passed."""
    skipped = [r for r in terminalreporter.stats.get("skipped", [])
               if isinstance(r.longrepr, tuple) and _REAL_MODEL_SKIP in str(r.longrepr[2])]
    if skipped:
        terminalreporter.write_line(
            f"real-model tests: {len(skipped)} skipped, {_REAL_MODEL_SKIP} {SHARED_IFC} "
            "(set BIMPROJ_IFC_DIR)", yellow=True, bold=True)
@pytest.fixture(autouse=True)
def _sanitized_time_limit(request: pytest.FixtureRequest) -> Iterator[None]:
    """Under the sanitizer, fail a test that runs past SANITIZED_TEST_LIMIT_S (SIGALRM; the
    exception unwinds through subprocess.run, which kills its child)."""
    if not SANITIZED or SANITIZED_TEST_LIMIT_S <= 0:
        yield
        return

    def expired(signum: int, frame: object) -> None:
        pytest.fail(f"{request.node.nodeid}: over {SANITIZED_TEST_LIMIT_S} s under the sanitizer "
                    "($BIMPROJ_TEST_TIMEOUT)", pytrace=False)

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(SANITIZED_TEST_LIMIT_S)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
