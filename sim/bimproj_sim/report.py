# SPDX-License-Identifier: Apache-2.0
"""report.json, report.md (with the paper's numbers beside), truth.json and the pictures of a run."""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import raster, scoring
from .records import TABLE1_KEYS, AlignmentMsg, AlignmentRecord, AlignmentScore, RelocRecord, RunResult, pose_report

if TYPE_CHECKING:
    from .runner import SimRun

# The alignment block's first keys (AlignmentScore.metrics, StatusAlignment.metrics), beside the paper's.
METRIC_KEYS = [*TABLE1_KEYS, "pose_err_m", "yaw_err_deg"]


def _clean(x: Any) -> Any:
    """JSON-safe: numpy to Python, NaN/inf to null (a number nothing measured is never written)."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def _pinhole(p: Any) -> dict[str, Any]:
    return {"width": p.width, "height": p.height, "K": p.K.reshape(-1).tolist(), "distortion": p.distortion.tolist()}


def build_report(run: SimRun, result: str, wall_s: float) -> dict[str, Any]:
    """report.json of a run; ``result`` a RunResult or its value ("ok", ...), written as the value."""
    sc, scores = run.sc, run.scores
    align = None
    picked = scores.scored_alignment()
    if picked is not None:
        align = alignment_entry(picked)
    elif scores.alignment is not None:
        st = scores.alignment
        align = {**st.metrics(), "source": "STATUS", "counts_source": st.COUNTS_SOURCE,
                 "distances_source": st.DISTANCES_SOURCE, "surfaces_scored": st.surfaces_scored, "t_s": st.t_s}
    attempts = [{"attempt": x.msg.attempt, "t_s": x.t_s, "outcome": x.msg.outcome, "accepted": x.msg.accepted,
                 "reason": x.msg.reason, **{k: v for k, v in x.score.metrics().items() if k in ATTEMPT_KEYS}}
                for x in scores.alignments]
    reloc = [reloc_entry(x) for x in scores.relocs]
    seen = {x.msg.goal for x in scores.relocs}
    for gid, r in sorted(scores.reloc.items()):
        if gid in seen:  # the RELOCALIZATION messages say more than STATUS's summary
            continue
        # Fallback for a daemon without RELOCALIZATION: STATUS said reloc_ok for this goal.
        e = {"goal": gid, "source": "STATUS", "accepted": True, **r.metrics()}
        if r.base_pose is not None:
            e.update({"base_pose_err_m": r.base_pose.pose_err_m, "base_yaw_err_deg": r.base_pose.yaw_err_deg})
        e["t_s"] = r.t_s
        reloc.append(e)
    scans = sorted(scores.scan_ms)
    goals = run.mission.goals if run.mission is not None else [g.id for g in run.plan.goals] if run.plan is not None else []
    projection = [asdict(scores.projection[k]) for k in sorted(scores.projection)]
    items = [(g.id, guid) for g in (run.plan.goals if run.plan is not None else []) if g.id in goals for guid in g.item_guids]
    flt = run.audit.report(run.inj.injected) if sc.faults.any else None
    thresholds = check_thresholds(sc.thresholds, align, reloc, goals, projection, items, flt) if sc.thresholds else None
    return _clean({
        "scenario": sc.name, "seed": sc.seed, "result": RunResult(result).value, "errors": run.errors,
        "alignment": align, "alignment_attempts": attempts, "relocalization": reloc,
        "thresholds": thresholds,
        "faults": flt,
        "projection": projection,
        "layout_checks": {g: [asdict(c) for c in scores.layout_checks[g]] for g in sorted(scores.layout_checks)},
        "status_check_worst_mm": dict(sorted(scores.status_check_worst.items())),
        "timing": {"sim_time_s": run.sim_s(), "wall_time_s": wall_s,
                   "first_state_s": scores.status_first, "arrival_s": scores.arrivals,
                   "scan_ms_median": scans[len(scans) // 2] if scans else None, "scans": len(scans)},
        "mission": run.mission.report() if run.mission is not None else None,
        "messages": {"published": run.counters.published, "received": run.counters.received,
                     "rejected": run.counters.rejected,
                     "daemon_last_status": None if scores.daemon_counts is None else asdict(scores.daemon_counts)},
    })


ATTEMPT_KEYS = ("detected", "matched", "pose_err_m", "yaw_err_deg")  # alignment_attempts' figures of each attempt


def alignment_entry(x: AlignmentRecord) -> dict[str, Any]:
    """report.json ``alignment`` from the ALIGNMENT the report scores."""
    s, a = x.score, x.msg
    return {**s.metrics(), "source": "ALIGNMENT", "attempt": a.attempt, "outcome": a.outcome, "accepted": a.accepted,
            "reason": a.reason, "t_s": x.t_s, "score": a.score, "runner_up_score": a.runner_up_score,
            "matched_claimed": s.matched_claimed, "matched_wrong": s.matched_wrong, "matchable": s.matchable,
            "rot_err_deg": pose_report(s.pose)["rot_err_deg"], "map_centre_err_m": s.map_centre_err_m,
            "planes_total": s.planes_total, **s.est.named("est_"), "daemon": a.daemon.as_report(),
            "matches": [m.as_report() for m in s.matches]}


def reloc_entry(x: RelocRecord) -> dict[str, Any]:
    """One report.json relocalization entry from SimRun.score_relocalization's record."""
    r, s = x.msg, x.score
    return {"goal": r.goal, "attempt": r.attempt, "t_s": x.t_s, "utime": r.utime, "source": "RELOCALIZATION",
            "outcome": r.outcome, "reason": r.reason, "accepted": r.accepted,
            "has_estimate": r.T_bim_base is not None, "items": x.items,
            **s.table1.as_report(), **pose_report(s.pose), "map_centre_err_m": s.map_centre_err_m,
            "matched_claimed": s.matched_claimed, "matched_wrong": s.matched_wrong, "matchable": s.matchable,
            "planes_total": s.planes_total, **(s.truth or scoring.Residuals()).named("truth_"), **s.est.named("est_"),
            **x.projector.figures(), "true_motion_mm_max": x.true_motion_mm_max,
            "projector_items": [asdict(p) for p in x.projector.items],
            "matches": [m.as_report() for m in s.matches], "daemon": r.daemon.as_report(),
            "planes_dropped": r.planes_dropped}


