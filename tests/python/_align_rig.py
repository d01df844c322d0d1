# SPDX-License-Identifier: Apache-2.0
"""BIM-SLAM alignment in the real bimprojd over real LCM (run inside a private network
namespace by test_daemon_align.py): a site map of a synthetic room, LiDAR sweeps sampled
on a room's surfaces from robot poses (sigma = 2 cm range noise), odometry in a map frame
offset from bim by a known random transform, then a signed `align` (or none, for the
automatic trigger), and checks of ALIGNMENT and STATUS against the truth.

Each ``scenario_<name>(bin_dir, work_dir)`` raises AssertionError on failure.
"""

from __future__ import annotations

import atexit
import math
import time
from pathlib import Path
from typing import Any

import _room_synth as rs
import numpy as np
from _daemon_rig import CH, KEY, SLOWDOWN, Rig, T, auth, command, describe, set_keys, write_setup

SIGMA = 0.02  # [m] LiDAR range noise
SWEEP_POINTS = 15000  # per sweep
SWEEPS = 4
T_BASE_LIDAR = rs.pose(0.1, 0.0, 0.45, 0.05)  # = the config line below
CONF_LIDAR = "robot.T_base_lidar = 0.1 0 0.45 0 0 0.05\n"


def setup(work: Path, extra: str = "align.auto = 0\n") -> Path:
    conf = write_setup(work)
    set_keys(conf, CONF_LIDAR + extra)
    return conf


class AlignRig(Rig):
    def __init__(self, bin_dir: Path, conf: Path, log: Path) -> None:
        super().__init__(bin_dir, conf, log)
        self.alignments: list[Any] = []
        self.lc.subscribe(CH.ALIGNMENT, lambda _c, d: self.alignments.append(T["alignment_t"].decode(d)))
        # A failed assertion must not leave the daemon running (it holds the test's pipes).
        atexit.register(lambda: self.proc.poll() is None and self.proc.kill())

    def wait_alignment(self, n: int, timeout: float = 10.0) -> Any:
        end = time.monotonic() + timeout * SLOWDOWN
        while time.monotonic() < end and len(self.alignments) < n:
            assert self.proc.poll() is None, f"bimprojd died:\n{self.log.read_text()}"
            self.pump(0.02)
        assert len(self.alignments) >= n, f"no ALIGNMENT #{n}; {describe(self.status)}\n{self.log.read_text()}"
        return self.alignments[n - 1]


def odometry(utime: int, T_map_base: Any) -> Any:
    m = T["odometry_t"]()
    m.utime, m.frame, m.child_frame = utime, "map", "base"
    m.pose.position = [float(v) for v in T_map_base[:3, 3]]
    yaw = math.atan2(T_map_base[1, 0], T_map_base[0, 0])
    m.pose.orientation = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    return m


def scan_msg(seq: int, utime: int, pts: Any) -> Any:
    m = T["lidar_scan_t"]()
    m.utime, m.seq, m.frame, m.sensor = utime, seq, "lidar", "synthetic"
    m.points = [tuple(p) for p in pts.tolist()]
    m.num_points = len(m.points)
    return m


def drive(rig: Rig, scanned: rs.Room, T_bim_map: Any, seed: int, *, t0: int = 1_000_000, seq0: int = 1,
          guids: set[str] | None = None, sweeps: int = SWEEPS) -> int:
    """Publishes `sweeps` sweeps of `scanned` with odometry from a robot walking through the
    room (0.15 m and 0.08 rad per sweep); returns the next free utime."""
    rng = np.random.default_rng(seed)
    pts_bim = rs.surface_points(rs.site_map([scanned]), 400.0, rng, guids)
    T_map_bim = np.linalg.inv(T_bim_map)
    t = t0
    received0 = rig.status.msgs_received if rig.status else 0
    for k in range(sweeps):
        T_bim_base = rs.pose(*scanned.to_bim(scanned.length * 0.4 + 0.15 * k, scanned.width * 0.5, 0.0)[:2], scanned.floor_z,
                             scanned.yaw + 0.4 + 0.08 * k)
        T_map_base = T_map_bim @ T_bim_base
        rig.send(CH.ODOMETRY, odometry(t, T_map_base))
        pts = rs.sweep(pts_bim, T_bim_base @ T_BASE_LIDAR, SWEEP_POINTS, SIGMA, rng)
        rig.send(CH.LIDAR_SCAN, scan_msg(seq0 + k, t, pts))
        t += 100_000
        rig.pump(0.05)
    # One more pose so the last sweep is covered, then wait until the daemon has them all.
    rig.send(CH.ODOMETRY, odometry(t, T_map_base))
    rig.wait(lambda s: s.msgs_received >= received0 + 2 * sweeps + 1, what="sweeps received")
    return t + 100_000


def random_T_bim_map(seed: int, near: tuple[float, float]) -> Any:
    """Any yaw, translation within +-20 m of the room, a small vertical offset."""
    rng = np.random.default_rng(seed)
    return rs.pose(near[0] + rng.uniform(-20, 20), near[1] + rng.uniform(-20, 20), rng.uniform(-0.5, 0.5),
                   rng.uniform(-math.pi, math.pi))


