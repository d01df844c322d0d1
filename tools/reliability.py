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

- the real bimprojd over LCM in a private network namespace (tools/daemon_reliability.py):
  nominal load (20 Hz OS1-64 sweeps of 65,536 points + 100 Hz odometry + 2 Hz signed commands,
  ``--load-seconds``, default 120; the issue's 10 minutes is ``--load-seconds 600``): messages
  published against received, peak RSS, CPU per thread; the same at twice the rate (scans shed
  by the load rule, commands lost), and at twice the rate with a map that makes each sweep cost
  more (1 cm voxels, scan-to-map ICP), so the loop falls behind and the rule has work;
  the bad-command probe (``accepted_bad_commands``); ``--kills`` SIGKILLs under a supervisor
  doing what the systemd unit does (``recovery_after_sigkill_s``).

- the lab with injected faults (config/scenarios/lab_faults.yaml through bimproj-sim and the real
  bimprojd: scans lost, NaN points, duplicated and reordered messages, odometry gaps and jumps, a
  clock step back, the robot pushed while projecting): every lit frame audited
  (``stale_pose_frames``, moving and misplaced lit frames, ``faults_injected``).

Usage: reliability.py BUILD_DIR [--fuzz-runs N] [--load-seconds S] [--kills N] [--no-daemon] [--no-faults]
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
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PLAN_EXITS = set(range(0, 12))  # docs/plan.md: 0-11
sys.path.insert(0, str(Path(__file__).resolve().parent))
from fuzz import TARGETS as FUZZ  # noqa: E402  (the one list of fuzz targets and their seeds, tools/fuzz.py)
from fuzz import fill_corpus  # noqa: E402

NOT_MEASURED: dict[str, str] = {}
ROOT = Path(__file__).resolve().parents[1]
FAULTS_SCENARIOS = [ROOT / "config" / "scenarios" / n for n in ("lab_faults.yaml", "lab_sigkills.yaml")]
DAEMON_KEYS = {  # measured by the daemon runs; listed as not measured when those are skipped
    "lost_messages": "the nominal-load run (20 Hz OS1-64 + 100 Hz odometry)",
    "accepted_bad_commands": "the command probe against a running bimprojd",
    "recovery_after_sigkill_s": "the supervised SIGKILL loop",
}
NETNS = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && "


def run_faults(bin_dir: Path, out: Path) -> dict[str, Any]:
    """The fault scenarios (lab_faults.yaml: every message and host fault; lab_sigkills.yaml: 50
    SIGKILLs in one run) through bimproj-sim against the real bimprojd, each in its own network
    namespace: their report's ``faults`` blocks summed (what was injected, the lit frames'
    invariants), each run's own figures under ``runs``."""
    import yaml

    runs: list[dict[str, Any]] = []
    for sc in FAULTS_SCENARIOS:
        o = out / sc.stem
        r = subprocess.run([str(bin_dir / "bimproj-sim"), "run", str(sc), "--out", str(o),
                            "--daemon", str(bin_dir / "bimprojd")], capture_output=True, text=True)
        rep = o / "report.json"
        if not rep.is_file():
            return {"error": f"{sc.name}: bimproj-sim exit {r.returncode}: {(r.stderr.strip().splitlines() or ['no output'])[-1]}"}
        d = json.loads(rep.read_text())
        f = d.get("faults")
        if not isinstance(f, dict):
            return {"error": f"{sc.name}: the sim's report has no faults block"}
        summary = (d.get("mission") or {}).get("run_summary") or {}
        runs.append({**f, "scenario": sc.name, "misplaced_mm": (yaml.safe_load(sc.read_text()).get("faults") or {}).get("misplaced_mm", 10.0),
                     "result": d.get("result"), "run_outcome": summary.get("outcome_name"), "restarts": summary.get("restarts"),
                     "errors": d.get("errors", []), "thresholds_passed": (d.get("thresholds") or {}).get("passed"),
                     "report": str(rep)})
    injected: dict[str, int] = {}
    for x in runs:
        for k, v in x["injected"].items():
            injected[k] = injected.get(k, 0) + int(v)
    return {"injected": injected, "runs": runs,
            **{k: sum(int(x[k]) for x in runs) for k in ("lit_frames", "stale_pose_frames", "moving_lit_frames",
                                                         "misplaced_lit_frames")},
            "misplaced_mm": max(float(x["misplaced_mm"]) for x in runs)}


def run_fuzz(bin_dir: Path, work: Path, runs: int) -> list[dict[str, object]]:
    out = []
    for target, seeds, what in FUZZ:
        exe = bin_dir / target
        entry: dict[str, object] = {"target": target, "covers": what}
        if not exe.is_file() or any(s.startswith("bin:") and not (bin_dir / s[4:]).is_file() for s in seeds):
            entry["skipped"] = f"{exe.name} not built (needs clang++, and not a sanitizer build of the main tree)"
            out.append(entry)
            continue
        corpus = work / f"{target}-corpus"
        fill_corpus(bin_dir, target, seeds, corpus)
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


def daemon_run(bin_dir: Path, work: Path, what: str, *args: str, timeout: float) -> dict[str, object]:
    """One tools/daemon_reliability.py run inside its own private network namespace: its LCM
    traffic stays on that namespace's loopback."""
    cmd = [sys.executable, str(ROOT / "tools" / "daemon_reliability.py"), what, str(bin_dir), str(work), *args]
    r = subprocess.run(["unshare", "--net", "sh", "-c", NETNS + 'exec "$@"', "sh", *cmd], capture_output=True, text=True,
                       timeout=timeout)
    if r.returncode != 0:
        return {"error": f"{what} run failed (exit {r.returncode}): " + (r.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(r.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def run_daemon(bin_dir: Path, work: Path, load_s: float, kills: int) -> dict[str, object] | str:
    """The daemon runs, or why they cannot run here."""
    r = subprocess.run(["unshare", "--net", "sh", "-c", NETNS + "true"], capture_output=True, text=True)
    if r.returncode != 0:
        return "no private network namespace here (needs root or user namespaces, and iproute2): " + r.stderr.strip()[:200]
    out: dict[str, object] = {}
    t = load_s + 300
    out["load"] = daemon_run(bin_dir, work / "load-1x", "load", "--seconds", str(load_s), "--rate", "1", timeout=t)
    out["load_2x"] = daemon_run(bin_dir, work / "load-2x", "load", "--seconds", str(load_s), "--rate", "2", timeout=t)
    out["load_2x_heavy"] = daemon_run(bin_dir, work / "load-2x-heavy", "load", "--seconds", str(min(load_s, 60.0)),
                                      "--rate", "2", "--conf", "map.icp = 1;map.voxel_size_m = 0.01", timeout=t)
    out["probe"] = daemon_run(bin_dir, work / "probe", "probe", timeout=300)
    out["sigkill"] = daemon_run(bin_dir, work / "sigkill", "sigkill", "--kills", str(kills), timeout=60 + 30 * kills)
    return out


def _load_summary(nom: dict[str, object], x2: dict[str, object], heavy: dict[str, object]) -> dict[str, object]:
    if "error" in nom:
        return {"error": nom["error"]}
    keys = ("duration_s", "rates_hz", "scans_sent", "scans_received", "odometry_sent", "odometry_received",
            "commands_sent", "commands_lost", "command_ack_latency_s", "shed_scans", "dropped_at_daemon", "kernel_udp_drops", "status_gap_max_s",
            "peak_rss_mb", "cpu_per_core")
    two = ("rates_hz", "scans_sent", "scans_received", "shed_scans", "dropped_at_daemon", "scans_lost_before_daemon", "odometry_sent",
           "odometry_received", "commands_sent", "commands_lost", "command_ack_latency_s", "lost_messages",
           "kernel_udp_drops", "status_gap_max_s", "peak_rss_mb", "cpu_per_core")
    out = {k: nom.get(k) for k in keys}
    out["scan_points"] = nom.get("scan_points")
    out["at_2x"] = x2 if "error" in x2 else {k: x2.get(k) for k in two}
    out["at_2x_heavy_map"] = heavy if "error" in heavy else dict({k: heavy.get(k) for k in two},
                                                               config="map.icp = 1, map.voxel_size_m = 0.01")
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("build", type=Path)
    ap.add_argument("--fuzz-runs", type=int, default=20000)
    ap.add_argument("--load-seconds", type=float, default=120.0, help="each load run [s] (the issue's: 600)")
    ap.add_argument("--kills", type=int, default=50, help="SIGKILLs of the supervised daemon")
    ap.add_argument("--no-daemon", action="store_true", help="skip the daemon runs (load, probe, SIGKILL)")
    ap.add_argument("--no-faults", action="store_true", help="skip the fault-injection sim run (lab_faults.yaml)")
    a = ap.parse_args()
    bin_dir = a.build / "bin"
    out_dir = a.build / "reliability"
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bimproj-reliability-") as tmp:
        work = Path(tmp)
        fuzz = run_fuzz(bin_dir, work / "fuzz", a.fuzz_runs)
        (work / "corpus").mkdir()
        corpus = run_corpus(bin_dir, work / "corpus")
        daemon = "skipped (--no-daemon)" if a.no_daemon else run_daemon(bin_dir, work / "daemon", a.load_seconds, a.kills)
        flt = {"error": "skipped (--no-faults)"} if a.no_faults else run_faults(bin_dir, out_dir / "faults")
    fuzz_done = [f for f in fuzz if "executions" in f]
    rss = [float(f["peak_rss_mb"]) for f in fuzz_done if f.get("peak_rss_mb") is not None]  # type: ignore[arg-type]
    report = {
        "format": "bimproj-reliability", "version": 1,
        "inputs_tried": sum(int(f["executions"] or 0) for f in fuzz_done) + int(corpus["inputs"]),  # type: ignore[call-overload]
        "crashes": sum(int(f["findings"]) for f in fuzz_done) + int(corpus["crashes"]),  # type: ignore[call-overload]
        "peak_rss_mb": {"fuzz": max(rss) if rss else None, "bimproj_plan": corpus["peak_rss_mb"]},
        "fuzz": fuzz, "bad_files": corpus,
    }
    not_measured = dict(NOT_MEASURED)
    figures: list[tuple[str, object, str]] = []
    if isinstance(daemon, str):
        not_measured.update({k: f"needs {v}: {daemon}" for k, v in DAEMON_KEYS.items()})
    else:
        nom, probe, kill = daemon["load"], daemon["probe"], daemon["sigkill"]
        assert isinstance(nom, dict) and isinstance(probe, dict) and isinstance(kill, dict)
        for key, run, value in (("lost_messages", nom, lambda: nom["lost_messages"]),
                                ("accepted_bad_commands", probe, lambda: probe["accepted_bad_commands"]),
                                ("recovery_after_sigkill_s", kill, lambda: {"p50": kill["kill_to_back_s"]["p50"],  # type: ignore[index]
                                                                            "max": kill["kill_to_back_s"]["max"]})):  # type: ignore[index]
            if "error" in run:
                not_measured[key] = f"{DAEMON_KEYS[key]} failed: {run['error']}"
            else:
                report[key] = value()
        report["load"] = _load_summary(nom, daemon["load_2x"], daemon["load_2x_heavy"])  # type: ignore[arg-type]
        # bimprojd's own peak (VmHWM) over the load runs: the figure the "bounded RSS" is about.
        d_rss = [float(r["peak_rss_mb"]) for r in (nom, daemon["load_2x"], daemon["load_2x_heavy"])  # type: ignore[union-attr]
                 if isinstance(r, dict) and r.get("peak_rss_mb") is not None]
        if d_rss:
            report["peak_rss_mb"]["bimprojd"] = max(d_rss)  # type: ignore[index]
        else:
            not_measured["peak_rss_mb.bimprojd"] = "no load run reported the daemon's VmHWM"
        report["command_probe"] = probe
        report["sigkill"] = kill
        report["machine_load"] = os.getloadavg()
        figures = [
            ("lost_messages", report.get("lost_messages"),
             "nominal load: sent - STATUS.msgs_received (never seen by the daemon; shed sweeps are in the table below)"),
            ("accepted_bad_commands", report.get("accepted_bad_commands"),
             f"{probe.get('probes')} bad commands, COMMAND_ACK ACCEPTED"),
            ("recovery_after_sigkill_s", report.get("recovery_after_sigkill_s"),
             f"{kill.get('kills')} SIGKILLs, kill -> ALIGNED + pose valid again (RestartSec {kill.get('restart_sec')} s)"),
        ]
        bad = [r for r in (nom, probe, kill) if "error" in r]
        report["crashes"] = int(report["crashes"]) + sum(1 for r in (probe, kill) if r.get("daemon_exit") not in (0, None))  # type: ignore[call-overload]
        if bad:
            report["daemon_errors"] = [r["error"] for r in bad]
    if "error" in flt:
        for key in ("stale_pose_frames", "faults_injected"):
            not_measured[key] = f"the fault-injection runs: {flt['error']}"
    else:
        report["faults_injected"] = sum(int(v) for v in flt["injected"].values())
        report["stale_pose_frames"] = flt["stale_pose_frames"]
        report["fault_run"] = flt
        figures.append(("stale_pose_frames", flt["stale_pose_frames"],
                        f"{', '.join(x['scenario'] for x in flt['runs'])}: {flt['lit_frames']} lit frames audited, {flt['moving_lit_frames']} "
                        f"while moving, {flt['misplaced_lit_frames']} misplaced (> {flt['misplaced_mm']} mm); "
                        f"{report['faults_injected']} faults injected ({', '.join(f'{k} {v}' for k, v in flt['injected'].items())})"))
    report["not_measured"] = not_measured
    (out_dir / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    md = ["# bimproj reliability", "", "| key | value | from |", "|---|---|---|",
          f"| inputs_tried | {report['inputs_tried']} | fuzz executions + bad files |",
          f"| crashes | {report['crashes']} | fuzz findings + bad files that crashed or tracebacked |",
          f"| peak_rss_mb (fuzz) | {report['peak_rss_mb']['fuzz']} | libFuzzer rss |",  # type: ignore[index]
          f"| peak_rss_mb (bimproj plan) | {report['peak_rss_mb']['bimproj_plan']} | getrusage of the corpus runs |",  # type: ignore[index]
          f"| peak_rss_mb (bimprojd) | {report['peak_rss_mb'].get('bimprojd', 'not measured')} | "  # type: ignore[union-attr]
          "VmHWM of the daemon, highest of the load runs |",
          "", "| fuzz target | executions | findings | peak RSS [MB] |", "|---|---|---|---|"]
    for f in fuzz:
        md.append(f"| {f['target']} | {f.get('executions', 'skipped')} | {f.get('findings', '-')} | {f.get('peak_rss_mb', '-')} |")
    if figures:
        md += ["", "| daemon figure | value | from |", "|---|---|---|"]
        md += [f"| {k} | {json.dumps(v)} | {w} |" for k, v, w in figures]
        ld = report["load"]
        assert isinstance(ld, dict)
        if "error" not in ld:
            md += ["", f"Load runs of {ld.get('duration_s')} s, {ld.get('scan_points')}-point sweeps; CPU = CPU seconds "
                       "per wall second of the daemon's poll() loop thread (1.0 = one core); longest STATUS gap "
                       "(period 0.1 s) = how long the loop stalled; kernel drops = datagrams the kernel dropped on the "
                       "daemon's full UDP receive buffer (they never reached it; a lost fragment loses its sweep).", "",
                   "| load run | scans sent / received / shed | odometry sent / received | commands lost | kernel drops | "
                   "command answer p50 / max [s] | longest STATUS gap [s] | peak RSS [MB] | CPU main loop [cores] |",
                   "|---|---|---|---|---|---|---|---|---|"]
            for name, r in (("nominal", ld), ("2x", ld["at_2x"]), ("2x, heavy map", ld["at_2x_heavy_map"])):
                if not isinstance(r, dict) or "error" in r:
                    md.append(f"| {name} | {r.get('error') if isinstance(r, dict) else r} | | | | | | | |")
                    continue
                cpu = r.get("cpu_per_core") or {}
                lat = r.get("command_ack_latency_s") or {}
                md.append(f"| {name} | {r.get('scans_sent')} / {r.get('scans_received')} / {r.get('shed_scans')} | "
                          f"{r.get('odometry_sent')} / {r.get('odometry_received')} | {r.get('commands_lost')} | "
                          f"{r.get('kernel_udp_drops')} | "
                          f"{lat.get('p50')} / {lat.get('max')} | {r.get('status_gap_max_s')} | "  # type: ignore[union-attr]
                          f"{r.get('peak_rss_mb')} | {cpu.get('threads', {}).get('main')} |")  # type: ignore[union-attr]
        md += ["", f"Machine load average (1, 5, 15 min) at the end: {report['machine_load']}"]
    md += ["", "Not measured (left out, not zero):", ""] + [f"- `{k}`: {v}" for k, v in not_measured.items()]
    (out_dir / "report.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    # Invariants fail the run; figures that depend on the machine (lost_messages) are only reported.
    # A command lost while the kernel dropped datagrams on the daemon's full socket buffer (the
    # process not scheduled: a machine figure) is reported; one lost without is the daemon's fault.
    ld = report.get("load") if isinstance(report.get("load"), dict) else {}
    cmds_lost = sum(int(r.get("commands_lost") or 0) for r in (ld, ld.get("at_2x"), ld.get("at_2x_heavy_map"))  # type: ignore[union-attr]
                    if isinstance(r, dict) and not r.get("kernel_udp_drops"))
    flt_bad = 0 if "error" in flt else flt["stale_pose_frames"] + flt["moving_lit_frames"] + flt["misplaced_lit_frames"]
    failed = report["crashes"] or report.get("accepted_bad_commands") or cmds_lost or report.get("daemon_errors") or flt_bad
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