def _bound_ok(v: Any, lim: dict[str, float]) -> bool:
    if v is None or isinstance(v, str):
        return False
    x = float(v)
    return math.isfinite(x) and ("min" not in lim or x >= lim["min"]) and ("max" not in lim or x <= lim["max"])


def _bound_text(k: str, lim: dict[str, float]) -> str:
    return " and ".join(f"{k} {'>=' if op == 'min' else '<='} {v:g}" for op, v in sorted(lim.items(), reverse=True))


def check_thresholds(thresholds: dict[str, dict[str, dict[str, float]]], align: dict[str, Any] | None,
                     reloc: list[dict[str, Any]], goals: list[str], projection: list[dict[str, Any]] | None = None,
                     items: list[tuple[str, str]] | None = None, flt: dict[str, Any] | None = None) -> dict[str, Any]:
    """The scenario's thresholds against the report's figures: a figure nothing measured fails.

    ``alignment``: the alignment block. ``relocalization``: per plan goal, every attempt the daemon
    accepted (it projects from each of them) must meet every bound, and a goal without an accepted
    attempt fails: a goal that never re-localises, or a run with no goals at all, is never a pass.
    ``projection``: per (goal, item GUID) of the run's goals, every scored projection must meet every
    bound, and an item never scored fails."""
    checks: list[dict[str, Any]] = []
    failed: list[str] = []

    def check(block: str, k: str, lim: dict[str, float], v: Any, **where: Any) -> None:
        ok = _bound_ok(v, lim)
        checks.append({"block": block, **where, "key": k, **lim, "value": v, "passed": ok})
        if not ok:
            at = "".join(f" {a} {b}" for a, b in where.items())
            shown = "not measured" if v is None else f"{v:.6g}" if isinstance(v, float) else v
            failed.append(f"{block}{at}: {k} = {shown} (needs {_bound_text(k, lim)})")

    for k, lim in thresholds.get("alignment", {}).items():
        check("alignment", k, lim, None if align is None else align.get(k))
    for k, lim in thresholds.get("faults", {}).items():
        check("faults", k, lim, None if flt is None else flt.get(k))
    rl = dict(thresholds.get("relocalization", {}))
    refused = rl.pop("refused", None)
    if refused:
        # Every goal must be tried and refused with that outcome; one accepted attempt fails.
        if not goals:
            failed.append("relocalization: no plan goals, so nothing was refused")
        for g in goals:
            tried = [e for e in reloc if e["goal"] == g]
            ok = bool(tried) and all(not e.get("accepted") and e.get("outcome") == refused for e in tried)
            outs = ", ".join(f"#{e.get('attempt')} {e.get('outcome')}{' accepted' if e.get('accepted') else ''}"
                             for e in tried) or "no attempt"
            checks.append({"block": "relocalization", "goal": g, "key": "refused", "expected": refused, "value": outs,
                           "passed": ok})
            if not ok:
                failed.append(f"relocalization goal {g}: must be refused as {refused} ({outs})")
    elif rl:
        if not goals:
            failed.append("relocalization: no plan goals, so nothing re-localised")
        for g in goals:
            tried = [e for e in reloc if e["goal"] == g]
            acc = [e for e in tried if e.get("accepted")]
            if not acc:
                outs = ", ".join(f"#{e.get('attempt')} {e.get('outcome')}: {e.get('reason') or '-'}" for e in tried)
                failed.append(f"relocalization goal {g}: never re-localised ({len(tried)} attempts{': ' + outs if outs else ''})")
                checks.append({"block": "relocalization", "goal": g, "key": "accepted", "min": 1, "value": 0, "passed": False})
                continue
            for e in acc:
                for k, lim in rl.items():
                    check("relocalization", k, lim, e.get(k), goal=g, attempt=e.get("attempt"))
    pj = thresholds.get("projection", {})
    if pj:
        if not items:
            failed.append("projection: no plan items in the run's goals, so nothing was projected")
        for g, guid in items or []:
            scored = [p for p in projection or [] if p.get("goal") == g and p.get("guid") == guid]
            if not scored:
                failed.append(f"projection goal {g} item {guid}: never scored")
                checks.append({"block": "projection", "goal": g, "item": guid, "key": "scored", "min": 1, "value": 0,
                               "passed": False})
                continue
            for p in scored:
                for k, lim in pj.items():
                    check("projection", k, lim, p.get(k), goal=g, item=p.get("name") or guid)
    return {"passed": not failed, "failed": failed, "checks": checks}


