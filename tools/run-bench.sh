#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs every benchmark (build/bin/bench_* and tests/bench/bench_*.py). Each prints one JSON
# object; they are merged into $BUILD/bench/results.json as {"<name>": {...}, "machine": {...}}.
set -uo pipefail
PY=$1
BUILD=${BIMPROJ_BUILD_DIR:?}
root=$(cd "$(dirname "$0")/.." && pwd)
export BIMPROJ_LIBRARY="$BUILD/lib/libbimproj.so.0"
export BIMPROJ_LCMTYPES_DIR="$BUILD/python/bimproj"
export PYTHONPATH="$root/bindings/python${PYTHONPATH:+:$PYTHONPATH}"
out="$BUILD/bench"
mkdir -p "$out"
rm -f "$out"/*.json
rc=0
for b in "$BUILD"/bin/bench_*; do
  [ -x "$b" ] || continue
  n=$(basename "$b")
  echo "bench: $n" >&2
  "$b" > "$out/$n.json" || { echo "bench: $n failed" >&2; rc=1; rm -f "$out/$n.json"; }
done
# A script with the line "# needs: bench-venv" measures an optional peer (Open3D) and runs in
# that venv (tools/setup-bench-venv.sh); when the peer did not install it is reported skipped.
bench_venv=${BIMPROJ_BENCH_VENV:-}
for b in "$root"/tests/bench/bench_*.py; do
  [ -f "$b" ] || continue
  n=$(basename "$b" .py)
  echo "bench: $n" >&2
  py=$PY
  if grep -q '^# needs: bench-venv' "$b"; then
    if [ -n "$bench_venv" ] && [ -f "$bench_venv/.ok" ]; then
      py=$bench_venv/bin/python
    else
      why=$(cat "$bench_venv/.failed" 2>/dev/null || echo "no benchmark-peer venv (run through make bench)")
      "$PY" -c 'import json, sys; print(json.dumps({"skipped": sys.argv[1]}))' "$why" > "$out/$n.json"
      echo "bench: $n skipped: $why" >&2
      continue
    fi
  fi
  "$py" "$b" > "$out/$n.json" || { echo "bench: $n failed" >&2; rc=1; rm -f "$out/$n.json"; }
done
"$PY" - "$out" <<'PYEOF'
import json, os, platform, sys
from pathlib import Path
out = Path(sys.argv[1])
res = {"machine": {"cpu": next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?"),
                   "cores": os.cpu_count(), "kernel": platform.release()}}
for f in sorted(out.glob("bench_*.json")):
    res[f.stem] = json.loads(f.read_text())
(out / "results.json").write_text(json.dumps(res, indent=2))
print(json.dumps(res, indent=2))
PYEOF
exit $rc