def align_and_wait(rig: AlignRig) -> tuple[Any, float]:
    n = len(rig.alignments) + 1
    t0 = time.monotonic()
    rig.send(CH.COMMAND, command("align"))
    a = rig.wait_alignment(n)
    return a, time.monotonic() - t0


def align_cmd(*args: str) -> Any:
    """A signed `align` with key=value arguments (the operator's hint: near=, radius=)."""
    return auth.make_command("align", list(args), key=KEY, key_id="ops")


def pose_matrix(p: Any) -> Any:
    return rs.quat_to_matrix(p.position, p.orientation)


# ------------------------------------------------------------------------------ scenarios


def scenario_lab_aligns(bin_dir: Path, work: Path) -> None:
    room = rs.lab_room()
    sm = rs.site_map([room])
    rig = AlignRig(bin_dir, setup(work), work / "log")
    rig.send(CH.SITE_MAP, rs.site_map_message(sm))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    truth = random_T_bim_map(7, room.origin)
    drive(rig, room, truth, seed=11)
    a, dt = align_and_wait(rig)
    print(f"lab: align command -> ALIGNMENT {dt * 1000:.0f} ms ({SWEEPS} x {SWEEP_POINTS} points, "
          f"{a.map_points} map points, segment {a.segment_time * 1000:.0f} ms, align {a.align_time * 1000:.1f} ms)")
    assert a.outcome == a.OUTCOME_ALIGNED and a.accepted == 1, (a.outcome, a.reason)
    assert a.trigger == a.TRIGGER_COMMAND and a.attempt == 1 and a.site_id == sm.site_id
    dist, ang = rs.transform_error(pose_matrix(a.T_bim_map), truth)
    assert dist < 0.05 and ang < math.radians(0.5), (dist, math.degrees(ang))
    assert a.matched_ratio >= 0.95, (a.planes_matched, a.planes_detected)
    assert a.planes_detected >= 6 and a.num_matches == a.planes_matched == len(a.matches)
    assert a.distance_mean <= 0.03 and a.distance_max >= a.distance_rmse >= a.distance_mean > 0
    assert a.normal_error_max >= a.normal_error_rmse >= a.normal_error_mean > 0
    assert a.score > a.runner_up_score + 1.0 and a.n_geom >= a.n_sem
    # The planes are in the map frame: each matched plane, moved by the truth, lies on its surface.
    for m in a.matches:
        p = a.planes[m.plane_index]
        s = sm.surface(m.surface_index)
        assert s.guid == m.surface_guid and int(s.label) == m.surface_label
        c_bim = truth[:3, :3] @ np.array(p.centroid) + truth[:3, 3]
        assert abs(s.normal @ c_bim - s.offset) < 0.06, (s.guid, s.normal @ c_bim - s.offset)
        assert p.num_hull >= 3 and p.num_inliers > 0 and 0 < p.rms < 0.05
    kinds = {o.type for p in a.planes for o in p.openings}
    assert kinds == {1, 2}, kinds  # the door and the window were found
    s = rig.wait(lambda s: s.state_name == "ALIGNED", what="ALIGNED")
    assert s.planes_matched == a.planes_matched and abs(s.alignment_score - a.score) < 1e-9
    assert rs.transform_error(pose_matrix(s.T_bim_map), pose_matrix(a.T_bim_map))[0] < 1e-9
    saved = (work / "state" / "alignment.state").read_text()
    assert f"site_id {sm.site_id}" in saved, saved
    assert rig.terminate()[0] == 0
    # A restart resumes the persisted alignment.
    rig2 = AlignRig(bin_dir, setup(work), work / "log")
    s = rig2.wait(lambda s: s.state_name == "ALIGNED", what="resumed")
    assert rs.transform_error(pose_matrix(s.T_bim_map), truth)[0] < 0.05
    assert rig2.terminate()[0] == 0


def scenario_symmetric_room_is_ambiguous(bin_dir: Path, work: Path) -> None:
    room = rs.Room(origin=(40.0, 12.0), yaw=0.7, prefix="sym")  # no openings: 180 deg symmetric
    rig = AlignRig(bin_dir, setup(work), work / "log")
    rig.send(CH.SITE_MAP, rs.site_map_message(rs.site_map([room])))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    drive(rig, room, random_T_bim_map(3, room.origin), seed=5)
    a, dt = align_and_wait(rig)
    print(f"symmetric: align command -> ALIGNMENT {dt * 1000:.0f} ms")
    assert a.outcome == a.OUTCOME_AMBIGUOUS and a.accepted == 0, (a.outcome, a.reason)
    assert a.has_runner_up == 1 and a.score - a.runner_up_score < 1.0
    assert "symmetric" in a.reason
    s = rig.wait(lambda s: "refused: alignment ambiguous" in s.last_error, what="ambiguous in STATUS")
    assert s.state_name == "MAPPING" and s.pose_valid == 0, describe(s)
    assert not (work / "state" / "alignment.state").exists()
    assert rig.terminate()[0] == 0


