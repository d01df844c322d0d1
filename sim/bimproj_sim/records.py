# SPDX-License-Identifier: Apache-2.0
"""Typed records the run loop keeps and the report reads (runner.SimRun -> report.build_report).

Each figure is a field named once, with its unit in the name; report.json's keys are these names
(``as_report`` / :func:`dataclasses.asdict`, in the report's key order). The report's JSON is
unchanged by these types: a RunResult is written as its value ("ok", ...), and the records hold the
same values the report always wrote. Poses are 4x4 numpy arrays; the report writes them as lists.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from enum import StrEnum
from typing import Any, ClassVar

import numpy as np

F = np.ndarray


class RunResult(StrEnum):
    """How a run ended: report.json ``result`` (sim/README.md) and the process exit status."""

    OK = "ok"  # every plan goal projected and scored
    TIMEOUT = "timeout"  # the scenario's time limit came first
    NO_DAEMON = "no_daemon"  # nothing answered within answer_timeout_s
    INCOMPLETE = "incomplete"  # the mission ended (or lockstep broke) before every goal was scored
    DAEMON_DIED = "daemon_died"
    MISSION_FAILED = "mission_failed"  # --daemon: the daemon or the publisher could not be started
    INTERRUPTED = "interrupted"  # SIGTERM


# ----------------------------------------------------------------------------- Table 1

@dataclass(frozen=True)
class Residuals:
    """The paper's Table-1 residuals of matched planes against their surfaces: point-to-plane
    distance of each plane's centroid [m] and the sign-free angle between the normals [deg]; mean,
    RMSE and max, None when nothing was matched."""

    dist_mean_m: float | None = None
    dist_rmse_m: float | None = None
    dist_max_m: float | None = None
    normal_mean_deg: float | None = None
    normal_rmse_deg: float | None = None
    normal_max_deg: float | None = None

    @classmethod
    def of(cls, dists_m: Sequence[float], angles_deg: Sequence[float]) -> Residuals:
        dm, dr, dx = _stats(dists_m)
        nm, nr, nx = _stats(angles_deg)
        return cls(dm, dr, dx, nm, nr, nx)

    def named(self, prefix: str = "") -> dict[str, float | None]:
        """report.json keys: the field names, with ``prefix`` ("est_", "truth_") in front."""
        return {prefix + f.name: getattr(self, f.name) for f in fields(self)}


def _stats(x: Sequence[float]) -> tuple[float | None, float | None, float | None]:
    if not len(x):
        return None, None, None
    a = np.asarray(x, float)
    return float(a.mean()), float(np.sqrt((a * a).mean())), float(a.max())


@dataclass(frozen=True)
class Table1:
    """The paper's Table 1 of one alignment: planes detected and matched, their ratio, and the
    residuals of the matches."""

    detected: int
    matched: int
    ratio: float | None
    fit: Residuals

    def as_report(self) -> dict[str, Any]:
        return {"detected": self.detected, "matched": self.matched, "ratio": self.ratio, **self.fit.named()}


# report.json's Table-1 keys, in its order (the alignment block and every relocalization entry).
TABLE1_KEYS = ("detected", "matched", "ratio", *(f.name for f in fields(Residuals)))


@dataclass(frozen=True)
class PoseError:
    """T_true^-1 T_est: translation [m], yaw [deg] and the full rotation angle [deg]."""

    pose_err_m: float
    yaw_err_deg: float
    rot_err_deg: float


def pose_report(p: PoseError | None) -> dict[str, float | None]:
    """report.json's pose-error keys; null when there is no estimate to compare."""
    return {f.name: None if p is None else getattr(p, f.name) for f in fields(PoseError)}


# ----------------------------------------------------------------------------- ALIGNMENT / RELOCALIZATION

@dataclass(frozen=True)
class MapPlane:
    """One map_plane_t of an ALIGNMENT or RELOCALIZATION, in the daemon's map (or base) frame."""

    centroid: F
    normal: F  # unit
    label: int
    orientation: int
    hull: F  # (N, 3), N may be 0
    area: float  # [m^2]
    num_inliers: int


@dataclass(frozen=True)
class PlaneMatch:
    """One plane_match_t: the daemon's pairing of one of its planes with a site-map surface."""

    plane_index: int
    surface_index: int
    surface_guid: str
    surface_label: int


