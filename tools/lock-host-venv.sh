#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Regenerates bindings/python/requirements-host.lock: downloads the runtime dependencies of
# bindings/python/pyproject.toml at the versions pinned in requirements.txt (and what they
# pull in) as CPython 3.11 x86_64 wheels, and writes each with its sha256.
# Usage: tools/lock-host-venv.sh [PYTHON]   (default: the checkout's .venv/bin/python)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
py=${1:-$root/.venv/bin/python}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mapfile -t pins < <("$py" - "$root" <<'PY'
import re, sys, tomllib
root = sys.argv[1]
deps = tomllib.load(open(f"{root}/bindings/python/pyproject.toml", "rb"))["project"]["dependencies"]
names = {re.split(r"[<>=!~ ]", d)[0].lower() for d in deps}
for line in open(f"{root}/bindings/python/requirements.txt"):
    line = line.split("#")[0].strip()
    if line and line.split("==")[0].lower() in names:
        print(line)
PY
)
# The wheels are those this interpreter would install: it must be the target's (CPython 3.11, x86_64).
"$py" -c 'import platform, sys; sys.exit(sys.version_info[:2] != (3, 11) or platform.machine() != "x86_64")' || {
  echo "lock-host-venv: error: $py is not CPython 3.11 on x86_64" >&2; exit 2; }
"$py" -m pip download -q --disable-pip-version-check --only-binary :all: -d "$work" "${pins[@]}"
out=$root/bindings/python/requirements-host.lock
{
  echo "# SPDX-License-Identifier: Apache-2.0"
  echo "# The host's private venv (make install, the bimproj-host package): the runtime dependencies of"
  echo "# bindings/python/pyproject.toml and everything they pull in, pinned with their hashes for"
  echo "# CPython 3.11 on x86_64 Linux (Debian 12). Regenerate with tools/lock-host-venv.sh."
  for w in "$work"/*.whl; do
    b=$(basename "$w")
    name=$(echo "$b" | cut -d- -f1 | tr _ - | tr '[:upper:]' '[:lower:]')
    echo "$name==$(echo "$b" | cut -d- -f2) --hash=sha256:$(sha256sum "$w" | cut -d' ' -f1)"
  done
} > "$out"
echo "wrote $out"