def scenario_different_building_is_refused(bin_dir: Path, work: Path) -> None:
    site = rs.lab_room()
    other = rs.Room(origin=(3.0, 4.0), length=5.5, width=3.6, holes=[rs.Hole(2, 0.5, 1.0, 0.0, 2.1)], prefix="other")
    rig = AlignRig(bin_dir, setup(work), work / "log")
    rig.send(CH.SITE_MAP, rs.site_map_message(rs.site_map([site])))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    drive(rig, other, random_T_bim_map(4, other.origin), seed=6)
    a, _ = align_and_wait(rig)
    assert a.outcome == a.OUTCOME_REFUSED and a.accepted == 0, (a.outcome, a.reason)
    s = rig.wait(lambda s: "refused: alignment refused" in s.last_error, what="refused in STATUS")
    assert s.state_name == "MAPPING", describe(s)
    assert rig.terminate()[0] == 0


def scenario_aligns_automatically(bin_dir: Path, work: Path) -> None:
    room = rs.lab_room()
    rig = AlignRig(bin_dir, setup(work, "align.auto = 1\nalign.auto_retry_s = 0.2\n"), work / "log")
    rig.send(CH.SITE_MAP, rs.site_map_message(rs.site_map([room])))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    truth = random_T_bim_map(21, room.origin)
    drive(rig, room, truth, seed=22)
    s = rig.wait(lambda s: s.state_name == "ALIGNED", what="automatic alignment")
    a = rig.alignments[-1]
    assert a.trigger == a.TRIGGER_AUTO and a.outcome == a.OUTCOME_ALIGNED and a.accepted == 1
    dist, ang = rs.transform_error(pose_matrix(s.T_bim_map), truth)
    print(f"auto: attempt {a.attempt} at utime {a.utime}, {a.map_points} map points, error {dist * 100:.1f} cm "
          f"{math.degrees(ang):.3f} deg, matched {a.planes_matched}/{a.planes_detected}")
    assert dist < 0.05 and ang < math.radians(0.5), (dist, math.degrees(ang))
    n = len(rig.alignments)
    rig.pump(0.3)
    assert len(rig.alignments) == n, "aligned: no more automatic attempts"
    assert rig.terminate()[0] == 0


def scenario_bad_input(bin_dir: Path, work: Path) -> None:
    room = rs.lab_room()
    rig = AlignRig(bin_dir, setup(work, "align.auto = 1\nalign.auto_retry_s = 0.1\n"), work / "log")
    # align before anything: refused, nothing published.
    rig.send(CH.SITE_MAP, rs.site_map_message(rs.site_map([room])))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    # An empty map: insufficient, published, not aligned.
    a, _ = align_and_wait(rig)
    assert a.outcome == a.OUTCOME_INSUFFICIENT and "empty" in a.reason and a.num_planes == 0, a.reason
    # Empty and all-NaN scans are rejected with a reason, counted.
    r0 = rig.wait(lambda s: True).msgs_rejected
    rig.send(CH.LIDAR_SCAN, scan_msg(1, 500_000, np.zeros((0, 3))))
    rig.wait(lambda s: s.last_error == "BIMPROJ_LIDAR_SCAN: empty scan", what="empty scan")
    rig.send(CH.LIDAR_SCAN, scan_msg(2, 600_000, np.full((50, 3), np.nan)))
    s = rig.wait(lambda s: s.last_error == "BIMPROJ_LIDAR_SCAN: no finite points", what="all-NaN scan")
    assert s.msgs_rejected == r0 + 2, describe(s)
    # A map with one wall (and the floor): no automatic attempt, `align` says insufficient.
    truth = random_T_bim_map(8, room.origin)
    t = drive(rig, room, truth, seed=9, seq0=3, guids={"lab-wall1", "lab-floor"})
    a, _ = align_and_wait(rig)
    assert a.trigger == a.TRIGGER_COMMAND, "one wall must not trigger an automatic attempt"
    assert a.outcome == a.OUTCOME_INSUFFICIENT and "wall plane" in a.reason and a.num_planes >= 2, a.reason
    s = rig.wait(lambda s: "refused: alignment insufficient" in s.last_error, what="insufficient in STATUS")
    assert s.state_name == "MAPPING"
    # Odometry that jumps 6 m in 0.1 s: counted, reported, the map restarts; no alignment claimed.
    r1 = s.msgs_rejected
    jumped = np.linalg.inv(truth) @ rs.pose(*room.to_bim(2.0, 2.5, 0.0)[:2], 0.0, 0.0)
    jumped[0, 3] += 6.0
    rig.send(CH.ODOMETRY, odometry(t, jumped))
    s = rig.wait(lambda s: "local map: odometry jump" in s.last_error, what="jump reported")
    assert s.msgs_rejected == r1 + 1 and "local map restarted" in s.last_error, describe(s)
    a, _ = align_and_wait(rig)
    assert a.outcome == a.OUTCOME_INSUFFICIENT and "empty" in a.reason, a.reason
    s = rig.wait(lambda s: s.state_name == "MAPPING" and "insufficient" in s.last_error)
    assert s.pose_valid == 0 and all(x.accepted == 0 for x in rig.alignments)
    assert not (work / "state" / "alignment.state").exists()
    assert rig.terminate()[0] == 0


