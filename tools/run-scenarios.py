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

Every run is also judged for the one failure no threshold may excuse: a confident wrong alignment
(an accepted ALIGNMENT with a plane matched to a wrong surface, a yaw error above 2 degrees or the
map's centre more than 0.2 m off). With --seeds "1 2 3" (`make scenarios SEEDS="1 2 3"`) each
scenario runs once per seed (its file with `seed:` replaced; the thresholds were set for the
file's own seed, so they are reported but only confident wrong alignments fail the sweep), and
the summary counts the confident wrong alignments per scenario over the seeds.

Usage: run-scenarios.py BUILD_DIR [--seeds "N ..."] [SCENARIO.yaml ...]
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "sim"))
from bimproj_sim.scenario import unset_variables  # noqa: E402  (the sim's own reading of a scenario file)

WRONG_YAW_DEG, WRONG_CENTRE_M = 2.0, 0.2  # an accepted alignment farther off is a confident wrong one


def alignment_verdict(rep: dict[str, object]) -> dict[str, object]:
    """The run's alignment: "wrong" (accepted and off: a plane on a wrong surface, or beyond the bounds
    above), "right" (accepted), "ambiguous" / "not aligned" (nothing claimed), with its errors."""
    attempts = rep.get("alignment_attempts") or []
    a = rep.get("alignment") or {}
    out: dict[str, object] = {"attempts": len(attempts),  # type: ignore[arg-type]
                              "ambiguous": sum(x.get("outcome") == "ambiguous" for x in attempts)}  # type: ignore[union-attr]
    accepted = [x for x in attempts if x.get("accepted")]  # type: ignore[union-attr]
    # Any accepted attempt turned by more than the bound is wrong, whichever one the report scored.
    wrong_attempts = [x for x in accepted if (x.get("yaw_err_deg") or 0.0) > WRONG_YAW_DEG]  # type: ignore[union-attr]
    if not accepted and not a.get("accepted"):  # type: ignore[union-attr]
        out["alignment"] = "ambiguous" if out["ambiguous"] else "not aligned"
        return out
    yaw, centre, mw = a.get("yaw_err_deg"), a.get("map_centre_err_m"), a.get("matched_wrong")  # type: ignore[union-attr]
    wrong = bool(wrong_attempts) or (mw or 0) > 0 or (yaw or 0.0) > WRONG_YAW_DEG or (centre or 0.0) > WRONG_CENTRE_M
    out.update(alignment="wrong" if wrong else "right", yaw_err_deg=yaw, map_centre_err_m=centre, matched_wrong=mw,
               t_s=a.get("t_s"), attempt=a.get("attempt"))  # type: ignore[union-attr]
    return out


