#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# `make demo`: the paper's experiment as separate processes over real LCM, inside a private network
# namespace whose only interface is a multicast loopback (nothing leaves the machine):
#   bimproj-sim setup (configs for the scenario) -> bimproj plan -> bimproj publish --serve
#   -> bimprojd (offscreen display) and bimproj-sim run --attach (the robot) -> bimproj run
# then prints Table 1 and the IoU table beside the paper's figures. Everything lands in $OUT
# (report.json in the sim's format, report.md, pictures, logs).
#
# Usage: tools/demo.sh [SCENARIO]   (env: BUILD=build, OUT=$BUILD/demo, DEMO_RUN_TIMEOUT=1800 s,
#        ROBOT=ID: the robot's id, so every channel is ID/BIMPROJ_* (docs/robots.md); default none)
# Exit status 0 only when `bimproj run` reports every goal projected (its exit code otherwise,
# daemon/README.md "Command line") and the sim scored every goal (bimproj-sim's exit code).
set -eu

here=$(CDPATH= cd -- "$(dirname -- "$0")/.." && pwd)
BUILD=${BUILD:-build}
SCENARIO=${1:-${SCENARIO:-config/scenarios/lab.yaml}}
case $BUILD in /*) ;; *) BUILD=$here/$BUILD ;; esac
case $SCENARIO in /*) ;; *) SCENARIO=$here/$SCENARIO ;; esac
OUT=${OUT:-$BUILD/demo}
BIN=$BUILD/bin
RUN_TIMEOUT=${DEMO_RUN_TIMEOUT:-1800}

if [ "${BIMPROJ_DEMO_NETNS:-}" != 1 ]; then
  for b in bimprojd bimproj bimproj-sim; do
    [ -x "$BIN/$b" ] || { echo "demo: $BIN/$b missing: run 'make build' first" >&2; exit 2; }
  done
  [ -f "$SCENARIO" ] || { echo "demo: no scenario file $SCENARIO" >&2; exit 2; }
  # As root a plain network namespace; otherwise a user namespace maps us to root inside it.
  map=""
  [ "$(id -u)" = 0 ] || map="--map-root-user"
  export BIMPROJ_DEMO_NETNS=1 BUILD OUT SCENARIO ROBOT
  # shellcheck disable=SC2086
  exec unshare $map --net sh -c 'ip link set lo up && ip link set lo multicast on &&
    ip route add 224.0.0.0/4 dev lo && exec "$0" "$1"' "$0" "$SCENARIO"
fi

say() { printf 'demo: %s\n' "$*" >&2; }
pids=""
cleanup() {
  for p in $pids; do kill "$p" 2>/dev/null || true; done
  for p in $pids; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT INT TERM

rm -rf "$OUT"
mkdir -p "$OUT"
say "scenario $SCENARIO -> $OUT"

# 1. The scenario's model and the planner's and the daemon's configs (the sim's own set-up code).
# Every program addresses the same robot id (none when ROBOT is empty: the bare channel names).
ROBOT=${ROBOT:-}
R=""
[ -z "$ROBOT" ] || R="--robot $ROBOT"
# shellcheck disable=SC2086
"$BIN/bimproj-sim" setup "$SCENARIO" --out "$OUT" --daemon "$BIN/bimprojd" $R > "$OUT/setup.json"
get() { "$here/.venv/bin/python" -c 'import json, shlex, sys; v = json.load(open(sys.argv[1]))[sys.argv[2]]
print(shlex.join(v) if isinstance(v, list) else v)' "$OUT/setup.json" "$1"; }
URL=$(get lcm_url)
KEYS="--key-file $(get key_file) --key-id $(get key_id) --lcm-url $URL $R"

# 2. Plan on the planning host.
say "bimproj plan $(get model)"
eval "$(get plan_command)" > "$OUT/plan.log" 2>&1 || { tail -3 "$OUT/plan.log" >&2; say "planning failed"; exit 1; }

# 3. The daemon, the publisher and the robot, each its own process.
"$BIN/bimprojd" --config "$(get daemon_config)" 2> "$(get daemon_log)" & pids="$pids $!"
# shellcheck disable=SC2086
"$BIN/bimproj" publish "$OUT/plan" --lcm-url "$URL" --serve "$RUN_TIMEOUT" --period 2 $R > "$OUT/publish.log" 2>&1 &
pids="$pids $!"
# shellcheck disable=SC2086
"$BIN/bimproj-sim" run "$SCENARIO" --out "$OUT" --attach $R > "$OUT/sim.log" 2>&1 & sim=$!

# 4. The operator: one `bimproj run` once the daemon holds the site map and the plan.
i=0
# shellcheck disable=SC2086
until "$BIN/bimproj" status --lcm-url "$URL" --timeout 2 $R 2>/dev/null |
    "$here/.venv/bin/python" -c 'import json, sys; s = json.load(sys.stdin); sys.exit(not (s["plan_id"] and s["site_id"]))'; do
  i=$((i + 1))
  [ $i -lt 60 ] || { say "bimprojd never reported the plan (see $(get daemon_log))"; exit 1; }
  kill -0 $sim 2>/dev/null || { say "the sim ended early (see $OUT/sim.log)"; exit 1; }
done
say "bimproj run"
set +e
# shellcheck disable=SC2086
"$BIN/bimproj" run $KEYS --timeout 10 --run-timeout "$RUN_TIMEOUT" --json > "$OUT/run_summary.json"
run_rc=$?
wait $sim
sim_rc=$?
set -e
cleanup
pids=""

echo
"$BIN/bimproj-sim" tables "$OUT/report.json"
echo
say "bimproj run exit $run_rc, bimproj-sim exit $sim_rc; report $OUT/report.json, $OUT/report.md; logs in $OUT"
[ $run_rc -eq 0 ] || exit $run_rc
exit $sim_rc