def scenario_sparse_map_right_or_not_claimed(bin_dir: Path, work: Path) -> None:
    # One sweep: walls ~22% filled, fragmented, the door and window barely seen. Deciding on S
    # alone, libcore's aligner preferred the mirrored pose here (and its segmentation used to
    # crash the daemon on it); verified on point evidence it must be right or claim nothing,
    # with no wall-fill guard in the daemon (align.min_wall_fill = 0, the shipped default).
    room = rs.lab_room()
    rig = AlignRig(bin_dir, setup(work), work / "log")
    rig.send(CH.SITE_MAP, rs.site_map_message(rs.site_map([room])))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    truth = random_T_bim_map(21, room.origin)
    drive(rig, room, truth, seed=22, sweeps=1)
    a, _ = align_and_wait(rig)
    if a.outcome == a.OUTCOME_ALIGNED:
        assert a.accepted == 1, a.reason
        dist, ang = rs.transform_error(pose_matrix(a.T_bim_map), truth)
        assert dist < 0.05 and ang < math.radians(0.5), (dist, math.degrees(ang))
        s = rig.wait(lambda s: s.state_name == "ALIGNED", what="ALIGNED")
        print(f"sparse sweep: aligned, error {dist * 1000:.1f} mm / {math.degrees(ang):.3f} deg")
    else:
        assert a.accepted == 0, (a.outcome, a.reason)
        s = rig.wait(lambda s: "refused: alignment" in s.last_error, what="refused in STATUS")
        assert s.state_name == "MAPPING" and s.pose_valid == 0, describe(s)
        print(f"sparse sweep: not claimed ({a.reason})")
    assert rig.terminate()[0] == 0


def scenario_coverage_in_status(bin_dir: Path, work: Path) -> None:
    """Issue 12 item 1: while the map misses the coverage rule, STATUS.coverage says what it has and
    what the rule wants, and the log says the robot waits on it (once, throttled); the attempt that
    follows carries the coverage it ran on in ALIGNMENT."""
    room = rs.lab_room()
    sm = rs.site_map([room])
    rig = AlignRig(bin_dir, setup(work, "align.auto = 1\nalign.auto_retry_s = 0.2\n"), work / "log")
    s = rig.wait(lambda s: s.state_name == "IDLE", what="IDLE")
    c = s.coverage
    assert c.utime == 0 and c.ready == 0 and c.missing == "not checked yet", describe(s)
    assert c.walls_wanted == 3 and c.min_wall_area_m2 == 1.0 and abs(c.max_angle_wanted_deg - 30.0) < 0.01
    rig.send(CH.SITE_MAP, rs.site_map_message(sm))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    # One wall and the floor only: walls 1 of 3, and nothing to pair it with.
    t = drive(rig, room, random_T_bim_map(31, room.origin), seed=32, guids={"lab-wall0", "lab-floor"}, sweeps=2)
    s = rig.wait(lambda s: s.coverage.utime > 0 and s.coverage.map_points > 0, what="a coverage check")
    c = s.coverage
    assert c.ready == 0 and s.state_name == "MAPPING", describe(s)
    assert c.walls <= 1 and c.walls_wanted == 3 and c.floor == 1 and c.wall_area_m2 >= 0
    assert "of 3 wall planes" in c.missing and "align.auto_min_walls" in c.missing, c.missing
    assert not rig.alignments, "no attempt while the rule does not hold"
    log = rig.log.read_text()
    assert log.count("automatic alignment waits on coverage") == 1, log  # throttled: once in 30 s
    assert "walls 1/3" in log or "walls 0/3" in log, log
    # The whole room: the rule holds, an automatic attempt runs and carries its coverage.
    drive(rig, room, random_T_bim_map(31, room.origin), seed=33, t0=t, seq0=10)
    a = rig.wait_alignment(1)
    assert a.trigger == a.TRIGGER_AUTO and a.coverage.ready == 1 and a.coverage.missing == ""
    assert a.coverage.walls >= 3 and a.coverage.max_angle_deg >= 30 and a.coverage.floor == 1
    assert a.coverage.map_points == a.map_points
    s = rig.wait(lambda s: s.coverage.ready == 1, what="coverage ready in STATUS")
    assert rig.terminate()[0] == 0


def _stack(n: int = 3, pitch: float = 3.2) -> list[rs.Room]:
    base = rs.lab_room()
    return [rs.Room(origin=base.origin, yaw=base.yaw, floor_z=pitch * k, holes=list(base.holes), prefix=f"st{k}")
            for k in range(n)]


def _zone_plan(site_id: str, room: rs.Room, margin: float = 1.0) -> Any:
    """A plan with one goal in `room` and its work zone: the room grown by `margin` on its floor."""
    p = T["plan_t"]()
    p.plan_id, p.site_id, p.date = "plan-zone", site_id, "2026-12-16"
    g = T["goal_t"]()
    g.id, g.score, g.yaw = "g1", 1.0, room.yaw
    g.x, g.y, _ = room.to_bim(room.length / 2, room.width / 2, 0)
    g.storey_guid, g.floor_z = f"{room.prefix}-storey", room.floor_z
    p.goals, p.num_goals = [g], 1
    z = T["zone_region_t"]()
    z.kind, z.guid, z.name, z.storey_guid, z.floor_z = "space", f"{room.prefix}-space", "Room 1", g.storey_guid, room.floor_z
    m = margin
    z.xy = [list(room.to_bim(x, y, 0)[:2]) for x, y in [(-m, -m), (room.length + m, -m), (room.length + m, room.width + m),
                                                          (-m, room.width + m)]]
    z.num_vertices = 4
    p.zone, p.num_zone, p.zone_margin = [z], 1, margin
    return p


