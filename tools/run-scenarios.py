#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""`make scenarios`: every shipped scenario (config/scenarios/*.yaml, or the files given) run by
bimproj-sim against the real bimprojd, each in its own private network namespace, one after
the other, and judged by the thresholds written in its own file (sim/README.md "Thresholds").

Writes BUILD/scenarios/<name>/ (the sim's report, pictures, daemon log) and
BUILD/scenarios/summary.json + summary.md: per scenario the run's result, the thresholds'
verdict with the failed checks, and the wall time. Exit 0 when every scenario's thresholds pass,
1 when any fails, 2 on bad usage. A run's `result` may be `incomplete` and still pass: a scenario
such as corridor.yaml requires the daemon to refuse a stand.

Usage: run-scenarios.py BUILD_DIR [SCENARIO.yaml ...]
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# `model: {ifc: ${BIMPROJ_IFC_DIR}/x.ifc}`: a third-party model not in the repository
_ENV_REF = re.compile(r"\$\{(\w+)\}|\$(\w+)")


def unset_variables(scenario: Path) -> list[str]:
    """Environment variables the scenario's paths name that are not set (comments aside)."""
    names = []
    for line in scenario.read_text(errors="replace").splitlines():
        for a, b in _ENV_REF.findall(line.split("#", 1)[0]):
            if (a or b) not in os.environ and (a or b) not in names:
                names.append(a or b)
    return names


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: run-scenarios.py BUILD_DIR [SCENARIO.yaml ...]", file=sys.stderr)
        return 2
    build = Path(argv[0]).resolve()
    files = [Path(a) for a in argv[1:]] or sorted((ROOT / "config" / "scenarios").glob("*.yaml"))
    for f in files:
        if not f.is_file():
            print(f"run-scenarios: no such scenario file: {f}", file=sys.stderr)
            return 2
    out_root = build / "scenarios"
    out_root.mkdir(parents=True, exist_ok=True)
    rows = []
    for f in files:
        name = f.stem
        out = out_root / name
        unset = unset_variables(f)
        if unset:  # not a failure: the model is not the repository's to ship
            rows.append({"scenario": name, "file": str(f), "result": "skipped", "passed": None, "failed": [],
                         "skipped": f"needs ${', $'.join(unset)}", "wall_s": 0.0})
            print(f"{name}: SKIP (needs ${', $'.join(unset)}: a model outside the repository)", flush=True)
            continue
        t0 = time.monotonic()
        r = subprocess.run([str(build / "bin" / "bimproj-sim"), "run", str(f), "--out", str(out),
                            "--daemon", str(build / "bin" / "bimprojd")], capture_output=True, text=True)
        wall = time.monotonic() - t0
        (out_root / f"{name}.log").write_text(r.stdout + r.stderr)
        row: dict[str, object] = {"scenario": name, "file": str(f), "exit": r.returncode, "wall_s": round(wall, 1)}
        rep = out / "report.json"
        if rep.is_file():
            d = json.loads(rep.read_text())
            th = d.get("thresholds") or {}
            row.update(result=d.get("result"), passed=bool(th.get("passed")), failed=th.get("failed", []),
                       checks=len(th.get("checks", [])))
        else:
            row.update(result="no report", passed=False, failed=[r.stderr.strip().splitlines()[-1:] or "no report"])
        rows.append(row)
        print(f"{name}: {'PASS' if row['passed'] else 'FAIL'} ({row['result']}, {row['wall_s']} s)"
              + "".join(f"\n  FAIL {x}" for x in row["failed"]), flush=True)  # type: ignore[union-attr]
    (out_root / "summary.json").write_text(json.dumps({"scenarios": rows}, indent=1) + "\n")
    md = ["# Shipped scenarios against their thresholds", "", "| scenario | thresholds | result | checks | wall s |",
          "|---|---|---|---|---|"]
    verdict = {True: "PASS", False: "FAIL", None: "SKIP"}
    md += [f"| {r['scenario']} | {verdict[r['passed']]} | {r['result']} | {r.get('checks', '-')} | {r['wall_s']} |"  # type: ignore[index]
           for r in rows]
    (out_root / "summary.md").write_text("\n".join(md) + "\n")
    failed = [r["scenario"] for r in rows if r["passed"] is False]
    skipped = [r["scenario"] for r in rows if r["passed"] is None]
    ran = len(rows) - len(skipped)
    print(f"{ran - len(failed)} of {ran} scenarios pass their thresholds"
          + (f"; failed: {', '.join(failed)}" if failed else "")  # type: ignore[arg-type]
          + (f"; {len(skipped)} skipped: {', '.join(skipped)}" if skipped else "")  # type: ignore[arg-type]
          + f" ({out_root / 'summary.md'})")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
