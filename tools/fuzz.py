#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""`make fuzz`: every libFuzzer target of tests/fuzz for a long run, then the Hypothesis tests of
the Python loaders with a large example count; build/fuzz/report.json and report.md.

Per fuzz target: executions, exec/s, crashes (crash-/leak-/oom-/timeout- files libFuzzer wrote),
the corpus size at the start (seeds + regressions/TARGET/) and at the end, peak RSS and seconds.
libFuzzer stops at its first finding, so a target with a crash shows it (artifact path and the
sanitizer's summary line) and ran fewer than the asked executions; make the input a regression
(tests/fuzz/regressions/TARGET/) once the bug is fixed. The seeds and corpora are the ones the
ctest runs use (tests/fuzz/CMakeLists.txt); here each target keeps the corpus it grew in
build/fuzz/TARGET/corpus/, so a second `make fuzz` continues from it.

Usage: fuzz.py BUILD_DIR [--runs N] [--examples N] [--seed S] [--only TARGET ...]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
FUZZ_DIR = ROOT / "tests" / "fuzz"
# target, seeds (a program in BUILD/bin, or a file or directory of the repository), what it covers
TARGETS: list[tuple[str, list[str], str]] = [
    ("bimprojd_fuzz_inputs", ["bin:bimprojd_fuzz_seeds"],
     "every bimprojd LCM input: decode + validate + authenticate (lidar, odometry, site map, plan, command, camera)"),
    ("bimproj_fuzz_site_map", ["bin:bimproj_fuzz_site_map_seeds"], "the site-map (.bpmap) loader"),
    ("bimprojd_fuzz_config", ["config/bimprojd.conf", "tests/fuzz/seeds/config"],
     "the bimprojd.conf parser (full and --safe-state) from a buffer"),
    ("bimprojd_fuzz_plan", ["tests/fuzz/seeds/plan"],
     "PLAN: decode + validate + apply (work zone + align hint, aligner, layout items in the EGL renderer)"),
    ("bimproj_fuzz_capi", [], "the C API entry points that take caller buffers, counts, strings, capacities"),
    ("bimprojd_fuzz_inbox_gate", [],
     "ODOMETRY / LIDAR_SCAN sequences: inbox (enqueue, shedding, peeked utime) + odometry decode + validate + apply + projector gate"),
]
HYPOTHESIS_TEST = ROOT / "tests" / "python" / "test_fuzz_loaders.py"


def fill_corpus(bin_dir: Path, target: str, seeds: list[str], corpus: Path) -> int:
    corpus.mkdir(parents=True, exist_ok=True)
    for s in [*seeds, f"tests/fuzz/regressions/{target}"]:
        if s.startswith("bin:"):
            subprocess.run([str(bin_dir / s[4:]), str(corpus)], check=True, capture_output=True)
            continue
        p = ROOT / s
        if p.is_dir():
            for f in p.iterdir():
                shutil.copy(f, corpus / f.name)
        elif p.is_file():
            shutil.copy(p, corpus / p.name)
        elif "regressions" not in s:
            raise FileNotFoundError(f"seed {s} of {target} does not exist")
    return sum(1 for _ in corpus.iterdir())


def run_target(bin_dir: Path, work: Path, target: str, seeds: list[str], covers: str, runs: int, seed: int) -> dict[str, Any]:
    exe = bin_dir / target
    entry: dict[str, Any] = {"target": target, "covers": covers}
    missing = [s[4:] for s in seeds if s.startswith("bin:") and not (bin_dir / s[4:]).is_file()]
    if not exe.is_file() or missing:
        entry["skipped"] = f"{target} not built (needs clang++, and not a sanitizer build of the main tree)"
        return entry
    d = work / target
    artifacts = d / "artifacts"
    shutil.rmtree(artifacts, ignore_errors=True)
    artifacts.mkdir(parents=True)
    corpus = d / "corpus"
    entry["corpus_start"] = fill_corpus(bin_dir, target, seeds, corpus)
    t0 = time.monotonic()
    # -timeout: one input running for 30 s is a hang, reported as a finding like a crash.
    r = subprocess.run([str(exe), f"-runs={runs}", f"-seed={seed}", "-max_len=16384", "-malloc_limit_mb=64",
                        "-rss_limit_mb=1024", "-timeout=30", "-print_final_stats=1", f"-artifact_prefix={artifacts}/",
                        str(corpus)], capture_output=True, text=True)
    seconds = time.monotonic() - t0
    (d / "stderr.log").write_text(r.stderr)
    done = re.findall(r"Done (\d+) runs in (\d+) second", r.stderr)
    execs = re.findall(r"stat::number_of_executed_units:\s*(\d+)", r.stderr)
    rate = re.findall(r"stat::average_exec_per_sec:\s*(\d+)", r.stderr)
    rss = re.findall(r"stat::peak_rss_mb:\s*(\d+)", r.stderr)
    found = sorted(p.name for p in artifacts.iterdir() if re.match(r"(crash|leak|oom|timeout|slow-unit)-", p.name))
    executions = int(execs[-1]) if execs else (int(done[-1][0]) if done else None)
    entry.update(runs_asked=runs, executions=executions,
                 exec_per_s=int(rate[-1]) if rate else (round(executions / seconds) if executions and seconds else None),
                 crashes=len([f for f in found if not f.startswith("slow-unit")]), artifacts=[str(artifacts / f) for f in found],
                 corpus_end=sum(1 for _ in corpus.iterdir()), peak_rss_mb=int(rss[-1]) if rss else None,
                 seconds=round(seconds, 1), exit_code=r.returncode)
    if r.returncode != 0:
        entry["finding"] = next((ln for ln in r.stderr.splitlines() if "SUMMARY" in ln or "ERROR" in ln), "see stderr.log")
        if not entry["crashes"]:
            entry["crashes"] = 1  # died without writing an artifact: still a finding
    return entry


def run_hypothesis(examples: int, work: Path) -> dict[str, Any]:
    env = dict(os.environ, BIMPROJ_HYPOTHESIS_EXAMPLES=str(examples))
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "bindings" / "python"), str(ROOT / "tests" / "python"), str(ROOT / "sim"),
                                         env.get("PYTHONPATH", "")])
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(HYPOTHESIS_TEST),
                        f"--junitxml={work / 'hypothesis.xml'}"], capture_output=True, text=True, env=env, cwd=ROOT)
    seconds = time.monotonic() - t0
    (work / "hypothesis.log").write_text(r.stdout + r.stderr)
    tests = []
    xml = (work / "hypothesis.xml").read_text() if (work / "hypothesis.xml").is_file() else ""
    for m in re.finditer(r'<testcase [^>]*name="([^"]+)"[^>]*time="([\d.]+)"[^>]*?(/>|>(.*?)</testcase>)', xml, re.S):
        body = m.group(4) or ""
        tests.append({"test": m.group(1), "seconds": round(float(m.group(2)), 1),
                      "result": "failed" if "<failure" in body or "<error" in body else ("skipped" if "<skipped" in body else "passed")})
    return {"examples_per_test": examples, "exit_code": r.returncode, "seconds": round(seconds, 1), "tests": tests,
            "failures": sum(t["result"] == "failed" for t in tests) + (1 if r.returncode not in (0, 5) and not tests else 0)}