@dataclass(frozen=True)
class DaemonAlignment:
    """The daemon's own figures on an ALIGNMENT (report.json alignment.daemon)."""

    table1: Table1
    segment_time_s: float
    align_time_s: float
    map_points: int

    def as_report(self) -> dict[str, Any]:
        return {**self.table1.as_report(), "segment_time_s": self.segment_time_s, "align_time_s": self.align_time_s,
                "map_points": self.map_points}


@dataclass(frozen=True)
class DegenerateDirection:
    direction: list[float]
    kind: str  # "translation" or "rotation"


@dataclass(frozen=True)
class SurfaceResidual:
    """The daemon's residual of one site-map surface after re-localisation (relocalization_t.surfaces)."""

    guid: str
    surface_index: int
    label: int
    num_points: int
    mean_m: float
    rms_m: float
    flagged: bool


@dataclass(frozen=True)
class DaemonReloc:
    """The daemon's own figures on a RELOCALIZATION (report.json relocalization[].daemon)."""

    table1: Table1
    inlier_ratio: float
    rms_m: float
    inliers: int
    iterations: int
    sweeps: int
    points_in: int
    points_used: int
    collect_time_s: float
    register_time_s: float
    planes_time_s: float
    eigenvalues: list[float]
    sigma: list[float] | None  # 1-sigma per axis from the covariance's diagonal (x y z [m], rx ry rz [deg])
    degenerate: list[DegenerateDirection]
    surfaces: list[SurfaceResidual]

    def as_report(self) -> dict[str, Any]:
        out = self.table1.as_report()
        out.update({f.name: getattr(self, f.name) for f in fields(self) if f.name != "table1"})
        out["degenerate"] = [asdict(x) for x in self.degenerate]
        out["surfaces"] = [asdict(x) for x in self.surfaces]
        return out


@dataclass(frozen=True)
class AlignmentMsg:
    """The fields of an alignment_t the scorer uses (scoring.alignment_from_msg)."""

    utime: int
    attempt: int
    outcome: str  # OUTCOME_* by name ("aligned", ...)
    accepted: bool
    reason: str
    T_bim_map: F | None  # None without a best hypothesis
    score: float
    runner_up_score: float | None
    planes: list[MapPlane | None]  # None: a non-finite plane, dropped
    planes_dropped: int
    matches: list[PlaneMatch]
    daemon: DaemonAlignment


@dataclass(frozen=True)
class RelocMsg:
    """The fields of a relocalization_t the scorer uses (scoring.relocalization_from_msg)."""

    utime: int
    attempt: int
    goal: str
    site_id: str
    outcome: str
    reason: str
    accepted: bool
    T_bim_base: F | None  # None without an estimate
    T_bim_projector: F | None
    T_bim_base_prior: F | None
    planes: list[MapPlane | None]
    planes_dropped: int
    matches: list[PlaneMatch]
    daemon: DaemonReloc


# ----------------------------------------------------------------------------- the sim's scores

@dataclass(frozen=True)
class MatchScore:
    """One of the daemon's matches judged by the truth (report.json alignment.matches).

    ``why`` is set (and the residuals are not) when the match names no plane or surface; ``truth_*``
    only with placed_with="estimate", ``est_*`` only when there is an estimate: report.json has
    those keys only then."""

    match: PlaneMatch
    correct: bool
    why: str | None = None
    dist_m: float | None = None  # the Table-1 residuals of this match
    normal_deg: float | None = None
    truth_dist_m: float | None = None  # placed with the true pose
    truth_normal_deg: float | None = None
    est_dist_m: float | None = None  # the estimate against the designed surface
    est_normal_deg: float | None = None

    def as_report(self) -> dict[str, Any]:
        out: dict[str, Any] = {**asdict(self.match), "correct": self.correct}
        if self.why is not None:
            out["why"] = self.why
            return out
        out.update(dist_m=self.dist_m, normal_deg=self.normal_deg)
        if self.truth_dist_m is not None:
            out.update(truth_dist_m=self.truth_dist_m, truth_normal_deg=self.truth_normal_deg)
        if self.est_dist_m is not None:
            out.update(est_dist_m=self.est_dist_m, est_normal_deg=self.est_normal_deg)
        return out