def build_truth(run: SimRun) -> dict[str, Any]:
    sc = run.sc
    return _clean({
        "T_bim_map_start": run.T_bim_map0, "T_bim_map_end": run.T_bim_map_now(),
        "note": "odometry drifts, so the true T_bim_map changes with the distance walked; *_end is at the end of the run",
        "goals": {g: {"T_bim_projector": f.T_bim_projector, "frame_seq": f.seq, "t_s": f.t_s,
                      "T_bim_projector_daemon": f.T_bim_projector_daemon} for g, f in run.scores.goal_frames.items()},
        "projector": _pinhole(sc.projector), "camera": _pinhole(sc.camera),
        "T_base_lidar": sc.T_base_lidar, "T_base_projector": sc.T_base_projector,
        "T_projector_camera": sc.T_projector_camera,
        "lidar": {"profile": sc.lidar_profile, "columns": sc.lidar_columns, "rate_hz": sc.lidar_rate_hz,
                  "range_noise_m": sc.range_noise_m, "dropout": sc.dropout},
        "odometry": {"scale_error": sc.scale_error, "yaw_drift_deg_per_m": sc.yaw_drift_deg_per_m,
                     "distance_m": run.odo.distance_m},
        "deviations": run.world.deviations,
        "relocalization": [{"goal": x.msg.goal, "attempt": x.msg.attempt, "utime": x.msg.utime,
                            "T_bim_base": x.T_bim_base_true, "T_bim_projector": x.T_bim_projector_true,
                            "T_bim_base_daemon": x.msg.T_bim_base} for x in run.scores.relocs],
        "start_pose_bim": [run.path_true[0][0], run.path_true[0][1]] if run.path_true else None,
    })


