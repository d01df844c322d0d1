#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs every test: GoogleTest (and process tests) through CTest, then pytest.
# Both runners print their own summary lines; the exit status is non-zero if either fails.
set -uo pipefail
PY=$1
BUILD=${BIMPROJ_BUILD_DIR:?}
root=$(cd "$(dirname "$0")/.." && pwd)
export BIMPROJ_LIBRARY="$BUILD/lib/libbimproj.so.0"
export BIMPROJ_LCMTYPES_DIR="$BUILD/python/bimproj"
export PYTHONPATH="$root/bindings/python${PYTHONPATH:+:$PYTHONPATH}"
if grep -q 'BIMPROJ_SANITIZE:BOOL=ON' "$BUILD/CMakeCache.txt"; then
  # Python is not built with ASan: preload the runtime so the instrumented library loads.
  export LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)"
  export ASAN_OPTIONS="detect_leaks=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
  # what the tests read to skip or shrink timing-only work (tests/python/conftest.py SANITIZED)
  export BIMPROJ_SANITIZE=1
  # where the time goes: the sanitizer suite must stay bounded
  PYTEST_ADDOPTS="--durations=25${PYTEST_ADDOPTS:+ $PYTEST_ADDOPTS}"
  export PYTEST_ADDOPTS
fi
rc=0
# Each half's wall time, so a slow suite (the sanitizer one above all) shows which half grew.
t0=$SECONDS
# CTest's parallelism is make's JOBS (default nproc): JOBS=1 on a machine others share.
(cd "$BUILD" && env -u LD_PRELOAD ctest --output-on-failure --no-tests=error -j "${BIMPROJ_TEST_JOBS:-$(nproc)}") || rc=1
t1=$SECONDS
"$PY" -m pytest -q -ra "$root/tests/python" || rc=1
t2=$SECONDS
echo "run-tests: ctest $((t1 - t0)) s, pytest $((t2 - t1)) s"
exit $rc
