# SPDX-License-Identifier: Apache-2.0
"""The Python code is ruff-clean (the rules in bindings/python/pyproject.toml) and type-checks
(mypy): a failure fails `make test`."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_ruff_clean() -> None:
    targets = [p for p in (ROOT / "bindings/python", ROOT / "tests", ROOT / "sim") if p.is_dir()]
    r = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "--config", str(ROOT / "bindings/python/pyproject.toml"), *map(str, targets)],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_mypy_clean(tmp_path: Path) -> None:
    """The package and the simulator type-check (the sim imports the package: one run sees both)."""
    import os

    env = dict(os.environ, MYPYPATH=str(ROOT / "bindings/python"))
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "bindings/python/pyproject.toml"),
         "--cache-dir", str(tmp_path / "mypy-cache"), "-p", "bimproj", "-p", "bimproj_sim"],
        capture_output=True, text=True, env=env, cwd=ROOT / "sim",
    )
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr


def test_every_source_file_carries_the_licence() -> None:
    """LICENSE is Apache-2.0; every tracked source, build and config file says so in its first
    lines (SPDX), so a file copied out of the tree still names its terms."""
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        import pytest

        pytest.skip("not a git checkout: the tracked-file list is git's")
    exts = {".cpp", ".hpp", ".h", ".c", ".lcm", ".py", ".sh", ".cmake", ".yaml", ".yml", ".conf", ".toml", ".rules",
            ".sysusers", ".txt", ".in", ".map", ".h2m"}
    missing = []
    for f in out.stdout.split():
        p = ROOT / f
        if (p.suffix in exts or p.name == "Makefile") and p.is_file():
            if "SPDX-License-Identifier: Apache-2.0" not in p.read_text(errors="replace")[:400]:
                missing.append(f)
    assert not missing, missing
    assert "Apache License" in (ROOT / "LICENSE").read_text()[:200]


_CITE = re.compile(r"§(\d+(?:\.\d+)*)(?:-(\d+(?:\.\d+)*))?")


def section_citations(text: str, default: str = "") -> list[tuple[int, str, str, list[str]]]:
    """(line, qualifier, as written, places) of every "§" citation in text. The qualifier is the
    word before it, "DESIGN.md" or "paper", also for the rest of a list ("DESIGN.md §1, §5") or
    range ("DESIGN.md §4.1-4.3", "DESIGN.md §7.2-3" = 7.2 and 7.3); else `default` ("" = bare)."""
    found = []
    qualifier, prev_end = "", -1
    for m in _CITE.finditer(text):
        before = text[max(0, m.start() - 16):m.start()]
        if q := re.search(r"(DESIGN\.md|paper)\s+$", before):
            qualifier = q.group(1)
        elif not (prev_end >= 0 and re.fullmatch(r"(?:'s)?[\s,;]*(?:(?:and|or)\s+)?", text[prev_end:m.start()])):
            qualifier = default
        prev_end = m.end()
        first, last = m.group(1), m.group(2)
        places = [first]
        if last:
            head, _, lo = first.rpartition(".")
            last_head, _, hi = last.rpartition(".") if "." in last else (head, "", last)
            places = ([f"{head}.{i}" if head else str(i) for i in range(int(lo), int(hi) + 1)]
                      if head == last_head else [first, last])
        found.append((text.count("\n", 0, m.start()) + 1, qualifier, m.group(0), places))
    return found


def test_section_citations_are_read_as_written() -> None:
    # The bare one is escaped so that this file passes its own check.
    got = section_citations("see DESIGN.md §1, §5 and §7.2-3; paper §3.1.2 (\u00a74.1)\nalso DESIGN.md §4.1-4.3")
    assert [(q, p) for _, q, _, p in got] == [
        ("DESIGN.md", ["1"]), ("DESIGN.md", ["5"]), ("DESIGN.md", ["7.2", "7.3"]), ("paper", ["3.1.2"]),
        ("", ["4.1"]), ("DESIGN.md", ["4.1", "4.2", "4.3"])]
    assert got[-1][0] == 2


def test_every_design_section_a_file_cites_exists() -> None:
    """Code and docs cite the design as "DESIGN.md §n" or "DESIGN.md §n.m" (section n, its
    numbered item m), the paper as "paper §n" (section_citations above). Each cited place of the
    design must exist in docs/DESIGN.md, the copy that ships with the repository; a bare "§n"
    outside DESIGN.md itself is an error, as a reader could not tell which document it means."""
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        import pytest

        pytest.skip("not a git checkout: the tracked-file list is git's")
    design = (ROOT / "docs" / "DESIGN.md").read_text()
    places: set[str] = set()
    section = ""
    for line in design.splitlines():
        if m := re.match(r"## (\d+)\.", line):
            section = m.group(1)
            places.add(section)
        elif section and (m := re.match(r"(\d+)\. ", line)):
            places.add(f"{section}.{m.group(1)}")
    missing, bare = [], []
    for f in out.stdout.split():
        p = ROOT / f
        if not p.is_file() or p.suffix in {".ifc", ".png", ".bpmap", ".whl"}:
            continue
        default = "DESIGN.md" if f == "docs/DESIGN.md" else ""
        for line, qualifier, written, cited in section_citations(p.read_text(errors="replace"), default):
            if not qualifier:
                bare.append(f"{f}:{line}: {written}")
            elif qualifier == "DESIGN.md":
                missing += [f"{f}:{line}: §{c}" for c in cited if c not in places]
    assert not missing, f"cited but not in docs/DESIGN.md: {missing}"
    assert not bare, f'say "DESIGN.md §n" or "paper §n": {bare}'


def test_the_product_names_nothing_beside_the_checkout() -> None:
    """Issue #14: the product and its docs stand alone. Nothing in them points at a folder beside
    the checkout (the test suite's optional third-party IFC files are found through
    $BIMPROJ_IFC_DIR, tests/python/conftest.py)."""
    dirs = ["README.md", "docs", "daemon", "libcore", "bindings", "sim", "config", "lcmtypes", "debian", "tools"]
    r = subprocess.run(["grep", "-rnI", "--exclude-dir=__pycache__", r"\.\./shared", *dirs], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 1 and not r.stdout, r.stdout + r.stderr


# libcore's functions still over 100 lines, each with the reason it is not split yet (issue 15):
# the list may only shrink. A new long function, or one of these growing past its bound, fails.
_LONG_LIBCORE = {
    # counted in clang-format's layout (.clang-format), which spreads the same code over more lines
    "Planner::run": (300, "the goal search's later stages (view costs, per-target checks, set cover, reasons) are still one function"),
}


def test_no_function_over_100_lines_in_daemon_or_new_in_libcore() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("function_lengths", ROOT / "tools" / "function_lengths.py")
    assert spec is not None and spec.loader is not None
    fl = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fl)
    daemon = [f for f in fl.functions([ROOT / "daemon" / "src"]) if f[0] > 100]
    assert not daemon, f"daemon functions over 100 lines (split them into named steps): {daemon}"
    libcore = [f for f in fl.functions([ROOT / "libcore"]) if f[0] > 100]
    assert libcore, "tools/function_lengths.py found nothing in libcore: ctags output changed?"
    bad = [(n, p, line, q) for n, p, line, q in libcore if q not in _LONG_LIBCORE or n > _LONG_LIBCORE[q][0]]
    assert not bad, f"libcore functions over 100 lines not on the list (or longer than listed): {bad}"


def test_cpp_sources_are_clang_formatted() -> None:
    """Every tracked C/C++ file is in the layout .clang-format describes (clang-format 14, the
    Debian 12 one: another version lays some constructs out differently). Fix with
    `git ls-files '*.cpp' '*.hpp' '*.h' '*.c' | xargs clang-format-14 -i`."""
    import shutil

    import pytest

    out = subprocess.run(["git", "ls-files", "*.cpp", "*.hpp", "*.h", "*.c"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout: the tracked-file list is git's")
    tool = shutil.which("clang-format-14")
    assert tool, "clang-format-14 is missing: `make test` installs it (tools/deps/test.txt)"
    files = out.stdout.split()
    assert len(files) > 100, files
    r = subprocess.run([tool, "--dry-run", "--Werror", *files], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, "not in clang-format's layout:\n" + "\n".join(
        sorted({line.split(":")[0] for line in r.stderr.splitlines() if ": error:" in line}))