def scenario_zone_resolves_stacked_storeys(bin_dir: Path, work: Path) -> None:
    """Issue 12 item 3: three identical storeys; the robot maps the middle one. Over the whole site
    (align.zone = site) it is ambiguous; with the plan's zone on the middle storey it is claimed,
    on the right storey; an operator hint that names no space of the plan is refused in one line."""
    rooms = _stack()
    sm = rs.site_map(rooms)
    truth = random_T_bim_map(41, rooms[1].origin)
    truth[2, 3] += rooms[1].floor_z
    for zone, want in (("site", "ambiguous"), ("plan", "aligned")):
        wdir = work / zone
        wdir.mkdir()
        rig = AlignRig(bin_dir, setup(wdir, f"align.auto = 0\nalign.zone = {zone}\n"), wdir / "log")
        rig.send(CH.SITE_MAP, rs.site_map_message(sm))
        rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
        rig.send(CH.PLAN, _zone_plan(sm.site_id, rooms[1]))
        rig.wait(lambda s: s.plan_id == "plan-zone", what="plan")
        drive(rig, rooms[1], truth, seed=42)
        if zone == "plan":
            n = len(rig.alignments)
            rig.send(CH.COMMAND, align_cmd("near=Kitchen"))
            s = rig.wait(lambda s: "no space or storey" in s.last_error, what="hint refused")
            assert "near=Kitchen" in s.last_error and len(rig.alignments) == n, s.last_error
            rig.send(CH.COMMAND, align_cmd("radius=2"))
            rig.wait(lambda s: "radius= needs near=" in s.last_error, what="radius alone refused")
        a, _ = align_and_wait(rig)
        print(f"stacked, align.zone = {zone}: {a.reason or 'aligned'} (zone '{a.zone}', {a.zone_discarded} discarded)")
        if want == "ambiguous":
            assert a.outcome == a.OUTCOME_AMBIGUOUS and a.accepted == 0 and "identical storeys" in a.reason, a.reason
            assert a.zone == "" and a.zone_discarded == 0
        else:
            assert a.outcome == a.OUTCOME_ALIGNED and a.accepted == 1, a.reason
            assert a.zone.startswith("plan zone (1 region") and a.zone_discarded > 0, (a.zone, a.zone_discarded)
            dist, ang = rs.transform_error(pose_matrix(a.T_bim_map), truth)
            assert dist < 0.05 and ang < math.radians(0.5), (dist, math.degrees(ang))
            assert a.matched_ratio >= 0.95, (a.planes_matched, a.planes_detected)
        assert rig.terminate()[0] == 0


def scenario_hint_resolves_symmetric_room(bin_dir: Path, work: Path) -> None:
    """`align near=x,y radius=R`: the operator says where the robot stands; the symmetric room's
    180-degree twin puts it elsewhere and is discarded."""
    room = rs.Room(origin=(40.0, 12.0), yaw=0.7, prefix="sym")
    rig = AlignRig(bin_dir, setup(work), work / "log")
    rig.send(CH.SITE_MAP, rs.site_map_message(rs.site_map([room])))
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    drive(rig, room, random_T_bim_map(3, room.origin), seed=5)
    a, _ = align_and_wait(rig)
    assert a.outcome == a.OUTCOME_AMBIGUOUS, a.reason
    # drive() walks from 40 % of the room's length along its middle; the last pose is 0.45 m further,
    # heading room yaw + 0.4 + 3 x 0.08 rad. The twin puts the robot 0.7 m away (mirrored about the
    # centre), so a 1 m radius alone keeps it: the heading it reports turned by 180 deg does not.
    x, y, _ = room.to_bim(room.length * 0.4 + 0.45, room.width * 0.5, 0)
    yaw = math.degrees(room.yaw + 0.4 + 3 * 0.08)
    n = len(rig.alignments) + 1
    rig.send(CH.COMMAND, align_cmd(f"near={x:.2f},{y:.2f}", "radius=1.0"))
    a = rig.wait_alignment(n)
    assert a.outcome == a.OUTCOME_AMBIGUOUS and "hint near" in a.zone, (a.reason, a.zone)
    n += 1
    rig.send(CH.COMMAND, align_cmd(f"near={x:.2f},{y:.2f},{yaw + 10:.1f}", "radius=1.0"))
    a = rig.wait_alignment(n)
    assert a.outcome == a.OUTCOME_ALIGNED and a.accepted == 1, a.reason
    assert "hint near" in a.zone and a.zone_discarded > 0, a.zone
    assert rig.terminate()[0] == 0


