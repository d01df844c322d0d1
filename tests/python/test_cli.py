# SPDX-License-Identifier: Apache-2.0
"""The command-line programs as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import bimproj


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(list(args), capture_output=True, text=True, timeout=60)


def test_versions_agree(bin_dir: Path) -> None:
    d = run(str(bin_dir / "bimprojd"), "--version")
    c = run(str(bin_dir / "bimproj"), "--version")
    p = run(sys.executable, "-c", "import bimproj; print(bimproj.__version__)")
    assert d.returncode == c.returncode == p.returncode == 0, (d.stderr, c.stderr, p.stderr)
    v = bimproj.__version__
    assert d.stdout.strip() == f"bimprojd {v}"
    assert c.stdout.strip() == f"bimproj {v}"
    assert p.stdout.strip() == v


def test_daemon_help_and_config_errors(bin_dir: Path, tmp_path: Path) -> None:
    r = run(str(bin_dir / "bimprojd"), "--help")
    assert r.returncode == 0 and "--check-config" in r.stdout
    r = run(str(bin_dir / "bimprojd"), "--bogus")
    assert r.returncode == 2 and "unknown option" in r.stderr
    bad = tmp_path / "bad.conf"
    bad.write_text("safety.pose_max_age_s = fast\n")
    r = run(str(bin_dir / "bimprojd"), "--config", str(bad), "--check-config")
    assert r.returncode == 3
    assert r.stderr.strip().splitlines() == [f"bimprojd: error: {bad}: line 1: safety.pose_max_age_s: 'fast' is not a number"]
    r = run(str(bin_dir / "bimprojd"), "--config", str(tmp_path / "none.conf"), "--check-config")
    assert r.returncode == 3 and "cannot open" in r.stderr


def test_sitemap_info(bin_dir: Path, tmp_path: Path) -> None:
    m = bimproj.SiteMap()
    m.source = "lab.ifc"
    m.add_surface("W1", bimproj.Label.WALL, [[0, 0, 0], [0, 5, 0], [0, 5, 3], [0, 0, 3]])
    p = tmp_path / "site.bpmap"
    m.save(p)
    r = run(str(bin_dir / "bimproj"), "sitemap", "info", str(p))
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["site_id"] == m.site_id and info["labels"] == {"wall": 1}
    p.write_bytes(p.read_bytes()[:20])
    r = run(str(bin_dir / "bimproj"), "sitemap", "info", str(p))
    assert r.returncode == 1
    assert r.stderr.startswith("bimproj: error: malformed or truncated data:") and "Traceback" not in r.stderr
    r = run(str(bin_dir / "bimproj"))
    assert r.returncode == 2


def test_align_hint_usage_errors(bin_dir: Path, tmp_path: Path) -> None:
    """`bimproj align --near ... --radius R` (issue 12): bad hints are one line and exit 2, before any key
    is read or anything is sent; `align --help` names them."""
    r = run(str(bin_dir / "bimproj"), "align", "--help")
    assert r.returncode == 0 and "--near" in r.stdout and "--radius" in r.stdout
    for args, needle in ((["--radius", "1"], "--radius needs --near"), (["--near", "1,2", "--radius", "-1"], "--radius must be"),
                         (["--near", "a=b"], "--near needs"), (["--near", " "], "--near needs")):
        r = run(str(bin_dir / "bimproj"), "align", *args, "--key-file", str(tmp_path / "none"), "--key-id", "ops")
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, (args, r.stderr)


def test_status_to_dict_expands_the_coverage() -> None:
    """`bimproj status` prints STATUS.coverage (what the map has and the rule wants) as an object."""
    from bimproj import msgs
    from bimproj.cli import status_to_dict

    s = msgs.TYPES["status_t"]()
    s.state_name, s.coverage.walls, s.coverage.walls_wanted, s.coverage.missing = "MAPPING", 1, 3, "1 of 3 wall planes"
    d = json.loads(json.dumps(status_to_dict(msgs.TYPES["status_t"].decode(s.encode()))))
    assert d["coverage"]["walls"] == 1 and d["coverage"]["walls_wanted"] == 3 and d["coverage"]["missing"].startswith("1 of 3")
    assert d["T_bim_base"]["position"] == [0.0, 0.0, 0.0]
