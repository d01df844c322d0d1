#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# `make deb`: builds the Debian packages (debian/: libbimproj0, bimproj-payload, bimproj-host,
# libbimproj-dev) from a copy of this tree's files (tracked and new, not ignored: no build
# directory or venv leaks in), then lets lintian judge them. Packages land in $1.
# Needs PyPI at build time: the host package's venv comes from the hash-pinned lock.
set -euo pipefail
out=${1:?usage: make-deb.sh OUT_DIR}
root=$(cd "$(dirname "$0")/.." && pwd)
version=$(sed -n 's/^#define BIMPROJ_VERSION_STRING "\(.*\)"/\1/p' "$root/libcore/include/bimproj/bimproj.h")
deb_version=$(dpkg-parsechangelog -l "$root/debian/changelog" -S Version)
if [ "$version" != "$deb_version" ]; then
  echo "deb: error: debian/changelog is at $deb_version but bimproj.h says $version: add a changelog entry" >&2
  exit 2
fi
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -rf "$out/src" "$out"/*.deb "$out"/*.changes "$out"/*.buildinfo
src=$out/src/bimproj-$version
mkdir -p "$src"
(cd "$root" && git ls-files -z --cached --others --exclude-standard | while IFS= read -r -d '' f; do
   [ -e "$f" ] || [ -L "$f" ] || continue          # deleted in the work tree
   [ -d "$f" ] && [ ! -L "$f" ] && continue        # submodule-like entries
   case "$f" in .venv|.venv-bench) continue ;; esac
   mkdir -p "$src/$(dirname "$f")"; cp -a "$f" "$src/$f"
 done)
jobs=${JOBS:-$(nproc)}
# A rebuild recompiles only what changed when ccache is there (the copy's path is the same each
# time); the packages do not depend on it.
# debhelper gives the build a HOME of its own inside the copy (deleted each time): the cache is
# named here so that it outlives the copy.
if command -v ccache >/dev/null 2>&1; then
  export CCACHE_DIR=${CCACHE_DIR:-$(ccache -k cache_dir)}
  export CMAKE_C_COMPILER_LAUNCHER=${CMAKE_C_COMPILER_LAUNCHER:-ccache}
  export CMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER:-ccache}
fi
echo "deb: building bimproj $version in $src" >&2
(cd "$src" && DEB_BUILD_OPTIONS="parallel=$jobs nocheck" dpkg-buildpackage -b -us -uc > "$out/build.log" 2>&1) || {
  tail -30 "$out/build.log" >&2; echo "deb: error: dpkg-buildpackage failed (log: $out/build.log)" >&2; exit 1; }
mv "$out"/src/*.deb "$out"/src/*.changes "$out"/src/*.buildinfo "$out"/
changes=$(ls "$out"/*.changes)
echo "deb: lintian $changes" >&2
# Errors and warnings fail the build; every override is in debian/*.lintian-overrides with its reason.
lintian --fail-on error,warning --info "$changes" | tee "$out/lintian.log" >&2
ls -l "$out"/*.deb