def write_md(report: dict[str, Any], path: Path) -> None:
    lines = [f"# make fuzz — {report['date']} on {report['machine']}", "",
             f"{report['runs_per_target']} executions asked per libFuzzer target (seed {report['seed']}), "
             f"Hypothesis {report['hypothesis']['examples_per_test']} examples per test.", "",
             "| target | executions | exec/s | crashes | corpus start → end | peak RSS [MB] | seconds | covers |",
             "|---|---|---|---|---|---|---|---|"]
    for t in report["targets"]:
        if "skipped" in t:
            lines.append(f"| {t['target']} | skipped: {t['skipped']} | | | | | | {t['covers']} |")
            continue
        lines.append(f"| {t['target']} | {t['executions']} | {t['exec_per_s']} | {t['crashes']} | "
                     f"{t['corpus_start']} → {t['corpus_end']} | {t['peak_rss_mb']} | {t['seconds']} | {t['covers']} |")
    for t in report["targets"]:
        if t.get("crashes"):
            lines += ["", f"**{t['target']}**: {t.get('finding', '')}", *[f"- `{a}`" for a in t.get("artifacts", [])]]
    h = report["hypothesis"]
    lines += ["", "| Hypothesis test | result | seconds |", "|---|---|---|"]
    lines += [f"| {t['test']} | {t['result']} | {t['seconds']} |" for t in h["tests"]]
    lines += ["", f"Total crashes: {report['crashes']}; Hypothesis failures: {h['failures']}."]
    path.write_text("\n".join(lines) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build", type=Path)
    ap.add_argument("--runs", type=int, default=1_000_000, help="executions per fuzz target (default 10^6)")
    ap.add_argument("--examples", type=int, default=5000, help="Hypothesis examples per test (default 5000)")
    ap.add_argument("--seed", type=int, default=1, help="libFuzzer -seed (default 1: a rerun tries the same inputs)")
    ap.add_argument("--only", nargs="*", help="only these fuzz targets (and no Hypothesis run)")
    a = ap.parse_args()
    if a.runs < 1 or a.examples < 1:
        print("fuzz.py: --runs and --examples must be >= 1", file=sys.stderr)
        return 2
    bin_dir, work = a.build.resolve() / "bin", a.build.resolve() / "fuzz"
    work.mkdir(parents=True, exist_ok=True)
    unknown = set(a.only or []) - {t[0] for t in TARGETS}
    if unknown:
        print(f"fuzz.py: unknown target(s) {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    targets = []
    for name, seeds, covers in TARGETS:
        if a.only and name not in a.only:
            continue
        print(f"fuzz: {name}: {a.runs} runs ...", flush=True)
        targets.append(run_target(bin_dir, work, name, seeds, covers, a.runs, a.seed))
        t = targets[-1]
        print(f"fuzz: {name}: " + (t["skipped"] if "skipped" in t else
                                   f"{t['executions']} executions, {t['exec_per_s']}/s, {t['crashes']} crashes, {t['seconds']} s"),
              flush=True)
    if a.only:
        hyp: dict[str, Any] = {"examples_per_test": 0, "tests": [], "failures": 0, "skipped": "--only"}
    else:
        print(f"fuzz: Hypothesis, {a.examples} examples per test ...", flush=True)
        hyp = run_hypothesis(a.examples, work)
    cpu = next((ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                if ln.startswith("model name")), "?") if Path("/proc/cpuinfo").is_file() else "?"
    report = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
              "machine": f"{os.cpu_count()} cores, {cpu}, load average {os.getloadavg()[0]:.1f} at the end",
              "runs_per_target": a.runs, "seed": a.seed, "targets": targets, "hypothesis": hyp,
              "crashes": sum(int(t.get("crashes", 0)) for t in targets)}
    (work / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    write_md(report, work / "report.md")
    print(f"fuzz: {work / 'report.json'}, {work / 'report.md'}")
    print((work / "report.md").read_text())
    built = [t for t in targets if "skipped" not in t]
    return 0 if report["crashes"] == 0 and hyp["failures"] == 0 and built else 1


if __name__ == "__main__":
    sys.exit(main())
