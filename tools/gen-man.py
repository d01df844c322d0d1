#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Writes a program's man page from its own --help, so the page cannot drift from the program.

    gen-man.py --include docs/man/bimproj.h2m --out build/man/bimproj.1 build/bin/bimproj

help2man turns `PROGRAM --help` and `--version` into the page; the include file (docs/man/)
adds what --help does not say (files, environment, see also) and help2man's own options (name,
section). For a program with subcommands (argparse's "positional arguments" block lists them
indented by four spaces) each `PROGRAM SUB [SUB2] --help` is appended, verbatim, as a
COMMANDS section: `man bimproj` shows every option of every subcommand as the program prints it.
Only the standard library: the build runs it with whatever Python it has.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

# argparse wraps to $COLUMNS - 2: a fixed width makes the page the same on every terminal and
# keeps preformatted lines inside man's 80 columns.
ENV = {**os.environ, "COLUMNS": "80", "LC_ALL": "C.UTF-8"}


def run_help(cmd: list[str]) -> str:
    r = subprocess.run([*cmd, "--help"], capture_output=True, text=True, env=ENV, timeout=120)
    if r.returncode != 0:
        sys.exit(f"gen-man: error: {' '.join(cmd)} --help exited {r.returncode}: {r.stderr.strip()}")
    return r.stdout


def subcommands(help_text: str) -> list[str]:
    """The subcommands argparse lists under "positional arguments": a name indented by exactly
    four spaces (plain positionals sit at two, wrapped descriptions deeper)."""
    names: list[str] = []
    in_block = False
    for line in help_text.splitlines():
        if re.match(r"^\S.*:$", line):
            in_block = line.startswith("positional arguments")
            continue
        if in_block and (m := re.match(r"^    ([a-z][a-z0-9_-]*)(\s|$)", line)):
            names.append(m.group(1))
    return names


def roff_verbatim(text: str) -> str:
    """Text for a .nf block: backslashes and hyphens escaped (an option stays copy-pasteable),
    a leading control character neutralised."""
    out = []
    for line in text.rstrip("\n").splitlines():
        line = line.replace("\\", "\\e").replace("-", "\\-")
        if line.startswith((".", "'")):
            line = "\\&" + line
        out.append(line)
    return "\n".join(out)


def command_section(program: str) -> str:
    """`[COMMANDS]` for help2man: one subsection per (nested) subcommand, its --help verbatim."""
    parts: list[str] = []
    prog = Path(program).name

    def walk(path: list[str]) -> None:
        text = run_help([program, *path])
        subs = subcommands(text)
        if path:
            parts.append(f'.SS "{prog} {" ".join(path)}"\n.nf\n{roff_verbatim(text)}\n.fi')
        for s in subs:
            walk([*path, s])

    walk([])
    return "[COMMANDS]\n" + "\n".join(parts) + "\n" if parts else ""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--include", required=True, help="help2man include file (docs/man/PROGRAM.h2m)")
    ap.add_argument("--out", required=True, help="man page to write")
    ap.add_argument("--help2man", default="help2man")
    ap.add_argument("program", help="the program whose --help the page is made from")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        commands = Path(tmp) / "commands.h2m"
        commands.write_text(command_section(a.program))
        cmd = [a.help2man, "--no-info", "--include", a.include, "--output", a.out]
        if commands.stat().st_size:
            cmd += ["--include", str(commands)]
        # help2man takes its SYNOPSIS from a line starting "Usage:"; argparse and bimprojd print
        # "usage:". A shim of the same name (help2man names the page after the executable)
        # capitalises that one word and passes everything else through.
        shim = Path(tmp) / Path(a.program).name
        shim.write_text('#!/bin/sh\nset -e\n"$BIMPROJ_MAN_PROGRAM" "$@" | sed "1s/^usage:/Usage:/"\n')
        shim.chmod(0o755)
        r = subprocess.run([*cmd, str(shim)], capture_output=True, text=True, timeout=300,
                           env={**ENV, "BIMPROJ_MAN_PROGRAM": str(Path(a.program).resolve())})
    if r.returncode != 0:
        sys.exit(f"gen-man: error: help2man for {a.program} exited {r.returncode}: {r.stderr.strip()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
