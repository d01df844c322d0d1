# SPDX-License-Identifier: Apache-2.0
"""The run loop: the robot over LCM. Publishes LIDAR_SCAN and ODOMETRY on the sim clock, follows
NAV_GOAL, answers PROJECTOR_FRAME with CAMERA_FRAME, listens to STATUS and PLAN, and scores.

Sim time lives in message utimes: it starts at a fixed epoch and advances in 10 ms steps, as fast
as the host allows (time_scale 0) or at time_scale x real time.
"""

from __future__ import annotations

import io
import json
import math
import select
import struct
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from bimproj import Label, msgs, simcore, transform

from . import faults, ifcworld, report, scoring, world
from .records import (
    LAYOUT_OUTCOMES,
    AlignmentRecord,
    DaemonCounts,
    GoalFrame,
    LastLit,
    LayoutCheck,
    LayoutCheckItem,
    PoseError,
    ProjectionRecord,
    ProjectorError,
    RelocMsg,
    RelocRecord,
    RunResult,
    Scores,
    StatusAlignment,
    Table1,
)
from .robot import FloorProbe, OccupancyGrid, Robot, T_pitch, T_xy_yaw
from .scenario import Scenario

START_UTIME = 1_700_000_000_000_000  # fixed: runs are reproducible for a seed
STEP_US = 10_000

EXIT_OK, EXIT_INVALID, EXIT_NO_ANSWER, EXIT_INCOMPLETE = 0, 2, 3, 4


def encode_scan(utime: int, seq: int, sensor: str, scan: simcore.Scan) -> bytes:
    """lidar_scan_t bytes, built with numpy: byte-identical to the generated encoder (tested), ~100x faster."""
    T = msgs.TYPES["lidar_scan_t"]
    n = len(scan.range)

    def s(x: str) -> bytes:
        b = x.encode()
        return struct.pack(">I", len(b) + 1) + b + b"\0"

    return b"".join([
        T._get_packed_fingerprint(), struct.pack(">qq", utime, seq), s("lidar"), s(sensor),
        struct.pack(">i", n), scan.points.astype(">f4").tobytes(),
        struct.pack(">i", n), scan.intensity.astype(">f4").tobytes(),
        struct.pack(">i", n), scan.ring.astype(">i2").tobytes(),
        struct.pack(">i", n), scan.time_offset_us.astype(">i4").tobytes(),
    ])


def pose_msg(T: np.ndarray) -> Any:
    p = msgs.TYPES["pose3d_t"]()
    t, q = transform.to_quaternion(T)
    p.position, p.orientation = [float(x) for x in t], [float(x) for x in q]
    return p


def msg_pose(p: Any) -> np.ndarray:
    return transform.from_quaternion(list(p.position), list(p.orientation))


def _finite(*xs: Any) -> bool:
    try:
        return bool(np.all(np.isfinite(np.concatenate([np.ravel(np.asarray(x, dtype=float)) for x in xs]))))
    except (TypeError, ValueError):
        return False


@dataclass
class Counters:
    published: dict[str, int] = field(default_factory=dict)
    received: dict[str, int] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)

    def bump(self, d: dict[str, int], k: str) -> None:
        d[k] = d.get(k, 0) + 1


def build_world(sc: Scenario, out: Path | None) -> world.World:
    """The scenario's world, with every element reference of its deviations resolved to a GUID.

    A generated model is written to a private temporary folder first and moved to
    ``out/model.ifc`` only once the whole world is valid (so planner and daemon can use that file,
    and an invalid scenario leaves nothing behind). Raises ifcworld.WorldError (one line).
    """
    import shutil
    import tempfile

    m = sc.model
    if "site_map" in m:
        from bimproj import SiteMap

        w = world.from_site_map(SiteMap.load(m["site_map"]), sc.name)
    elif "generate" in m:
        with tempfile.TemporaryDirectory(prefix="bimproj-sim-") as tmp:
            path = ifcworld.generate(m["generate"], Path(tmp), m["params"])
            w = ifcworld.from_ifc(path, sc.name, None, sc.date, sc.guids)
            _resolve_refs(sc, w)
            if out is not None:
                out.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, out / "model.ifc")
                w.model_path = out / "model.ifc"
            else:
                w.model_path = None
        return w
    else:
        w = ifcworld.from_ifc(m["ifc"], sc.name, m["cache_dir"], sc.date, sc.guids)
    _resolve_refs(sc, w)
    return w


def _resolve_refs(sc: Scenario, w: world.World) -> None:
    for i, d in enumerate(sc.deviations):
        if d["type"] in ("wall_moved", "wall_missing", "door"):
            g = ifcworld.resolve(w, d, f"deviations[{i}]")
            if g not in {e.guid for e in w.elements}:
                raise ifcworld.WorldError(f"deviations[{i}]: element {g} has no as-built geometry (glass, or laid out in this run)")
            sc.deviations[i] = {**d, "guid": g}


# Lockstep boundary: daemon messages take effect on the sim at most this late [us].
LOCKSTEP_US = 100_000