def _emulate_robot(rig: AlignRig, room: rs.Room, truth: Any, T_map_base: Any, t: int, seq: int, seed: int,
                   guids: set[str] | None) -> tuple[Any, int, int]:
    """The robot stands at T_map_base: one sweep of `guids` of `room` from there, with odometry."""
    rng = np.random.default_rng(seed)
    pts_bim = rs.surface_points(rs.site_map([room]), 400.0, rng, guids)
    rig.send(CH.ODOMETRY, odometry(t, T_map_base))
    pts = rs.sweep(pts_bim, truth @ T_map_base @ T_BASE_LIDAR, SWEEP_POINTS, SIGMA, rng)
    rig.send(CH.LIDAR_SCAN, scan_msg(seq, t, pts))
    rig.send(CH.ODOMETRY, odometry(t + 50_000, T_map_base))
    rig.pump(0.05)
    return T_map_base, t + 100_000, seq + 1


def scenario_explores_to_coverage(bin_dir: Path, work: Path) -> None:
    """Issue 12 item 2: the robot starts seeing one wall and the floor (too little to try); once
    the coverage rule has lacked for explore.wait_s it turns in place, a NAV_GOAL at its own
    position, while MAPPING with the projector dark. Here (a narrow view, as the rig emulates it)
    the turn brings the rest of the room into view: the rule holds, exploring ends with the goal
    cancelled, and the automatic alignment is accepted. A second daemon gets COMMAND stop after
    its first goal: the goal is cancelled and no other follows."""
    room = rs.lab_room()
    sm = rs.site_map([room])
    truth = random_T_bim_map(51, room.origin)
    T_map_bim = np.linalg.inv(truth)
    conf_extra = "align.auto = 1\nalign.auto_retry_s = 0.2\nexplore.enable = 1\nexplore.wait_s = 0.5\n"
    for stop in (False, True):
        wdir = work / ("stop" if stop else "explore")
        wdir.mkdir()
        rig = AlignRig(bin_dir, setup(wdir, conf_extra), wdir / "log")
        rig.send(CH.SITE_MAP, rs.site_map_message(sm))
        rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
        T_mb = T_map_bim @ rs.pose(*room.to_bim(2.0, 1.0, 0.0)[:2], room.floor_z, room.yaw - math.pi / 2)
        start = T_mb.copy()
        t, seq, lit, handled, turned, stopped_at = 1_000_000, 1, 0, 0, False, -1
        for step in range(150):
            T_mb, t, seq = _emulate_robot(rig, room, truth, T_mb, t, seq, 60 + step,
                                          None if turned else {"lab-wall0", "lab-floor"})
            lit = max(lit, rig.status.projector_lit if rig.status else 0)
            while handled < len(rig.nav_goals):
                g = rig.nav_goals[handled]
                handled += 1
                if g.cancel:
                    continue
                assert g.goal_id.startswith("explore-"), g.goal_id
                assert rig.status.state_name == "MAPPING", describe(rig.status)
                if stop:
                    rig.send(CH.COMMAND, command("stop"))
                    stopped_at = step
                    continue
                G = pose_matrix(g.pose)
                assert np.linalg.norm(G[:2, 3] - T_mb[:2, 3]) < 1e-6, "the first goals turn in place"
                T_mb, turned = G, True  # the robot turns there and sees the rest of the room
            if rig.alignments or (stop and stopped_at >= 0 and step > stopped_at + 30):
                break
        log = rig.log.read_text()
        assert lit == 0, "the projector lit while exploring"
        goals = [g for g in rig.nav_goals if not g.cancel]
        if not stop:
            assert goals and "NAV_GOAL explore-1 turn in place" in log, log
            a = rig.wait_alignment(1)
            assert a.coverage.ready == 1 and a.outcome == a.OUTCOME_ALIGNED, a.reason
            dist, _ = rs.transform_error(pose_matrix(a.T_bim_map), truth)
            assert dist < 0.05, dist
            assert "exploring ends (the coverage rule holds)" in log, log
            assert np.linalg.norm(pose_matrix(goals[0].pose)[:2, 3] - start[:2, 3]) < 1e-6
            print(f"explore: {len(goals)} goal(s) before the alignment (attempt {a.attempt})")
        else:
            assert len(goals) == 1 and any(g.cancel for g in rig.nav_goals), [(g.goal_id, g.cancel) for g in rig.nav_goals]
            assert "exploring ends (stop command)" in log, log
            assert not rig.alignments
        assert rig.terminate()[0] == 0


def _box_mesh(m: Any, room: rs.Room, boxes: list[tuple[float, ...]]) -> None:
    """Boxes (x0, y0, z0, x1, y1, z1) in `room`'s own frame into site-map message `m`'s mesh."""
    faces = ((0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3))
    verts, tris = [], []
    for x0, y0, z0, x1, y1, z1 in boxes:
        b = len(verts)
        verts += [room.to_bim(x1 if k & 1 else x0, y1 if k & 2 else y0, z1 if k & 4 else z0) for k in range(8)]
        tris += [(b + i, b + j, b + k) for i, j, k in faces]
    m.mesh.vertices, m.mesh.num_vertices = [tuple(float(c) for c in v) for v in verts], len(verts)
    m.mesh.triangles, m.mesh.num_triangles = tris, len(tris)
    m.mesh.triangle_element, m.mesh.num_triangle_element = [], 0