@dataclass(frozen=True)
class AlignmentScore:
    """scoring.score_alignment: Table 1 of one ALIGNMENT (or re-localisation) against the truth."""

    table1: Table1  # matched = correct by the truth; residuals as placed_with says
    matched_claimed: int  # the daemon's matches
    matched_wrong: int
    matchable: int  # planes that lie on some real surface: what a perfect matcher could match
    est: Residuals  # the daemon's ESTIMATE against the designed surfaces
    truth: Residuals | None  # placed_with="estimate": the planes placed with the TRUE pose
    pose: PoseError | None  # None without an estimate
    map_centre_err_m: float | None  # the estimate's error at the planes' mean centroid
    planes_total: int
    matches: list[MatchScore]

    def metrics(self) -> dict[str, Any]:
        """report.json's METRIC_KEYS: Table 1, then the pose error and the yaw error."""
        p = pose_report(self.pose)
        return {**self.table1.as_report(), "pose_err_m": p["pose_err_m"], "yaw_err_deg": p["yaw_err_deg"]}


@dataclass(frozen=True)
class ProjectorItemError:
    """scoring.projector_error of one item: [mm] over its outline's vertices and centre."""

    guid: str
    name: str
    points: int
    err_mm_mean: float
    err_mm_max: float
    surface_err_mm_max: float


@dataclass(frozen=True)
class ProjectorError:
    """scoring.projector_error over a goal's items (None: no items)."""

    err_mm_mean: float | None = None
    err_mm_max: float | None = None
    surface_err_mm_max: float | None = None
    items: list[ProjectorItemError] = field(default_factory=list)

    def figures(self) -> dict[str, float | None]:
        """report.json's projector_* figures (its projector_items, the rows, come after true_motion_mm_max)."""
        return {"projector_err_mm_mean": self.err_mm_mean, "projector_err_mm_max": self.err_mm_max,
                "projector_surface_err_mm_max": self.surface_err_mm_max}


@dataclass(frozen=True)
class AlignmentRecord:
    """One ALIGNMENT the daemon published, with the sim's Table 1 of it."""

    msg: AlignmentMsg
    score: AlignmentScore  # against the truth at the message's utime
    t_s: float  # sim time it arrived [s]


@dataclass(frozen=True)
class RelocRecord:
    """One RELOCALIZATION the daemon published, scored against the robot's true pose at its utime."""

    msg: RelocMsg
    score: AlignmentScore  # Table 1 placed with the estimate
    projector: ProjectorError  # at the goal's items, the estimated against the true T_bim_projector
    true_motion_mm_max: float | None  # how far the items moved with the true projector during the scan
    t_s: float
    T_bim_base_true: F
    T_bim_projector_true: F
    items: int  # how many of the goal's items the projector error was measured on


@dataclass(frozen=True)
class StatusAlignment:
    """Table-1 figures from a STATUS (a daemon without ALIGNMENT / RELOCALIZATION): its counts,
    and distances over the as-built surfaces the LiDAR has seen, placed with its T_bim_map."""

    COUNTS_SOURCE: ClassVar[str] = "daemon STATUS"
    DISTANCES_SOURCE: ClassVar[str] = "as-built surfaces seen by the LiDAR, placed with the estimated T_bim_map"

    table1: Table1  # detected / matched: STATUS's counts; residuals: the sim's
    pose: PoseError  # of T_bim_map
    surfaces_scored: int
    t_s: float
    T_est: F  # for the pictures; not written to report.json
    base_pose: PoseError | None = None  # re-localisation with a valid pose: of T_bim_base

    def metrics(self) -> dict[str, Any]:
        return {**self.table1.as_report(), "pose_err_m": self.pose.pose_err_m, "yaw_err_deg": self.pose.yaw_err_deg}


# ----------------------------------------------------------------------------- frames and checks

@dataclass(frozen=True)
class ProjectionRecord:
    """One scored projection of one base of an item (report.json ``projection``, in this order)."""

    guid: str
    name: str
    goal: str
    iou: float | None
    outline_source: str  # "model" (the sim's own outline) or "plan"
    max_outline_err_mm: float | None
    visible_fraction: float
    grid_step_mm: float
    frame: str  # "first" or "last" cast frame of the goal (runner.projection_key)
    seq: int
    t_s: float  # [s], rounded to ms


