# SPDX-License-Identifier: Apache-2.0
"""The man pages (docs/man/CMakeLists.txt): the build makes bimprojd(8), bimproj(1) and
bimproj-sim(1) from the programs' own --help (tools/gen-man.py, help2man) and bimprojd.conf(5)
from the shipped config/bimprojd.conf (tools/gen-conf-man.py). Here: each page is there, man
renders it without the warnings lintian reports, it names every subcommand, option and key the
program or file has today, and every installed program and the conffile get their page."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = {"bimprojd": "8", "bimproj": "1", "bimproj-sim": "1", "bimprojd.conf": "5"}
ENV = {**os.environ, "COLUMNS": "80", "LC_ALL": "C.UTF-8"}


@pytest.fixture(scope="module")
def man_dir(bin_dir: Path) -> Path:
    d = bin_dir.parent / "man"
    missing = [f"{n}.{s}" for n, s in PAGES.items() if not (d / f"{n}.{s}").is_file()]
    assert not missing, f"not built: {missing} in {d} (help2man is in tools/deps/build.txt; `make` installs it)"
    return d


def _plain(roff: str) -> str:
    """The page's roff with the escapes gen-man.py and help2man write undone, for searching."""
    return roff.replace("\\-", "-").replace("\\e", "\\").replace("\\&", "").replace("\\fB", "").replace("\\fI", "").replace("\\fR", "")


def _subsections(page: Path) -> dict[str, str]:
    parts = re.split(r'^\.SS "([^"]+)"$', page.read_text(), flags=re.M)
    return {parts[i]: _plain(parts[i + 1]) for i in range(1, len(parts) - 1, 2)}


def _help(*cmd: str) -> str:
    r = subprocess.run([*cmd, "--help"], capture_output=True, text=True, env=ENV, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize("page", [f"{n}.{s}" for n, s in PAGES.items()])
def test_page_renders_without_warnings(man_dir: Path, page: str) -> None:
    # lintian's manpage-has-errors-from-man runs exactly this and reports any stderr.
    r = subprocess.run(["man", "--warnings", "-E", "UTF-8", "-l", "-Tutf8", "-Z", str(man_dir / page)],
                       capture_output=True, text=True, env={**ENV, "MANROFFSEQ": ""}, timeout=60)
    assert r.returncode == 0 and not r.stderr, r.stderr
    assert len(r.stdout) > 1000


def test_bimproj_page_has_every_subcommand_and_option(man_dir: Path) -> None:
    """Walked from the parser itself (not from --help, which the page is made from): a subcommand
    or option added since the page was made, or one the generator missed, fails here."""
    from bimproj.cli import build_parser

    sections = _subsections(man_dir / "bimproj.1")
    missing: list[str] = []

    def walk(parser, path: list[str]) -> None:  # type: ignore[no-untyped-def]
        for action in parser._actions:
            if action.choices and hasattr(action, "_name_parser_map"):
                for name, sub in action._name_parser_map.items():
                    walk(sub, [*path, name])
            elif path and action.option_strings:
                text = sections.get("bimproj " + " ".join(path), "")
                missing.extend(f"bimproj {' '.join(path)} {o}" for o in action.option_strings if o not in text)
        if path and "bimproj " + " ".join(path) not in sections:
            missing.append("bimproj " + " ".join(path))

    walk(build_parser(), [])
    assert not missing, f"not in bimproj.1 (rebuild: the page is made from --help): {missing}"
    assert len(sections) >= 20
    # The exit codes are part of --help (the parser's epilog), so of the page.
    assert "14 run ended without every goal projected" in " ".join(_plain((man_dir / "bimproj.1").read_text()).split())


def test_sim_and_daemon_pages_have_every_option(bin_dir: Path, man_dir: Path) -> None:
    sections = _subsections(man_dir / "bimproj-sim.1")
    top = _help(str(bin_dir / "bimproj-sim"))
    subs = re.search(r"\{([a-z,]+)\}", top).group(1).split(",")  # type: ignore[union-attr]
    assert len(subs) >= 4
    for s in subs:
        opts = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", _help(str(bin_dir / "bimproj-sim"), s)))
        text = sections.get(f"bimproj-sim {s}")
        assert text is not None, f"no subsection for bimproj-sim {s}"
        assert not [o for o in opts if o not in text], (s, opts)
    daemon = _plain((man_dir / "bimprojd.8").read_text())
    opts = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", _help(str(bin_dir / "bimprojd"))))
    assert {"--config", "--check-config", "--safe-state"} <= opts
    assert not [o for o in opts if o not in daemon]
    assert re.search(r"^\.SH SYNOPSIS", (man_dir / "bimprojd.8").read_text(), flags=re.M)


def test_conf_page_has_every_key_of_the_shipped_file(man_dir: Path) -> None:
    text = _plain((man_dir / "bimprojd.conf.5").read_text())
    keys = re.findall(r"^(?:#\s*)?([a-z]+\.[A-Za-z0-9_]+)\s*=", (ROOT / "config/bimprojd.conf").read_text(), flags=re.M)
    assert len(keys) > 100
    assert not [k for k in keys if k not in text]
    # A value and its comment are kept together: the page says what the file says.
    assert re.search(r"reloc\.max_rms_m = 0\.03\ninlier RMS above this", text)


def test_generator_finds_nested_subcommands() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("gen_man", ROOT / "tools/gen-man.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    text = ("usage: x [-h] COMMAND ...\n\npositional arguments:\n  COMMAND\n    plan      plan it\n"
            "    relocalize\n              again\n  FILE        a file\n\noptions:\n  -h, --help  help\n")
    assert mod.subcommands(text) == ["plan", "relocalize"]
    assert mod.roff_verbatim(".x -a \\b") == "\\&.x \\-a \\eb"


def test_every_installed_program_and_the_conffile_have_a_page(bin_dir: Path, man_dir: Path, tmp_path: Path) -> None:
    r = subprocess.run(["cmake", "--install", str(bin_dir.parent), "--prefix", "/usr"], capture_output=True,
                       text=True, timeout=120, env={**os.environ, "DESTDIR": str(tmp_path)})
    assert r.returncode == 0, r.stderr
    programs = sorted(p.name for p in (tmp_path / "usr/bin").iterdir())
    assert {"bimprojd", "bimproj", "bimproj-sim"} <= set(programs)
    pages = {p.name for p in (tmp_path / "usr/share/man").rglob("*.[0-9]")}
    assert not [p for p in programs if f"{p}.{PAGES.get(p, '?')}" not in pages], (programs, pages)
    assert (tmp_path / "etc/bimproj/bimprojd.conf").is_file() and "bimprojd.conf.5" in pages
