# SPDX-License-Identifier: Apache-2.0
"""The Debian packaging (debian/, `make deb`) stays true to what `make install` installs: every
installed file belongs to exactly one package, every package's list matches something, the payload
carries no Python, and the package version is the library's. `make deb` (a full rebuild plus
lintian) and `make package-test` (a fresh Debian 12 chroot, root, minutes) check the packages
themselves; this check is the part cheap enough for every `make test`."""

from __future__ import annotations

import fnmatch
import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DEB = ROOT / "debian"


def _packages() -> list[str]:
    return re.findall(r"^Package:\s*(\S+)", (DEB / "control").read_text(), flags=re.M)


def _patterns(name: str) -> list[str]:
    lines = (DEB / name).read_text().splitlines()
    return [ln.split()[0] for ln in lines if ln.strip() and not ln.startswith("#")]


def _matches(pattern: str, path: str) -> bool:
    pattern = pattern.rstrip("/")
    return fnmatch.fnmatch(path, pattern) or path.startswith(pattern + "/")


@pytest.fixture(scope="module")
def staged(bin_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """`cmake --install --prefix /usr` staged into a scratch root, as debian/rules does (the host
    venv component needs PyPI and is made by `make deb` only)."""
    root = tmp_path_factory.mktemp("debroot")
    r = subprocess.run(["cmake", "--install", str(bin_dir.parent), "--prefix", "/usr"], capture_output=True,
                       text=True, timeout=120, env={**os.environ, "DESTDIR": str(root)})
    assert r.returncode == 0, r.stderr
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() or p.is_symlink())


def test_every_installed_file_is_in_exactly_one_package(staged: list[str]) -> None:
    owners: dict[str, list[str]] = {f: [] for f in staged}
    ignored = _patterns("not-installed")
    for pkg in _packages():
        for pat in _patterns(f"{pkg}.install"):
            hits = [f for f in staged if _matches(pat, f)]
            if pat.rstrip("/") != "usr/lib/bimproj/venv":  # made by the host-venv component
                assert hits, f"{pkg}.install: {pat} matches nothing `make install` writes"
            for f in hits:
                owners[f].append(pkg)
    orphans = [f for f, o in owners.items() if not o and not any(_matches(p, f) for p in ignored)]
    assert not orphans, f"installed but in no package (debian/*.install): {orphans}"
    doubles = {f: o for f, o in owners.items() if len(o) > 1}
    assert not doubles, doubles


def test_payload_package_has_no_python_and_the_host_has_the_wrappers(staged: list[str]) -> None:
    payload = [f for f in staged for p in _patterns("bimproj-payload.install") if _matches(p, f)]
    assert "usr/bin/bimprojd" in payload and "etc/bimproj/bimprojd.conf" in payload
    assert not [f for f in payload if f.endswith(".py") or "python" in f], payload
    host = [f for f in staged for p in _patterns("bimproj-host.install") if _matches(p, f)]
    assert {"usr/bin/bimproj", "usr/bin/bimproj-sim"} <= set(host)
    # The installed wrappers run the private venv beside the package, never a checkout's.
    for w in ("bimproj", "bimproj-sim"):
        text = (ROOT / ("bindings/bimproj.in" if w == "bimproj" else "sim/bimproj-sim.in")).read_text()
        assert "@WRAP_PYTHON@" in text
    text = (ROOT / "bindings/CMakeLists.txt").read_text()
    assert 'set(WRAP_PYTHON "\\${prefix}/${CMAKE_INSTALL_LIBDIR}/bimproj/venv/bin/python3")' in text


def test_package_version_is_the_library_version() -> None:
    h = (ROOT / "libcore/include/bimproj/bimproj.h").read_text()
    version = re.search(r'#define BIMPROJ_VERSION_STRING "([^"]+)"', h).group(1)  # type: ignore[union-attr]
    first = (DEB / "changelog").read_text().splitlines()[0]
    assert first.startswith(f"bimproj ({version})"), first


def test_host_lock_pins_every_runtime_dependency_with_a_hash() -> None:
    import tomllib

    deps = tomllib.loads((ROOT / "bindings/python/pyproject.toml").read_text())["project"]["dependencies"]
    lock = {}
    for ln in (ROOT / "bindings/python/requirements-host.lock").read_text().splitlines():
        if ln and not ln.startswith("#"):
            m = re.fullmatch(r"([a-z0-9-]+)==(\S+) --hash=sha256:[0-9a-f]{64}", ln)
            assert m, ln
            lock[m.group(1)] = m.group(2)
    pins = {}
    for ln in (ROOT / "bindings/python/requirements.txt").read_text().splitlines():
        ln = ln.split("#")[0].strip()
        if "==" in ln:
            name, v = ln.split("==")
            pins[name.lower().replace("_", "-")] = v
    for d in deps:
        name = re.split(r"[<>=!~ ]", d)[0].lower()
        assert lock.get(name) == pins.get(name), (name, lock.get(name), pins.get(name))


def test_every_lintian_override_is_explained_and_no_program_lacks_a_man_page() -> None:
    """Each override sits under a comment that says why (a run of overrides may share one); none
    excuses a missing man page any more: the build makes them (docs/man/, test_man_pages.py)."""
    unexplained, manpage = [], []
    for f in sorted(DEB.glob("*.lintian-overrides")):
        explained = False
        for n, ln in enumerate(f.read_text().splitlines(), 1):
            if ln.startswith("#"):
                explained = True
            elif not ln.strip():
                explained = False
            else:
                if not explained:
                    unexplained.append(f"{f.name}:{n}")
                if "no-manual-page" in ln:
                    manpage.append(f"{f.name}:{n}")
    assert not unexplained, unexplained
    assert not manpage, manpage
