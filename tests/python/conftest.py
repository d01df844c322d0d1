# SPDX-License-Identifier: Apache-2.0
"""Shared fixtures: where the build put its programs, and a private network namespace runner."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("BIMPROJ_BUILD_DIR", ROOT / "build"))
BIN = BUILD / "bin"
# Real IFC models from authoring tools (third-party files with their own terms, not in the
# repository): BIMPROJ_IFC_DIR, else the folder beside the checkout. Without them the tests that
# use them skip, and the run's summary says how many and why (pytest_terminal_summary below).
SHARED_IFC = Path(os.environ.get("BIMPROJ_IFC_DIR", ROOT.parent / "shared" / "data" / "ifc"))

# Under `make test SANITIZE=1` every native call runs several times slower; process tests
# scale their wall-clock budgets by this factor instead of failing on time.
SLOWDOWN = 6 if "libasan" in os.environ.get("LD_PRELOAD", "") else 1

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
