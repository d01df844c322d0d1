# SPDX-License-Identifier: Apache-2.0
"""bimproj-sim: the robot, its LiDAR, odometry and a camera watching the projected light, over LCM."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bimproj-sim", description=__doc__)
    ap.add_argument("--version", action="store_true", help="print the version and exit")
    sub = ap.add_subparsers(dest="cmd")
    r = sub.add_parser("run", help="run a scenario against bimprojd over LCM and score it")
    r.add_argument("scenario", type=Path)
    r.add_argument("--out", type=Path, required=True, help="output directory (report.json, report.md, truth.json, frames)")
    r.add_argument("--daemon", type=Path, metavar="BIMPROJD",
                   help="also plan the model, start this bimprojd with a test config and act as the operator, "
                        "all inside a private network namespace (sim/README.md)")
    r.add_argument("--operator", choices=["sim", "run"], default=None,
                   help="with --daemon: who drives the goals: the sim (a goto per goal) or the daemon "
                        "itself after one signed `run` command (default: the scenario's daemon.operator, else sim)")
    r.add_argument("--in-netns", action="store_true",
                   help="with --daemon: the caller already made a private network namespace (several robots side "
                        "by side on one bus): run in it instead of in a fresh one of this run's own")
    r.add_argument("--attach", action="store_true",
                   help="the daemon, planner and operator are someone else's (tools/demo.sh): use the set-up "
                        "`bimproj-sim setup` wrote to --out and the plan in OUT/plan, start and send nothing, "
                        "end at the daemon's RUN_SUMMARY; runs in the caller's network namespace")
    su = sub.add_parser("setup", help="write a scenario's planner and bimprojd configs, key file and model to --out "
                                      "and print them as JSON (what `run --daemon` would use)")
    su.add_argument("scenario", type=Path)
    su.add_argument("--out", type=Path, required=True)
    su.add_argument("--daemon", type=Path, required=True, metavar="BIMPROJD", help="bimprojd that checks the config")
    for q in (r, su):
        q.add_argument("--robot", metavar="ID", help="the robot's id: its channels are ID/BIMPROJ_*, the daemon gets "
                                                   "lcm.robot_id and commands are signed for it (default: the "
                                                   "scenario's robot_id, else none)")
        q.add_argument("--key-file", type=Path, metavar="FILE",
                       help="with --daemon: the operator's key file ('KEY_ID HEX_KEY', mode 0600) instead of a fresh "
                            "random key; robots on one site share it")
        q.add_argument("--key-id", metavar="ID", help="with --key-file: which of its keys")
    tb = sub.add_parser("tables", help="print a report.json's Table 1 and IoU table beside the paper's numbers")
    tb.add_argument("report", type=Path)
    c = sub.add_parser("check", help="only load and check a scenario")
    c.add_argument("scenario", type=Path)
    a = ap.parse_args(argv)
    if a.version:
        import bimproj

        print(f"bimproj-sim {bimproj.__version__}")
        return 0
    if a.cmd is None:
        ap.print_help(sys.stderr)
        return 2
    if a.cmd == "tables":
        from . import tables

        return tables.main(a.report)
    if a.cmd == "run" and a.attach and a.daemon is not None:
        print("bimproj-sim: --attach and --daemon exclude each other", file=sys.stderr)
        return 2
    if a.cmd == "run" and a.operator not in (None, "sim") and a.daemon is None:
        print("bimproj-sim: --operator needs --daemon", file=sys.stderr)
        return 2
    from . import scenario

    try:
        sc = scenario.load(a.scenario)
    except scenario.ScenarioError as e:
        print(f"bimproj-sim: invalid scenario: {e}", file=sys.stderr)
        return 2
    key = None
    if a.cmd in ("run", "setup"):
        if a.robot is not None:
            try:
                sc.robot_id = scenario.check_robot_id(a.robot, "--robot")
            except scenario.ScenarioError as e:
                print(f"bimproj-sim: {e}", file=sys.stderr)
                return 2
        if (a.key_file is None) != (a.key_id is None):
            print("bimproj-sim: --key-file and --key-id go together", file=sys.stderr)
            return 2
        if a.key_file is not None:
            from bimproj import auth

            try:
                keys = auth.load_key_file(a.key_file)
            except auth.KeyFileError as e:
                print(f"bimproj-sim: --key-file: {e}", file=sys.stderr)
                return 2
            if a.key_id not in keys:
                print(f"bimproj-sim: --key-id: '{a.key_id}' is not in {a.key_file}", file=sys.stderr)
                return 2
            key = (a.key_id, keys[a.key_id])
    if a.cmd in ("run", "setup") and a.daemon is not None:
        if not os.access(a.daemon, os.X_OK):
            print(f"bimproj-sim: --daemon: not an executable: {a.daemon}", file=sys.stderr)
            return 2
        if a.cmd == "run" and os.environ.get("BIMPROJ_SIM_NETNS") != "1" and not a.in_netns:
            from .mission import reexec_in_netns

            return reexec_in_netns(list(argv if argv is not None else sys.argv[1:]))
    from . import ifcworld, runner

    try:
        w = runner.build_world(sc, None if a.cmd == "check" else a.out)
    except ifcworld.WorldError as e:
        print(f"bimproj-sim: invalid scenario: {e}", file=sys.stderr)
        return 2
    if a.cmd == "check":
        print(f"{sc.name}: ok ({len(w.elements)} elements, {len(w.site_map)} surfaces, {len(w.items)} layout outlines)")
        return 0
    if a.cmd in ("run", "setup") and (a.daemon is not None or getattr(a, "attach", False)) and w.model_path is None:
        print("bimproj-sim: invalid scenario: --daemon needs an IFC model (the planner plans it)", file=sys.stderr)
        return 2
    if a.cmd == "setup":
        import json

        from .mission import Mission

        try:
            info = Mission(sc, a.out, a.daemon.resolve(), Path(w.model_path).resolve(), key=key).write_setup()
        except (RuntimeError, OSError) as e:
            print(f"bimproj-sim: setup: {e}", file=sys.stderr)
            return 2
        print(json.dumps(info, indent=2))
        return 0
    # SIGTERM unwinds (SystemExit), so the daemon and publisher started with --daemon are stopped.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        if getattr(a, "attach", False):
            # An external daemon: the name is only reported, nothing is started.
            rc = runner.run(sc, a.out, w=w, daemon=Path("bimprojd"), operator="external")
        else:
            rc = runner.run(sc, a.out, w=w, daemon=a.daemon.resolve() if a.daemon else None,
                            operator=a.operator or sc.operator, key=key)
    except ifcworld.WorldError as e:  # the start does not fit the model (no floor under it)
        print(f"bimproj-sim: invalid scenario: {e}", file=sys.stderr)
        return 2
    print(f"bimproj-sim: {sc.name}: {['ok', '', 'invalid', 'nothing answered', 'incomplete'][rc]} -> {a.out / 'report.json'}",
          file=sys.stderr)
    _say_thresholds(a.out / "report.json", sc.name)
    return rc


def _say_thresholds(report: Path, name: str) -> None:
    """The scenario's threshold verdict on stderr too: a run whose figures miss them must not look fine
    (the exit status stays the run's result, sim/README.md)."""
    import json

    try:
        t = json.loads(report.read_text()).get("thresholds")
    except (OSError, ValueError):
        return
    if t is not None:
        print(f"bimproj-sim: {name}: thresholds {'PASS' if t['passed'] else 'FAIL'}", file=sys.stderr)
        for f in t["failed"]:
            print(f"  FAIL {f}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
