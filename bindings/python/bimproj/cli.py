# SPDX-License-Identifier: Apache-2.0
"""The ``bimproj`` command line of the planning host.

A thin layer: each subcommand parses its arguments and calls library functions that
tests call directly. Exit codes: 0 ok, 1 the request failed (e.g. bad input file),
2 usage error (also a bad planner config); the planning commands add 3 model file (or plan
directory) missing/unreadable, 4 not IFC / truncated / unsupported schema, 5 empty selection
(no task on the date, unknown GUID or task name), 6 no selected object has a base, 7 the
robot footprint fits nowhere, 8 no stand pose serves any object, 9 plan incomplete under
--strict (not publishable), 10 publish not acknowledged, 11 partial plan (written and publishable) — see bimproj.planning.errors and docs/plan.md;
``render`` uses 3 plan directory / site map missing, 4 plan.json malformed (docs/render.md).
The triggers (``align``, ``goto``, ``relocalize``, ``project``, ``blank``, ``next``, ``stop``,
``reset``, ``run``) use 11 refused by bimprojd (reason printed), 12 rejected (authentication,
replay window), 13 no answer within --timeout, 14 ``run`` ended without every goal projected
(daemon/README.md "Command line").
``record`` / ``replay`` use 3 log missing or unreadable, 4 not an LCM log, 13 the daemon did not keep
up, 15 the replay diverged from the recording (docs/record-replay.md).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import bimproj

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_REFUSED = 11
EXIT_REJECTED = 12
EXIT_TIMEOUT = 13
EXIT_RUN_INCOMPLETE = 14


def _cmd_sitemap_info(args: argparse.Namespace) -> int:
    m = bimproj.SiteMap.load(args.file)
    counts: dict[str, int] = {}
    for s in m:
        counts[s.label.name.lower()] = counts.get(s.label.name.lower(), 0) + 1
    mesh = m.mesh()
    info = {
        "file": args.file,
        "site_id": m.site_id,
        "source": m.source,
        "surfaces": len(m),
        "labels": counts,
        "mesh_vertices": int(mesh.vertices.shape[0]),
        "mesh_triangles": int(mesh.triangles.shape[0]),
        "elements": len(mesh.element_guids),
    }
    if len(m):
        lo, hi = m.bounds()
        info["bounds_min"] = [round(float(x), 4) for x in lo]
        info["bounds_max"] = [round(float(x), 4) for x in hi]
    print(json.dumps(info, indent=2))
    return EXIT_OK


def _robot_id(text: str) -> str:
    """--robot: a robot id as lcmtypes/channels.txt defines it (its channels are ID/BIMPROJ_*)."""
    from . import msgs

    try:
        return msgs.channels.validate_robot_id(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _add_robot(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--robot", type=_robot_id, default=None, metavar="ID",
                   help=f"{what} the robot with this id (lcm.robot_id; channels ID/BIMPROJ_*; default "
                        "$BIMPROJ_ROBOT_ID, else none: the bare channel names)")


def _robot(args: argparse.Namespace) -> str:
    """--robot, else $BIMPROJ_ROBOT_ID (checked like --robot), else ""."""
    if args.robot is not None:
        return str(args.robot)
    env = os.environ.get("BIMPROJ_ROBOT_ID", "")
    try:
        return _robot_id(env)
    except argparse.ArgumentTypeError as e:
        raise _UsageError(f"$BIMPROJ_ROBOT_ID: {e}") from None


class _UsageError(Exception):
    """A bad option value found after parsing (exit 2, one line)."""


def _area(text: str) -> float:
    """A face area [m^2]: finite and >= 0 (libbimproj refuses NaN; it used to keep every face)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: an area must be finite and >= 0 m^2")
    return v


