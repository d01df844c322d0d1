#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Lists C/C++ function definitions longer than a limit, longest first (issue #15: no function
in libcore or the daemon over ~100 lines without a reason a reader would accept).

Uses Universal Ctags' `end:` field (Debian 12's universal-ctags), so a length is the line span
of the definition, its signature and closing brace included. Lambdas are left out: they are
counted in the function that holds them.

  tools/function_lengths.py [--limit N] PATH...   (directories are searched for *.c, *.cpp, *.h, *.hpp)
"""
import argparse
import subprocess
import sys
from pathlib import Path


def functions(paths: list[Path]) -> list[tuple[int, str, int, str]]:
    files = []
    for p in paths:
        files += sorted(x for x in p.rglob("*") if x.suffix in {".c", ".cpp", ".h", ".hpp"}) if p.is_dir() else [p]
    out = subprocess.run(["ctags", "--kinds-c++=f", "--kinds-c=f", "--fields=+ne", "-u", "-o", "-", *map(str, files)],
                         capture_output=True, text=True, check=True).stdout
    found = []
    for line in out.splitlines():
        name, path, *rest = line.split("\t")
        fields = dict(f.split(":", 1) for f in rest if ":" in f)
        if name.startswith("__anon") or "line" not in fields or "end" not in fields:
            continue
        scope = fields.get("class") or fields.get("struct") or fields.get("namespace") or ""
        qual = scope.rsplit("::", 1)[-1] + "::" + name if fields.get("class") or fields.get("struct") else name
        start, end = int(fields["line"]), int(fields["end"])
        found.append((end - start + 1, path, start, qual))
    return sorted(found, key=lambda t: (-t[0], t[1], t[2]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--limit", type=int, default=100, help="list functions longer than this many lines (default 100)")
    ap.add_argument("paths", nargs="+", type=Path)
    a = ap.parse_args()
    long = [f for f in functions(a.paths) if f[0] > a.limit]
    for n, path, start, name in long:
        print(f"{n:5d}  {path}:{start}  {name}")
    print(f"{len(long)} function(s) over {a.limit} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())
