#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs the build into a scratch prefix, builds main.c with nothing but pkg-config
# and the C compiler, and runs it.
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Staged (DESTDIR): the systemd, sysusers and udev files go to the absolute directories
# pkg-config names, which must not be this machine's own.
DESTDIR="$work/stage" cmake --install "$build" --prefix /opt/bimproj >/dev/null
mv "$work/stage/opt/bimproj" "$work/prefix"   # relocatable: the .pc and CMake package follow
pcdir=$(dirname "$(find "$work/prefix" -name bimproj.pc | head -n1)")
export PKG_CONFIG_PATH="$pcdir"
flags=$(pkg-config --cflags --libs bimproj)
echo "pkg-config: $flags"
san=
if grep -q "BIMPROJ_SANITIZE:BOOL=ON" "$build/CMakeCache.txt"; then san="-fsanitize=address,undefined"; fi
cc -std=c99 -Wall -Werror $san -o "$work/consumer" "$src/main.c" $flags
libdir=$(pkg-config --variable=libdir bimproj)
LD_LIBRARY_PATH="$libdir" "$work/consumer" "$work/out.bpmap"
test -s "$work/out.bpmap"
# The installed daemon and CLI wrapper report the library's version.
"$work/prefix/bin/bimprojd" --version
# And the exported CMake package.
if [ -z "$san" ]; then
  cmake -S "$src/cmake_project" -B "$work/cmake-build" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
  cmake --build "$work/cmake-build" >/dev/null
  LD_LIBRARY_PATH="$libdir" "$work/cmake-build/consumer" "$work/out2.bpmap"
fi