class SimRun:
    def __init__(self, sc: Scenario, out: Path, w: world.World | None = None) -> None:
        self.sc, self.out = sc, out
        self.answer_timeout_s = sc.answer_timeout_s
        self.rng = np.random.default_rng(sc.seed)
        self.world = w if w is not None else build_world(sc, out)
        start = self._start_pose()
        world.apply_deviations(self.world, sc.deviations, self.rng, keep_clear=[np.array(start[:2])])
        v, t, te, guids = self.world.mesh_arrays()
        self.mesh = (v, t, te, guids)
        self.caster = simcore.Raycaster(v, t, te)
        # The base stands on the floor under its start (any storey, any site elevation) and
        # follows the floor it walks on; the grid's obstacle band is taken from that floor.
        self.floor = FloorProbe(self.caster)
        z_ref = sc.start_z if sc.start_z is not None else self.world.floor_z
        z0 = self.floor.height(start[0], start[1], z_ref)
        if z0 is None:
            raise ifcworld.WorldError(f"robot.start: no floor under ({start[0]:.2f}, {start[1]:.2f}) near z {z_ref:.2f} m "
                                   f"(give robot.start.z: the height of the storey's floor)")
        self.grid = OccupancyGrid(v, t, z0, sc.radius_m)
        self.lidar = simcore.Lidar(sc.lidar_profile, columns=sc.lidar_columns, rate_hz=sc.lidar_rate_hz,
                                   range_noise_m=sc.range_noise_m, dropout=sc.dropout, range_max=sc.range_max_m)
        self.robot = Robot(start[0], start[1], start[2], sc.max_speed, math.radians(sc.max_yaw_rate_deg),
                           sc.stop_error_m, math.radians(sc.stop_error_deg), math.radians(sc.sway_deg), sc.sway_m,
                           sc.sway_hz, self.rng, z=z0, floor=self.floor.height)
        # The unknown start: T_bim_map drawn from the seed, known only to the sim.
        if sc.map_frame_random:
            self.T_bim_map0 = transform.from_xyz_rpy(
                [self.rng.uniform(-20, 20), self.rng.uniform(-20, 20), self.rng.uniform(-1, 1)],
                [0.0, 0.0, self.rng.uniform(-math.pi, math.pi)])
        else:
            self.T_bim_map0 = np.eye(4)
        T_bim_base0 = self.robot.T_bim_base(0.0)
        self.odo = simcore.Odometry(np.linalg.inv(self.T_bim_map0) @ T_bim_base0, sc.scale_error,
                                    math.radians(sc.yaw_drift_deg_per_m))
        self.T_map_base = np.linalg.inv(self.T_bim_map0) @ T_bim_base0
        self.T_bim_base = T_bim_base0
        self.light = simcore.LightModel(
            projector_size=(sc.projector.width, sc.projector.height), projector_K=sc.projector.K,
            projector_distortion=sc.projector.distortion, camera_size=(sc.camera.width, sc.camera.height),
            camera_K=sc.camera.K, camera_distortion=sc.camera.distortion, T_projector_camera=sc.T_projector_camera,
            supersample=sc.supersample)
        self.counters = Counters()
        self.ch = msgs.channels.for_robot(sc.robot_id)  # this robot's channel names
        self.plan: Any = None
        self.scores = Scores()  # what report.json writes
        self.truth_hist: list[tuple[int, np.ndarray]] = []  # (utime, effective true T_bim_map) at odometry rate
        # The true T_bim_base at every sim step (utime -> pose): RELOCALIZATION is scored against the
        # robot's pose at the message's utime, and the standing sway moves it within one odometry period.
        self.base_hist: dict[int, np.ndarray] = {START_UTIME: T_bim_base0}
        self.errors: list[str] = []
        self.seen_hits = np.zeros(len(guids), dtype=np.int64)
        self.path_true: list[tuple[float, float]] = []
        self.path_odom: list[tuple[float, float]] = []
        self.t_us = START_UTIME
        self.pending_frames: list[Any] = []
        self.last_lit: dict[str, LastLit] = {}  # goal -> its last lit frame cast
        self.last_cast_s: dict[str, float] = {}  # goal -> sim time of its last cast (operator run / external)
        self.mission: Any = None  # mission.Mission with --daemon
        # Lockstep (--daemon runs, scenario `lockstep`): the daemon's messages are held and handed
        # to their handlers only at LOCKSTEP_US boundaries, once a STATUS shows the daemon has
        # processed everything the sim sent until then (see _lockstep_wait).
        self.lockstep = False
        self.held: list[tuple[int, int, str, bytes, Any]] = []  # (utime, arrival, channel, data, handler)
        self.arrivals_held = 0  # arrival counter: orders held messages of equal utime
        self.daemon_now = -1  # the newest STATUS utime: the daemon's "now"
        self.daemon_ids = ("", "")  # (site_id, plan_id) of that STATUS
        # Fault injection (scenario `faults`): its own random stream, so a scenario without faults
        # draws exactly what it drew before; every lit frame is audited against the invariants.
        self.inj = faults.Injector(sc.faults, np.random.default_rng(sc.seed * 7919 + 17))
        self.audit = faults.FrameAudit(sc.faults)
        self.first_lit_s: dict[str, float] = {}  # goal -> sim time of its first lit frame
        self.plan_bytes = b""  # the planner's last PLAN as sent (faults.truncated_plan_at_s cuts it)
        self.next_kill_s: float | None = None  # faults.sigkill: sim time of the next SIGKILL

    # ------------------------------------------------------------------ truth helpers
    def _start_pose(self) -> tuple[float, float, float]:
        if self.sc.start_xy_yaw is not None:
            return self.sc.start_xy_yaw
        lo, hi = self.world.interior_min, self.world.interior_max
        return (float(self.rng.uniform(lo[0], hi[0])), float(self.rng.uniform(lo[1], hi[1])),
                float(self.rng.uniform(-math.pi, math.pi)))

    def T_bim_map_now(self) -> np.ndarray:
        """The effective truth now: odometry drift makes T_bim_map drift with the distance walked, and
        an odometry jump (faults) moves the map frame the robot and the daemon both see."""
        return self.T_bim_base @ np.linalg.inv(self.inj.jump_T @ self.T_map_base)

    def sim_s(self) -> float:
        return (self.t_us - START_UTIME) * 1e-6

    # ------------------------------------------------------------------ LCM handlers
    def _decode(self, name: str, data: bytes) -> Any:
        self.counters.bump(self.counters.received, name)
        try:
            return msgs.TYPES[name].decode(data)
        except Exception:
            self.counters.bump(self.counters.rejected, name)
            return None

    def on_nav_goal(self, channel: str, data: bytes) -> None:
        m = self._decode("nav_goal_t", data)
        if m is None:
            return
        if m.cancel:
            self.robot.cancel()
            return
        T = msg_pose(m.pose) if _finite(m.pose.position, m.pose.orientation) else None
        if T is None:
            self.counters.bump(self.counters.rejected, "nav_goal_t")
            return
        x, y, yaw = T_xy_yaw(T)
        # The body pitch is binding too (nav_goal_t): the projector's tilt at this stand.
        if not self.robot.set_goal(m.goal_id, x, y, yaw, np.linalg.inv(self.T_bim_map_now()), self.grid, T_pitch(T)):
            self.errors.append(f"nav goal {m.goal_id}: no collision-free path at t={self.sim_s():.1f} s")

    def on_status(self, channel: str, data: bytes) -> None:
        m = self._decode("status_t", data)
        if m is None:
            return
        scores = self.scores
        scores.status_first.setdefault(m.state_name or str(m.state), self.sim_s())
        worst = getattr(m, "check_worst_error_mm", -1.0)
        if m.goal_id and worst >= 0:  # the daemon's camera check, as STATUS keeps it for the goal
            scores.status_check_worst[m.goal_id] = float(worst)
        if self.mission is not None:
            self.mission.on_status(self.lc, m, {k[0] for k in scores.projection}, self.sim_s())
        scores.daemon_counts = DaemonCounts(int(m.msgs_received), int(m.msgs_dropped), int(m.msgs_rejected),
                                            int(m.cmds_rejected_auth), m.last_error)
        S = msgs.TYPES["status_t"]
        T_est = msg_pose(m.T_bim_map) if _finite(m.T_bim_map.position, m.T_bim_map.orientation) and any(m.T_bim_map.orientation) else None
        if T_est is None:
            return
        if scores.alignment is None and m.state >= S.STATE_ALIGNED and m.state != S.STATE_FAULT:
            scores.alignment = self._alignment_metrics(T_est, m)
        if m.goal_id and m.reloc_ok:
            base = scoring.pose_error(msg_pose(m.T_bim_base), self.T_bim_base) if m.pose_valid else None
            scores.reloc[m.goal_id] = self._alignment_metrics(T_est, m, base)

    def on_alignment(self, channel: str, data: bytes) -> None:
        m = self._decode("alignment_t", data)
        if m is None:
            return
        a = scoring.alignment_from_msg(m)
        skip = set(self.world.removed) | {s.guid for s in self.world.site_map if s.label == Label.WINDOW}
        sm = self.mission.site_map if self.mission is not None and self.mission.site_map is not None else self.world.site_map
        score = scoring.score_alignment(a.T_bim_map, a.planes, a.matches, sm, self.world.true_plane,
                                        self._truth_at(a.utime), skip)
        self.scores.alignments.append(AlignmentRecord(a, score, self.sim_s()))

    def on_relocalization(self, channel: str, data: bytes) -> None:
        m = self._decode("relocalization_t", data)
        if m is None:
            return
        self.scores.relocs.append(self.score_relocalization(scoring.relocalization_from_msg(m)))

    def on_layout_check(self, channel: str, data: bytes) -> None:
        """The daemon's closed-loop camera check, recorded as it says (report.json layout_checks):
        its camera is the sim's, so these are the daemon's own figures, not the sim's scores."""
        m = self._decode("layout_check_t", data)
        if m is None:
            return
        items = [LayoutCheckItem(
            item_index=int(it.item_index), guid=it.guid, outline_index=int(it.outline_index),
            outcome=LAYOUT_OUTCOMES[it.outcome] if 0 <= it.outcome < len(LAYOUT_OUTCOMES) else int(it.outcome),
            reason=it.reason, measured=bool(it.measured), offset_mm=[float(x) for x in it.offset_mm],
            rotation_deg=float(it.rotation_deg), max_error_mm=float(it.max_error_mm), rms_mm=float(it.rms_mm),
            samples_used=int(it.samples_used), blanked=bool(it.blanked), axis_u=[float(x) for x in it.axis_u],
            axis_v=[float(x) for x in it.axis_v], predicted_mm=float(it.predicted_mm)) for it in m.items]
        self.scores.layout_checks.setdefault(m.goal_id, []).append(LayoutCheck(
            t_s=self.sim_s(), utime=int(m.utime), camera_seq=int(m.camera_seq), frame_utime=int(m.frame_utime),
            T_bim_projector=msg_pose(m.T_bim_projector), T_bim_projector_refined=msg_pose(m.T_bim_projector_refined),
            threshold_mm=float(m.threshold_mm), passed=int(m.passed), failed=int(m.failed), not_found=int(m.not_found),
            worst_error_mm=float(m.worst_error_mm), items_blanked=int(m.items_blanked), refined=bool(m.refined),
            observable=bool(m.observable), refine_reason=m.refine_reason, correction_m=float(m.correction_m),
            correction_deg=float(m.correction_deg), rms_before_mm=float(m.rms_before_mm),
            rms_after_mm=float(m.rms_after_mm), check_time_s=float(m.check_time), worst_after_mm=float(m.worst_after_mm),
            frame_corrected=bool(m.frame_corrected), T_projector_correction=msg_pose(m.T_projector_correction),
            refinement_applied=bool(m.refinement_applied), refinement_note=m.refinement_note, items=items))

    def score_relocalization(self, r: RelocMsg) -> RelocRecord:
        """One re-localisation attempt against the truth at its utime (the robot stands): Table 1 of
        its static-scan planes placed with the ESTIMATED T_bim_base against the as-built surfaces,
        the pose error of T_bim_base and the error its T_bim_projector would put on the goal's items."""
        T_true = self._base_truth_at(r.utime)
        skip = set(self.world.removed) | {s.guid for s in self.world.site_map if s.label == Label.WINDOW}
        sm = self.mission.site_map if self.mission is not None and self.mission.site_map is not None else self.world.site_map
        score = scoring.score_alignment(r.T_bim_base, r.planes, r.matches, sm, self.world.true_plane, T_true, skip,
                                        placed_with="estimate")
        items = [(g, n, o, nrm) for g, n, o, nrm, _src in self._items_for_goal(r.goal)]
        Tp_true = T_true @ self.sc.T_base_projector
        proj = (scoring.projector_error(r.T_bim_projector, Tp_true, items) if r.T_bim_projector is not None
                else ProjectorError())
        return RelocRecord(r, score, proj, self._true_motion_mm(r, items, Tp_true), self.sim_s(), T_true, Tp_true,
                           len(items))

    def _true_motion_mm(self, r: RelocMsg, items: list[Any], Tp_true: np.ndarray) -> float | None:
        """How far the goal's item points moved with the TRUE projector while the static scan was taken
        (its sweeps up to the message's utime): the standing sway the daemon must take out (per-sweep
        odometry) before its pose can hold at the utime; when the projector error comes near this
        figure, the motion was not compensated, rather than the fit being bad."""
        n = r.daemon.sweeps
        if not items or n <= 0:
            return None
        t0 = r.utime - int(n * 1e6 / self.sc.lidar_rate_hz)
        poses = [T for u, T in self.base_hist.items() if t0 <= u <= r.utime]
        if not poses:
            return None
        pts = np.concatenate([scoring.item_points(o) for _g, _n, o, _nrm in items])
        worst = 0.0
        for T in poses:
            D = Tp_true @ np.linalg.inv(T @ self.sc.T_base_projector)
            worst = max(worst, float(np.linalg.norm(pts @ D[:3, :3].T + D[:3, 3] - pts, axis=1).max()))
        return worst * 1000.0

    def _base_truth_at(self, utime: int) -> np.ndarray:
        """The true T_bim_base at a message time: exact at a sim step, else the nearest step."""
        if utime in self.base_hist:
            return self.base_hist[utime]
        if not self.base_hist:
            return self.T_bim_base
        return self.base_hist[min(self.base_hist, key=lambda u: abs(u - utime))]

    def _truth_at(self, utime: int) -> np.ndarray:
        """The effective true T_bim_map at a message time (odometry drift moves it as the robot walks)."""
        if not self.truth_hist:
            return self.T_bim_map_now()
        k = min(range(len(self.truth_hist)), key=lambda i: abs(self.truth_hist[i][0] - utime))
        return self.truth_hist[k][1]

    def on_plan(self, channel: str, data: bytes) -> None:
        m = self._decode("plan_t", data)
        if m is not None:
            self.plan = m
            self.plan_bytes = data

    def on_projector_frame(self, channel: str, data: bytes) -> None:
        """Lit frames are cast onto the world (seconds each: sim time stands still meanwhile); dark ones
        (the daemon publishes them at its frame rate whenever it is not projecting) and unchanged
        repeats of the last lit frame of a goal are only counted."""
        m = self._decode("projector_frame_t", data)
        if m is None:
            return
        if not m.lit:
            self.counters.bump(self.counters.received, "projector_frame_dark")
            return
        self._audit_lit(m)
        if self.mission is not None and self.mission.operator != "sim":
            # The daemon keeps a stand lit for run.hold_s while its frame timer runs on the wall
            # clock: casting every lit frame (seconds each, sim time standing still) would let the
            # frames outrun the sim's clock and the hold never end. One cast per goal per sim second.
            last = self.last_cast_s.get(m.goal_id)
            if last is not None and self.sim_s() - last < 1.0:
                self.counters.bump(self.counters.received, "projector_frame_not_cast")
                return
            self.last_cast_s[m.goal_id] = self.sim_s()
        digest = hash(bytes(m.data))
        prev = self.last_lit.get(m.goal_id)
        if prev is not None and prev.digest == digest and np.allclose(prev.T_bim_base, self.T_bim_base, atol=1e-4):
            self.counters.bump(self.counters.received, "projector_frame_repeated")
            return
        self.last_lit[m.goal_id] = LastLit(digest, self.T_bim_base.copy())
        self.pending_frames.append((m, data))

    def _frame_truth_us(self, utime: int) -> int:
        """A daemon message time in the sim's own clock. After a clock_back step a stamp may be in
        either clock (a pose from before the step, held while the stepped odometry is refused as
        going backwards, or one from after): the later reading that is not in the future."""
        if not self.inj.clock_offset_us:
            return utime
        shifted = utime - self.inj.clock_offset_us
        return shifted if shifted <= self.t_us + LOCKSTEP_US else utime

    def _audit_lit(self, m: Any) -> None:
        """The invariants of a lit frame (faults.FrameAudit): its pose's age, the robot at rest,
        the projector where the frame says it is."""
        u = self._frame_truth_us(int(m.utime))
        T_true = self._base_truth_at(u) @ self.sc.T_base_projector
        T_frame = msg_pose(m.T_bim_projector)
        # Where the light lands against where it should: the projector error at the goal's items
        # (as the re-localisation is scored); a goal without items: at 3 m down the lens axis.
        items = [(g, n, o, nrm) for g, n, o, nrm, _src in self._items_for_goal(m.goal_id)]
        err = scoring.projector_error(T_frame, T_true, items).err_mm_max if items else None
        if err is None:
            probe = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 3.0, 1.0]]).T
            err = float(np.max(np.linalg.norm((T_true @ probe - T_frame @ probe)[:3], axis=0))) * 1e3
        err_mm = float(err)
        moved = float(np.linalg.norm(self._base_truth_at(u)[:3, 3] - self._base_truth_at(u - 200_000)[:3, 3]))
        self.first_lit_s.setdefault(m.goal_id, self.sim_s())
        self.audit.check(m.goal_id, (self.t_us - u) * 1e-6, moved, err_mm, self.sim_s(), (u - START_UTIME) * 1e-6)

    def _host_faults(self) -> None:
        """faults.truncated_plan_at_s / publisher_restart_at_s: the planning host's side, once each."""
        f, s = self.sc.faults, self.sim_s()
        if f.truncated_plan_at_s and s >= f.truncated_plan_at_s and "truncated_plan" not in self.inj.injected:
            if self.plan_bytes:
                self.lc.publish(self.ch.PLAN, self.plan_bytes[: len(self.plan_bytes) // 2])
                self.inj.bump("truncated_plan")
        if (f.publisher_restart_at_s and s >= f.publisher_restart_at_s and self.mission is not None
                and "publisher_restarts" not in self.inj.injected):
            self.mission.restart_publisher()
            self.inj.bump("publisher_restarts")
        if f.sigkill_count and self.mission is not None and self.inj.injected.get("sigkills", 0) < f.sigkill_count:
            if self.next_kill_s is None:
                self.next_kill_s = f.sigkill_from_s
            if s >= self.next_kill_s:
                self.mission.kill_daemon()
                self.inj.bump("sigkills")
                self.next_kill_s = s + float(self.inj.rng.uniform(*f.sigkill_gap_s))

    def _maybe_push(self) -> None:
        """faults.push: the robot shoved sideways once per goal, push_after_lit_s after it first lit."""
        f = self.sc.faults
        if not f.push_m:
            return
        for goal, t_lit in self.first_lit_s.items():
            if goal not in self.inj.pushed and self.sim_s() >= t_lit + f.push_after_lit_s:
                self.inj.pushed.add(goal)
                self.robot.x -= f.push_m * math.sin(self.robot.yaw)
                self.robot.y += f.push_m * math.cos(self.robot.yaw)
                self.inj.bump("pushes")

    def _alignment_metrics(self, T_est: np.ndarray, status: Any, base_pose: PoseError | None = None
                           ) -> StatusAlignment:
        """Table-1 figures of T_est against the truth. The daemon publishes counts, not its planes, so the
        distances are over the as-built surfaces the LiDAR has seen, placed with the estimated T_bim_map.
        ``base_pose``: the error of STATUS's T_bim_base, when it says the pose is valid."""
        T_true = self.T_bim_map_now()
        T_map_bim_true = np.linalg.inv(T_true)
        planes, bim, matches = [], [], []
        for s in self.world.site_map:
            if s.label in (Label.WINDOW,) or s.guid in self.world.removed:
                continue
            try:
                k = self.world.element_index(s.guid)
            except KeyError:
                continue
            if self.seen_hits[k] < 200:
                continue
            n, _ = self.world.true_plane(s)
            c = s.vertices[: (s.ring_start[1] if len(s.ring_start) > 1 else len(s.vertices))].mean(0)
            c = c + self.world.true_offsets.get(s.guid, np.zeros(3))
            planes.append(scoring.Plane(T_map_bim_true[:3, :3] @ n, T_map_bim_true[:3, :3] @ c + T_map_bim_true[:3, 3]))
            bim.append((s.normal, s.offset))
            matches.append((len(planes) - 1, len(bim) - 1))
        fit = scoring.table1(planes, matches, bim, T_est, T_true).fit
        det, matched = int(status.planes_detected), int(status.planes_matched)
        return StatusAlignment(Table1(det, matched, (matched / det) if det else None, fit),
                               scoring.pose_error(T_est, T_true), len(planes), self.sim_s(), T_est, base_pose)

    # ------------------------------------------------------------------ projector light
    def handle_frame(self, m: Any, raw: bytes) -> None:
        sc = self.sc
        PF = msgs.TYPES["projector_frame_t"]
        gdir = self.out / f"goal_{m.goal_id or 'none'}"
        gdir.mkdir(parents=True, exist_ok=True)
        (gdir / f"projector_{m.seq}.lcm").write_bytes(raw)  # exactly as received
        if (m.width, m.height) != (sc.projector.width, sc.projector.height) or m.num_bytes != len(m.data):
            self.counters.bump(self.counters.rejected, "projector_frame_t")
            self.errors.append(f"projector frame {m.seq}: {m.width}x{m.height}, the projector is "
                               f"{sc.projector.width}x{sc.projector.height}")
            return
        from PIL import Image

        try:
            if m.encoding == PF.ENCODING_PNG:
                img = np.asarray(Image.open(io.BytesIO(bytes(m.data))).convert("L"))
                (gdir / f"projector_{m.seq}.png").write_bytes(bytes(m.data))
            elif m.encoding == PF.ENCODING_GRAY8:
                img = np.frombuffer(bytes(m.data), dtype=np.uint8).reshape(m.height, m.width)
                Image.fromarray(img).save(gdir / f"projector_{m.seq}.png")
            else:
                raise ValueError(f"unknown encoding {m.encoding}")
            if img.shape != (sc.projector.height, sc.projector.width):
                raise ValueError(f"image is {img.shape[1]}x{img.shape[0]}")
        except Exception as e:  # a bad frame is counted and reported, never fatal
            self.counters.bump(self.counters.rejected, "projector_frame_t")
            self.errors.append(f"projector frame {m.seq}: cannot decode ({e})")
            return
        if not m.lit:
            img = np.zeros_like(img)
        # The light leaves the projector from where the robot truly stood at the pose time the frame
        # was rendered for (its utime): lockstep hands frames over up to a step late, and the standing
        # sway would otherwise score that hand-over delay (not a property of the daemon) as an error.
        T_bim_projector = self._base_truth_at(self._frame_truth_us(int(m.utime))) @ sc.T_base_projector
        view = self.light.render(self.caster, T_bim_projector, img)
        cam8 = np.clip(np.rint(view.image * 255), 0, 255).astype(np.uint8)
        # Exposed at the instant the light left the projector (the truth at the frame's utime, as
        # cast above): stamped so, the daemon can tell which of its lit frames this image shows.
        self.publish_camera(cam8, int(m.utime))
        Image.fromarray(cam8).save(gdir / f"camera_{m.seq}.png")
        T_wc = T_bim_projector @ sc.T_projector_camera
        self.scores.goal_frames[m.goal_id] = GoalFrame(
            T_bim_projector, int(m.seq), int(m.lit), self.sim_s(),
            msg_pose(m.T_bim_projector) if _finite(m.T_bim_projector.position, m.T_bim_projector.orientation)
            and any(m.T_bim_projector.orientation) else None)
        if not m.lit:
            return
        outlines = []
        bases: dict[str, int] = {}
        for guid, name, outline, normal, source in self._items_for_goal(m.goal_id):
            s = scoring.score_projection(view.image, T_wc, sc.camera.K, self.caster, outline, normal,
                                         camera_distortion=sc.camera.distortion)
            base = bases.get(guid, 0)
            bases[guid] = base + 1
            key = projection_key(self.scores.projection, m.goal_id, guid, base)
            self.scores.projection[key] = ProjectionRecord(
                guid=guid, name=name, goal=m.goal_id, iou=s.iou, outline_source=source,
                max_outline_err_mm=s.max_outline_err_mm, visible_fraction=s.visible_fraction,
                grid_step_mm=s.grid_step_mm, frame="last" if key[1].endswith("@last") else "first", seq=int(m.seq),
                t_s=round(self.sim_s(), 3))
            outlines.append(outline)
        report.overlay(gdir / f"overlay_{m.seq}.png", cam8, outlines, T_wc, sc.camera.K, sc.camera.distortion)

    def _items_for_goal(self, goal_id: str) -> list[tuple[str, str, np.ndarray, np.ndarray, str]]:
        """The true outlines of the goal's items: the sim's own, from the model (world.items, on the
        as-built surfaces), or for items the scenario did not select, the PLAN's outlines (what the
        daemon was told) moved onto the as-built surfaces."""
        if self.plan is None:
            return []
        goal = next((g for g in self.plan.goals if g.id == goal_id), None)
        wanted = set(goal.item_guids) if goal is not None else set()
        out = []
        for it in self.plan.items:
            if it.guid not in wanted:
                continue
            own = [i for i in self.world.items if i.guid == it.guid]
            if own:
                out += [(i.guid, it.name or i.name, self.world.true_outline(i), i.normal, "model") for i in own]
                continue
            for o in it.outlines:
                v = np.asarray(o.vertices, float).reshape(-1, 3)
                end = o.ring_start[1] if o.num_rings > 1 else len(v)
                off = self.world.true_offsets.get(o.base_guid, np.zeros(3))
                out.append((it.guid, it.name, v[:end] + off, np.asarray(o.normal, float), "plan"))
        return out

    # ------------------------------------------------------------------ publishing
    def publish(self, channel: str, name: str, data: bytes) -> None:
        if name in ("lidar_scan_t", "odometry_t") and self.sc.faults.message_faults:
            self.inj.send(self.lc.publish, channel, data)  # duplicate / reorder
        else:
            self.lc.publish(channel, data)
        self.counters.bump(self.counters.published, name)

    # ------------------------------------------------------------------ lockstep
    def _hold(self, handler: Any) -> Any:
        """Lockstep: queue a daemon message by its utime (every daemon message starts with int64
        utime, after LCM's 8-byte fingerprint) instead of handling it now."""
        def h(channel: str, data: bytes) -> None:
            utime = int.from_bytes(data[8:16], "big", signed=True) if len(data) >= 16 else 0
            if channel == self.ch.STATUS and len(data) >= 16:
                m = self._decode("status_t", data)
                if m is not None:
                    self.daemon_now = max(self.daemon_now, int(m.utime))
                    self.daemon_ids = (m.site_id, m.plan_id)
            self.arrivals_held += 1
            self.held.append((utime, self.arrivals_held, channel, data, handler))
        return h

    def _lockstep_wait(self, until_us: int | None, wall_timeout_s: float, need_ids: bool = False) -> str | None:
        """Wait until a STATUS says the daemon's time has reached `until_us` (it has processed every
        message the sim sent up to then, in order), then deliver the held messages stamped no later
        than that, in utime order. None, or why the daemon is not keeping up."""
        deadline = time.monotonic() + wall_timeout_s
        while (until_us is not None and self.daemon_now < until_us) or (need_ids and not all(self.daemon_ids)):
            if self.mission is not None:
                why = self.mission.alive()
                if why:
                    return why
            if time.monotonic() > deadline:
                have = "no STATUS" if self.daemon_now < 0 else f"its last STATUS is at {(self.daemon_now - START_UTIME) * 1e-6:.2f} s"
                if until_us is None:
                    return f"lockstep: bimprojd did not report the site map and plan within {wall_timeout_s:.0f} s ({have})"
                return (f"lockstep: bimprojd did not reach {(until_us - START_UTIME) * 1e-6:.2f} s of sim time within "
                        f"{wall_timeout_s:.0f} s ({have})")
            if select.select([self.lc.fileno()], [], [], 0.02)[0]:
                self.lc.handle()
        ready = sorted((x for x in self.held if x[0] <= self.daemon_now), key=lambda x: x[:2])
        self.held = [x for x in self.held if x[0] > self.daemon_now]
        for _u, _k, channel, data, handler in ready:
            handler(channel, data)
        return None

    def publish_odometry(self, T_prev_map: np.ndarray, dt: float) -> None:
        if self.inj.odometry_gap(self.sim_s()):
            return
        m = msgs.TYPES["odometry_t"]()
        m.utime, m.frame, m.child_frame = self.inj.clock(self.t_us, self.sim_s()), "map", "base"
        m.pose = pose_msg(self.inj.jump_T @ self.T_map_base)
        D = np.linalg.inv(T_prev_map) @ self.T_map_base
        m.linear_velocity = [float(x) for x in D[:3, 3] / dt]
        # Yaw rate and the body's deliberate pitch rate; the standing sway stays out, as an
        # IMU-filtered legged odometry reports the commanded motion.
        m.angular_velocity = [0.0, float(self.robot.pitch_rate), math.atan2(D[1, 0], D[0, 0]) / dt]
        m.pose_covariance = [0.0] * 36
        m.twist_covariance = [0.0] * 36
        self.publish(self.ch.ODOMETRY, "odometry_t", m.encode())

    def publish_camera(self, cam8: np.ndarray, utime: int) -> None:
        sc = self.sc
        m = msgs.TYPES["camera_frame_t"]()
        m.utime, m.seq = utime, self.counters.published.get("camera_frame_t", 0)
        m.width, m.height = sc.camera.width, sc.camera.height
        m.K = [float(x) for x in sc.camera.K.reshape(-1)]
        m.distortion = [float(x) for x in sc.camera.distortion]  # the image is as distorted as the lens makes it
        m.T_projector_camera = pose_msg(sc.T_projector_camera)
        m.encoding = m.ENCODING_GRAY8
        m.data = cam8.tobytes()
        m.num_bytes = len(m.data)
        self.publish(self.ch.CAMERA_FRAME, "camera_frame_t", m.encode())

    def _guard(self, handler: Any, name: str) -> Any:
        """A message that breaks a handler is counted and reported, never fatal (DESIGN.md §5)."""
        def h(channel: str, data: bytes) -> None:
            try:
                handler(channel, data)
            except Exception as e:
                self.counters.bump(self.counters.rejected, name)
                if len(self.errors) < 50:
                    self.errors.append(f"{name} on {channel} rejected: {type(e).__name__}: {e}")
        return h

    # ------------------------------------------------------------------ main loop
    def answered(self) -> bool:
        r = self.counters.received
        return any(r.get(k) for k in ("status_t", "nav_goal_t", "projector_frame_t", "plan_t"))

    def done(self) -> bool:
        if self.plan is None or not self.plan.goals:
            return False
        return all(any(k[0] == g.id for k in self.scores.projection) for g in self.plan.goals)

    def subscribe(self) -> None:
        """The daemon's messages (held in lockstep mode, see _hold) and the planner's PLAN."""
        ch = self.ch
        hold = self._hold if self.lockstep else (lambda h: h)
        for channel, handler, name in ((ch.NAV_GOAL, self.on_nav_goal, "nav_goal_t"), (ch.STATUS, self.on_status, "status_t"),
                                       (ch.PROJECTOR_FRAME, self.on_projector_frame, "projector_frame_t")):
            self.lc.subscribe(channel, hold(self._guard(handler, name)))
        self.lc.subscribe(ch.PLAN, self._guard(self.on_plan, "plan_t"))  # the planner's, not the daemon's
        if "alignment_t" in msgs.TYPES:
            self.lc.subscribe(getattr(ch, "ALIGNMENT", "ALIGNMENT"), hold(self._guard(self.on_alignment, "alignment_t")))
        # Held like ALIGNMENT: scored at the step of its utime, in the daemon's order with its other
        # messages (by utime, then arrival), so the truth it is scored against is that of its own step.
        self.lc.subscribe(ch.RELOCALIZATION, hold(self._guard(self.on_relocalization, "relocalization_t")))
        if "layout_check_t" in msgs.TYPES:
            self.lc.subscribe(ch.LAYOUT_CHECK, hold(self._guard(self.on_layout_check, "layout_check_t")))
        if self.mission is not None:
            # The operator's side of a run: the daemon's answers and its run summary, in its order.
            self.lc.subscribe(ch.COMMAND_ACK, hold(self._guard(self.on_command_ack, "command_ack_t")))
            self.lc.subscribe(ch.RUN_SUMMARY, hold(self._guard(self.on_run_summary, "run_summary_t")))

    def on_command_ack(self, channel: str, data: bytes) -> None:
        m = self._decode("command_ack_t", data)
        if m is not None and self.mission is not None:
            self.mission.on_ack(m)

    def on_run_summary(self, channel: str, data: bytes) -> None:
        m = self._decode("run_summary_t", data)
        if m is not None and self.mission is not None:
            self.mission.on_summary(m, {k[0] for k in self.scores.projection})

    def run(self, lc: Any = None) -> int:
        import lcm

        sc = self.sc
        self.lc = lc or lcm.LCM(sc.lcm_url)
        # Lockstep needs a daemon whose STATUS period the sim set: only with --daemon.
        self.lockstep = self.mission is not None and sc.lockstep
        self.subscribe()
        wall0 = time.monotonic()
        odom_every = int(round(1e6 / sc.odom_rate_hz))
        scan_period = int(round(1e6 / sc.lidar_rate_hz))
        end_us = START_UTIME + int(sc.time_limit_s * 1e6)
        if self.mission is not None:
            try:
                self.mission.start()
            except (RuntimeError, OSError, subprocess.SubprocessError) as e:
                self.errors.append(f"--daemon: {e}")
                self.mission.stop()
                report.write(self, RunResult.MISSION_FAILED, time.monotonic() - wall0)
                return EXIT_INCOMPLETE
        try:
            result = self._loop(end_us, odom_every, scan_period, wall0)
        except SystemExit:  # SIGTERM (see __main__): still leave a report of what was measured
            self.errors.append(f"interrupted (SIGTERM) at {self.sim_s():.1f} s of sim time")
            if self.mission is not None:
                self.mission.stop()
            report.write(self, RunResult.INTERRUPTED, time.monotonic() - wall0)
            raise
        finally:
            if self.mission is not None:
                self.mission.stop()
        if result == RunResult.TIMEOUT and not self.answered():
            result = RunResult.NO_DAEMON
        if result == RunResult.NO_DAEMON:
            self.errors.append(
                f"nothing answered: no STATUS, PLAN, NAV_GOAL or PROJECTOR_FRAME in {self.sim_s():.1f} s of sim time "
                f"(is bimprojd{' with lcm.robot_id = ' + sc.robot_id if sc.robot_id else ''} running on {sc.lcm_url}?)")
        elif result == RunResult.TIMEOUT:
            self.errors.append(f"time limit {sc.time_limit_s:.0f} s reached before every plan goal was projected and scored")
        elif result == RunResult.INCOMPLETE:
            self.errors.append("mission over: not every plan goal was projected and scored (see mission.outcomes)")
        report.write(self, result, time.monotonic() - wall0)
        return {RunResult.OK: EXIT_OK, RunResult.NO_DAEMON: EXIT_NO_ANSWER}.get(result, EXIT_INCOMPLETE)

    def _loop(self, end_us: int, odom_every: int, scan_period: int, wall0: float) -> RunResult:
        sc = self.sc
        sweep_start = self.t_us
        T_lidar_start = self.T_bim_base @ sc.T_base_lidar
        T_prev_odom_pub = self.T_map_base.copy()
        last_pub = self.t_us
        seq = 0
        finish_at = None
        result = RunResult.TIMEOUT
        # The pacing's reference: sim time runs at most time_scale x real time. After a stall (a
        # loaded host, a lockstep wait) the sim goes on from where it is rather than catching up
        # by running faster: a robot's clock never does, and in a catch-up a gap in its messages
        # (odometry and scans both lost) lasts more sim time than the daemon's monotonic
        # odometry timeout sees, which lit a frame 1.12 s old in message time (lab_faults, issue 13).
        pace0 = wall0
        last_step = START_UTIME
        if self.lockstep:
            # Time starts once the daemon has the site map and the plan, whenever the publisher's
            # first copy reaches it: their arrival is not tied to sim time.
            why = self._lockstep_wait(None, max(30.0, self.sc.answer_timeout_s), need_ids=True)
            if why:
                self.errors.append(why)
                return RunResult.DAEMON_DIED if self.mission.alive() else RunResult.NO_DAEMON
        while self.t_us < end_us:
            # Messages first, then one 10 ms step of the world.
            while select.select([self.lc.fileno()], [], [], 0)[0]:
                self.lc.handle()
            while self.pending_frames:
                self._guard(lambda _c, fr: self.handle_frame(*fr), "projector_frame_t")("", self.pending_frames.pop(0))
            T_prev = self.T_bim_base
            self.inj.advance(self.sim_s())  # odometry jumps: the robot's own controller sees them too
            ox, oy, oyaw = T_xy_yaw(self.inj.jump_T @ self.T_map_base)
            was_goal = self.robot.goal is not None and not self.robot.goal.reached
            self.robot.step(STEP_US * 1e-6, (ox, oy, oyaw))
            self._maybe_push()
            self._host_faults()
            self.t_us += STEP_US
            self.T_bim_base = self.robot.T_bim_base(self.sim_s())
            self.T_map_base = self.odo.update(T_prev, self.T_bim_base)
            self.base_hist[self.t_us] = self.T_bim_base
            if was_goal and self.robot.goal is not None and self.robot.goal.reached:
                self.scores.arrivals.setdefault(self.robot.goal.goal_id, self.sim_s())
            # The sweep before the odometry of the same step (lockstep relies on that order).
            if self.t_us - sweep_start >= scan_period:
                T_lidar_end = self.T_bim_base @ sc.T_base_lidar
                w0 = time.perf_counter()
                scan = self.lidar.scan(self.caster, T_lidar_start, T_lidar_end, seed=sc.seed * 1_000_003 + seq)
                self.scores.scan_ms.append((time.perf_counter() - w0) * 1e3)
                np.add.at(self.seen_hits, scan.element[scan.element < len(self.seen_hits)], 1)
                if not self.inj.drop_scan():
                    if sc.faults.nan_points:
                        import dataclasses

                        scan = dataclasses.replace(scan, points=self.inj.spoil_points(scan.points))
                    self.publish(self.ch.LIDAR_SCAN, "lidar_scan_t",
                                 encode_scan(self.inj.clock(sweep_start, self.sim_s()), seq, sc.lidar_profile, scan))
                seq += 1  # a lost sweep leaves a gap in the sequence, as on the wire
                sweep_start, T_lidar_start = self.t_us, T_lidar_end
            if (self.t_us - START_UTIME) % odom_every == 0:
                self.publish_odometry(T_prev_odom_pub, (self.t_us - last_pub) * 1e-6)
                T_prev_odom_pub, last_pub = self.T_map_base.copy(), self.t_us
                self.path_true.append((self.T_bim_base[0, 3], self.T_bim_base[1, 3]))
                self.path_odom.append((self.T_map_base[0, 3], self.T_map_base[1, 3]))
                self.truth_hist.append((self.t_us, self.T_bim_map_now()))
                if self.lockstep and self.t_us - last_step >= LOCKSTEP_US:
                    # ODOMETRY is the last message of this step: a STATUS at its utime comes
                    # after the daemon has processed it and everything before it.
                    last_step = self.t_us
                    why = self._lockstep_wait(self.t_us, 30.0)
                    if why:
                        self.errors.append(why)
                        return RunResult.DAEMON_DIED if self.mission.alive() else RunResult.INCOMPLETE
            if sc.time_scale > 0:
                lag = (self.t_us - START_UTIME) * 1e-6 / sc.time_scale - (time.monotonic() - pace0)
                if lag > 0:
                    time.sleep(lag)
                else:
                    pace0 -= lag  # behind: no catching up (see pace0)
            if not self.answered() and self.sim_s() >= self.answer_timeout_s:
                result = RunResult.NO_DAEMON
                break
            # With the daemon running the goals (operator run / external) the run ends at its
            # RUN_SUMMARY: stopping the world earlier would freeze the daemon's message time mid-goal.
            sim_operator = self.mission is None or self.mission.operator == "sim"
            if finish_at is None and sim_operator and self.done():
                finish_at = self.t_us + 1_000_000
            if finish_at is not None and self.t_us >= finish_at:
                result = RunResult.OK
                break
            if self.mission is not None and (self.t_us - START_UTIME) % 100_000 == 0:
                why = self.mission.alive()
                if why:
                    self.errors.append(why)
                    return RunResult.DAEMON_DIED
                if self.mission.over:
                    return RunResult.OK if self.done() else RunResult.INCOMPLETE
        return result


def projection_key(scored: dict[tuple[str, str], Any], goal: str, guid: str, base: int) -> tuple[str, str]:
    """Where one lit frame's score of one base of an item goes in report.json ``projection``: the
    first cast frame of each (goal, item, base) keeps its record, and every later one replaces a
    second, the goal's last cast frame of it (``@last``, ``frame: "last"``). Base 0 is keyed by the
    GUID, base k > 0 by GUID#k. (Before, a later frame of a one-base item was filed as GUID#k, a
    second base it does not have: lab_faults' IoU 0 "Socket 2" record was the last frame of goal
    g1, cast from the stand the robot had been pushed to, where the item is outside the
    projector's image.)"""
    b = guid if base == 0 else f"{guid}#{base}"
    return (goal, b) if (goal, b) not in scored else (goal, f"{b}@last")


def run(sc: Scenario, out: Path, lc: Any = None, w: world.World | None = None, daemon: Path | None = None,
        operator: str = "sim", key: tuple[str, bytes] | None = None) -> int:
    if w is None:
        out.mkdir(parents=True, exist_ok=True)  # build_world writes the generated model there
    r = SimRun(sc, out, w)  # before anything is written: a start that does not fit the model is refused
    out.mkdir(parents=True, exist_ok=True)
    if daemon is not None:
        from .mission import Mission

        r.mission = Mission(sc, out, daemon, Path(r.world.model_path), operator, key=key)
    return r.run(lc)


def dumps(x: Any) -> str:
    return json.dumps(x, indent=2, allow_nan=False)