def _fmt(v: Any, key: str) -> str:
    if v is None:
        return "—"
    if key == "ratio":
        return f"{100 * v:.2f} %"
    if key.endswith("_m"):
        return f"{100 * v:.2f} cm"
    if key.endswith("_deg"):
        return f"{v:.2f}°"
    return str(v)


def markdown(rep: dict[str, Any]) -> str:
    L = [f"# bimproj-sim run: {rep['scenario']} (seed {rep['seed']})", "", f"Result: **{rep['result']}**", ""]
    for e in rep["errors"]:
        L.append(f"- {e}")
    L += ["", "## Alignment and re-localisation (paper Table 1)", ""]
    cols = ["metric", "BIM-SLAM (this run)", "BIM-SLAM (paper)"]
    # Table 1 beside the paper's: the attempts the daemon projected from (every attempt is listed below).
    rl = [r for r in rep["relocalization"] if r.get("accepted")]
    for r in rl:
        cols.append(f"re-loc {r['goal']}" + (f" #{r['attempt']}" if r.get("attempt") is not None else ""))
    cols.append("re-loc (paper)")
    L.append("| " + " | ".join(cols) + " |")
    L.append("|" + "---|" * len(cols))
    a = rep["alignment"] or {}
    for k in METRIC_KEYS:
        row = [k, _fmt(a.get(k), k), _fmt(scoring.PAPER_TABLE1["alignment"].get(k), k)]
        row += [_fmt(r.get(k), k) for r in rl]
        row.append(_fmt(scoring.PAPER_TABLE1["relocalization"].get(k), k))
        L.append("| " + " | ".join(row) + " |")
    if a and a.get("source") == "ALIGNMENT":
        d = a["daemon"]
        L += ["", f"From the daemon's ALIGNMENT (attempt {a['attempt']}, {a['outcome']}, "
              f"{'accepted' if a['accepted'] else 'not accepted'}), scored against the sim's truth: matched = correct by the "
              f"true T_bim_map ({a['matched_claimed']} claimed, {a['matched_wrong']} wrong, {a['matchable']} matchable); "
              "distances and normal errors with the TRUE T_bim_map against the as-built surfaces.",
              f"Error of the estimated T_bim_map where the robot mapped (at the planes' mean centroid; "
              f"pose_err_m is at the odometry frame's origin): {_fmt(a['map_centre_err_m'], 'x_m')}.",
              f"With the estimated T_bim_map against the BIM: distance mean {_fmt(a['est_dist_mean_m'], 'x_m')}, "
              f"max {_fmt(a['est_dist_max_m'], 'x_m')}, normal mean {_fmt(a['est_normal_mean_deg'], 'x_deg')}; "
              f"the daemon's own figures: {d['matched']}/{d['detected']} matched, distance mean {_fmt(d['dist_mean_m'], 'x_m')}, "
              f"normal mean {_fmt(d['normal_mean_deg'], 'x_deg')}."]
    elif a:
        L += ["", f"No ALIGNMENT message arrived: figures from STATUS. Counts: {a.get('counts_source')}; "
              f"distances: {a.get('distances_source')}."]
    L += reloc_markdown(rep)
    L += ["", "## Projection (paper Fig. 4: IoU 98.98 %, 66.23 %, 53.41 %)", "",
          "| object | goal | frame | IoU | worst outline error | visible |", "|---|---|---|---|---|---|"]
    for p in rep["projection"]:
        iou = "—" if p["iou"] is None else f"{100 * p['iou']:.2f} %"
        err = "—" if p["max_outline_err_mm"] is None else f"{p['max_outline_err_mm']:.1f} mm"
        fr = f"{p.get('frame', '—')} (seq {p['seq']}, {p['t_s']:.1f} s)" if "seq" in p else "—"
        L.append(f"| {p['name']} ({p['guid']}) | {p['goal']} | {fr} | {iou} | {err} | {100 * p['visible_fraction']:.0f} % |")
    if not rep["projection"]:
        L.append("| — | — | — | — | — | — |")
    t = rep["timing"]
    L += ["", "## Timing and messages", "", f"- sim time {t['sim_time_s']:.1f} s, wall time {t['wall_time_s']:.1f} s",
          f"- first time in each daemon state [sim s]: {json.dumps(t['first_state_s'])}",
          f"- arrivals [sim s]: {json.dumps(t['arrival_s'])}",
          f"- LiDAR sweep ray casting: median {t['scan_ms_median'] if t['scan_ms_median'] is None else round(t['scan_ms_median'], 2)} ms over {t['scans']} sweeps",
          f"- published {json.dumps(rep['messages']['published'])}",
          f"- received {json.dumps(rep['messages']['received'])}, rejected {json.dumps(rep['messages']['rejected'])}", ""]
    return "\n".join(L)