def _date(text: str) -> dt.date:
    try:
        return dt.date.fromisoformat(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a date (YYYY-MM-DD)") from None


def _cache_dir(args: argparse.Namespace) -> Path | None:
    from .planning.ifcmodel import default_cache_dir

    if getattr(args, "no_cache", False):
        return None
    return Path(args.cache_dir) if getattr(args, "cache_dir", None) else default_cache_dir()


def _cmd_tasks(args: argparse.Namespace) -> int:
    from .planning.ifcmodel import open_ifc
    from .planning.schedule import read_schedule, schedule_json

    s = read_schedule(open_ifc(args.model))
    chosen = None
    if args.date is not None or args.task or args.guid:
        sel = s.select(args.date, args.task, args.guid)
        chosen = list(sel.tasks)
    data = schedule_json(s, chosen)
    if args.date is not None or args.task or args.guid:
        data["selected_products"] = [p.__dict__ for p in sel.products]
    if args.json:
        print(json.dumps(data, indent=2))
        return EXIT_OK
    names = {w["guid"]: w["name"] or w["guid"] for w in data["schedules"]}
    for w in data["schedules"]:
        print(f"{w['ifc_class']} {w['name'] or '(unnamed)'} [{w['guid']}]")
    depth: dict[str, int] = {}
    for t in data["tasks"]:
        d = depth.get(t["parent"] or "", -1) + 1 if t["parent"] else 0
        depth[t["guid"]] = d
        span = f"{(t['start'] or '?')[:10]} .. {(t['finish'] or '?')[:10]}"
        sched = ", ".join(names.get(g, g) for g in t["schedules"])
        print(f"{'  ' * d}{t['name'] or '(unnamed)'} [{t['guid']}] {span} ({t['date_source'] or 'no dates'})"
              + (f" in {sched}" if sched else ""))
        for p in t["products"]:
            typ = f" type {p['type_class']} {p['type_name']}".rstrip() if p["type_class"] else ""
            print(f"{'  ' * d}  - {p['ifc_class']} {p['name'] or '(unnamed)'} [{p['guid']}]{typ}")
    if "selected_products" in data:
        print(f"selected {len(data['selected_products'])} product(s):")
        for p in data["selected_products"]:
            print(f"  - {p['ifc_class']} {p['name'] or '(unnamed)'} [{p['guid']}]")
    return EXIT_OK


def _cmd_sitemap_build(args: argparse.Namespace) -> int:
    from .planning.ifcmodel import load_model
    from .planning.sitemap_build import SiteMapSettings, build_site_map

    progress = True if args.progress else None
    model = load_model(args.model, cache_dir=_cache_dir(args), progress=progress)
    b = build_site_map(model, SiteMapSettings(min_area=args.min_area), progress=progress)
    b.site_map.save(args.out)
    info = {
        "model": str(args.model), "out": str(args.out), "site_id": b.site_map.site_id, "schema": model.schema,
        "unit_scale": model.unit_scale, "elements": len(model), "structural_elements": len(b.elements),
        "surfaces": len(b.surfaces), "labels": b.labels(), "rejected": len(b.rejected),
        "tessellation_cached": model.from_cache, "tessellation_s": round(model.tessellation_seconds, 3),
    }
    print(json.dumps(info, indent=2))
    return EXIT_OK


def _cmd_plan(args: argparse.Namespace) -> int:
    from .planning.errors import PlanningError, library_detail
    from .planning.plan import PlanPartialWarning, PlanRequest, plan

    if args.date is None and not args.task and not args.guid:
        print("bimproj: error: plan needs --date, --task or --guid", file=sys.stderr)
        return EXIT_USAGE
    req = PlanRequest(Path(args.model), Path(args.out), args.date, tuple(args.task), tuple(args.guid),
                      Path(args.config) if args.config else None, _cache_dir(args),
                      True if args.progress else None, png=not args.no_png, strict=args.strict)
    try:
        res = plan(req)
    except PlanningError:
        raise
    except bimproj.BimprojError as e:  # a library failure plan() did not name: still one line, no status text
        raise PlanningError(f"{args.model}: {library_detail(e)}") from None
    d = res.data
    summary = {
        "out": str(res.out_dir), "plan_id": d["plan_id"], "site_id": d["site_id"], "outcome": d["outcome"],
        "items": [{"guid": i["guid"], "name": i["name"], "status": i["status"], "goal_id": i["goal_id"],
                   "bases": [f"{b['label']} {b['guid']}" for b in i["bases"]]} for i in d["items"]],
        "goals": [{k: g[k] for k in ("id", "x", "y", "yaw", "pitch", "storey", "floor_z", "items", "score")} for g in d["goals"]],
        "rejected_objects": len(d["rejected_objects"]), "samples": d["samples"]["by_status"],
        "timing_s": {k: round(v, 4) for k, v in res.timing.items()},
    }
    print(json.dumps(summary, indent=2))
    edge = [f"{i['name'] or i['ifc_class']} [{i['guid']}]" for i in d["items"] if i.get("at_frame_edge")]
    if edge:  # served, but only at the exact goal pose: a stop within the nav tolerance may clip them
        print(f"bimproj: warning: {len(edge)} object(s) fit the projector's frame only at the exact goal pose "
              f"(robot.stop_tolerance; a real stop may clip them): {', '.join(edge)}", file=sys.stderr)
    if isinstance(res.exit_error, PlanPartialWarning):  # not an error: the plan is good for what it serves
        print(f"bimproj: {res.exit_error}", file=sys.stderr)
        return res.exit_error.exit_code
    if res.exit_error is not None:
        raise res.exit_error
    return EXIT_OK


def _cmd_publish(args: argparse.Namespace) -> int:
    from .planning.publish import PublishOptions, publish

    if not (args.period > 0 and args.timeout > 0 and (args.serve is None or args.serve >= 0)):
        print("bimproj: error: --period and --timeout must be > 0, --serve >= 0", file=sys.stderr)
        return EXIT_USAGE
    opts = PublishOptions(Path(args.dir), args.lcm_url, args.repeat_until_acked, args.serve, args.period,
                          args.timeout, args.no_mesh, args.max_mesh_bytes, robot_id=_robot(args))
    report = publish(opts)
    print(json.dumps(report, indent=2))
    return EXIT_OK


EXIT_PLAN_MISSING = 3
EXIT_PLAN_FORMAT = 4


def _cmd_render(args: argparse.Namespace) -> int:
    import os

    from . import render as rd
    from .transform import validate

    def fail(code: int, msg: str) -> int:
        print(f"bimproj: error: {msg}", file=sys.stderr)
        return code

    plan_dir = Path(args.plan)
    pj = plan_dir / "plan.json"
    if not pj.is_file():
        return fail(EXIT_PLAN_MISSING, f"{plan_dir}: no plan.json (write one with `bimproj plan`)")
    try:
        plan = json.loads(pj.read_text())
    except OSError as e:
        return fail(EXIT_PLAN_MISSING, f"{pj}: cannot read: {e.strerror or e}")
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        return fail(EXIT_PLAN_FORMAT, f"{pj}: not valid JSON: {e}")
    if not isinstance(plan, dict) or plan.get("format") != "bimproj-plan":
        return fail(EXIT_PLAN_FORMAT, f"{pj}: not a bimproj plan (format is not 'bimproj-plan')")
    site_path = plan_dir / "site.bpmap"
    if not args.no_occluder and not site_path.is_file():
        return fail(EXIT_PLAN_MISSING, f"{plan_dir}: no site.bpmap (or pass --no-occluder)")
    try:
        prof = rd.load_projector_profile(args.projector)
        try:
            pose_data = json.loads(Path(args.pose).read_text())
        except OSError as e:
            raise rd.ProfileError(f"{args.pose}: cannot read: {e.strerror or e}") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise rd.ProfileError(f"{args.pose}: not valid JSON: {e}") from None
        T = rd.pose_from_json(pose_data, args.pose)
        try:
            validate(T, 1e-6)
        except bimproj.BimprojError as e:
            raise rd.ProfileError(f"{args.pose}: T_bim_projector is not a rigid transform ({e})") from None
        if args.line_width_mm is not None and not (0 < args.line_width_mm <= 1000):
            raise rd.ProfileError(f"--line-width-mm must be in (0, 1000], got {args.line_width_mm}")
    except rd.ProfileError as e:
        return fail(EXIT_USAGE, str(e))
    r = rd.Renderer.for_profile(prof)
    if args.line_width_mm is not None:
        r.set_line_width_mm(args.line_width_mm)
    if not args.no_occluder:
        r.set_site_mesh(bimproj.SiteMap.load(site_path))
    try:
        n_items = rd.add_plan_items(r, plan)
    except (ValueError, bimproj.BimprojError) as e:
        return fail(EXIT_PLAN_FORMAT, f"{pj}: {e}")
    img = r.render(T)
    from PIL import Image

    out = Path(args.out)
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    try:
        Image.fromarray(img).save(tmp, format="PNG")  # 2-D uint8: 8-bit gray
        os.replace(tmp, out)  # readers never see a half-written frame
    except OSError as e:
        tmp.unlink(missing_ok=True)
        return fail(EXIT_FAILED, f"{out}: cannot write: {e.strerror or e}")
    info = r.info()
    print(json.dumps({"out": str(out), "width": prof.width, "height": prof.height, "items": n_items,
                      "lit_pixels": int((img > prof.brightness[0]).sum()), "occluder": not args.no_occluder,
                      "gl_renderer": info["gl_renderer"]}, indent=2))
    return EXIT_OK


DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"


def _cmd_cmd(args: argparse.Namespace) -> int:
    import lcm

    from . import auth, msgs

    try:
        keys = auth.load_key_file(args.key_file)
    except auth.KeyFileError as e:
        print(f"bimproj: error: {e}", file=sys.stderr)
        return EXIT_FAILED
    if args.key_id not in keys:
        print(f"bimproj: error: key id '{args.key_id}' not in {args.key_file}", file=sys.stderr)
        return EXIT_FAILED
    robot = _robot(args)
    rest = list(args.args)
    goal = args.goal or ""
    if args.verb == "goto" and not goal:
        if not rest:
            print("bimproj: error: goto needs a GOAL", file=sys.stderr)
            return EXIT_USAGE
        goal = rest.pop(0)
    cmd = auth.make_command(args.verb, rest, key=keys[args.key_id], key_id=args.key_id, goal_id=goal, robot_id=robot)
    lcm.LCM(args.lcm_url).publish(msgs.channels.for_robot(robot).COMMAND, cmd.encode())
    return EXIT_OK


def _trigger_key(args: argparse.Namespace) -> tuple[str, bytes] | int:
    """(key id, key) from --key-file/--key-id (or $BIMPROJ_KEY_FILE / $BIMPROJ_KEY_ID), else an exit code."""
    import os

    from . import auth

    key_file = args.key_file or os.environ.get("BIMPROJ_KEY_FILE")
    key_id = args.key_id or os.environ.get("BIMPROJ_KEY_ID")
    if not key_file or not key_id:
        print("bimproj: error: --key-file and --key-id are needed (or $BIMPROJ_KEY_FILE, $BIMPROJ_KEY_ID)", file=sys.stderr)
        return EXIT_USAGE
    try:
        keys = auth.load_key_file(key_file)
    except auth.KeyFileError as e:
        print(f"bimproj: error: {e}", file=sys.stderr)
        return EXIT_FAILED
    if key_id not in keys:
        print(f"bimproj: error: key id '{key_id}' not in {key_file}", file=sys.stderr)
        return EXIT_FAILED
    return key_id, keys[key_id]


def _cmd_trigger(args: argparse.Namespace) -> int:
    """One trigger: signed command, wait for COMMAND_ACK (and for `run`, the RUN_SUMMARY)."""
    from . import triggers

    verb = args.command
    goal = getattr(args, "goal", None) or ""
    if verb == "goto" and not goal.strip():
        print("bimproj: error: goto needs a GOAL", file=sys.stderr)
        return EXIT_USAGE
    if not (args.timeout > 0) or (verb == "run" and not (args.run_timeout > 0)):
        print("bimproj: error: --timeout and --run-timeout must be > 0", file=sys.stderr)
        return EXIT_USAGE
    robot = _robot(args)
    cmd_args: list[str] = []
    if verb == "align":
        if args.radius is not None and args.near is None:
            print("bimproj: error: --radius needs --near", file=sys.stderr)
            return EXIT_USAGE
        if args.radius is not None and not (math.isfinite(args.radius) and args.radius >= 0):
            print("bimproj: error: --radius must be a length >= 0 [m]", file=sys.stderr)
            return EXIT_USAGE
        if args.near is not None:
            if not args.near.strip() or "=" in args.near:
                print("bimproj: error: --near needs a space (guid or name) or x,y[,yaw_deg]", file=sys.stderr)
                return EXIT_USAGE
            cmd_args.append(f"near={args.near.strip()}")
        if args.radius is not None:
            cmd_args.append(f"radius={args.radius:g}")
    k = _trigger_key(args)
    if isinstance(k, int):
        return k
    ans = triggers.send(args.lcm_url, verb, key=k[1], key_id=k[0], goal_id=goal, args=cmd_args, timeout_s=args.timeout,
                        summary_timeout_s=args.run_timeout if verb == "run" else None, robot_id=robot)
    what = f"{verb} {goal}".strip()
    out: dict[str, object] = {"verb": verb, "goal_id": goal, "nonce": ans.nonce, "waited_s": round(ans.waited_s, 3)}
    if ans.ack is None:
        out.update(result="timeout", reason=f"no answer from bimprojd{f' {robot}' if robot else ''} within {args.timeout} s "
                                            f"on {args.lcm_url}")
        code = EXIT_TIMEOUT
    else:
        a = ans.ack
        out.update(result={a.RESULT_ACCEPTED: "accepted", a.RESULT_REFUSED: "refused", a.RESULT_REJECTED: "rejected"}.get(
            a.result, str(a.result)), reason=a.reason, state=a.state_name, run_id=a.run_id)
        code = {a.RESULT_ACCEPTED: EXIT_OK, a.RESULT_REFUSED: EXIT_REFUSED}.get(a.result, EXIT_REJECTED)
    if code == EXIT_OK and verb == "run":
        if ans.summary is None:
            out.update(result="timeout", reason=f"run accepted, but no RUN_SUMMARY within {args.run_timeout} s")
            code = EXIT_TIMEOUT
        else:
            out["summary"] = triggers.summary_to_dict(ans.summary)
            if ans.summary.outcome != ans.summary.OUTCOME_COMPLETE:
                code = EXIT_RUN_INCOMPLETE
    if args.json:
        print(json.dumps(out, indent=2))
    elif ans.summary is not None:
        print(triggers.summary_table(ans.summary))
    elif code == EXIT_OK:
        print(f"{what}: accepted (state {out['state']}, {ans.waited_s:.2f} s)")
    if code in (EXIT_REFUSED, EXIT_REJECTED, EXIT_TIMEOUT):
        print(f"bimproj: {what}: {out['result']}: {out['reason']}", file=sys.stderr)
    elif code == EXIT_RUN_INCOMPLETE:
        s = ans.summary
        print(f"bimproj: run {s.run_id} {triggers.RUN_OUTCOMES.get(s.outcome, '?')}: {s.goals_projected} of "
              f"{s.num_goals} goals projected" + (f" ({s.reason})" if s.reason else ""), file=sys.stderr)
    return code


def status_to_dict(s: object) -> dict[str, object]:
    """A decoded ``status_t`` as plain JSON-able values."""
    out: dict[str, object] = {}
    for name in s.__slots__:  # type: ignore[attr-defined]
        v = getattr(s, name)
        if hasattr(v, "position"):
            v = {"position": list(v.position), "orientation": list(v.orientation)}
        elif hasattr(v, "__slots__"):  # a nested struct (coverage_t): its fields
            v = status_to_dict(v)
        out[name] = v
    return out


def _cmd_status(args: argparse.Namespace) -> int:
    import select
    import time

    import lcm

    from . import msgs

    robot = _robot(args)
    if args.watch:
        from . import triggers

        def show(m: object) -> None:
            print(json.dumps(status_to_dict(m)), flush=True)

        try:
            n = triggers.watch_status(args.lcm_url, args.timeout or 0.0, show, robot_id=robot)
        except KeyboardInterrupt:
            return EXIT_OK
        if n == 0:
            print(f"bimproj: error: no STATUS on {msgs.channels.for_robot(robot).STATUS} within {args.timeout} s on "
                  f"{args.lcm_url}", file=sys.stderr)
            return EXIT_TIMEOUT
        return EXIT_OK
    if args.timeout is None:
        args.timeout = 5.0
    lc = lcm.LCM(args.lcm_url)
    got: list[object] = []
    lc.subscribe(msgs.channels.for_robot(robot).STATUS, lambda _c, data: got.append(msgs.TYPES["status_t"].decode(data)))
    deadline = time.monotonic() + args.timeout
    while not got and time.monotonic() < deadline:
        r, _, _ = select.select([lc.fileno()], [], [], max(0.0, deadline - time.monotonic()))
        if r:
            lc.handle()
    if not got:
        print(f"bimproj: error: no STATUS on {msgs.channels.for_robot(robot).STATUS} within {args.timeout} s on "
              f"{args.lcm_url}", file=sys.stderr)
        return EXIT_FAILED
    print(json.dumps(status_to_dict(got[0]), indent=2))
    return EXIT_OK


def _cmd_record(args: argparse.Namespace) -> int:
    from . import replay

    try:
        return replay.record(args.out, args.lcm_url, regex=args.channels, duration_s=args.duration, force=args.force,
                             robot_id=_robot(args))
    except replay.ReplayError as e:
        print(f"bimproj: error: {e}", file=sys.stderr)
        return e.code


def _cmd_replay(args: argparse.Namespace) -> int:
    from . import replay

    key = None
    if args.key_file or args.key_id or os.environ.get("BIMPROJ_KEY_FILE"):
        k = _trigger_key(args)
        if isinstance(k, int):
            return k
        key = k
    for name in ("speed", "step", "timeout"):
        v = getattr(args, name)
        if v is not None and not v > 0:  # also NaN
            print(f"bimproj: error: --{name} must be > 0", file=sys.stderr)
            return EXIT_USAGE
    progress = (lambda s: print(f"bimproj replay: {s}", file=sys.stderr)) if args.verbose else None
    try:
        st = replay.replay(args.log, args.lcm_url, key=key, speed=args.speed, step_s=args.step,
                           timeout_s=args.timeout, progress=progress, robot_id=_robot(args))
    except replay.ReplayError as e:
        print(f"bimproj: error: {e}", file=sys.stderr)
        return e.code
    if st.truncated:
        print(f"bimproj: warning: {args.log} ends inside an event (logger killed mid-write?): "
              f"replayed the {st.events} complete events", file=sys.stderr)
    if st.commands_skipped:
        print(f"bimproj: warning: {st.commands_skipped} recorded command(s) not replayed: they need --key-file "
              "and --key-id to be re-signed", file=sys.stderr)
    print(json.dumps(st.as_dict(), sort_keys=True) if args.json else
          f"replayed {sum(st.published.values())} messages ({', '.join(f'{k} {v}' for k, v in sorted(st.published.items()))}), "
          f"{st.commands_resigned} command(s) re-signed, {(st.last_utime - st.first_utime) * 1e-6:.2f} s of message time "
          f"in {st.wall_s:.2f} s")
    return EXIT_OK


def _exit_status_help() -> str:
    """The exit codes of this module's docstring, for --help (bimproj(1) is made from --help, so
    the codes have one home)."""
    doc = __doc__ or ""
    i = doc.find("Exit codes:")
    return " ".join(doc[i:].replace("``", "").split()) if i >= 0 else ""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bimproj", description="bimproj planning host tools", epilog=_exit_status_help())
    p.add_argument("--version", action="version", version=f"bimproj {bimproj.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sm = sub.add_parser("sitemap", help="inspect site-map files")
    smsub = sm.add_subparsers(dest="sitemap_command", metavar="SUBCOMMAND")
    info = smsub.add_parser("info", help="summarise a site-map file as JSON")
    info.add_argument("file")
    info.set_defaults(func=_cmd_sitemap_info)
    bld = smsub.add_parser("build", help="extract the structural surfaces of an IFC model into a site map")
    bld.add_argument("model", help="IFC file (IFC2X3, IFC4, IFC4X3)")
    bld.add_argument("--out", required=True, help="site-map file to write (atomically)")
    bld.add_argument("--min-area", type=_area, default=0.2, help="smallest face kept [m^2] (default 0.2)")
    bld.add_argument("--cache-dir", help="tessellation cache (default $BIMPROJ_CACHE_DIR or ~/.cache/bimproj)")
    bld.add_argument("--no-cache", action="store_true", help="always tessellate, write no cache")
    bld.add_argument("--progress", action="store_true", help="progress bar on stderr even when not a terminal")
    bld.set_defaults(func=_cmd_sitemap_build)
    tk = sub.add_parser("tasks", help="list the 4D schedule: work schedules, tasks, dates, products")
    tk.add_argument("model", help="IFC file")
    tk.add_argument("--date", type=_date, help="only the innermost tasks active on YYYY-MM-DD")
    tk.add_argument("--task", action="append", default=[], metavar="NAME", help="select a task by name (repeatable)")
    tk.add_argument("--guid", action="append", default=[], metavar="G", help="select a product by GlobalId (repeatable)")
    tk.add_argument("--json", action="store_true", help="print JSON instead of text")
    tk.set_defaults(func=_cmd_tasks)
    pl = sub.add_parser("plan", help="plan a layout task: bases, outlines, navigation goals -> DIR/plan.json, "
                                     "site.bpmap, plan.png")
    pl.add_argument("model", help="IFC file (IFC2X3, IFC4, IFC4X3)")
    pl.add_argument("--date", type=_date, help="lay out the innermost tasks active on YYYY-MM-DD")
    pl.add_argument("--task", action="append", default=[], metavar="NAME", help="lay out a task by name (repeatable)")
    pl.add_argument("--guid", action="append", default=[], metavar="G", help="lay out a product by GlobalId (repeatable)")
    pl.add_argument("--out", required=True, metavar="DIR", help="plan directory to write")
    pl.add_argument("--config", metavar="FILE", help="planner config merged over config/planner.yaml")
    pl.add_argument("--cache-dir", help="tessellation/site-map cache (default $BIMPROJ_CACHE_DIR or ~/.cache/bimproj)")
    pl.add_argument("--no-cache", action="store_true", help="always tessellate, write no cache")
    pl.add_argument("--no-png", action="store_true", help="do not draw plan.png")
    pl.add_argument("--progress", action="store_true", help="progress bar on stderr even when not a terminal")
    pl.add_argument("--strict", action="store_true", help="all or nothing: an object not served fails the plan "
                    "(exit 9, not publishable) instead of a partial plan (exit 11)")
    pl.set_defaults(func=_cmd_plan)
    pb = sub.add_parser("publish", help="send DIR's site map (SITE_MAP) and plan (PLAN) on LCM")
    pb.add_argument("dir", help="plan directory written by `bimproj plan`")
    pb.add_argument("--lcm-url", default=DEFAULT_LCM_URL)
    mode = pb.add_mutually_exclusive_group()
    mode.add_argument("--repeat-until-acked", action="store_true",
                      help="re-send every --period until bimprojd's STATUS reports the site and plan ids")
    mode.add_argument("--serve", type=float, metavar="SECONDS",
                      help="keep serving for SECONDS: re-send every --period and on a 'resend' COMMAND")
    pb.add_argument("--period", type=float, default=2.0, help="re-send period [s] (default 2)")
    pb.add_argument("--timeout", type=float, default=30.0, help="--repeat-until-acked gives up after this [s]")
    pb.add_argument("--no-mesh", action="store_true", help="send the site map without its triangle mesh")
    pb.add_argument("--max-mesh-bytes", type=int, default=8 << 20,
                    help="leave the mesh out (and say so) when it would exceed this encoded size [bytes]")
    _add_robot(pb, "address the plan to")
    pb.set_defaults(func=_cmd_publish)
    cmd = sub.add_parser("cmd", help="send a signed command to bimprojd")
    cmd.add_argument("verb", choices=["align", "goto", "relocalize", "project", "stop", "blank", "next", "reset", "run",
                                     "resend"])
    cmd.add_argument("args", nargs="*", help="for goto: GOAL; otherwise key=value arguments")
    cmd.add_argument("--goal", help="plan goal id (default: goto's first argument)")
    cmd.add_argument("--key-file", required=True, help="file of 'KEY_ID HEX_KEY' lines, mode 0600")
    cmd.add_argument("--key-id", required=True)
    cmd.add_argument("--lcm-url", default=DEFAULT_LCM_URL)
    _add_robot(cmd, "sign for and send to")
    cmd.set_defaults(func=_cmd_cmd)
    st = sub.add_parser("status", help="print one bimprojd STATUS as JSON (--watch: one JSON line per change)")
    st.add_argument("--lcm-url", default=DEFAULT_LCM_URL)
    st.add_argument("--timeout", type=float, default=None,
                    help="seconds to wait for a STATUS (default 5); with --watch: stop after this long (default: never)")
    st.add_argument("--watch", action="store_true", help="keep printing STATUS whenever state, goal, light or error change")
    st.add_argument("--json", action="store_true", help="JSON output (the default; accepted for symmetry with the triggers)")
    _add_robot(st, "listen to")
    st.set_defaults(func=_cmd_status)
    trig = {
        "align": "align the local map to the BIM now", "goto": "navigate to plan goal GOAL",
        "relocalize": "re-localise again at the current stand", "project": "re-localise and project at the goal reached",
        "blank": "blank the projector (ends a run)", "next": "during a run: end this goal, go to the next",
        "stop": "stop: cancel navigation, blank, end a run", "reset": "leave FAULT, clear the last error, end a run",
        "run": "take the plan through every goal autonomously; waits for and prints the run summary",
    }
    for verb, text in trig.items():
        t = sub.add_parser(verb, help=f"{text} (signed; waits for bimprojd's answer)")
        if verb == "goto":
            t.add_argument("goal", help="plan goal id")
        if verb == "align":
            t.add_argument("--near", metavar="SPACE|X,Y[,YAW]",
                           help="operator hint: the robot is in this space of the plan's work zone (guid or name), "
                                "or near bim x,y [m] (and heading yaw [deg]); kept until an alignment is accepted")
            t.add_argument("--radius", type=float, metavar="R",
                           help="with --near: how far from the point / beyond the space it may be [m] (default 2)")
        t.add_argument("--key-file", help="file of 'KEY_ID HEX_KEY' lines, mode 0600 (default $BIMPROJ_KEY_FILE)")
        t.add_argument("--key-id", help="which key signs (default $BIMPROJ_KEY_ID)")
        t.add_argument("--lcm-url", default=DEFAULT_LCM_URL)
        t.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the daemon's answer (default 5)")
        if verb == "run":
            t.add_argument("--run-timeout", type=float, default=3600.0,
                           help="seconds to wait for the run summary once the run is accepted (default 3600)")
        t.add_argument("--json", action="store_true", help="print the answer (and the run summary) as JSON")
        _add_robot(t, "sign for and send to")
        t.set_defaults(func=_cmd_trigger)
    rd = sub.add_parser("render", help="render the projector frame of a plan from a pose -> PNG (docs/render.md)")
    rd.add_argument("--plan", required=True, metavar="DIR", help="plan directory written by `bimproj plan`")
    rd.add_argument("--projector", required=True, metavar="PROFILE", help="projector profile YAML "
                    "(width, height, fx, fy, cx, cy, dist; or config/projector/*.yaml)")
    rd.add_argument("--pose", required=True, metavar="POSE", help='JSON {"T_bim_projector": [[4 rows of 4]]}')
    rd.add_argument("--out", required=True, metavar="PNG", help="gray8 PNG of exactly the projector's resolution")
    rd.add_argument("--line-width-mm", type=float, help="line width on the surface (default: profile, else 3)")
    rd.add_argument("--no-occluder", action="store_true", help="do not hide marks behind the site mesh")
    rd.set_defaults(func=_cmd_render)
    rc = sub.add_parser("record", help="record the bus with lcm-logger into LOG, until Ctrl-C or --duration "
                                       "(docs/record-replay.md)")
    rc.add_argument("--out", required=True, metavar="LOG", help="LCM log file to write")
    rc.add_argument("--lcm-url", default=DEFAULT_LCM_URL)
    rc.add_argument("--channels", metavar="REGEX", help="channels to record (default BIMPROJ_.*, with --robot "
                    "ID/BIMPROJ_.*: inputs and answers)")
    _add_robot(rc, "record")
    rc.add_argument("--duration", type=float, metavar="SECONDS", help="stop after this long")
    rc.add_argument("--force", action="store_true", help="overwrite LOG")
    rc.set_defaults(func=_cmd_record)
    rp = sub.add_parser("replay", help="replay a recorded run's inputs into a (fresh) bimprojd, in lockstep with it "
                                       "or --speed X; re-signs recorded commands (docs/record-replay.md)")
    rp.add_argument("log", metavar="LOG", help="LCM log written by `bimproj record` or lcm-logger")
    rp.add_argument("--lcm-url", default=DEFAULT_LCM_URL, help="must keep ttl=0")
    rp.add_argument("--speed", type=float, metavar="X", help="free-running at X times the recorded pace, not lockstep")
    rp.add_argument("--step", type=float, default=0.1, metavar="SECONDS",
                    help="lockstep: wait for the daemon after every this much message time (default 0.1)")
    rp.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the daemon at each step (default 30)")
    rp.add_argument("--key-file", help="re-sign recorded commands with this key file (default $BIMPROJ_KEY_FILE)")
    rp.add_argument("--key-id", help="which key re-signs (default $BIMPROJ_KEY_ID)")
    rp.add_argument("--json", action="store_true", help="print the replay's figures as JSON")
    rp.add_argument("-v", "--verbose", action="store_true", help="say each re-signed command on stderr")
    _add_robot(rp, "replay the recorded channels of (and re-sign for)")
    rp.set_defaults(func=_cmd_replay)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(func(args))
    except bimproj.BimprojError as e:
        # planning errors carry their own exit code (bimproj.planning.errors)
        print(f"bimproj: error: {e}", file=sys.stderr)
        return int(getattr(e, "exit_code", EXIT_FAILED))
    except _UsageError as e:
        print(f"bimproj: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("bimproj: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug, not bad input: still one line; BIMPROJ_DEBUG=1 shows where
        if os.environ.get("BIMPROJ_DEBUG") == "1":
            raise
        text = " ".join(str(e).split())[:300]
        print(f"bimproj: internal error: {type(e).__name__}{': ' + text if text else ''} "
              "(a bug: please report it with the command line; BIMPROJ_DEBUG=1 shows the traceback)", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