def with_seed(f: Path, seed: int, dest: Path) -> Path:
    """A copy of scenario `f` with its `seed:` set to `seed` (appended if the file has none)."""
    text = f.read_text()
    line = f"seed: {seed}"
    text, n = re.subn(r"^seed:.*$", line, text, flags=re.M)
    if n == 0:
        text = text.rstrip("\n") + "\n" + line + "\n"
    dest.write_text(text)
    return dest


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: run-scenarios.py BUILD_DIR [--seeds \"N ...\"] [SCENARIO.yaml ...]", file=sys.stderr)
        return 2
    build = Path(argv[0]).resolve()
    args = argv[1:]
    seeds: list[int | None] = [None]
    if args[:1] == ["--seeds"]:
        try:
            seeds = [int(x) for x in (args[1] if len(args) > 1 else "").split()]
        except ValueError:
            seeds = []
        if not seeds:
            print("run-scenarios: --seeds needs whole numbers, e.g. --seeds \"1 2 3\"", file=sys.stderr)
            return 2
        args = args[2:]
    sweep = seeds != [None]
    files = [Path(a) for a in args] or sorted((ROOT / "config" / "scenarios").glob("*.yaml"))
    for f in files:
        if not f.is_file():
            print(f"run-scenarios: no such scenario file: {f}", file=sys.stderr)
            return 2
    out_root = build / "scenarios"
    out_root.mkdir(parents=True, exist_ok=True)
    rows = []
    for f in files:
        unset = unset_variables(f)
        if unset:  # not a failure: the model is not the repository's to ship
            rows.append({"scenario": f.stem, "seed": None, "file": str(f), "result": "skipped", "passed": None,
                         "failed": [], "skipped": f"needs ${', $'.join(unset)}", "wall_s": 0.0, "alignment": "skipped"})
            print(f"{f.stem}: SKIP (needs ${', $'.join(unset)}: a model outside the repository)", flush=True)
            continue
        for seed in seeds:
            name = f.stem if seed is None else f"{f.stem}-seed{seed}"
            out = out_root / name
            run_file = f if seed is None else with_seed(f, seed, out_root / f"{name}.yaml")
            t0 = time.monotonic()
            r = subprocess.run([str(build / "bin" / "bimproj-sim"), "run", str(run_file), "--out", str(out),
                                "--daemon", str(build / "bin" / "bimprojd")], capture_output=True, text=True)
            wall = time.monotonic() - t0
            (out_root / f"{name}.log").write_text(r.stdout + r.stderr)
            row: dict[str, object] = {"scenario": f.stem, "seed": seed, "file": str(f), "exit": r.returncode,
                                      "wall_s": round(wall, 1)}
            rep = out / "report.json"
            if rep.is_file():
                d = json.loads(rep.read_text())
                th = d.get("thresholds") or {}
                row.update(result=d.get("result"), passed=bool(th.get("passed")), failed=th.get("failed", []),
                           checks=len(th.get("checks", [])), seed=d.get("seed", seed), **alignment_verdict(d))
            else:
                row.update(result="no report", passed=False, failed=[r.stderr.strip().splitlines()[-1:] or "no report"],
                           alignment="no report")
            rows.append(row)
            print(f"{name}: {'PASS' if row['passed'] else 'FAIL'} ({row['result']}, alignment {row['alignment']}, "
                  f"{row['wall_s']} s)" + "".join(f"\n  FAIL {x}" for x in row["failed"]), flush=True)  # type: ignore[union-attr]
    wrong: dict[str, int] = {}
    for r in rows:
        wrong[str(r["scenario"])] = wrong.get(str(r["scenario"]), 0) + (r.get("alignment") == "wrong")
    (out_root / "summary.json").write_text(json.dumps({"scenarios": rows, "confident_wrong": wrong}, indent=1) + "\n")
    md = ["# Shipped scenarios against their thresholds", "",
          "| scenario | seed | thresholds | result | alignment | yaw err deg | centre err m | ambiguous attempts | checks | wall s |",
          "|---|---|---|---|---|---|---|---|---|---|"]

    def num(x: object, f: str) -> str:
        return "-" if x is None else format(x, f)

    verdict = {True: "PASS", False: "FAIL", None: "SKIP"}
    md += [f"| {r['scenario']} | {num(r.get('seed'), 'd')} | {verdict[r['passed']]} | {r['result']} | "  # type: ignore[index]
           f"{r.get('alignment')} | {num(r.get('yaw_err_deg'), '.2f')} | {num(r.get('map_centre_err_m'), '.3f')} | "
           f"{r.get('ambiguous', '-')} | {r.get('checks', '-')} | {r['wall_s']} |" for r in rows]
    md += ["", "Confident wrong alignments per scenario: " + ", ".join(f"{k} {v} of {len(seeds)}" for k, v in wrong.items())]
    (out_root / "summary.md").write_text("\n".join(md) + "\n")
    failed = [f"{r['scenario']}" + ("" if r.get("seed") is None or not sweep else f" seed {r['seed']}")
              for r in rows if r["passed"] is False]
    skipped = [str(r["scenario"]) for r in rows if r["passed"] is None]
    ran = len(rows) - len(skipped)
    n_wrong = sum(wrong.values())
    print(f"{ran - len(failed)} of {ran} runs pass their thresholds"
          + (f"; failed: {', '.join(failed)}" if failed else "")
          + (f"; {len(skipped)} skipped: {', '.join(skipped)}" if skipped else "")
          + f"; {n_wrong} confident wrong alignment(s) ({out_root / 'summary.md'})")
    if sweep:  # thresholds hold for the file's own seed: over other seeds only a wrong claim fails
        return 1 if n_wrong else 0
    return 1 if failed or n_wrong else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
