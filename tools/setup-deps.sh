#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs the missing Debian packages of the given roles, each listed in tools/deps/ROLE.txt
# (build, test, bench, package; payload-runtime and host-runtime document what a machine of
# that role needs at run time). A no-op (one dpkg-query per package) when all are there.
# Usage: tools/setup-deps.sh ROLE...
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -gt 0 ] || { echo "usage: setup-deps.sh ROLE... (roles: $(cd "$here/deps" && ls | sed 's/\.txt$//' | tr '\n' ' '))" >&2; exit 2; }
wanted=()
for role in "$@"; do
  list=$here/deps/$role.txt
  [ -f "$list" ] || { echo "setup: error: no package list for role '$role' ($list)" >&2; exit 2; }
  mapfile -t -O "${#wanted[@]}" wanted < <(sed 's/#.*//; s/^\s*//; s/\s*$//; /^$/d' "$list")
done
missing=()
for p in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "setup: installing Debian packages: ${missing[*]}" >&2
if [ "$(id -u)" -eq 0 ]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
  SUDO=(sudo -n)
else
  echo "setup: error: these packages are missing and I am neither root nor allowed to sudo:" >&2
  echo "setup:   apt-get install ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
# Refresh the package lists only when they are missing or older than a day.
if [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*Packages*' -mtime -1 2>/dev/null | head -n1)" ]; then
  "${SUDO[@]}" apt-get update -q
fi
"${SUDO[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
