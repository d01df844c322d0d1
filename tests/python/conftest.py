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
SHARED_IFC = ROOT.parent / "shared" / "data" / "ifc"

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


@pytest.fixture(scope="session")
def shared_ifc() -> Path:
    if not SHARED_IFC.is_dir():
        pytest.skip(f"shared IFC models not found at {SHARED_IFC}")
    return SHARED_IFC