def _mm(v: Any) -> str:
    return "—" if v is None else f"{v:.2f} mm"


def reloc_markdown(rep: dict[str, Any]) -> list[str]:
    """The re-localisation attempts and the scenario's threshold checks."""
    L = ["", "## Re-localisation attempts (RELOCALIZATION, scored against the sim's truth)", "",
         "Planes placed with the ESTIMATED T_bim_base against the as-built surfaces; projector error at the "
         "goal's items (outline vertices and centre) between the estimated and the true T_bim_projector.", "",
         "| goal | # | outcome | accepted | dist mean / max | normal max | pose err | yaw / rot err | projector err mean / max"
         " | body motion in scan | daemon: inliers, rms | flagged surfaces | degenerate | register |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = [r for r in rep["relocalization"] if r.get("source") == "RELOCALIZATION"]
    for r in rows:
        d = r["daemon"]
        flagged = ", ".join(f"{s['guid']} {1000 * s['mean_m']:+.1f} mm" for s in d["surfaces"] if s["flagged"]) or "—"
        deg = ", ".join(f"{x['kind']} {np.round(x['direction'], 2).tolist()}" for x in d["degenerate"]) or "—"
        pe = "—" if r["pose_err_m"] is None else f"{1000 * r['pose_err_m']:.2f} mm"
        yr = "—" if r["yaw_err_deg"] is None else f"{r['yaw_err_deg']:.3f}° / {r['rot_err_deg']:.3f}°"
        L.append(f"| {r['goal']} | {r['attempt']} | {r['outcome']}{': ' + r['reason'] if r['reason'] else ''} | "
                 f"{'yes' if r['accepted'] else 'no'} | {_mm(None if r['dist_mean_m'] is None else 1000 * r['dist_mean_m'])} / "
                 f"{_mm(None if r['dist_max_m'] is None else 1000 * r['dist_max_m'])} | {_fmt(r['normal_max_deg'], 'x_deg')} | "
                 f"{pe} | {yr} | {_mm(r['projector_err_mm_mean'])} / {_mm(r['projector_err_mm_max'])} | "
                 f"{_mm(r['true_motion_mm_max'])} | {100 * d['inlier_ratio']:.1f} %, {1000 * d['rms_m']:.2f} mm | {flagged} | "
                 f"{deg} | {1000 * d['register_time_s']:.1f} ms |")
    if not rows:
        L.append("| — |" + " — |" * 13)
    fl = rep.get("faults")
    if fl is not None:
        L += ["", "## Faults injected and the lit frames' invariants (sim/README.md \"Faults\")", "",
              "injected: " + (", ".join(f"{k} {v}" for k, v in fl["injected"].items()) or "nothing"), "",
              f"{fl['lit_frames']} lit frames: {fl['stale_pose_frames']} with a stale pose, {fl['moving_lit_frames']} "
              f"while the robot moved, {fl['misplaced_lit_frames']} misplaced; oldest pose {fl['worst_lit_age_s']:.3f} s, "
              f"worst projector error {fl['worst_lit_error_mm']:.1f} mm"]
        L += [f"- {x}" for x in fl["examples"]]
    t = rep.get("thresholds")
    if t is not None:
        L += ["", f"## Thresholds of the scenario: **{'PASS' if t['passed'] else 'FAIL'}**", ""]
        L += [f"- FAIL {f}" for f in t["failed"]]
        L.append(f"- {sum(c['passed'] for c in t['checks'])} of {len(t['checks'])} checks passed")
    return L


def overlay(path: Path, cam8: np.ndarray, outlines: list[np.ndarray], T_world_camera: np.ndarray, K: np.ndarray,
            distortion: np.ndarray | None = None) -> None:
    """Camera view with the true outlines drawn over it in green (the paper's Fig. 4), through the camera's lens."""
    from PIL import Image, ImageDraw

    im = Image.fromarray(cam8).convert("RGB")
    d = ImageDraw.Draw(im)
    for o in outlines:
        uv, front = raster.project(raster.densify(o, 0.005), T_world_camera, K, distortion)
        if front.all():
            pts = [tuple(p) for p in uv] + [tuple(uv[0])]
            d.line(pts, fill=(0, 255, 0), width=1)
    im.save(path)


def topdown(path: Path, run: SimRun) -> None:
    """BIM surfaces (grey) vs as-built mesh (black), true path (blue), odometry placed with the
    daemon's T_bim_map if it gave one (orange): the picture of Fig. 3."""
    from PIL import Image, ImageDraw

    v = run.mesh[0]
    lo, hi = v[:, :2].min(0) - 0.5, v[:, :2].max(0) + 0.5
    s = 800 / float((hi - lo).max())
    W, H = int((hi[0] - lo[0]) * s) + 1, int((hi[1] - lo[1]) * s) + 1
    im = Image.new("RGB", (W, H), "white")
    d = ImageDraw.Draw(im)

    def px(p: Any) -> tuple[float, float]:
        return ((p[0] - lo[0]) * s, H - (p[1] - lo[1]) * s)

    t = run.mesh[1]
    tri = v[t]
    floor = run.world.floor_z
    for tr in tri:
        if tr[:, 2].min() <= floor + 1.0 <= tr[:, 2].max():
            d.polygon([px(p) for p in tr], outline=(0, 0, 0))
    for srf in run.world.site_map:
        if abs(srf.normal[2]) < 0.5:
            ring = srf.vertices[: (srf.ring_start[1] if len(srf.ring_start) > 1 else len(srf.vertices))]
            d.line([px(p) for p in ring] + [px(ring[0])], fill=(150, 150, 150), width=2)
    if len(run.path_true) > 1:
        d.line([px(p) for p in run.path_true], fill=(0, 0, 255), width=2)
    picked = run.scores.scored_alignment()
    st = run.scores.alignment
    T = picked.msg.T_bim_map if picked is not None else st.T_est if st is not None else None
    if len(run.path_odom) > 1:
        if T is not None:
            pts = [(T[:2, :2] @ np.array(p) + T[:2, 3]) for p in run.path_odom]
            d.line([px(p) for p in pts], fill=(255, 140, 0), width=2)
    im.save(path)


def write(run: SimRun, result: str, wall_s: float) -> None:
    rep = build_report(run, result, wall_s)
    (run.out / "report.json").write_text(json.dumps(rep, indent=2, allow_nan=False) + "\n")
    (run.out / "report.md").write_text(markdown(rep))
    (run.out / "truth.json").write_text(json.dumps(build_truth(run), indent=2, allow_nan=False) + "\n")
    topdown(run.out / "topdown.png", run)
    picked = run.scores.scored_alignment()
    if picked is not None and picked.msg.T_bim_map is not None:
        slam_planes(run.out / "alignment.png", run.world.site_map, picked.msg, picked.score)


def slam_planes(path: Path, site_map: Any, a: AlignmentMsg, score: AlignmentScore, px_per_m: float = 100.0) -> None:
    """The paper's Fig. 3, top-down: the BIM surfaces (grey; floor and ceiling faint) with the daemon's
    SLAM planes over them, placed with its ESTIMATED T_bim_map: green = matched and right by the
    truth, red = matched wrongly, blue = not matched; horizontal planes as outlines."""
    from PIL import Image, ImageDraw

    T = a.T_bim_map
    assert T is not None, "slam_planes: the ALIGNMENT has no estimate to place its planes with"
    planes = [None if p is None else (p, p.hull @ T[:3, :3].T + T[:3, 3] if len(p.hull) else
                                      (T[:3, :3] @ p.centroid + T[:3, 3])[None]) for p in a.planes]
    pts = [s.vertices[:, :2] for s in site_map] + [h[:, :2] for x in planes if x is not None for h in [x[1]]]
    allp = np.concatenate(pts)
    lo, hi = allp.min(0) - 0.5, allp.max(0) + 0.5
    s = min(px_per_m, 1600 / float((hi - lo).max()))
    W, H = int((hi[0] - lo[0]) * s) + 1, int((hi[1] - lo[1]) * s) + 1
    im = Image.new("RGB", (W, H + 40), "white")
    d = ImageDraw.Draw(im)

    def px(p: Any) -> tuple[float, float]:
        return ((p[0] - lo[0]) * s, H - (p[1] - lo[1]) * s)

    for srf in site_map:
        ring = srf.vertices[: (srf.ring_start[1] if len(srf.ring_start) > 1 else len(srf.vertices))]
        if abs(srf.normal[2]) > 0.9:
            d.polygon([px(p) for p in ring], outline=(225, 225, 225))
        else:
            d.line([px(p) for p in ring] + [px(ring[0])], fill=(140, 140, 140), width=3)
    status = {m.match.plane_index: m.correct for m in score.matches}
    for k, x in enumerate(planes):
        if x is None:
            continue
        p, h = x
        col = (0, 170, 0) if status.get(k) else (220, 0, 0) if k in status else (40, 90, 255)
        if abs(p.normal[2]) > 0.9:
            if len(h) >= 3:
                d.polygon([px(q) for q in h], outline=col)
        elif len(h) >= 2:
            # A vertical plane seen from above is a segment: its hull's extreme points along the wall.
            n = T[:3, :3] @ p.normal
            u = np.array([-n[1], n[0]]) / max(1e-9, float(np.hypot(n[0], n[1])))
            t = h[:, :2] @ u
            a0, a1 = h[int(t.argmin())], h[int(t.argmax())]
            d.line([px(a0), px(a1)], fill=col, width=2)
            c = h.mean(0)
            d.line([px(c), px(c[:2] + 0.15 * n[:2])], fill=col, width=1)  # the side the LiDAR saw
    pe = "-" if score.pose is None else f"{100 * score.pose.pose_err_m:.1f} cm, {score.pose.yaw_err_deg:.2f} deg"
    d.text((5, H + 5), f"attempt {a.attempt} {a.outcome}: {score.table1.matched}/{score.table1.detected} planes matched "
           f"(green right, red wrong, blue unmatched); pose error {pe}", fill=(0, 0, 0))
    im.save(path)
