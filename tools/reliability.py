# SPDX-License-Identifier: Apache-2.0
"""`make reliability`: measured evidence, written to BUILD/reliability/report.json and report.md.

Only what this run measured is reported; a key it did not measure is absent from the figures
and named under ``not_measured`` with the reason (never a made-up 0).

Measured here:
- the libFuzzer targets that the build made (tests/fuzz): executions, findings (a crash, a
  sanitizer report, a leak or an allocation over the limit all end libFuzzer with a non-zero
  exit), peak RSS as libFuzzer reports it;
- the bad-files corpus of tests/python/test_bad_files.py through ``bimproj plan``: every input
  must end with one line and a documented exit code; a signal, a traceback, an
  ``internal error`` or an undocumented exit code counts as a crash. Peak RSS of those runs.

Usage: reliability.py BUILD_DIR [--fuzz-runs N]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLAN_EXITS = set(range(0, 12))  # docs/plan.md: 0-11
FUZZ = [  # target, seed writer, what it covers
    ("bimprojd_fuzz_inputs", "bimprojd_fuzz_seeds", "every bimprojd LCM input: decode + validate + authenticate"),
    ("bimproj_fuzz_site_map", "bimproj_fuzz_site_map_seeds", "the site-map (.bpmap) loader"),
]
NOT_MEASURED = {
    "stale_pose_frames": "needs the sim run with injected faults (scan loss, odometry gaps, SIGKILL): not built yet",
    "lost_messages": "needs the nominal-load run (20 Hz OS1-64 + 100 Hz odometry): not built yet",
    "accepted_bad_commands": "needs the command probe against a running bimprojd: not built yet",
    "recovery_after_sigkill_s": "needs the supervised SIGKILL loop: not built yet",
}


def run_fuzz(bin_dir: Path, work: Path, runs: int) -> list[dict[str, object]]:
    out = []
    for target, seeds, what in FUZZ:
        exe, seed = bin_dir / target, bin_dir / seeds
        entry: dict[str, object] = {"target": target, "covers": what}
        if not exe.is_file() or not seed.is_file():
            entry["skipped"] = f"{exe.name} not built (needs clang++, and not a sanitizer build of the main tree)"
            out.append(entry)
            continue
        corpus = work / f"{target}-corpus"
        corpus.mkdir(parents=True, exist_ok=True)
        subprocess.run([str(seed), str(corpus)], check=True, capture_output=True)
        t0 = time.monotonic()
        r = subprocess.run([str(exe), f"-runs={runs}", "-seed=1", "-max_len=16384", "-malloc_limit_mb=64",
                            "-rss_limit_mb=1024", f"-artifact_prefix={work}/", str(corpus)],
                           capture_output=True, text=True)
        done = re.findall(r"Done (\d+) runs", r.stderr)
        rss = [int(x) for x in re.findall(r"rss: (\d+)Mb", r.stderr)]
        entry.update(executions=int(done[-1]) if done else None, findings=0 if r.returncode == 0 else 1,
                     exit_code=r.returncode, wall_s=round(time.monotonic() - t0, 1),
                     peak_rss_mb=max(rss) if rss else None)
        if r.returncode != 0:
            entry["finding"] = next((ln for ln in r.stderr.splitlines() if "ERROR" in ln or "SUMMARY" in ln), "see stderr")
        out.append(entry)
    return out


def run_corpus(bin_dir: Path, work: Path) -> dict[str, object]:
    sys.path.insert(0, str(ROOT / "tests" / "python"))
    import test_bad_files as tb  # the corpus is defined once, where the tests use it
    from bimproj.planning.labmodel import LabParams, generate_lab

    lab = work / "lab.ifc"
    _, truth = generate_lab(lab, LabParams())
    date = truth.params.task_date.isoformat()
    inputs: list[tuple[str, Path, list[str]]] = []
    for name, (body, _code, _needle) in tb.ifc_corpus(lab.read_text()).items():
        p = work / f"ifc-{name}.ifc"
        p.write_bytes(body if isinstance(body, bytes) else body.encode())
        inputs.append((f"ifc {name}", p, [str(p), "--date", date]))
    for name, body in tb.config_corpus().items():
        p = work / f"cfg-{name}"
        p.write_bytes(body)
        inputs.append((f"planner config {name}", p, [str(lab), "--date", date, "--config", str(p)]))
    crashes, results = 0, []
    env = dict(os.environ, BIMPROJ_CACHE_DIR=str(work / "cache"))
    env.pop("BIMPROJ_DEBUG", None)
    for label, _p, args in inputs:
        out = work / f"out-{len(results)}"
        r = subprocess.run([str(bin_dir / "bimproj"), "plan", *args, "--out", str(out)], capture_output=True, text=True,
                           env=env, timeout=600)
        lines = r.stderr.strip().splitlines()
        bad = (r.returncode < 0 or r.returncode not in PLAN_EXITS or "Traceback" in r.stderr
               or "internal error" in r.stderr or (r.returncode not in (0, 11) and len(lines) != 1))
        crashes += bad
        results.append({"input": label, "exit": r.returncode, "line": lines[-1] if lines else "", "crash": bool(bad)})
    rss_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return {"inputs": len(inputs), "crashes": crashes, "peak_rss_mb": round(rss_kb / 1024, 1), "results": results}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("build", type=Path)
    ap.add_argument("--fuzz-runs", type=int, default=20000)
    a = ap.parse_args()
    bin_dir = a.build / "bin"
    out_dir = a.build / "reliability"
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bimproj-reliability-") as tmp:
        work = Path(tmp)
        fuzz = run_fuzz(bin_dir, work / "fuzz", a.fuzz_runs)
        (work / "corpus").mkdir()
        corpus = run_corpus(bin_dir, work / "corpus")
    fuzz_done = [f for f in fuzz if "executions" in f]
    rss = [float(f["peak_rss_mb"]) for f in fuzz_done if f.get("peak_rss_mb") is not None]  # type: ignore[arg-type]
    report = {
        "format": "bimproj-reliability", "version": 1,
        "inputs_tried": sum(int(f["executions"] or 0) for f in fuzz_done) + int(corpus["inputs"]),  # type: ignore[call-overload]
        "faults_injected": 0,
        "crashes": sum(int(f["findings"]) for f in fuzz_done) + int(corpus["crashes"]),  # type: ignore[call-overload]
        "peak_rss_mb": {"fuzz": max(rss) if rss else None, "bimproj_plan": corpus["peak_rss_mb"]},
        "fuzz": fuzz, "bad_files": corpus,
        "not_measured": NOT_MEASURED,
    }
    (out_dir / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    md = ["# bimproj reliability", "", "| key | value | from |", "|---|---|---|",
          f"| inputs_tried | {report['inputs_tried']} | fuzz executions + bad files |",
          f"| crashes | {report['crashes']} | fuzz findings + bad files that crashed or tracebacked |",
          f"| peak_rss_mb (fuzz) | {report['peak_rss_mb']['fuzz']} | libFuzzer rss |",  # type: ignore[index]
          f"| peak_rss_mb (bimproj plan) | {report['peak_rss_mb']['bimproj_plan']} | getrusage of the corpus runs |",  # type: ignore[index]
          "", "| fuzz target | executions | findings | peak RSS [MB] |", "|---|---|---|---|"]
    for f in fuzz:
        md.append(f"| {f['target']} | {f.get('executions', 'skipped')} | {f.get('findings', '-')} | {f.get('peak_rss_mb', '-')} |")
    md += ["", "Not measured (left out, not zero):", ""] + [f"- `{k}`: {v}" for k, v in NOT_MEASURED.items()]
    (out_dir / "report.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 1 if report["crashes"] else 0


if __name__ == "__main__":
    sys.exit(main())
