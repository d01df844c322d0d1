# SPDX-License-Identifier: Apache-2.0
"""The installed systemd unit (config/systemd/bimprojd.service.in, written by `make install`):
systemd itself judges it, as `systemd-analyze` would on the payload computer."""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ANALYZE = shutil.which("systemd-analyze")
pytestmark = pytest.mark.skipif(ANALYZE is None, reason="systemd-analyze not installed (Debian package systemd)")


@pytest.fixture(scope="module")
def staged(bin_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`make install PREFIX=/usr` staged into a scratch root (DESTDIR), as the payload package is."""
    root = tmp_path_factory.mktemp("root")
    r = subprocess.run(["cmake", "--install", str(bin_dir.parent), "--prefix", "/usr"],
                       capture_output=True, text=True, timeout=120, env={**os.environ, "DESTDIR": str(root)})
    assert r.returncode == 0, r.stderr
    return root


@pytest.fixture(scope="module")
def unit(staged: Path) -> Path:
    units = list(staged.rglob("bimprojd.service"))
    assert len(units) == 1, units
    return units[0]


def _pkg_dir(pc: str, var: str, fallback: str) -> str:
    r = subprocess.run(["pkg-config", f"--variable={var}", pc], capture_output=True, text=True)
    return r.stdout.strip() or fallback


def test_install_puts_unit_sysusers_and_udev_rule_where_systemd_and_udev_look(staged: Path) -> None:
    """Whatever the prefix, the directories are the ones systemd's and udev's pkg-config files
    name (an /opt prefix used to hide the unit from systemd)."""
    unitdir = _pkg_dir("systemd", "systemdsystemunitdir", "/lib/systemd/system")
    sysusers = _pkg_dir("systemd", "sysusersdir", "/usr/lib/sysusers.d")
    udev = _pkg_dir("udev", "udevdir", "/lib/udev")
    for f in (f"{unitdir}/bimprojd.service", f"{sysusers}/bimproj.conf", f"{udev}/rules.d/60-bimproj-gpio.rules"):
        assert (staged / f.lstrip("/")).is_file(), f


def test_unit_verifies_and_runs_the_installed_binary(staged: Path, unit: Path) -> None:
    # systemd judges the unit inside the staged root (so ExecStart must exist there), which needs
    # the targets and slices every unit depends on: this machine's own, copied in.
    for f in [*Path("/lib/systemd/system").glob("*.target"), *Path("/lib/systemd/system").glob("*.slice")]:
        if not (unit.parent / f.name).exists():
            shutil.copyfile(f, unit.parent / f.name)
    r = subprocess.run([ANALYZE, "verify", f"--root={staged}", "/" + str(unit.relative_to(staged))],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    svc = configparser.ConfigParser(strict=False, interpolation=None)
    svc.read_string(unit.read_text())
    start = svc["Service"]["ExecStart"].split()
    assert start[0] == "/usr/bin/bimprojd" and (staged / start[0].lstrip("/")).is_file(), start
    assert start[start.index("--config") + 1] == "/etc/bimproj/bimprojd.conf", start
    assert "--safe-state" in svc["Service"]["ExecStopPost"]
    # Without deployment keys the unit is skipped, not failed (no restart loop on a fresh install).
    assert svc["Unit"]["ConditionPathExists"] == "/etc/bimproj/keys"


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
