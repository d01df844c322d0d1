#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Makes the planning host's private Python environment at $1 from the hash-pinned lock
# (bindings/python/requirements-host.lock): `make install` and the bimproj-host package run
# it (through `cmake --install --component host-venv`). The installed bimproj and bimproj-sim
# wrappers run <libdir>/bimproj/venv/bin/python3, so nothing points into a checkout.
# The venv may be made in a staging directory (DESTDIR): its interpreter links to the
# system python3 and nothing left in it names the staging path.
set -euo pipefail
venv=${1:?usage: install-venv.sh VENV_DIR [LOCK]}
lock=${2:-$(cd "$(dirname "$0")/.." && pwd)/bindings/python/requirements-host.lock}
py=${BIMPROJ_HOST_PYTHON:-/usr/bin/python3}
[ -f "$lock" ] || { echo "install-venv: error: lock file $lock not found" >&2; exit 2; }
"$py" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || {
  echo "install-venv: error: $py is not CPython 3.11, the lock's wheels are built for it" >&2; exit 2; }
rm -rf "$venv"
"$py" -m venv "$venv"
"$venv/bin/python3" -m pip install -q --disable-pip-version-check --no-cache-dir --no-compile \
  --require-hashes --only-binary :all: -r "$lock"
# pip and setuptools are tools of this build, not of the product; the activate scripts and
# console scripts name the staging path, and the wrappers never use them.
"$venv/bin/python3" -m pip uninstall -q -y --disable-pip-version-check pip setuptools
find "$venv/bin" -mindepth 1 ! -name 'python*' -exec rm -rf {} +
# The lcm wheel also unpacks LCM's C SDK and Java tools into site-packages (bin/, include/, lib/,
# share/); its Python module is self-contained, and the host package runs none of them.
site=$(echo "$venv"/lib/python3*/site-packages)
rm -rf "$site/bin" "$site/include" "$site/lib" "$site/share"
"$venv/bin/python3" -c 'import lcm, numpy, ifcopenshell, yaml, PIL, scipy, shapely' ||
  { echo "install-venv: error: the venv does not import its packages" >&2; exit 1; }
sed -i '/^command = /d' "$venv/pyvenv.cfg"
find "$venv" -name __pycache__ -type d -prune -exec rm -rf {} +
