#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Creates the benchmark-peer venv ($1) from the requirements ($2). The peers are optional: a
# failed install is recorded in $1/.failed (read by tools/run-bench.sh) and is not an error,
# so `make bench` still measures everything else. Re-running after success is a no-op.
set -uo pipefail
venv=$1
reqs=$2
mkdir -p "$venv"
rm -f "$venv/.failed"
if [ ! -x "$venv/bin/python" ] && ! python3 -m venv "$venv" >"$venv/.log" 2>&1; then
  echo "python3 -m venv failed: $(tail -n 1 "$venv/.log")" >"$venv/.failed"
elif ! "$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$reqs" >"$venv/.log" 2>&1; then
  echo "pip install -r $reqs failed: $(grep -m1 -i error "$venv/.log" || tail -n 1 "$venv/.log")" >"$venv/.failed"
fi
if [ -f "$venv/.failed" ]; then
  echo "setup-bench-venv: optional benchmark peers not installed: $(cat "$venv/.failed")" >&2
else
  touch "$venv/.ok"
fi
exit 0