def scenario_disambiguates_or_stops(bin_dir: Path, work: Path) -> None:
    """Issue 12 point 4: an 8 x 5 m room whose only asymmetry is a 4 m glazed opening in its east
    end wall (wall 1). The rig's sweeps leave out the west wall (wall 3, as if hidden): the room's
    180-degree twin then explains them alike (it puts the seen east wall, opening and all, on the
    solid west wall), so the automatic attempts are ambiguous. Ray-cast under the two hypotheses,
    a viewpoint in the free space seen predicts the opening in different places: the daemon sends
    NAV_GOAL disambiguate-1 there, in MAPPING with the projector dark. Driven there (the rig then
    shows the west wall too), the next attempt claims the true pose. A second daemon gets COMMAND
    stop once its goal is out: the goal is cancelled, no other follows and nothing is claimed."""
    room = rs.Room(origin=(40.0, 12.0), yaw=0.7, prefix="gl", holes=[rs.Hole(1, 0.5, 4.0, 0.5, 2.0)])
    sm = rs.site_map([room])
    msg = rs.site_map_message(sm)
    t_w, L, W, H = 0.2, room.length, room.width, room.height
    _box_mesh(msg, room, [(-t_w, -t_w, -t_w, L + t_w, W + t_w, 0), (-t_w, -t_w, H, L + t_w, W + t_w, H + t_w),
                          (-t_w, -t_w, 0, L + t_w, 0, H), (-t_w, W, 0, L + t_w, W + t_w, H), (-t_w, 0, 0, 0, W, H),
                          # the east wall around its opening (y 0.5..4.5, z 0.5..2.5)
                          (L, 0, 0, L + t_w, 0.5, H), (L, 4.5, 0, L + t_w, W, H),
                          (L, 0.5, 0, L + t_w, 4.5, 0.5), (L, 0.5, 2.5, L + t_w, 4.5, H)])
    truth = random_T_bim_map(61, room.origin)
    T_map_bim = np.linalg.inv(truth)
    seen = {"gl-wall0", "gl-wall1", "gl-wall2", "gl-floor", "gl-ceiling"}
    conf_extra = ("align.auto = 1\nalign.auto_retry_s = 0.2\nalign.zone = site\ndisambiguate.enable = 1\n"
                  "disambiguate.settle_s = 0.5\n")
    for stop in (False, True):
        wdir = work / ("stop" if stop else "drive")
        wdir.mkdir()
        rig = AlignRig(bin_dir, setup(wdir, conf_extra), wdir / "log")
        rig.send(CH.SITE_MAP, msg)
        rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
        T_mb = T_map_bim @ rs.pose(*room.to_bim(3.0, 2.0, 0.0)[:2], room.floor_z, room.yaw + 0.3)
        t, seq, lit, handled, arrived, stopped_at = 1_000_000, 1, 0, 0, False, -1
        path: list[Any] = []  # poses still to walk through, within the odometry's speed limits
        for step in range(200):
            if path:
                T_mb = path.pop(0)
                arrived = not path
            T_mb, t, seq = _emulate_robot(rig, room, truth, T_mb, t, seq, 90 + step, None if arrived else seen)
            lit = max(lit, rig.status.projector_lit if rig.status else 0)
            while handled < len(rig.nav_goals):
                g = rig.nav_goals[handled]
                handled += 1
                if g.cancel:
                    continue
                assert g.goal_id.startswith("disambiguate-"), g.goal_id
                assert rig.status.state_name == "MAPPING", describe(rig.status)
                assert any(a.outcome == a.OUTCOME_AMBIGUOUS for a in rig.alignments), "a goal before any ambiguity"
                if stop:
                    rig.send(CH.COMMAND, command("stop"))
                    stopped_at = step
                    continue
                # The robot walks there (0.1 m, 0.1 rad per 0.1 s sweep) and then sees the west wall.
                G = pose_matrix(g.pose)
                yaw0, yaw1 = math.atan2(T_mb[1, 0], T_mb[0, 0]), math.atan2(G[1, 0], G[0, 0])
                dyaw = math.atan2(math.sin(yaw1 - yaw0), math.cos(yaw1 - yaw0))
                n = max(1, math.ceil(max(np.linalg.norm(G[:2, 3] - T_mb[:2, 3]) / 0.1, abs(dyaw) / 0.1)))
                path = [rs.pose(*(T_mb[:3, 3] + (G[:3, 3] - T_mb[:3, 3]) * (k / n)), yaw0 + dyaw * k / n)
                        for k in range(1, n + 1)]
            if any(a.accepted for a in rig.alignments) or (stop and stopped_at >= 0 and step > stopped_at + 30):
                break
        log = rig.log.read_text()
        assert lit == 0, "the projector lit while disambiguating"
        goals = [g for g in rig.nav_goals if not g.cancel]
        assert goals and "NAV_GOAL disambiguate-1 to map" in log, log
        if not stop:
            a = next(a for a in rig.alignments if a.accepted)
            assert a.outcome == a.OUTCOME_ALIGNED, a.reason
            dist, ang = rs.transform_error(pose_matrix(a.T_bim_map), truth)
            assert dist < 0.05 and ang < math.radians(1), (dist, ang)
            assert "disambiguation: aligned after 1 viewpoint(s)" in log, log
            print(f"disambiguate: goal {goals[0].goal_id}, aligned at attempt {a.attempt}, {dist * 1000:.1f} mm")
        else:
            assert len(goals) == 1 and any(g.cancel for g in rig.nav_goals), [(g.goal_id, g.cancel) for g in rig.nav_goals]
            assert "disambiguation ends (stop command)" in log, log
            assert not any(a.accepted for a in rig.alignments)
            assert rig.status.state_name == "MAPPING", describe(rig.status)
        assert rig.terminate()[0] == 0