@dataclass(frozen=True)
class GoalFrame:
    """The last frame cast for a goal (truth.json goals)."""

    T_bim_projector: F  # where the light truly left from
    seq: int
    lit: int
    t_s: float
    T_bim_projector_daemon: F | None  # the frame's own pose, None when unset


@dataclass(frozen=True)
class LastLit:
    """A goal's last lit frame cast: a repeat of it from the same stand is only counted."""

    digest: int  # hash of the frame's bytes
    T_bim_base: F  # the true base pose it was cast from


LAYOUT_OUTCOMES = ("passed", "failed", "not_found", "not_in_view")  # layout_check_item_t.outcome by value


@dataclass(frozen=True)
class LayoutCheckItem:
    """One item of a LAYOUT_CHECK, as the daemon said (report.json layout_checks.*.items)."""

    item_index: int
    guid: str
    outline_index: int
    outcome: str | int  # LAYOUT_OUTCOMES by name, the number when out of range
    reason: str
    measured: bool
    offset_mm: list[float]
    rotation_deg: float
    max_error_mm: float
    rms_mm: float
    samples_used: int
    blanked: bool
    axis_u: list[float]
    axis_v: list[float]
    predicted_mm: float


@dataclass(frozen=True)
class LayoutCheck:
    """The daemon's closed-loop camera check of a goal (report.json layout_checks, in this order):
    its own figures, not the sim's scores."""

    t_s: float  # sim time it arrived
    utime: int
    camera_seq: int
    frame_utime: int
    T_bim_projector: F
    T_bim_projector_refined: F
    threshold_mm: float
    passed: int
    failed: int
    not_found: int
    worst_error_mm: float
    items_blanked: int
    refined: bool
    observable: bool
    refine_reason: str
    correction_m: float
    correction_deg: float
    rms_before_mm: float
    rms_after_mm: float
    check_time_s: float
    worst_after_mm: float
    frame_corrected: bool
    T_projector_correction: F
    refinement_applied: bool
    refinement_note: str
    items: list[LayoutCheckItem]


@dataclass(frozen=True)
class DaemonCounts:
    """The daemon's message counters from its last STATUS (report.json messages.daemon_last_status)."""

    msgs_received: int
    msgs_dropped: int
    msgs_rejected: int
    cmds_rejected_auth: int
    last_error: str


@dataclass
class Scores:
    """What a run measured and report.json writes, kept apart from the run loop's own state."""

    status_first: dict[str, float] = field(default_factory=dict)  # daemon state -> sim time first seen [s]
    alignment: StatusAlignment | None = None  # STATUS-based fallback figures
    alignments: list[AlignmentRecord] = field(default_factory=list)  # every ALIGNMENT, scored
    reloc: dict[str, StatusAlignment] = field(default_factory=dict)  # STATUS fallback per goal (no RELOCALIZATION)
    relocs: list[RelocRecord] = field(default_factory=list)  # every RELOCALIZATION, scored
    projection: dict[tuple[str, str], ProjectionRecord] = field(default_factory=dict)  # runner.projection_key
    layout_checks: dict[str, list[LayoutCheck]] = field(default_factory=dict)  # the daemon's LAYOUT_CHECK, per goal
    status_check_worst: dict[str, float] = field(default_factory=dict)  # STATUS.check_worst_error_mm, last per goal
    goal_frames: dict[str, GoalFrame] = field(default_factory=dict)
    arrivals: dict[str, float] = field(default_factory=dict)  # goal -> sim time the robot reached it [s]
    scan_ms: list[float] = field(default_factory=list)  # wall time of each LiDAR sweep's ray casting [ms]
    daemon_counts: DaemonCounts | None = None  # from the last STATUS

    def scored_alignment(self) -> AlignmentRecord | None:
        """The ALIGNMENT the report scores: the first the daemon accepted, else its last attempt."""
        acc = [x for x in self.alignments if x.msg.accepted]
        return acc[0] if acc else (self.alignments[-1] if self.alignments else None)

