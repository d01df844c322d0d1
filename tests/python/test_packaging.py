# SPDX-License-Identifier: Apache-2.0
"""The Python package as a user installs it: `pip install bindings/python` against an installed
libbimproj (`make install`), with no checkout, build tree or BIMPROJ_* variable to lean on."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_package_version_is_the_library_version() -> None:
    h = (ROOT / "libcore/include/bimproj/bimproj.h").read_text()
    v = ".".join(re.search(rf"#define BIMPROJ_VERSION_{k} (\d+)", h).group(1) for k in ("MAJOR", "MINOR", "PATCH"))
    meta = tomllib.loads((ROOT / "bindings/python/pyproject.toml").read_text())["project"]
    assert meta["version"] == v
    assert meta["scripts"]["bimproj"] == "bimproj.cli:main"
    req = {ln.split("==")[0].lower() for ln in (ROOT / "bindings/python/requirements.txt").read_text().splitlines()
           if ln and not ln.startswith("#")}
    for dep in meta["dependencies"]:  # every runtime range is pinned for the venv too
        assert re.split(r"[<>=]", dep)[0].lower() in req, dep


def test_pip_install_runs_against_an_installed_library(bin_dir: Path, tmp_path: Path) -> None:
    prefix, site, src = tmp_path / "prefix", tmp_path / "site", tmp_path / "src"
    # Staged (DESTDIR), then moved: the systemd/udev files go to absolute directories, and the
    # installed tree must work wherever it lands.
    stage = tmp_path / "stage"
    r = subprocess.run(["cmake", "--install", str(bin_dir.parent), "--prefix", "/opt/bimproj"], capture_output=True,
                       text=True, timeout=120, env={**os.environ, "DESTDIR": str(stage)})
    assert r.returncode == 0, r.stderr
    (stage / "opt/bimproj").rename(prefix)
    shutil.copytree(ROOT / "bindings/python", src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    # No build isolation: the venv's own setuptools and wheel, so no network is needed.
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--target", str(site), str(src)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    env = {k: v for k, v in os.environ.items() if not k.startswith("BIMPROJ_") and k != "PYTHONPATH"}
    env.update(PYTHONPATH=str(site), LD_LIBRARY_PATH=str(prefix / "lib"))
    code = ("import bimproj, bimproj.msgs as m, bimproj._native as n; "
            "print(bimproj.__version__, n.library_path(), m._dir, len(m.TYPES))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=60)
    assert r.returncode == 0, r.stderr
    version, lib, types_dir, n = r.stdout.split()
    assert Path(lib).is_relative_to(prefix) and Path(types_dir) == (prefix / "lib/bimproj/python/bimproj").resolve()
    assert int(n) >= 10
    # The console script pip wrote: `bimproj` itself, from the installed package.
    r = subprocess.run([str(site / "bin" / "bimproj"), "--version"], capture_output=True, text=True, env=env,
                       cwd=tmp_path, timeout=60)
    assert r.returncode == 0 and version in r.stdout + r.stderr, r.stdout + r.stderr