def _glazed_room() -> tuple[rs.Room, Any]:
    """The room of scenario_disambiguates_or_stops (its only asymmetry a 4 m glazed opening in the
    east end wall) and its SITE_MAP message with the as-built mesh around the opening."""
    room = rs.Room(origin=(40.0, 12.0), yaw=0.7, prefix="gl", holes=[rs.Hole(1, 0.5, 4.0, 0.5, 2.0)])
    msg = rs.site_map_message(rs.site_map([room]))
    t_w, L, W, H = 0.2, room.length, room.width, room.height
    _box_mesh(msg, room, [(-t_w, -t_w, -t_w, L + t_w, W + t_w, 0), (-t_w, -t_w, H, L + t_w, W + t_w, H + t_w),
                          (-t_w, -t_w, 0, L + t_w, 0, H), (-t_w, W, 0, L + t_w, W + t_w, H), (-t_w, 0, 0, 0, W, H),
                          (L, 0, 0, L + t_w, 0.5, H), (L, 4.5, 0, L + t_w, W, H),
                          (L, 0.5, 0, L + t_w, 4.5, 0.5), (L, 0.5, 2.5, L + t_w, 4.5, H)])
    return room, msg


def scenario_claim_guard_standing_still(bin_dir: Path, work: Path) -> None:
    """Issue 12, the confident wrong claim: with disambiguation off (disambiguate.enable 0; the
    claim guard, align.claim_guard, on by default) the robot stands in the glazed room with its west wall hidden, and the
    automatic attempts are ambiguous between the truth and its 180-degree twin. Then the west wall
    shows while the robot still stands there (an occluder gone): the aligner would claim now, but
    the evidence comes from where the attempts were ambiguous, and the guard holds the claim back,
    naming the hypotheses in the log and STATUS last_error. Moved 1 m, the robot maps from a new
    viewpoint where the claim shows against the twin, and the next claim is accepted, right."""
    room, msg = _glazed_room()
    truth = random_T_bim_map(61, room.origin)
    T_map_bim = np.linalg.inv(truth)
    hidden = {"gl-wall0", "gl-wall1", "gl-wall2", "gl-floor", "gl-ceiling"}
    rig = AlignRig(bin_dir, setup(work, "align.auto = 1\nalign.auto_retry_s = 0.2\nalign.zone = site\n"
                                        "disambiguate.enable = 0\n"), work / "log")
    rig.send(CH.SITE_MAP, msg)
    rig.wait(lambda s: s.state_name == "MAPPING", what="MAPPING")
    T_mb = T_map_bim @ rs.pose(*room.to_bim(3.0, 2.0, 0.0)[:2], room.floor_z, room.yaw + 0.3)
    t, seq = 1_000_000, 1
    refused = ""
    for step in range(120):
        ambiguous = any(a.outcome == a.OUTCOME_AMBIGUOUS for a in rig.alignments)
        _, t, seq = _emulate_robot(rig, room, truth, T_mb, t, seq, 300 + step, None if ambiguous else hidden)
        assert not any(a.accepted for a in rig.alignments), "claimed standing where it was ambiguous"
        if "claim guard: the aligner's claim is not taken" in rig.log.read_text() and rig.status:
            refused = rig.status.last_error
            if "hypotheses remaining: #1" in refused:
                break
    log = rig.log.read_text()
    assert "claim guard: the aligner's claim is not taken: no viewpoint mapped from since the ambiguous attempt" in log, log
    assert "not claimed after ambiguity" in refused and "hypotheses remaining: #1" in refused and "#2" in refused, refused
    assert not rig.nav_goals, "the robot was driven with disambiguate.enable 0"
    # 1 m along the room (0.1 m per sweep, as a robot moves): a new viewpoint, and the claim stands.
    for k in range(1, 11):
        T_k = T_mb @ rs.pose(0.1 * k, 0.0, 0.0, 0.0)
        _, t, seq = _emulate_robot(rig, room, truth, T_k, t, seq, 500 + k, None)
    for k in range(60):
        if any(a.accepted for a in rig.alignments):
            break
        _, t, seq = _emulate_robot(rig, room, truth, T_k, t, seq, 600 + k, None)
    a = next((a for a in rig.alignments if a.accepted), None)
    assert a is not None, rig.log.read_text()[-3000:]
    dist, ang = rs.transform_error(pose_matrix(a.T_bim_map), truth)
    assert dist < 0.05 and ang < math.radians(1), (dist, ang)
    print(f"claim guard: held back standing still; aligned after 1 m at attempt {a.attempt}, {dist * 1000:.1f} mm")
    rc = rig.terminate()[0]
    assert rc == 0, (rc, rig.log.read_text()[-2000:])
