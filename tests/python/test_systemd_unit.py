# SPDX-License-Identifier: Apache-2.0
"""The installed systemd unit (config/systemd/bimprojd.service.in, written by `make install`):
systemd itself judges it, as `systemd-analyze` would on the payload computer."""

from __future__ import annotations

import configparser
import shutil
import subprocess
from pathlib import Path

import pytest

ANALYZE = shutil.which("systemd-analyze")
pytestmark = pytest.mark.skipif(ANALYZE is None, reason="systemd-analyze not installed (Debian package systemd)")


@pytest.fixture(scope="module")
def unit(bin_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    prefix = tmp_path_factory.mktemp("prefix")
    r = subprocess.run(["cmake", "--install", str(bin_dir.parent), "--prefix", str(prefix)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    units = list(prefix.rglob("bimprojd.service"))
    assert len(units) == 1, units
    return units[0]


def test_unit_verifies_and_runs_the_installed_binary(unit: Path) -> None:
    r = subprocess.run([ANALYZE, "verify", str(unit)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    svc = configparser.ConfigParser(strict=False, interpolation=None)
    svc.read_string(unit.read_text())
    start = svc["Service"]["ExecStart"].split()
    assert Path(start[0]).is_file() and Path(start[0]).name == "bimprojd", start
    assert "--safe-state" in svc["Service"]["ExecStopPost"]


def test_unit_never_runs_as_root_and_its_exposure_is_at_most_2_5(unit: Path) -> None:
    svc = configparser.ConfigParser(strict=False, interpolation=None)
    svc.read_string(unit.read_text())
    assert svc["Service"].get("User", "root") not in ("root", "0", "")
    assert svc["Service"].get("DynamicUser", "no") == "no"  # the state directory outlives a run
    # --threshold is in tenths of systemd's 0-10 exposure scale: fails above 2.5.
    r = subprocess.run([ANALYZE, "security", "--offline=yes", "--threshold=25", str(unit)],
                       capture_output=True, text=True, timeout=60)
    level = [ln for ln in r.stdout.splitlines() if "Overall exposure level" in ln]
    assert r.returncode == 0, level or r.stdout[-2000:] + r.stderr
