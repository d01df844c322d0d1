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
    from . import scenario

    try:
        sc = scenario.load(a.scenario)
    except scenario.ScenarioError as e:
        print(f"bimproj-sim: invalid scenario: {e}", file=sys.stderr)
        return 2
    if a.cmd == "run" and a.daemon is not None:
        if not os.access(a.daemon, os.X_OK):
            print(f"bimproj-sim: --daemon: not an executable: {a.daemon}", file=sys.stderr)
            return 2
        if os.environ.get("BIMPROJ_SIM_NETNS") != "1":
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
    if a.cmd == "run" and a.daemon is not None and w.model_path is None:
        print("bimproj-sim: invalid scenario: --daemon needs an IFC model (the planner plans it)", file=sys.stderr)
        return 2
    # SIGTERM unwinds (SystemExit), so the daemon and publisher started with --daemon are stopped.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        rc = runner.run(sc, a.out, w=w, daemon=a.daemon.resolve() if a.cmd == "run" and a.daemon else None)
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
