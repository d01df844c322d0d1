# SPDX-License-Identifier: Apache-2.0
"""The simulator: simcore bindings, LiDAR profile mirror, scoring, the perfect-projector check,
scenario validation and a run over real LCM in a private network namespace."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import bimproj
import numpy as np
import pytest
import yaml
from bimproj import msgs, simcore, transform
from conftest import SLOWDOWN, shipped_scenarios

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "sim"))

from bimproj.planning import labmodel  # noqa: E402
from bimproj_sim import ifcworld, raster, report, runner, scenario, scoring, world  # noqa: E402
from bimproj_sim.robot import FloorProbe, OccupancyGrid, Robot  # noqa: E402

LAB_DATE = labmodel.LabParams().task_date


def box(lo: list[float], hi: list[float]) -> tuple[np.ndarray, np.ndarray]:
    return world.box_mesh(lo, hi)


@pytest.fixture(scope="module")
def lab_ifc(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, labmodel.LabTruth]:
    """The planner's generated lab (IFC4) and its analytic truth; tessellated once into a private cache."""
    d = tmp_path_factory.mktemp("lab")
    _, truth = labmodel.generate_lab(d / "lab.ifc")
    return d / "lab.ifc", d / "cache", truth


@pytest.fixture()
def lab(lab_ifc: tuple[Path, Path, labmodel.LabTruth]) -> world.World:
    """A fresh sim world of the IFC lab, laying out the task of its date (sockets and grille)."""
    return ifcworld.from_ifc(lab_ifc[0], "lab", lab_ifc[1], LAB_DATE)


# ----------------------------------------------------------------------------- simcore


def test_raycaster_exact_hits_float32_and_float64() -> None:
    v, t = box([1, -1, -1], [3, 1, 1])
    rc = simcore.Raycaster(v, t, np.full(len(t), 4))
    d = np.array([[1, 0, 0], [1, 0.3, -0.4], [-1, 0, 0], [2, 0, 0]], dtype=np.float64)
    h = rc.cast([0, 0, 0], d)
    assert h.t[0] == 1.0 and h.element[0] == 4 and np.allclose(h.normal[0], [-1, 0, 0])
    assert h.t[1] == pytest.approx(math.sqrt(1 + 0.09 + 0.16), abs=1e-12)
    assert not h.hit[2] and h.triangle[2] == simcore.NO_ELEMENT and np.all(h.normal[2] == 0)
    assert h.t[3] == 1.0  # direction need not be unit
    h32 = rc.cast([0, 0, 0], d.astype(np.float32))
    assert np.allclose(h32.t[h32.hit], h.t[h.hit], atol=1e-6)
    # t gates and the brute-force reference agree.
    assert rc.cast([0, 0, 0], d[:1], t_min=1.5).t[0] == pytest.approx(3.0)
    rc.set_brute_force(True)
    hb = rc.cast([0, 0, 0], d)
    assert np.array_equal(hb.t, h.t) and np.array_equal(hb.triangle, h.triangle)
    assert rc.stats()["triangles"] == 12


def test_raycaster_errors_have_exact_types() -> None:
    v, t = box([1, -1, -1], [3, 1, 1])
    rc = simcore.Raycaster(v, t)
    with pytest.raises(bimproj.InvalidArgumentError, match="direction 1 is zero"):
        rc.cast([0, 0, 0], [[1, 0, 0], [0, 0, 0]])
    with pytest.raises(bimproj.NotFiniteError):
        rc.cast([0, 0, 0], [[np.nan, 0, 0]])
    with pytest.raises(bimproj.NotFiniteError):
        rc.cast([np.inf, 0, 0], [[1, 0, 0]])
    with pytest.raises(bimproj.OutOfRangeError):
        rc.cast([0, 0, 0], [[1, 0, 0]], t_min=-1.0)
    with pytest.raises(bimproj.OutOfRangeError):
        simcore.Raycaster(v, np.array([[0, 1, 99]]))
    with pytest.raises(bimproj.GeometryError):
        simcore.Raycaster(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]), [[0, 1, 2]])
    with pytest.raises(bimproj.InvalidArgumentError):
        simcore.Raycaster(v, np.zeros((0, 3)))
    with pytest.raises(bimproj.StateError, match="no mesh"):
        simcore.Raycaster.from_site_map(bimproj.SiteMap())


def test_line_of_sight_segments() -> None:
    v, t = box([1, -1, -1], [3, 1, 1])
    rc = simcore.Raycaster(v, t)
    blocked = rc.segments_blocked([[0, 0, 0], [0, 0, 0], [0, 2, 0]], [[5, 0, 0], [1, 0, 0], [5, 2, 0]])
    assert blocked.tolist() == [True, False, False]  # the second ends on the face: not blocked by it


def test_raycaster_from_site_map_reports_site_map_elements(lab: world.World, lab_ifc) -> None:
    truth = lab_ifc[2]
    v, t, te, guids = lab.mesh_arrays()
    lab.site_map.set_mesh(v, t, te, guids)
    rc = simcore.Raycaster.from_site_map(lab.site_map)
    h = rc.cast([4, 3, 1.5], [[1, 0, 0], [0, 0, 1]])
    mesh = lab.site_map.mesh()
    assert mesh.element_guids[h.element[0]] == truth.walls["east"][0] and h.t[0] == pytest.approx(2.0)
    assert mesh.element_guids[h.element[1]] == truth.ceiling[0] and h.t[1] == pytest.approx(1.5)


def test_ifc_lab_world_hits_the_analytic_lab_truth(lab: world.World, lab_ifc) -> None:
    """The world built through the planner's IFC import puts every wall, the floor and the ceiling
    where LabTruth says: rays to the inner faces hit at the analytic distance, and a noise-free
    OS1-64 sweep puts every return of those elements on the analytic plane (to 1 mm)."""
    truth = lab_ifc[2]
    v, t, te, guids = lab.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    o = np.array([3.1, 2.4, 1.3])
    for key, (guid, _, pl) in truth.walls.items():
        # Three points on the inner face away from the door (south) and window (west) openings.
        for a, z in ((0.5, 0.5), (-0.3, 2.5), (0.9, 1.0)):
            target = o - (pl.normal @ o - pl.offset) * pl.normal + a * np.cross(pl.normal, [0, 0, 1])
            target[2] = z
            d = target - o
            h = rc.cast(o, [d])
            assert guids[h.element[0]] == guid, key
            assert h.t[0] == pytest.approx(np.linalg.norm(d), abs=1e-9), key
            assert abs(np.asarray(h.normal[0]) @ pl.normal) == pytest.approx(1.0)
    for guid, pl in (truth.floor[0], truth.floor[2]), (truth.ceiling[0], truth.ceiling[2]):
        h = rc.cast(o, [[0.3, 0.2, pl.normal[2] * -1.0]])
        assert guids[h.element[0]] == guid and h.t[0] * math.sqrt(1 / 1.13) == pytest.approx(abs(pl.offset - o[2] * pl.normal[2]), abs=1e-9)
    T = transform.from_xyz_rpy(o, [0, 0, 0.4])
    scan = simcore.Lidar("os1-64", range_noise_m=0.0).scan(rc, T, seed=2)
    p_bim = scan.points.astype(float) @ T[:3, :3].T + T[:3, 3]
    el = np.array([guids[k] for k in scan.element])
    planes = {truth.walls["north"][0]: truth.walls["north"][2], truth.walls["east"][0]: truth.walls["east"][2],
              truth.floor[0]: truth.floor[2]}  # (+-22.5 deg from 1.3 m: the ceiling is out of view)
    for guid, pl in planes.items():
        sel = el == guid
        assert sel.sum() > 1000, guid
        # float32 points in the lidar frame: ~1e-6 relative, so 1 mm is generous but meaningful
        assert np.abs(p_bim[sel] @ pl.normal - pl.offset).max() < 1e-3, guid
    # The layout objects are not built yet and windows are glass: neither returns anything.
    assert not ({o.guid for o in truth.objects} | {truth.window[0]}) & set(el.tolist())


def test_lidar_profiles_match_config_files() -> None:
    for f in sorted((ROOT / "config" / "lidar").glob("*.yaml")):
        cfg = yaml.safe_load(f.read_text())
        li = simcore.Lidar(cfg["name"])
        info = li.info()
        assert info["beams"] == cfg["beams"] and info["columns"] == cfg["default_columns"]
        assert info["rate_hz"] == cfg["default_rate_hz"]
        e = np.degrees(li.elevations())
        half = cfg["vertical_fov_deg"] / 2
        assert np.allclose(e, np.linspace(-half, half, cfg["beams"]), atol=1e-9)
        for cols in cfg["columns"]:
            assert simcore.Lidar(cfg["name"], columns=cols).info()["max_points"] == cols * cfg["beams"]
    with pytest.raises(bimproj.NotFoundError):
        simcore.Lidar("hdl-64")
    with pytest.raises(bimproj.OutOfRangeError):
        simcore.Lidar("os1-32", range_noise_m=-0.01)
    with pytest.raises(bimproj.OutOfRangeError):
        simcore.Lidar("os1-32", dropout=1.5)


def test_lidar_noise_sigma_through_the_bindings(lab: world.World) -> None:
    v, t, te, _ = lab.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    T = transform.from_xyz_rpy([3, 3, 0.5], [0, 0, 0.3])
    clean = simcore.Lidar("os1-64", range_noise_m=0.0).scan(rc, T, seed=1)
    noisy = simcore.Lidar("os1-64", range_noise_m=0.03).scan(rc, T, seed=1)
    assert len(clean.range) == len(noisy.range)  # no dropouts: the same rays return (the window lets some out)
    err = noisy.range.astype(float) - clean.range
    assert abs(err.std() - 0.03) < 0.03 * 0.03 and abs(err.mean()) < 4 * 0.03 / math.sqrt(len(err))


def test_odometry_drift_through_the_bindings() -> None:
    odo = simcore.Odometry(np.eye(4), scale_error=0.05, yaw_drift_per_m=0.0)
    T = odo.update(np.eye(4), transform.from_xyz_rpy([2, 0, 0], [0, 0, 0]))
    assert T[0, 3] == pytest.approx(2.1) and odo.distance_m == pytest.approx(2.0)
    with pytest.raises(bimproj.BimprojError):
        simcore.Odometry(np.eye(4), scale_error=0.9)


# ----------------------------------------------------------------------------- scoring


def test_polygon_iou_of_known_polygons() -> None:
    a = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    assert scoring.polygon_iou(a, a + [0.5, 0]) == pytest.approx(1 / 3, abs=2e-3)
    assert scoring.polygon_iou(a, a) == pytest.approx(1.0)
    assert scoring.polygon_iou(a, a + [2, 0]) == 0.0
    tri = np.array([[0, 0], [1, 0], [0, 1.0]])
    assert scoring.polygon_iou(a, tri) == pytest.approx(0.5, abs=2e-3)
    assert scoring.polygon_area(a) == 1.0


def _inner(w: world.World, guid: str):
    """The site-map surface of element ``guid`` that faces into the room."""
    return next(s for s in w.site_map if s.guid == guid and np.allclose(s.normal, w.inward[guid]))


def test_table1_metrics_of_a_known_transform(lab: world.World, lab_ifc) -> None:
    truth = lab_ifc[2]
    T_true = transform.from_xyz_rpy([10, -4, 0.3], [0, 0, 1.0])
    # Planes as the daemon would see them: BIM surfaces expressed in its map frame.
    srf = [_inner(lab, g) for g in (truth.walls["east"][0], truth.walls["north"][0], truth.floor[0])]
    Tmb = np.linalg.inv(T_true)
    planes = [scoring.Plane(Tmb[:3, :3] @ s.normal, Tmb[:3, :3] @ s.vertices[:4].mean(0) + Tmb[:3, 3]) for s in srf]
    bim = [(s.normal, s.offset) for s in srf]
    # The estimate is off by 5 cm along bim x: only the east wall (normal -x) shows it.
    T_est = transform.from_xyz_rpy([0.05, 0, 0], [0, 0, 0]) @ T_true
    m = scoring.table1(planes, [(0, 0), (1, 1), (2, 2)], bim, T_est, T_true)
    assert m.detected == 3 and m.matched == 3 and m.ratio == 1.0
    assert m.fit.dist_max_m == pytest.approx(0.05, abs=1e-9) and m.fit.dist_mean_m == pytest.approx(0.05 / 3, abs=1e-9)
    assert m.fit.dist_rmse_m == pytest.approx(math.sqrt(0.05**2 / 3), abs=1e-9)
    assert m.fit.normal_max_deg == pytest.approx(0.0, abs=1e-6)
    assert scoring.pose_error(T_est, T_true).pose_err_m == pytest.approx(0.05)
    # A 2 degree yaw error tilts both walls' normals by 2 degrees, the floor's not at all.
    T_est = T_true @ transform.from_xyz_rpy([0, 0, 0], [0, 0, math.radians(2)])
    m = scoring.table1(planes, [(0, 0), (1, 1), (2, 2)], bim, T_est, T_true)
    assert m.fit.normal_max_deg == pytest.approx(2.0, abs=1e-6)
    assert m.fit.normal_mean_deg == pytest.approx(4.0 / 3, abs=1e-6)
    assert scoring.pose_error(T_est, T_true).yaw_err_deg == pytest.approx(2.0)
    # A wrong match (east wall planes paired with the north wall) is not counted as matched.
    m = scoring.table1(planes, [(0, 1), (1, 1)], bim, T_true, T_true)
    assert m.matched == 1 and m.ratio == pytest.approx(1 / 3)


def _alignment_msg(planes_map: list[tuple[np.ndarray, np.ndarray, int]], matches: list[tuple[int, int, str]],
                   T_bim_map_est: np.ndarray, accepted: int = 1):
    """An alignment_t as bimprojd would publish it (encoded and decoded: the real wire type)."""
    M = msgs.TYPES
    a = M["alignment_t"]()
    a.utime, a.attempt, a.outcome, a.accepted, a.has_best = 5, 1, a.OUTCOME_ALIGNED, accepted, 1
    t, q = transform.to_quaternion(T_bim_map_est)
    a.T_bim_map.position, a.T_bim_map.orientation = list(t), list(q)
    for ring, n, label in planes_map:
        p = M["map_plane_t"]()
        p.centroid, p.normal, p.offset = list(ring.mean(0)), list(n), float(n @ ring.mean(0))
        p.label, p.orientation = label, p.ORIENTATION_HORIZONTAL if abs(n[2]) > 0.9 else p.ORIENTATION_VERTICAL
        p.num_hull, p.hull = len(ring), ring.tolist()
        a.planes.append(p)
    a.num_planes = len(a.planes)
    for i, j, g in matches:
        m = M["plane_match_t"]()
        m.plane_index, m.surface_index, m.surface_guid = i, j, g
        a.matches.append(m)
    a.num_matches = len(a.matches)
    a.planes_detected, a.planes_matched = len(planes_map), len(matches)
    return M["alignment_t"].decode(a.encode())


def test_alignment_message_scored_against_the_truth(lab: world.World, lab_ifc) -> None:
    """Table 1 from an ALIGNMENT: map planes put into bim by the TRUE T_bim_map against the as-built
    surfaces; a wrong match is counted wrong and shows in the distances; est_* use the estimate."""
    truth = lab_ifc[2]
    north = truth.walls["north"][0]
    world.apply_deviations(lab, [{"type": "wall_moved", "guid": north, "offset_m": 0.04}], np.random.default_rng(0))
    T_true = transform.from_xyz_rpy([7, -3, 0.2], [0, 0, 2.0])
    Tmb = np.linalg.inv(T_true)
    srf = {k: _inner(lab, truth.walls[k][0]) for k in ("north", "east", "south", "west")}
    srf["floor"] = _inner(lab, truth.floor[0])
    idx = {k: next(i for i, x in enumerate(lab.site_map) if x.guid == s.guid and np.allclose(x.normal, s.normal))
           for k, s in srf.items()}
    order = ["north", "east", "floor", "south", "west"]
    planes = []
    for k in order:  # what the LiDAR saw: the as-built faces, in the map frame
        ring = scoring._outer(srf[k]) + lab.true_offsets.get(srf[k].guid, np.zeros(3))
        planes.append((ring @ Tmb[:3, :3].T + Tmb[:3, 3], Tmb[:3, :3] @ srf[k].normal, 2 if k == "floor" else 1))
    matches = [(0, idx["north"], srf["north"].guid), (1, idx["east"], srf["east"].guid),
               (2, idx["floor"], srf["floor"].guid), (3, idx["west"], srf["west"].guid)]  # the last one is wrong
    T_est = transform.from_xyz_rpy([0, 0.03, 0], [0, 0, 0]) @ T_true
    a = scoring.alignment_from_msg(_alignment_msg(planes, matches, T_est))
    r = scoring.score_alignment(a.T_bim_map, a.planes, a.matches, lab.site_map, lab.true_plane, T_true)
    assert r.table1.detected == 5 and r.table1.matched == 3 and r.matched_wrong == 1 and r.matched_claimed == 4
    assert r.table1.ratio == pytest.approx(0.6) and r.matchable == 5
    # True residuals: 0 for the right matches (the moved wall is measured where it really is); the south
    # wall plane paired with the west wall (x = 0) is off by its centroid's x.
    x_south = float(scoring._outer(srf["south"]).mean(0)[0])
    assert x_south > 1.0
    fit = r.table1.fit
    assert fit.dist_max_m == pytest.approx(x_south, abs=1e-6) and fit.dist_mean_m == pytest.approx(x_south / 4, abs=1e-6)
    assert fit.normal_max_deg == pytest.approx(90.0, abs=1e-4) and fit.normal_mean_deg == pytest.approx(22.5, abs=1e-4)
    est = {m.match.surface_guid: m.est_dist_m for m in r.matches}
    # Estimate 3 cm north against the designed wall 4 cm further north: 1 cm.
    assert est[north] == pytest.approx(0.01, abs=1e-6) and est[truth.walls["east"][0]] == pytest.approx(0.0, abs=1e-6)
    assert r.pose is not None
    assert r.pose.pose_err_m == pytest.approx(0.03, abs=1e-9) and r.pose.yaw_err_deg == pytest.approx(0.0, abs=1e-6)
    assert r.map_centre_err_m == pytest.approx(0.03, abs=1e-9)  # a pure translation: the same everywhere
    # A yaw error about the map origin: T_bim_map's translation is exact, the mapped room is not.
    T_yaw = T_true @ transform.from_xyz_rpy([0, 0, 0], [0, 0, 0.01])
    a3 = scoring.alignment_from_msg(_alignment_msg(planes, matches, T_yaw))
    r3 = scoring.score_alignment(a3.T_bim_map, a3.planes, a3.matches, lab.site_map, lab.true_plane, T_true)
    c = np.mean([pl[0].mean(0) for pl in planes], axis=0)  # the plane centroids, as the message carries them
    assert r3.pose is not None and r3.pose.pose_err_m == pytest.approx(0.0, abs=1e-9)
    assert r3.map_centre_err_m == pytest.approx(2 * math.sin(0.005) * np.linalg.norm(c[:2]), rel=1e-3)
    # Indices into another site map: the surface is found by GUID (the face the estimate fits).
    bad = [(i, 999, g) for i, _, g in matches]
    a2 = scoring.alignment_from_msg(_alignment_msg(planes, bad, T_est))
    r2 = scoring.score_alignment(a2.T_bim_map, a2.planes, a2.matches, lab.site_map, lab.true_plane, T_true)
    assert r2.table1.matched == 3 and r2.table1.fit.dist_max_m == pytest.approx(x_south, abs=1e-6)


def test_fig3_picture_of_slam_planes_over_bim(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    from bimproj_sim import report
    from PIL import Image

    truth = lab_ifc[2]
    s = _inner(lab, truth.walls["east"][0])
    ring = scoring._outer(s)
    a = scoring.alignment_from_msg(_alignment_msg([(ring, s.normal, 1)], [(0, 0, s.guid)], np.eye(4)))
    r = scoring.score_alignment(a.T_bim_map, a.planes, a.matches, lab.site_map, lab.true_plane, np.eye(4))
    report.slam_planes(tmp_path / "a.png", lab.site_map, a, r)
    im = np.asarray(Image.open(tmp_path / "a.png").convert("RGB")).astype(int)
    green = (im[..., 1] > 150) & (im[..., 0] < 50) & (im[..., 2] < 50)
    assert green.sum() > 100  # the matched east wall plane, drawn over the east wall
    ys, xs = np.nonzero(green)
    assert xs.max() - xs.min() < 25 and ys.max() - ys.min() > 300  # a vertical segment 5 m long at 100 px/m


# ----------------------------------------------------------------------------- perfect projector

KP = np.array([[1100.0, 0, 639.5], [0, 1100.0, 359.5], [0, 0, 1]])
KC = np.array([[920.0, 0, 319.5], [0, 920.0, 239.5], [0, 0, 1]])  # D435 1280x720 focal, cropped to 640x480
T_PROJ_CAM = transform.from_xyz_rpy([0.06, 0, 0], [0, 0, 0])


def _T_base_proj(tilt_up_deg: float) -> np.ndarray:
    return transform.from_xyz_rpy([0.15, 0, 0.55], np.radians([-90 + tilt_up_deg, 0, -90]))


def _view(rc: simcore.Raycaster, T_bim_base: np.ndarray, T_bp_render: np.ndarray, T_base_proj: np.ndarray,
          items: list[world.Item]):
    img = raster.render_outlines([i.outline for i in items], T_bp_render, KP, (1280, 720))
    lm = simcore.LightModel(projector_size=(1280, 720), projector_K=KP, camera_size=(640, 480), camera_K=KC,
                            T_projector_camera=T_PROJ_CAM, supersample=3)
    T_bp = T_bim_base @ T_base_proj
    view = lm.render(rc, T_bp, img)
    return view, T_bp @ T_PROJ_CAM


# Sockets low on the north wall (head 5 deg down), the grille high on the east wall (30 deg up).
@pytest.mark.parametrize("stand,wall,tilt", [((2.5, 2.5, math.pi / 2), "north", -5.0), ((3.5, 2.5, 0.0), "east", 30.0)])
def test_perfect_projector_scores_iou_99_for_every_object(lab: world.World, lab_ifc, stand, wall: str, tilt: float) -> None:
    """On the IFC-built lab: a frame rendered from the TRUE pose scores IoU >= 99 % for every object."""
    v, t, te, _ = lab.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    items = [i for i in lab.items if i.base_guid == lab_ifc[2].walls[wall][0]]
    assert len(items) == (2 if wall == "north" else 1)
    T_bim_base = transform.from_xyz_rpy([stand[0], stand[1], 0], [0, 0, stand[2]])
    Tbp = _T_base_proj(tilt)
    view, T_wc = _view(rc, T_bim_base, T_bim_base @ Tbp, Tbp, items)
    for it in items:
        s = scoring.score_projection(view.image, T_wc, KC, rc, lab.true_outline(it), it.normal)
        assert s.visible_fraction == 1.0, it.guid
        assert s.iou >= 0.99, (it.guid, s)
        assert s.max_outline_err_mm < 3.0, (it.guid, s)


def test_ifc_items_are_the_true_outlines_on_their_walls(lab: world.World, lab_ifc) -> None:
    truth = lab_ifc[2]
    assert sorted(i.guid for i in lab.items) == sorted(o.guid for o in truth.objects)
    for it in lab.items:
        obj = next(o for o in truth.objects if o.guid == it.guid)
        assert it.base_guid == obj.wall_guid and np.allclose(it.normal, obj.base_plane.normal)
        assert np.abs(it.outline @ obj.base_plane.normal - obj.base_plane.offset).max() < 1e-9
        lo, hi = it.outline.min(0), it.outline.max(0)  # the box's back face, exactly
        flat = np.abs(obj.base_plane.normal) > 0.5
        assert np.allclose(lo[~flat], obj.box.min[~flat]) and np.allclose(hi[~flat], obj.box.max[~flat])


def test_scorer_sees_a_projector_pose_error(lab: world.World, lab_ifc) -> None:
    """The same frame rendered from a pose 1 cm off along the wall: the scorer must see ~1 cm."""
    v, t, te, _ = lab.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    items = [i for i in lab.items if i.base_guid == lab_ifc[2].walls["north"][0]]
    T_bim_base = transform.from_xyz_rpy([2.5, 2.5, 0], [0, 0, math.pi / 2])
    Tbp = _T_base_proj(-5.0)
    T_wrong = transform.from_xyz_rpy([0.01, 0, 0], [0, 0, 0]) @ T_bim_base @ Tbp
    view, T_wc = _view(rc, T_bim_base, T_wrong, Tbp, items)
    for it in items:
        s = scoring.score_projection(view.image, T_wc, KC, rc, lab.true_outline(it), it.normal)
        # 86 mm square shifted 10 mm: IoU = 76/96.
        assert s.iou == pytest.approx(76 / 96, abs=0.02), s
        assert 8.0 < s.max_outline_err_mm < 13.0, s


# The sim camera's default lens (scenario.py), for the camera's distortion.
CAM_DIST = scenario.DEFAULT_CAMERA_DISTORTION
# Scoring floor of the renderer's strokes from the true pose (measured 99.3-99.9 % and 0.3-0.5 mm).
SCORE_FLOOR_IOU, SCORE_FLOOR_MM = 0.985, 1.0


def _stroked_view(rc: simcore.Raycaster, T_bim_base: np.ndarray, T_bp_render: np.ndarray, T_base_proj: np.ndarray,
                  items: list[world.Item], camera_distortion: np.ndarray | None = None):
    """bimprojd's way of drawing (its renderer: 8 mm outlines, a 10 cm centre cross that sticks out of
    a socket), filmed by the head camera (with its lens, when given)."""
    from bimproj.render import Renderer

    r = Renderer(1280, 720, KP)
    r.set_line_width_mm(8.0)
    for k, it in enumerate(items):
        r.add_outline(k, it.normal, it.outline)
        r.add_mark(k, "cross", it.outline.mean(0), np.cross([0.0, 0.0, 1.0], it.normal), it.normal, 0.10)
    img = r.render(T_bp_render)
    lm = simcore.LightModel(projector_size=(1280, 720), projector_K=KP, camera_size=(640, 480), camera_K=KC,
                            camera_distortion=camera_distortion, T_projector_camera=T_PROJ_CAM, supersample=3)
    T_bp = T_bim_base @ T_base_proj
    return lm.render(rc, T_bp, img), T_bp @ T_PROJ_CAM


@pytest.mark.parametrize("stand,wall,tilt", [((2.5, 2.5, math.pi / 2), "north", -5.0), ((3.5, 2.5, 0.0), "east", 30.0)])
def test_daemon_strokes_from_the_true_pose_score_at_their_centre_lines(lab: world.World, lab_ifc, stand, wall: str,
                                                                       tilt: float) -> None:
    """The renderer's real strokes from the TRUE pose, filmed through a distorted camera lens: the
    scorer finds every outline's centre line (the scoring floor of a whole-loop run)."""
    v, t, te, _ = lab.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    items = [i for i in lab.items if i.base_guid == lab_ifc[2].walls[wall][0]]
    T_bim_base = transform.from_xyz_rpy([stand[0], stand[1], 0], [0, 0, stand[2]])
    Tbp = _T_base_proj(tilt)
    view, T_wc = _stroked_view(rc, T_bim_base, T_bim_base @ Tbp, Tbp, items, CAM_DIST)
    for it in items:
        s = scoring.score_projection(view.image, T_wc, KC, rc, lab.true_outline(it), it.normal,
                                     camera_distortion=CAM_DIST)
        assert s.visible_fraction == 1.0, it.guid
        assert s.iou >= SCORE_FLOOR_IOU, (it.guid, s)
        assert s.max_outline_err_mm < SCORE_FLOOR_MM, (it.guid, s)
        # The same image read as if the camera were an ideal pinhole: the lens is really in it.
        s0 = scoring.score_projection(view.image, T_wc, KC, rc, lab.true_outline(it), it.normal)
        assert s0.max_outline_err_mm is None or s0.max_outline_err_mm > s.max_outline_err_mm + 1.0, (it.guid, s, s0)


def test_scorer_sees_a_pose_error_of_stroked_outlines(lab: world.World, lab_ifc) -> None:
    """Strokes rendered from a pose 1 cm off along the wall: the centre lines are measured 1 cm off."""
    v, t, te, _ = lab.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    items = [i for i in lab.items if i.base_guid == lab_ifc[2].walls["north"][0]]
    T_bim_base = transform.from_xyz_rpy([2.5, 2.5, 0], [0, 0, math.pi / 2])
    Tbp = _T_base_proj(-5.0)
    T_wrong = transform.from_xyz_rpy([0.01, 0, 0], [0, 0, 0]) @ T_bim_base @ Tbp
    view, T_wc = _stroked_view(rc, T_bim_base, T_wrong, Tbp, items)
    for it in items:
        s = scoring.score_projection(view.image, T_wc, KC, rc, lab.true_outline(it), it.normal)
        assert s.iou == pytest.approx(76 / 96, abs=0.01), s  # 86 mm square shifted 10 mm
        assert 9.0 < s.max_outline_err_mm < 11.0, s


# ----------------------------------------------------------------------------- world, robot


def test_walls_jitter_moves_every_wall_and_a_few_far(lab: world.World) -> None:
    """As built, no wall is where it was drawn: each moves along its normal by up to few_cm_m,
    large_count of them by large_m; the design (site map) is untouched; the same seed, the same
    building."""
    from bimproj import Label

    before = [(s.guid, s.offset) for s in lab.site_map]
    walls = {s.guid for s in lab.site_map if s.label == Label.WALL}
    dev = {"type": "walls_jitter", "few_cm_m": 0.02, "large_count": 1, "large_m": [0.05, 0.10]}
    world.apply_deviations(lab, [dev], np.random.default_rng(4))
    assert [(s.guid, s.offset) for s in lab.site_map] == before
    offs = lab.deviations[-1]["offsets_m"]
    assert set(offs) == walls and len(walls) == 4
    mags = sorted(abs(v) for v in offs.values())
    assert all(m <= 0.02 for m in mags[:-1]) and 0.05 <= mags[-1] <= 0.10, offs
    assert {math.copysign(1, v) for v in offs.values()} == {-1.0, 1.0} or len(walls) < 3  # both ways
    for g, v in offs.items():
        n = lab.inward[g]
        assert np.allclose(lab.true_offsets[g], n * v, atol=1e-4)
        e = lab.elements[lab.element_index(g)]
        assert e.vertices is not None
    again = ifcworld.from_ifc(lab.model_path, "lab", None, LAB_DATE)
    world.apply_deviations(again, [dev], np.random.default_rng(4))
    assert again.deviations[-1]["offsets_m"] == offs


def test_mirrored_house_units_are_each_others_mirror_image(tmp_path: Path) -> None:
    """rooms.HOUSES["mirrored"]: two units, one the reflection of the other across the party wall,
    each with its IfcSpace; only the east unit's objects are in the day's task."""
    from bimproj.planning.ifcmodel import load_model
    from bimproj.planning.schedule import read_schedule
    from bimproj_sim import rooms

    path = tmp_path / "house.ifc"
    rooms.write("mirrored", path)
    m = load_model(path)
    spaces = sorted(str(s.Name) for s in m.file.by_type("IfcSpace"))
    assert spaces == ["Unit unit-e", "Unit unit-w"]
    assert all(s.Decomposes[0].RelatingObject.is_a("IfcBuildingStorey") for s in m.file.by_type("IfcSpace"))
    axis = (6.0 + 6.4) / 2  # the party wall's middle
    def xs(cls: str) -> list[tuple[float, float]]:
        return sorted((round(float(e.bounds[0][0]), 3), round(float(e.bounds[1][0]), 3)) for e in m if e.ifc_class == cls)
    for cls in ("IfcDoor", "IfcWindow", "IfcWall", "IfcOutlet", "IfcAirTerminal"):
        spans = xs(cls)
        mirrored = sorted((round(2 * axis - hi, 3), round(2 * axis - lo, 3)) for lo, hi in spans)
        assert spans == mirrored, (cls, spans)
    sel = read_schedule(m.file).select(rooms.TASK_DATE)
    assert len(sel.products) == 2 and all(m.element(p.guid).bounds[0][0] >= 6.4 - 1e-9 for p in sel.products)


def test_deviations_on_the_ifc_lab_change_only_the_as_built_mesh(lab: world.World, lab_ifc) -> None:
    truth = lab_ifc[2]
    before = [(s.guid, s.offset) for s in lab.site_map]
    devs = [{"type": "wall_moved", "role": "wall-north", "offset_m": 0.05}, {"type": "clutter", "count": 3},
            {"type": "door", "role": "door", "state": "open"}, {"type": "wall_missing", "name": "Wall west"}]
    for d in devs:
        if "type" in d and d["type"] != "clutter":
            d["guid"] = ifcworld.resolve(lab, d, "test")
    assert devs[0]["guid"] == truth.walls["north"][0] and devs[3]["guid"] == truth.walls["west"][0]
    v0, t0, te0, g0 = lab.mesh_arrays()
    rc0 = simcore.Raycaster(v0, t0, te0)
    world.apply_deviations(lab, devs, np.random.default_rng(0), keep_clear=[np.array([3.0, 2.5])])
    assert [(s.guid, s.offset) for s in lab.site_map] == before  # the site map (the design) is untouched
    v, t, te, guids = lab.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    o = np.array([3.0, 2.5, 1.5])
    # Moved wall: the north wall came 5 cm into the room; so did its outlines and its true plane.
    assert rc0.cast(o, [[0, 1, 0]]).t[0] == pytest.approx(2.5)
    assert rc.cast(o, [[0, 1, 0]]).t[0] == pytest.approx(2.45)
    sock = next(i for i in lab.items if i.base_guid == truth.walls["north"][0])
    assert np.allclose(lab.true_outline(sock)[:, 1], 4.95)
    n, d = lab.true_plane(_inner(lab, truth.walls["north"][0]))
    assert n @ np.array([1.0, 4.95, 1.0]) == pytest.approx(d)
    # Missing wall: nothing left to hit westwards (before: the west wall at 3 m).
    low = np.array([3.0, 2.5, 0.5])  # below the window's sill
    west = rc.cast(low, [[-1, 0, 0], [-1, 0.2, 0], [-1, -0.3, 0.1]])
    assert rc0.cast(low, [[-1, 0, 0]]).t[0] == pytest.approx(3.0)
    assert not west.hit.any() and truth.walls["west"][0] not in guids
    # Open door: the ray through the doorway leaves the room (before: the leaf at y = -0.08).
    door = np.array([1.45, 1.0, 1.0])
    assert guids0_hit(rc0, g0, door) == truth.door[0]
    assert not rc.cast(door, [[0, -1, 0]]).hit[0] and truth.door[0] not in guids
    assert sum(g.startswith("clutter") for g in guids) == 3


def guids0_hit(rc: simcore.Raycaster, guids: list[str], o: np.ndarray) -> str:
    h = rc.cast(o, [[0, -1, 0]])
    assert h.hit[0]
    return guids[h.element[0]]


def test_robot_paths_around_obstacles_and_stops_within_error(lab: world.World) -> None:
    world.apply_deviations(lab, [{"type": "clutter", "boxes": [{"center": [3.0, 2.5], "size": [1.0, 1.6, 1.0]}]}],
                           np.random.default_rng(0))
    v, t, _, _ = lab.mesh_arrays()
    grid = OccupancyGrid(v, t, 0.0, 0.35)
    rob = Robot(1.2, 2.5, 0.0, 0.6, math.radians(60), 0.10, math.radians(3), 0, 0, 1, np.random.default_rng(1))
    odo = simcore.Odometry(transform.from_xyz_rpy([1.2, 2.5, 0], [0, 0, 0]), 0.0, 0.0)
    T_map = transform.from_xyz_rpy([1.2, 2.5, 0], [0, 0, 0])
    assert rob.set_goal("g", 4.8, 2.5, math.pi / 2, np.eye(4), grid)
    assert len(rob.goal.waypoints_map) >= 2  # detour around the box
    T_prev = rob.T_bim_base(0)
    for k in range(3000):
        ox, oy, oyaw = T_map[0, 3], T_map[1, 3], math.atan2(T_map[1, 0], T_map[0, 0])
        rob.step(0.01, (ox, oy, oyaw))
        T_cur = rob.T_bim_base(k * 0.01)
        T_map = odo.update(T_prev, T_cur)
        T_prev = T_cur
        gap = math.hypot(max(2.5 - rob.x, 0, rob.x - 3.5), max(1.7 - rob.y, 0, rob.y - 3.3))
        assert gap > 0.25, f"base centre {gap:.2f} m from the box: the 0.35 m footprint hits it"
        if rob.goal.reached:
            break
    assert rob.goal.reached
    assert math.hypot(rob.x - 4.8, rob.y - 2.5) <= 0.10 + 0.011
    assert abs(rob.yaw - math.pi / 2) <= math.radians(3.0) + math.radians(0.31)


def test_floor_probe_finds_each_storeys_floor_never_the_ceiling_above() -> None:
    """Two stacked rooms: the ground floor's top at 0, its ceiling slab 3.0-3.2, the upper storey's
    floor slab 3.2-3.4. The base stands on the floor of its own storey, steps onto a 0.2 m mat,
    and finds nothing over a hole or outside the building."""
    parts = [box([0, 0, -0.2], [6, 5, 0]), box([0, 0, 3.0], [6, 5, 3.2]), box([0, 0, 3.2], [6, 5, 3.4]),
             box([4, 4, 3.4], [5, 5, 3.6])]
    v = np.concatenate([p[0] for p in parts])
    t = np.concatenate([p[1] + 8 * i for i, p in enumerate(parts)])
    probe = FloorProbe(simcore.Raycaster(v, t))
    assert probe.height(1, 1, 0.0) == pytest.approx(0.0, abs=1e-9)
    assert probe.height(1, 1, 3.4) == pytest.approx(3.4, abs=1e-9)
    assert probe.height(1, 1, 3.2) == pytest.approx(3.4, abs=1e-9)  # within a step above the feet
    assert probe.height(4.5, 4.5, 3.4) == pytest.approx(3.6, abs=1e-9)  # the mat
    assert probe.height(1, 1, 2.0) is None  # mid-air between the storeys: nothing within reach
    assert probe.height(8, 8, 0.0) is None


def test_sim_robot_starts_walks_and_scans_on_a_storey_at_6m(tmp_path: Path) -> None:
    """A room whose floor is at 6 m (an upper storey, or a model at its site elevation): the
    simulated base stands on that floor, its LiDAR sees the room, it walks there on the floor,
    and the odometry sees no height change; a start with no floor under it is refused."""
    p = _write(tmp_path, """\
        model: {generate: lab, params: {origin: [0.0, 0.0, 6.0]}}
        date: 2026-12-14
        robot: {start: {x: 2.0, y: 1.5, yaw_deg: 35.0, z: 6.0}, sway: {amplitude_deg: 0, amplitude_m: 0}}
        """)
    sc = scenario.load(p)
    r = runner.SimRun(sc, tmp_path / "out")
    T0 = r.robot.T_bim_base(0.0)
    assert T0[2, 3] == pytest.approx(6.0, abs=1e-9)
    T_lidar = T0 @ sc.T_base_lidar
    scan = r.lidar.scan(r.caster, T_lidar, T_lidar, seed=1)
    pts = (T_lidar[:3, :3] @ scan.points.astype(float).T).T + T_lidar[:3, 3]
    assert len(pts) > 10000 and np.count_nonzero(np.abs(pts[:, 2] - 6.0) < 0.05) > 1000  # floor returns
    T_map_bim = np.linalg.inv(r.T_bim_map0)
    g = T_map_bim @ np.array([4.5, 3.5, 6.0, 1.0])  # the goal is given in the odometry frame, as NAV_GOAL
    assert r.robot.set_goal("g", g[0], g[1], math.atan2(T_map_bim[1, 0], T_map_bim[0, 0]), T_map_bim, r.grid)
    T_prev, T_map = T0, r.T_map_base
    z_map0 = T_map[2, 3]
    for k in range(3000):
        r.robot.step(0.01, (T_map[0, 3], T_map[1, 3], math.atan2(T_map[1, 0], T_map[0, 0])))
        T_cur = r.robot.T_bim_base(k * 0.01)
        assert T_cur[2, 3] == pytest.approx(6.0, abs=1e-9)
        T_map = r.odo.update(T_prev, T_cur)
        T_prev = T_cur
        if r.robot.goal.reached:
            break
    assert r.robot.goal.reached and math.hypot(r.robot.x - 4.5, r.robot.y - 3.5) <= 0.10 + 0.011
    assert T_map[2, 3] == pytest.approx(z_map0, abs=1e-6)
    bad = _write(tmp_path, p.read_text().replace("z: 6.0", "z: 0.0"))
    with pytest.raises(ifcworld.WorldError, match=r"robot.start: no floor under \(2.00, 1.50\) near z 0.00"):
        runner.SimRun(scenario.load(bad), tmp_path / "out2")


# ----------------------------------------------------------------------------- scenarios and CLI


def _write(tmp: Path, text: str) -> Path:
    p = tmp / "s.yaml"
    p.write_text(textwrap.dedent(text))
    return p


@pytest.mark.parametrize("body,needle", [
    ("model: {site_map: nowhere.bsm}\n", "model.site_map: file not found"),
    ("model: MODEL\nlidar: {profile: vlp-16}\n", "lidar.profile: unknown profile 'vlp-16'"),
    ("model: MODEL\nlidar: {range_noise_m: -0.01}\n", "lidar.range_noise_m: must be >= 0"),
    ("model: {generate: lab, params: {width: -1}}\n", "lab dimensions must be positive"),
    ("model: MODEL\nbogus: 1\n", "unknown top-level key(s): bogus"),
    ("model: MODEL\nodometry: {scale_error: .nan}\n", "odometry.scale_error: expected a finite number"),
    ("lidar: {profile: os1-32}\n", "model: missing"),
    ("model: nowhere.ifc\n", "model.ifc: file not found"),
    ("model: {generate: castle}\n", "model.generate: unknown model 'castle'"),
    ("model: {generate: lab, params: {colour: red}}\n", "model.params: unknown key colour"),
    ("model: MODEL\nlidar: {profile: os1-32, beams: 16}\n", "lidar: unknown key(s) beams"),
    ("model: MODEL\nrobot: {sway: {amplitude: 1}}\n", "robot.sway: unknown key(s) amplitude"),
    ("model: MODEL\ncamera: {widht: 640}\n", "camera: unknown key(s) widht"),
    ("model: MODEL\ncamera: {distortion: [-3, 0, 0, 0, 0]}\n", "camera.distortion: no unique ray"),
    ("model: MODEL\ndate: 14/12/2026\n", "date: expected YYYY-MM-DD"),
    ("model: MODEL\ndate: 2030-01-01\n", "date: no task is active on 2030-01-01"),
    ("model: MODEL\nguids: [NOPE]\n", "guids: no product has GlobalId 'NOPE'"),
    ("model: MODEL\ndeviations: [{type: wall_moved, role: wall-up, offset_m: 0.1}]\n",
     "deviations[0]: unknown role 'wall-up'"),
    ("model: MODEL\ndeviations: [{type: wall_moved, role: wall-north}]\n", "deviations[0]: wall_moved needs offset_m"),
    ("model: MODEL\ndeviations: [{type: wall_missing, guid: NOPE}]\n", "deviations[0]: no element with GUID NOPE"),
    ("model: MODEL\ndeviations: [{type: door, role: door, state: ajar}]\n", "door state must be open or closed"),
    ("model: MODEL\ndeviations: [{type: clutter, count: 2, colour: red}]\n", "unknown key(s) colour for clutter"),
    ("model: MODEL\ndeviations: [{type: wall_missing, role: window}]\n", "has no as-built geometry"),
    ("model: MODEL\ndeviations: [{type: walls_jitter, few_cm_m: 0.5}]\n", "deviations[0].few_cm_m: must be <= 0.2"),
    ("model: MODEL\ndeviations: [{type: walls_jitter, large_count: 1.5}]\n", "deviations[0].large_count: expected an integer 0-50"),
    ("model: MODEL\ndeviations: [{type: walls_jitter, large_m: [0.1, 0.05]}]\n", "deviations[0].large_m: expected [min, max]"),
    ("model: MODEL\ndeviations: [{type: walls_jitter, guid: X}]\n", "unknown key(s) guid for walls_jitter"),
    ("model: MODEL\nodometry: {random_map_frame: maybe}\n", "odometry.random_map_frame: expected true or false"),
    ("model: MODEL\ndaemon: {cfg: {}}\n", "daemon: unknown key(s) cfg"),
    ("model: MODEL\ndaemon: {config: {icp: 1}}\n", "daemon.config: 'icp' is not a bimprojd.conf key"),
    ("model: MODEL\ndaemon: {config: {lcm.url: 'udpm://1.2.3.4:5'}}\n", "daemon.config: lcm.url is set by the sim"),
    ("model: MODEL\ndaemon: {config: {map.icp: [1, 2]}}\n", "daemon.config.map.icp: expected one number or word"),
    ("model: MODEL\ndate: 2026-02-30\n", "an impossible value (day is out of range for month)"),
    ("model: MODEL\nrobot: {start: {x: 2, y: 1.5, yaw_deg: 0, z: 40}}\n", "robot.start: no floor under (2.00, 1.50) near z 40.00"),
])
def test_invalid_scenario_one_line_exit_2(tmp_path: Path, lab_ifc, capsys: pytest.CaptureFixture[str], body: str,
                                         needle: str) -> None:
    """Every validation error, in process through the CLI's own main(): one line, exit 2, nothing written."""
    from bimproj_sim.__main__ import main

    model = f"{{ifc: {lab_ifc[0]}, cache_dir: {lab_ifc[1]}}}"
    p = _write(tmp_path, body.replace("MODEL", model))
    assert main(["run", str(p), "--out", str(tmp_path / "o")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], lines
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("body,needle", [
    ("model: {generate: lab}\nlidar: {range_noise_m: -0.01}\n", "lidar.range_noise_m: must be >= 0"),
    ("model: {generate: lab}\ndeviations: [{type: wall_missing, role: wall-up}]\n", "deviations[0]: unknown role 'wall-up'"),
])
def test_invalid_scenario_one_line_nonzero_exit(tmp_path: Path, bin_dir: Path, body: str, needle: str) -> None:
    p = _write(tmp_path, body)
    r = subprocess.run([str(bin_dir / "bimproj-sim"), "run", str(p), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=60 * SLOWDOWN)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], r.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("cmd", ["check", "run"])
def test_binary_scenario_file_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], cmd: str) -> None:
    from bimproj_sim.__main__ import main

    p = tmp_path / "s.yaml"
    p.write_bytes(b"model: \xa0\xff\x00\x01 binary")
    assert main([cmd, str(p)] + (["--out", str(tmp_path / "o")] if cmd == "run" else [])) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "not a UTF-8 text file (byte 7)" in lines[0], lines


def test_a_run_into_a_used_out_dir_starts_with_an_empty_state_dir(tmp_path: Path, bin_dir: Path) -> None:
    """The daemon of a --daemon run starts from nothing: the last run's saved alignment and run
    book in OUT/daemon/state (another site map, another plan) are gone before it starts."""
    from bimproj_sim import mission

    sc = scenario.load(_write(tmp_path, "model: {generate: lab}\n"))
    m = mission.Mission(sc, tmp_path / "o", bin_dir / "bimprojd", tmp_path / "model.ifc")
    (m.dir / "state").mkdir(parents=True)
    for f in ("alignment.state", "run.state"):
        (m.dir / "state" / f).write_text("from the last run\n")
    m.write_setup()
    assert (m.dir / "state").is_dir() and not any((m.dir / "state").iterdir())


def test_scenario_daemon_config_reaches_bimprojd_conf(tmp_path: Path, bin_dir: Path) -> None:
    """`daemon.config` lines go after the sim's own, and bimprojd itself judges them."""
    from bimproj_sim import mission

    def conf_for(cfg: str) -> tuple[subprocess.CompletedProcess[str], str]:
        sc = scenario.load(_write(tmp_path, f"model: {{generate: lab}}\ndaemon: {{config: {cfg}}}\n"))
        m = mission.Mission(sc, tmp_path / "o", bin_dir / "bimprojd", tmp_path / "model.ifc")
        m.dir.mkdir(parents=True, exist_ok=True)
        (m.dir / "keys").write_text(f"{mission.KEY_ID} {m.key.hex()}\n")
        (m.dir / "keys").chmod(0o600)
        text = m.config_text()
        (m.dir / "c.conf").write_text(text)
        r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(m.dir / "c.conf"), "--check-config"],
                           capture_output=True, text=True, timeout=30 * SLOWDOWN)
        return r, text

    r, text = conf_for("{map.icp: true, status.period_s: 0.25}")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in text.splitlines() if ln]
    # The scenario's value replaces the sim's own line (a key set twice is refused by bimprojd).
    assert lines[-1] == "map.icp = 1" and "status.period_s = 0.25" in lines
    assert [ln for ln in lines if ln.startswith("status.period_s")] == ["status.period_s = 0.25"]
    r, _ = conf_for("{map.icp: 7}")
    assert r.returncode != 0 and "map.icp" in r.stderr


def test_missing_scenario_file(tmp_path: Path, bin_dir: Path) -> None:
    r = subprocess.run([str(bin_dir / "bimproj-sim"), "run", str(tmp_path / "none.yaml"), "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=60 * SLOWDOWN)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "scenario file not found" in r.stderr


def test_shipped_scenarios_load() -> None:
    names = {scenario.load(f).name for f in shipped_scenarios()}
    assert {"lab", "hall_far_oblique", "lab_cluttered", "lab_moved_wall", "symmetric_room", "corridor",
            "lab_upper_storey", "stacked_storeys", "stacked_storeys_site", "explore_from_wall", "mirrored_house",
            "mirrored_house_off_plan", "lab_faults", "lab_sigkills"} <= names


def test_a_scenario_naming_an_unset_variable_is_skipped_by_make_scenarios(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """One reading of `${VAR}` in a scenario file (bimproj_sim.scenario.unset_variables) for the
    loader's error, `make scenarios`' SKIP and the tests' list: a variable in a comment is not one."""
    monkeypatch.delenv("BIMPROJ_TEST_UNSET_DIR", raising=False)
    f = tmp_path / "elsewhere.yaml"
    f.write_text("name: elsewhere  # ${NOT_A_PATH}\nmodel:\n  ifc: ${BIMPROJ_TEST_UNSET_DIR}/a.ifc\n")
    assert scenario.unset_variables(f) == ["BIMPROJ_TEST_UNSET_DIR"]
    with pytest.raises(scenario.ScenarioError, match=r"\$BIMPROJ_TEST_UNSET_DIR is not set"):
        scenario.load(f)
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run-scenarios.py"), str(tmp_path / "build"), str(f)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "elsewhere: SKIP (needs $BIMPROJ_TEST_UNSET_DIR" in r.stdout
    rows = json.loads((tmp_path / "build" / "scenarios" / "summary.json").read_text())
    rows = rows["scenarios"]
    assert [x["skipped"] for x in rows] == ["needs $BIMPROJ_TEST_UNSET_DIR"]
    monkeypatch.setenv("BIMPROJ_TEST_UNSET_DIR", str(tmp_path))
    assert scenario.unset_variables(f) == []
    # A GUID with a `$` in it (IFC's alphabet has one) is no variable: rooms3_bedroom_start.yaml
    # opens the door 3WyG$Pp7D4bOi78IL9mIS5, and was skipped as "needs $Pp7D4bOi78IL9mIS5".
    g = tmp_path / "door.yaml"
    g.write_text("name: door\nmodel: {ifc: \"${BIMPROJ_TEST_UNSET_DIR}/a.ifc\"}\n"
                 "deviations:\n  - {type: door, guid: \"3WyG$Pp7D4bOi78IL9mIS5\", state: open}\n")
    assert scenario.unset_variables(g) == []
    monkeypatch.delenv("BIMPROJ_TEST_UNSET_DIR")
    assert scenario.unset_variables(g) == ["BIMPROJ_TEST_UNSET_DIR"]


def test_fast_scan_encoder_is_byte_identical(lab: world.World) -> None:
    v, t, te, _ = lab.mesh_arrays()
    scan = simcore.Lidar("os1-32", columns=512).scan(simcore.Raycaster(v, t, te), transform.from_xyz_rpy([3, 3, .5], [0, 0, 0]), seed=3)
    fast = runner.encode_scan(123, 7, "os1-32", scan)
    m = msgs.TYPES["lidar_scan_t"]()
    m.utime, m.seq, m.frame, m.sensor = 123, 7, "lidar", "os1-32"
    m.num_points, m.points = len(scan.range), scan.points.tolist()
    m.num_intensity, m.intensity = len(scan.range), scan.intensity.tolist()
    m.num_ring, m.ring = len(scan.range), scan.ring.tolist()
    m.num_time, m.time_offset_us = len(scan.range), scan.time_offset_us.tolist()
    assert fast == m.encode()


# ----------------------------------------------------------------------------- over LCM

DRIVER = textwrap.dedent(
    """
    import math, select, sys, time, lcm
    import numpy as np
    from bimproj import msgs, transform
    ch = msgs.channels
    lc = lcm.LCM(sys.argv[1])
    got = {"scan": 0, "odo": 0, "cam": 0}
    last = {}
    def on_scan(c, d):
        m = msgs.TYPES["lidar_scan_t"].decode(d)
        assert m.num_points > 20000 and m.num_ring == m.num_points and m.sensor == "os1-32"
        got["scan"] += 1
    def on_odo(c, d):
        last["odo"] = msgs.TYPES["odometry_t"].decode(d)
        got["odo"] += 1
    def on_cam(c, d):
        m = msgs.TYPES["camera_frame_t"].decode(d)
        assert m.num_bytes == m.width * m.height
        got["cam"] += 1
    lc.subscribe(ch.LIDAR_SCAN, on_scan)
    lc.subscribe(ch.ODOMETRY, on_odo)
    lc.subscribe(ch.CAMERA_FRAME, on_cam)
    def pump(t):
        end = time.time() + t
        while time.time() < end:
            if select.select([lc.fileno()], [], [], 0.05)[0]:
                lc.handle()
    print("driver ready", flush=True)
    deadline = time.time() + 30
    while "odo" not in last and time.time() < deadline:
        pump(0.1)
    o = last["odo"]
    T0 = transform.from_quaternion(list(o.pose.position), list(o.pose.orientation))
    goal = T0 @ transform.from_xyz_rpy([1.5, 0.0, 0.0], [0, 0, 0.5])
    g = msgs.TYPES["nav_goal_t"]()
    g.utime, g.goal_id, g.cancel = o.utime, "g1", 0
    t, q = transform.to_quaternion(goal)
    g.pose.position, g.pose.orientation = list(t), list(q)
    g.position_tolerance, g.yaw_tolerance = 0.1, 0.05
    lc.publish(ch.NAV_GOAL, g.encode())
    arrived = False
    while time.time() < deadline:
        pump(0.1)
        T = transform.from_quaternion(list(last["odo"].pose.position), list(last["odo"].pose.orientation))
        d = math.hypot(T[0, 3] - goal[0, 3], T[1, 3] - goal[1, 3])
        if d <= 0.1 + 1e-3 and np.linalg.norm(last["odo"].linear_velocity) < 1e-6:
            arrived = True
            break
    assert arrived, "robot did not reach the NAV_GOAL"
    f = msgs.TYPES["projector_frame_t"]()
    f.utime, f.seq, f.goal_id, f.lit, f.width, f.height = last["odo"].utime, 1, "g1", 1, 64, 36
    f.T_bim_projector.orientation = [1.0, 0.0, 0.0, 0.0]
    f.K = [60.0, 0, 31.5, 0, 60.0, 17.5, 0, 0, 1]
    f.distortion = [0.0] * 5
    f.encoding = f.ENCODING_GRAY8
    f.data = bytes([255]) * (64 * 36)
    f.num_bytes = len(f.data)
    lc.publish(ch.PROJECTOR_FRAME, f.encode())
    while got["cam"] == 0 and time.time() < deadline:
        pump(0.1)
    print("driver got", got, flush=True)
    assert got["scan"] >= 5 and got["odo"] >= 50 and got["cam"] >= 1
    """
)

LCM_SCENARIO = """
name: lcm-test
model: {generate: lab}
robot: {start: {x: 2.0, y: 3.0, yaw_deg: 0.0}}
lidar: {profile: os1-32}
projector: {width: 64, height: 36, fx: 60.0}
camera: {width: 64, height: 36, fx: 50.0}
light: {supersample: 1}
seed: 11
time_limit_s: 20
time_scale: 8.0
answer_timeout_s: 20
"""


def test_sim_over_lcm_publishes_and_follows_a_nav_goal(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    (tmp_path / "drv.py").write_text(DRIVER)
    sc = tmp_path / "s.yaml"
    sc.write_text(LCM_SCENARIO)
    url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
    cmd = (netns + f"{sys.executable} {tmp_path / 'drv.py'} '{url}' & d=$!; sleep 0.5; "
           + f"{bin_dir / 'bimproj-sim'} run {sc} --out {tmp_path / 'out'}; echo sim_rc=$?; wait $d; echo drv_rc=$?")
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=120 * SLOWDOWN)
    assert "drv_rc=0" in r.stdout, r.stdout + r.stderr
    # No PLAN was given, so the run cannot be complete: time limit, exit 4, but a full report.
    assert "sim_rc=4" in r.stdout, r.stdout + r.stderr
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert rep["result"] == "timeout"
    assert rep["messages"]["received"]["nav_goal_t"] == 1 and rep["messages"]["received"]["projector_frame_t"] == 1
    assert rep["messages"]["published"]["camera_frame_t"] == 1
    assert rep["timing"]["arrival_s"]["g1"] > 0
    assert rep["alignment"] is None and rep["projection"] == []  # nothing the daemon did not say is invented
    truth = json.loads((tmp_path / "out" / "truth.json").read_text())
    assert len(truth["T_bim_map_start"]) == 4 and truth["camera"]["width"] == 64
    assert (tmp_path / "out" / "goal_g1" / "camera_1.png").is_file()
    assert (tmp_path / "out" / "goal_g1" / "projector_1.lcm").is_file()


def test_no_daemon_is_reported_not_invented(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    sc = tmp_path / "s.yaml"
    sc.write_text("model: {generate: lab}\ntime_scale: 0\nanswer_timeout_s: 2\nseed: 3\n")
    cmd = netns + f"{bin_dir / 'bimproj-sim'} run {sc} --out {tmp_path / 'out'}"
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=120 * SLOWDOWN)
    assert r.returncode == 3, r.stderr
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert rep["result"] == "no_daemon" and "nothing answered" in rep["errors"][0]
    assert rep["alignment"] is None and rep["relocalization"] == [] and rep["projection"] == []
    assert rep["messages"]["published"]["lidar_scan_t"] == 20 and rep["messages"]["published"]["odometry_t"] == 100
    md = (tmp_path / "out" / "report.md").read_text()
    assert "89.45 %" in md and "nothing answered" in md  # the paper's numbers beside, ours empty


STAND_IN = textwrap.dedent(
    """
    # A stand-in for bimprojd that knows the truth (no drift, T_bim_map = identity, no stop error):
    # PLAN, STATUS, NAV_GOAL, then a perfect projector frame from the pose it reads on ODOMETRY.
    import io, math, select, sys, time, lcm
    import numpy as np
    from PIL import Image
    from bimproj import msgs, transform
    sys.path.insert(0, sys.argv[2])
    from bimproj_sim import raster, runner, scenario
    sc = scenario.load(sys.argv[3])
    ch, M = msgs.channels, msgs.TYPES
    lc = lcm.LCM(sys.argv[1])
    last = {}
    lc.subscribe(ch.ODOMETRY, lambda c, d: last.__setitem__("odo", M["odometry_t"].decode(d)))
    lc.subscribe(ch.LIDAR_SCAN, lambda c, d: last.__setitem__("scans", last.get("scans", 0) + 1))
    def pump(t):
        end = time.time() + t
        while time.time() < end:
            if select.select([lc.fileno()], [], [], 0.05)[0]:
                lc.handle()
    def pose(T):
        p = M["pose3d_t"](); t, q = transform.to_quaternion(T)
        p.position, p.orientation = list(t), list(q)
        return p
    w = runner.build_world(sc, None)  # the same generated IFC lab (its GUIDs are fixed)
    items = [i for i in w.items if i.base_guid == w.roles["wall-north"]]
    plan = M["plan_t"](); plan.plan_id, plan.site_id = "p", w.site_map.site_id
    g = M["goal_t"](); g.id, g.x, g.y, g.yaw = "g1", 2.5, 2.5, math.pi / 2
    g.num_items, g.item_guids = len(items), [i.guid for i in items]
    plan.num_goals, plan.goals = 1, [g]
    for it in items:
        li = M["layout_item_t"](); li.guid, li.name, li.ifc_class = it.guid, it.name, it.ifc_class
        o = M["outline_t"](); o.base_guid = it.base_guid; o.normal = list(it.normal)
        o.offset = float(it.normal @ it.outline[0]); o.num_vertices = len(it.outline)
        o.vertices = it.outline.tolist(); o.num_rings, o.ring_start = 1, [0]
        li.num_outlines, li.outlines, li.num_marks, li.marks = 1, [o], 0, []
        plan.items.append(li)
    plan.num_items = len(plan.items)
    def status(state, goal="", reloc=0, T_bim_base=np.eye(4)):
        s = M["status_t"](); s.utime = last["odo"].utime; s.state = state; s.state_name = str(state)
        s.goal_id, s.reloc_ok, s.pose_valid = goal, reloc, 1
        s.T_bim_map, s.T_bim_base = pose(np.eye(4)), pose(T_bim_base)
        s.planes_detected, s.planes_matched = 10, 9
        lc.publish(ch.STATUS, s.encode())
    deadline = time.time() + 60 * float(sys.argv[4])  # wall clock: the sanitizer build is slower
    while last.get("scans", 0) < 5 and time.time() < deadline:  # align after some scans, as a daemon would
        pump(0.1)
    lc.publish(ch.PLAN, plan.encode())
    # A truthful ALIGNMENT: every wall's inner face and the floor, seen exactly, T_bim_map = identity.
    al = M["alignment_t"](); al.utime = last["odo"].utime; al.attempt, al.accepted, al.has_best = 1, 1, 1
    al.T_bim_map = pose(np.eye(4))
    for k, srf in enumerate(x for x in w.site_map if x.guid in w.inward and np.allclose(x.normal, w.inward[x.guid])
                            and x.label in (1, 2)):
        ring = srf.vertices[: (srf.ring_start[1] if len(srf.ring_start) > 1 else len(srf.vertices))]
        pl = M["map_plane_t"](); pl.centroid, pl.normal, pl.offset, pl.label = list(ring.mean(0)), list(srf.normal), srf.offset, srf.label
        pl.num_hull, pl.hull = len(ring), ring.tolist()
        al.planes.append(pl)
        mt = M["plane_match_t"](); mt.plane_index, mt.surface_guid = k, srf.guid
        mt.surface_index = next(i for i, x in enumerate(w.site_map) if x.guid == srf.guid and np.allclose(x.normal, srf.normal))
        al.matches.append(mt)
    al.num_planes, al.num_matches = len(al.planes), len(al.matches)
    lc.publish(getattr(ch, "ALIGNMENT", "ALIGNMENT"), al.encode())
    status(M["status_t"].STATE_ALIGNED)
    n = M["nav_goal_t"](); n.utime, n.goal_id = last["odo"].utime, "g1"
    n.pose = pose(transform.from_xyz_rpy([2.5, 2.5, 0], [0, 0, math.pi / 2]))
    lc.publish(ch.NAV_GOAL, n.encode())
    arrived = False
    while not arrived and time.time() < deadline:
        pump(0.1)
        o = last["odo"]
        arrived = (math.hypot(o.pose.position[0] - 2.5, o.pose.position[1] - 2.5) < 0.02
                   and abs(o.linear_velocity[0]) < 1e-9 and abs(o.angular_velocity[2]) < 1e-9)
    if not arrived:  # a frame from anywhere else would be scored as a (false) projection failure
        sys.exit("stand-in: the robot never arrived at g1")
    pump(0.3)
    o = last["odo"]
    T_bim_base = transform.from_quaternion(list(o.pose.position), list(o.pose.orientation))
    T_bp = T_bim_base @ sc.T_base_projector
    # A truthful RELOCALIZATION at the stand: the inner faces seen exactly, in the base frame.
    rl = M["relocalization_t"](); rl.utime, rl.attempt, rl.goal_id, rl.site_id = o.utime, 1, "g1", w.site_map.site_id
    rl.outcome, rl.accepted, rl.has_estimate = rl.OUTCOME_OK, 1, 1
    rl.T_bim_base_prior, rl.T_bim_base, rl.T_bim_projector, rl.T_bim_map = pose(T_bim_base), pose(T_bim_base), pose(T_bp), pose(np.eye(4))
    Tb = np.linalg.inv(T_bim_base)
    for pl, mt in zip(al.planes, al.matches):
        q = M["map_plane_t"](); q.label = pl.label
        q.centroid, q.normal = list(Tb[:3, :3] @ np.array(pl.centroid) + Tb[:3, 3]), list(Tb[:3, :3] @ np.array(pl.normal))
        rl.planes.append(q); rl.matches.append(mt)
    rl.num_planes, rl.num_matches = len(rl.planes), len(rl.matches)
    lc.publish(ch.RELOCALIZATION, rl.encode())
    status(M["status_t"].STATE_PROJECTING, "g1", 1, T_bim_base)
    img = raster.render_outlines([i.outline for i in items], T_bp, sc.projector.K, (sc.projector.width, sc.projector.height))
    buf = io.BytesIO(); Image.fromarray(img).save(buf, format="PNG")
    f = M["projector_frame_t"](); f.utime, f.seq, f.goal_id, f.lit = o.utime, 1, "g1", 1
    f.width, f.height = sc.projector.width, sc.projector.height
    f.T_bim_projector = pose(T_bp); f.K = list(sc.projector.K.reshape(-1)); f.distortion = [0.0] * 5
    f.encoding = f.ENCODING_PNG; f.data = buf.getvalue(); f.num_bytes = len(f.data)
    lc.publish(ch.PROJECTOR_FRAME, f.encode())
    print("stand-in sent frame", flush=True)
    pump(2.0)
    """
)

E2E_SCENARIO = """
name: e2e-perfect
model: {generate: lab}
date: 2026-12-14
robot: {start: {x: 2.0, y: 3.0, yaw_deg: 0.0}, stop_error: {position_m: 0.0, yaw_deg: 0.0},
        T_base_projector: {xyz: [0.15, 0, 0.55], rpy_deg: [-95, 0, -90]}}   # 5 deg down: sockets low on the wall
odometry: {scale_error: 0.0, yaw_drift_deg_per_m: 0.0, random_map_frame: false}
camera: {width: 640, height: 480, fx: 920.0}   # the D435 focal length on a crop: a faster render
seed: 12
time_limit_s: 60
time_scale: 4.0
answer_timeout_s: 20
thresholds:
  relocalization: {dist_mean_m: {max: 0.002}, dist_max_m: {max: 0.005}, projector_err_mm_max: {max: 2.0}}
"""


def test_end_to_end_with_a_truthful_stand_in_daemon_scores_perfectly(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    """The whole loop over LCM (PLAN, STATUS, NAV_GOAL, PROJECTOR_FRAME -> scores): with a stand-in that
    knows the truth, every number must come out perfect, and the run must end `ok` (exit 0)."""
    (tmp_path / "standin.py").write_text(STAND_IN)
    sc = tmp_path / "s.yaml"
    sc.write_text(E2E_SCENARIO)
    url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
    cmd = (netns + f"{sys.executable} {tmp_path / 'standin.py'} '{url}' {ROOT / 'sim'} {sc} {SLOWDOWN} & d=$!; sleep 0.5; "
           + f"{bin_dir / 'bimproj-sim'} run {sc} --out {tmp_path / 'out'}; echo sim_rc=$?; wait $d; echo drv_rc=$?")
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=180 * SLOWDOWN)
    assert "sim_rc=0" in r.stdout and "drv_rc=0" in r.stdout, r.stdout + r.stderr
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert rep["result"] == "ok" and rep["errors"] == []
    a = rep["alignment"]
    assert a["source"] == "ALIGNMENT" and a["accepted"] and a["outcome"] == "aligned"
    assert a["detected"] == 5 and a["matched"] == 5 and a["matchable"] == 5  # four walls and the floor
    assert a["pose_err_m"] < 1e-9 and a["dist_max_m"] < 1e-6 and a["normal_max_deg"] < 1e-4
    assert (tmp_path / "out" / "alignment.png").is_file()
    (rl,) = rep["relocalization"]  # from RELOCALIZATION over LCM; STATUS's summary is only a fallback
    assert rl["goal"] == "g1" and rl["source"] == "RELOCALIZATION" and rl["accepted"] and rl["outcome"] == "ok"
    assert rl["detected"] == 5 and rl["matched"] == 5 and rl["dist_max_m"] < 1e-6 and rl["pose_err_m"] < 1e-6
    assert rl["items"] == 2 and rl["projector_err_mm_max"] < 1e-3
    assert rep["thresholds"]["passed"], rep["thresholds"]  # E2E_SCENARIO carries the lab's thresholds
    proj = {p["name"]: p for p in rep["projection"]}
    assert set(proj) == {"Socket 1", "Socket 2"}
    assert all(p["outline_source"] == "model" for p in proj.values())  # scored against the sim's own truth
    assert (tmp_path / "out" / "model.ifc").is_file()  # the model planner and daemon would use
    for p in proj.values():
        assert p["iou"] >= 0.99 and p["max_outline_err_mm"] < 3.0, p
    assert (tmp_path / "out" / "goal_g1" / "overlay_1.png").is_file()
    assert rep["messages"]["daemon_last_status"]["msgs_dropped"] == 0


def test_stroked_outline_scores_at_its_centre_line_without_its_marks() -> None:
    """bimprojd's way of drawing: an outline 8 cells wide centred on the true edge, a centre cross
    longer than the object, a label with holes beside it. The region is the true square."""
    lit = np.zeros((200, 200), bool)
    lo, hi, h = 50, 150, 4  # true square [50, 150) in both axes; strokes 8 cells wide about its edges
    for a in (lo, hi):
        lit[a - h:a + h, lo - h:hi + h] = True
        lit[lo - h:hi + h, a - h:a + h] = True
    lit[96:104, 40:160] = lit[40:160, 96:104] = True  # the cross sticks out 10 cells on every side
    lit[170:190, 60:140] = True  # a label beside it, with two letter holes
    lit[176:184, 70:80] = lit[176:184, 100:110] = False
    truth = np.zeros_like(lit)
    truth[lo:hi, lo:hi] = True
    reg = scoring._outline_region(lit, truth)
    iou = (reg & truth).sum() / (reg | truth).sum()
    assert iou > 0.985, iou
    assert not reg[160:, :].any() and not reg[:, :45].any(), "label or cross ends counted"
    # A filled drawing (the stand-in's) is taken as it is.
    assert (scoring._outline_region(truth, truth) == truth).all()


def test_stroked_outlines_count_as_the_area_they_enclose() -> None:
    a = np.zeros((20, 20), bool)
    a[5, 5:15] = a[14, 5:15] = a[5:15, 5] = a[5:15, 14] = True  # a square drawn as a line
    f = scoring._fill_enclosed(a)
    assert f[5:15, 5:15].all() and f.sum() == 100
    b = a.copy()
    b[5, 9] = False  # an open outline encloses nothing
    assert scoring._fill_enclosed(b).sum() == b.sum()
    c = np.zeros((30, 30), bool)  # nested squares: all of the outer one
    c[3:27, 3] = c[3:27, 26] = c[3, 3:27] = c[26, 3:27] = True
    c[10:20, 10] = c[10:20, 19] = c[10, 10:20] = c[19, 10:20] = True
    assert scoring._fill_enclosed(c).sum() == 24 * 24
    spiral = np.zeros((9, 9), bool)  # an unlit corridor winding in from the border stays outside
    spiral[1, 1:8] = spiral[1:8, 7] = spiral[7, 1:8] = spiral[3:8, 1] = spiral[3, 1:6] = spiral[3:6, 5] = True
    filled = scoring._fill_enclosed(spiral)
    assert not filled[2, 3] and not filled[4, 3]


# ----------------------------------------------------------------------------- --daemon mission


def test_mission_daemon_config_passes_bimprojd_check(tmp_path: Path, bin_dir: Path) -> None:
    """The config --daemon writes from a scenario is one the real bimprojd accepts, with the
    scenario's mounts (x y z roll pitch yaw that rebuild the same transforms)."""
    from bimproj_sim import mission

    sc = scenario.load(ROOT / "config" / "scenarios" / "lab.yaml")
    for T in (sc.T_base_lidar, sc.T_base_projector):
        v = mission.xyz_rpy(T)
        assert np.allclose(transform.from_xyz_rpy(v[:3], v[3:]), T, atol=1e-12)
    m = mission.Mission(sc, tmp_path, bin_dir / "bimprojd", tmp_path / "model.ifc")
    m.dir.mkdir(parents=True)
    (m.dir / "keys").write_text(f"{mission.KEY_ID} {m.key.hex()}\n")
    (m.dir / "keys").chmod(0o600)
    conf = m.dir / "bimprojd.conf"
    conf.write_text(m.config_text())
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--check-config"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = conf.read_text()
    assert "nav.position_tolerance_m = 0.1200" in text and "safety.stationary_linear_mps = 0.0441" in text


def test_mission_operator_sends_signed_goto_then_stop() -> None:
    from types import SimpleNamespace

    from bimproj import auth
    from bimproj_sim import mission

    S = msgs.TYPES["status_t"]
    sent: list[tuple[str, object]] = []
    lc = SimpleNamespace(publish=lambda ch, data: sent.append((ch, msgs.TYPES["command_t"].decode(data))))
    sc = scenario.load(ROOT / "config" / "scenarios" / "lab.yaml")
    m = mission.Mission(sc, Path("/nonexistent"), Path("/bin/true"), Path("/nonexistent"))
    m.goals = ["g1", "g2"]

    def st(state: int, goal: str = "", err: str = "") -> SimpleNamespace:
        return SimpleNamespace(state=state, goal_id=goal, last_error=err, state_name=str(state))

    m.on_status(lc, st(S.STATE_MAPPING), set(), 1.0)
    assert sent == []  # nothing before the daemon is aligned
    m.on_status(lc, st(S.STATE_ALIGNED), set(), 2.0)
    assert sent[-1][1].verb == "goto" and sent[-1][1].goal_id == "g1" and auth.verify(sent[-1][1], m.key)
    m.on_status(lc, st(S.STATE_NAVIGATING, "g1"), set(), 3.0)
    m.on_status(lc, st(S.STATE_FAULT, "g1", "re-localisation failed"), set(), 9.0)
    assert sent[-1][1].verb == "stop" and m.outcomes["g1"]["result"] == "fault"
    m.on_status(lc, st(S.STATE_ALIGNED), set(), 10.0)
    assert sent[-1][1].goal_id == "g2" and not m.over
    m.on_status(lc, st(S.STATE_PROJECTING, "g2"), {"g2"}, 20.0)  # its projection was scored
    m.on_status(lc, st(S.STATE_PROJECTING, "g2"), {"g2"}, 20.5)
    m.on_status(lc, st(S.STATE_ALIGNED), {"g2"}, 21.0)
    assert [c.verb for _, c in sent] == ["goto", "stop", "goto", "stop"] and m.over
    assert m.outcomes["g2"]["result"] == "projected"


def test_daemon_run_is_deterministic_and_meets_the_alignment_targets(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    """`bimproj-sim run lab.yaml --daemon bimprojd`, twice, as fast as the host allows: in lockstep
    the real daemon's alignment lands on the same sim time with the same figures, and they meet
    issue #5's targets in the sim (matched ratio >= 95 %, mean plane distance <= 3 cm)."""
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
    sc.update(time_limit_s=8, time_scale=0)  # the daemon aligns at ~5 s; no goal is reached
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sc))
    reps = []
    for k in (1, 2):
        cmd = netns + f"{bin_dir / 'bimproj-sim'} run {tmp_path / 's.yaml'} --out {tmp_path / str(k)} --daemon {bin_dir / 'bimprojd'}"
        r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=180 * SLOWDOWN)
        assert r.returncode == 4, r.stderr  # time limit: the first goal is not reached in 8 s
        reps.append(json.loads((tmp_path / str(k) / "report.json").read_text()))
    a = reps[0]["alignment"]
    assert a["source"] == "ALIGNMENT" and a["outcome"] == "aligned" and a["accepted"]
    assert a["ratio"] >= 0.95 and a["dist_mean_m"] <= 0.03 and a["map_centre_err_m"] < 0.02, a

    def scored(rep: dict) -> dict:  # all but wall-clock durations and message counts
        al = {k: v for k, v in rep["alignment"].items() if k != "daemon"}
        return {"alignment": al, "attempts": rep["alignment_attempts"], "result": rep["result"],
                "first_state_s": rep["timing"]["first_state_s"], "arrival_s": rep["timing"].get("arrival_s")}

    assert scored(reps[0]) == scored(reps[1])


def test_daemon_projects_the_lab_layout_with_iou_95_for_every_object(tmp_path: Path, bin_dir: Path, netns: str) -> None:
    """The whole loop with the real daemon: planner, bimprojd (re-localised T_bim_map, EGL-rendered
    layout frames lit only in PROJECTING) and the sim casting them from the true projector pose. Every
    object of the lab (two sockets on the north wall, a grille high on the east wall) is projected and
    scored through the camera's lens. Bound: DESIGN's IoU >= 95 % and outline error <= 2 mm for every
    object (paper 98.98 / 66.23 / 53.41 %); see docs/render.md "Whole loop in the sim" for the
    figures measured over seeds."""
    sc = yaml.safe_load((ROOT / "config" / "scenarios" / "lab.yaml").read_text())
    sc.update(time_scale=0, time_limit_s=60)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sc))
    cmd = netns + f"{bin_dir / 'bimproj-sim'} run {tmp_path / 's.yaml'} --out {tmp_path / 'o'} --daemon {bin_dir / 'bimprojd'}"
    r = subprocess.run(["unshare", "--net", "sh", "-c", cmd], capture_output=True, text=True, timeout=300 * SLOWDOWN)
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    assert r.returncode == 0 and rep["result"] == "ok", (r.returncode, rep["errors"], r.stderr[-2000:])
    assert all(o["result"] == "projected" for o in rep["mission"]["outcomes"].values()), rep["mission"]
    best: dict[str, dict] = {}
    for p in rep["projection"]:  # the first cast frame per object: later ones follow the wall-clock frame timer
        best.setdefault(p["name"], p)
    assert set(best) == {"Socket 1", "Socket 2", "Grille"}, best
    for p in best.values():
        assert p["outline_source"] == "model" and p["visible_fraction"] == 1.0, p
        assert p["iou"] >= 0.95, p
        assert p["max_outline_err_mm"] is not None and p["max_outline_err_mm"] <= 2.0, p
    assert all(x["accepted"] for x in rep["relocalization"] if x["source"] == "RELOCALIZATION"), rep["relocalization"]


# ----------------------------------------------------------------------------- RELOCALIZATION scoring

RELOC_UTIME = runner.START_UTIME + 42 * runner.STEP_US
RELOC_STAND = transform.from_xyz_rpy([2.5, 2.5, 0.0], [0.0, 0.0, math.pi / 2])  # facing the north wall's sockets


def _reloc_run(lab: world.World, lab_ifc, tmp_path: Path, thresholds: str = "") -> runner.SimRun:
    """A SimRun of the lab without LCM or daemon: the robot's true pose at RELOC_UTIME is RELOC_STAND,
    and the PLAN has one goal g1 with the north wall's items (the sim scores the items of the goal)."""
    body = (f"model: {{ifc: {lab_ifc[0]}, cache_dir: {lab_ifc[1]}}}\ndate: {LAB_DATE.isoformat()}\n"
            "robot: {start: {x: 1.0, y: 1.0, yaw_deg: 0.0}}\nodometry: {random_map_frame: false}\n" + thresholds)
    r = runner.SimRun(scenario.load(_write(tmp_path, body)), tmp_path / "out", lab)
    # The truth is looked up at the message's utime, not taken from "now" (the robot started elsewhere)
    # nor from a neighbouring step (the sway moves the body between steps: here 1 cm and 0.1 deg).
    r.base_hist[RELOC_UTIME] = RELOC_STAND
    r.base_hist[RELOC_UTIME + runner.STEP_US] = RELOC_STAND @ transform.from_xyz_rpy([0.01, 0, 0], [0.0, math.radians(0.1), 0])
    M = msgs.TYPES
    items = [i for i in lab.items if i.base_guid == lab_ifc[2].walls["north"][0]]
    assert len(items) == 2  # the two sockets
    plan = M["plan_t"]()
    g = M["goal_t"]()
    g.id, g.num_items, g.item_guids = "g1", len(items), [i.guid for i in items]
    plan.num_goals, plan.goals = 1, [g]
    for it in items:
        li = M["layout_item_t"]()
        li.guid, li.name = it.guid, it.name
        plan.items.append(li)
    plan.num_items = len(plan.items)
    r.plan = M["plan_t"].decode(plan.encode())
    return r


def _reloc_msg(lab: world.World, lab_ifc, T_bim_base_est: np.ndarray, T_base_projector: np.ndarray,
               goal: str = "g1", outcome: int = 0, accepted: int = 1, attempt: int = 1):
    """A relocalization_t as bimprojd would publish it (the generated class, encoded and decoded): the
    static scan's planes are the lab's inner wall faces and floor exactly where they are, seen from
    RELOC_STAND (base frame), matched to their site-map surfaces; the estimate is T_bim_base_est."""
    M = msgs.TYPES
    m = M["relocalization_t"]()
    m.utime, m.attempt, m.goal_id, m.site_id = RELOC_UTIME, attempt, goal, lab.site_map.site_id
    m.outcome, m.accepted, m.reason = outcome, accepted, "" if outcome == 0 else "inlier ratio 0.41 < 0.6"
    m.has_estimate = 1
    for f, T in (("T_bim_base_prior", RELOC_STAND), ("T_bim_base", T_bim_base_est),
                 ("T_bim_projector", T_bim_base_est @ T_base_projector), ("T_bim_map", np.eye(4))):
        t, q = transform.to_quaternion(T)
        getattr(m, f).position, getattr(m, f).orientation = list(t), list(q)
    m.covariance = [1e-6 if k % 7 == 0 else 0.0 for k in range(36)]
    m.eigenvalues = [1.0] * 6
    m.sweeps, m.inlier_ratio, m.rms, m.register_time = 5, 0.93, 0.0041, 0.006
    truth = lab_ifc[2]
    Tbb = np.linalg.inv(RELOC_STAND)
    srf = [_inner(lab, truth.walls[k][0]) for k in ("north", "east", "south", "west")] + [_inner(lab, truth.floor[0])]
    for k, s in enumerate(srf):
        ring = scoring._outer(s)
        pl = M["map_plane_t"]()
        pl.centroid, pl.normal = list(Tbb[:3, :3] @ ring.mean(0) + Tbb[:3, 3]), list(Tbb[:3, :3] @ s.normal)
        pl.label = s.label
        m.planes.append(pl)
        mt = M["plane_match_t"]()
        mt.plane_index, mt.surface_guid, mt.surface_label = k, s.guid, s.label
        mt.surface_index = next(i for i, x in enumerate(lab.site_map) if x.guid == s.guid and np.allclose(x.normal, s.normal))
        m.matches.append(mt)
    m.num_planes, m.num_matches = len(m.planes), len(m.matches)
    sr = M["surface_residual_t"]()
    sr.surface_guid, sr.mean, sr.rms, sr.flagged, sr.num_points = srf[0].guid, 0.031, 0.033, 1, 900
    m.surfaces, m.num_surfaces = [sr], 1
    m.degenerate_directions, m.degenerate_kinds, m.num_degenerate = [[1.0, 0.0, 0.0]], [0], 1
    m.planes_detected, m.planes_matched = len(srf), len(srf)
    return M["relocalization_t"].decode(m.encode())


RELOC_THRESHOLDS = ("thresholds:\n  relocalization:\n    dist_mean_m: {max: 0.002}\n    dist_max_m: {max: 0.005}\n"
                    "    projector_err_mm_max: {max: 2.0}\n")


# report.json's keys, in order, as tools and other tests read them (sim/bimproj_sim/records.py builds them).
_T1 = ["detected", "matched", "ratio", "dist_mean_m", "dist_rmse_m", "dist_max_m", "normal_mean_deg", "normal_rmse_deg",
       "normal_max_deg"]
_EST = ["est_dist_mean_m", "est_dist_rmse_m", "est_dist_max_m", "est_normal_mean_deg", "est_normal_rmse_deg",
        "est_normal_max_deg"]
_MATCH = ["plane_index", "surface_index", "surface_guid", "surface_label", "correct", "dist_m", "normal_deg"]
REPORT_KEYS = {
    "alignment": [*_T1, "pose_err_m", "yaw_err_deg", "source", "attempt", "outcome", "accepted", "reason", "t_s", "score",
                  "runner_up_score", "matched_claimed", "matched_wrong", "matchable", "rot_err_deg", "map_centre_err_m",
                  "planes_total", *_EST, "daemon", "matches"],
    "alignment.daemon": [*_T1, "segment_time_s", "align_time_s", "map_points"],
    "alignment.matches": [_MATCH + ["est_dist_m", "est_normal_deg"], _MATCH[:5] + ["why"]],
    "alignment_attempts": ["attempt", "t_s", "outcome", "accepted", "reason", "detected", "matched", "pose_err_m",
                           "yaw_err_deg"],
    "relocalization": ["goal", "attempt", "t_s", "utime", "source", "outcome", "reason", "accepted", "has_estimate",
                       "items", *_T1, "pose_err_m", "yaw_err_deg", "rot_err_deg", "map_centre_err_m", "matched_claimed",
                       "matched_wrong", "matchable", "planes_total", *(k.replace("est_", "truth_") for k in _EST), *_EST,
                       "projector_err_mm_mean", "projector_err_mm_max", "projector_surface_err_mm_max",
                       "true_motion_mm_max", "projector_items", "matches", "daemon", "planes_dropped"],
    "relocalization.daemon": [*_T1, "inlier_ratio", "rms_m", "inliers", "iterations", "sweeps", "points_in", "points_used",
                              "collect_time_s", "register_time_s", "planes_time_s", "eigenvalues", "sigma", "degenerate",
                              "surfaces"],
    "relocalization.matches": _MATCH + ["truth_dist_m", "truth_normal_deg", "est_dist_m", "est_normal_deg"],
    "relocalization.projector_items": ["guid", "name", "points", "err_mm_mean", "err_mm_max", "surface_err_mm_max"],
}


def test_report_keys_keep_their_names_and_order(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    """The typed records write report.json with the keys it always had, in the same order."""
    run = _reloc_run(lab, lab_ifc, tmp_path)
    truth = lab_ifc[2]
    s = _inner(lab, truth.walls["east"][0])
    k = next(i for i, x in enumerate(lab.site_map) if x.guid == s.guid and np.allclose(x.normal, s.normal))
    a = _alignment_msg([(scoring._outer(s), s.normal, 1)], [(0, k, s.guid), (3, k, s.guid)], np.eye(4))
    run.on_alignment(msgs.channels.ALIGNMENT, a.encode())
    run.on_relocalization(msgs.channels.RELOCALIZATION, _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector).encode())
    rep = report.build_report(run, "ok", 1.0)
    al, (rl,) = rep["alignment"], rep["relocalization"]
    assert list(al) == REPORT_KEYS["alignment"] and list(al["daemon"]) == REPORT_KEYS["alignment.daemon"]
    assert [list(m) for m in al["matches"]] == REPORT_KEYS["alignment.matches"]
    assert [list(x) for x in rep["alignment_attempts"]] == [REPORT_KEYS["alignment_attempts"]]
    assert list(rl) == REPORT_KEYS["relocalization"] and list(rl["daemon"]) == REPORT_KEYS["relocalization.daemon"]
    assert {tuple(m) for m in rl["matches"]} == {tuple(REPORT_KEYS["relocalization.matches"])}
    assert [list(x) for x in rl["projector_items"]] == [REPORT_KEYS["relocalization.projector_items"]] * 2


def test_relocalization_with_the_true_pose_scores_zero(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    """A perfect RELOCALIZATION, through the sim's own handler (decode, truth at its utime, the goal's
    items from the PLAN): every error ~0, the daemon's figures copied, the thresholds pass."""
    run = _reloc_run(lab, lab_ifc, tmp_path, RELOC_THRESHOLDS)
    m = _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector)
    run.on_relocalization(msgs.channels.RELOCALIZATION, m.encode())
    rep = report.build_report(run, "ok", 1.0)
    (e,) = rep["relocalization"]
    assert e["source"] == "RELOCALIZATION" and e["goal"] == "g1" and e["attempt"] == 1 and e["outcome"] == "ok"
    assert e["accepted"] and e["items"] == 2
    assert e["detected"] == 5 and e["matched"] == 5 and e["ratio"] == 1.0
    assert e["dist_max_m"] < 1e-9 and e["normal_max_deg"] < 1e-5 and e["pose_err_m"] < 1e-9 and e["rot_err_deg"] < 1e-5
    assert e["projector_err_mm_max"] < 1e-6 and e["projector_surface_err_mm_max"] < 1e-6
    assert len(e["projector_items"]) == 2 and all(p["points"] == 5 for p in e["projector_items"])  # 4 corners + centre
    d = e["daemon"]
    assert d["inlier_ratio"] == pytest.approx(0.93) and d["rms_m"] == pytest.approx(0.0041)
    assert d["register_time_s"] == pytest.approx(0.006) and d["sigma"][0] == pytest.approx(1e-3)
    assert d["surfaces"] == [{"guid": lab_ifc[2].walls["north"][0], "surface_index": 0, "label": 0, "num_points": 900,
                              "mean_m": 0.031, "rms_m": 0.033, "flagged": True}]
    assert d["degenerate"] == [{"direction": [1.0, 0.0, 0.0], "kind": "translation"}]
    assert rep["thresholds"]["passed"] and rep["thresholds"]["failed"] == [], rep["thresholds"]
    assert len(rep["thresholds"]["checks"]) == 3
    md = report.markdown(rep)
    assert "## Re-localisation attempts" in md and "Thresholds of the scenario: **PASS**" in md


def test_relocalization_pose_error_is_reported_as_injected(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    """T_bim_base off by 5 mm (base x) and 0.2 deg yaw: pose, yaw and rotation errors are those; the plane
    distances are where the estimate puts each plane against its as-built surface; the projector error at
    each item point is how far the estimated pose carries it; the 2 mm threshold then fails."""
    run = _reloc_run(lab, lab_ifc, tmp_path, RELOC_THRESHOLDS)
    delta = transform.from_xyz_rpy([0.005, 0.0, 0.0], [0.0, 0.0, math.radians(0.2)])
    T_est = RELOC_STAND @ delta
    run.on_relocalization(msgs.channels.RELOCALIZATION, _reloc_msg(lab, lab_ifc, T_est, run.sc.T_base_projector).encode())
    rep = report.build_report(run, "ok", 1.0)
    (e,) = rep["relocalization"]
    assert e["pose_err_m"] == pytest.approx(0.005, abs=1e-9)
    assert e["yaw_err_deg"] == pytest.approx(0.2, abs=1e-6) and e["rot_err_deg"] == pytest.approx(0.2, abs=1e-6)
    # Plane by plane: the centroid moved by the error (T_est T_true^-1), measured along the surface's normal.
    truth = lab_ifc[2]
    E = T_est @ np.linalg.inv(RELOC_STAND)
    want = []
    for s in [_inner(lab, truth.walls[k][0]) for k in ("north", "east", "south", "west")] + [_inner(lab, truth.floor[0])]:
        c = scoring._outer(s).mean(0)
        want.append(abs(float(s.normal @ (E[:3, :3] @ c + E[:3, 3] - c))))
    assert e["dist_max_m"] == pytest.approx(max(want), abs=1e-9) and e["dist_mean_m"] == pytest.approx(np.mean(want), abs=1e-9)
    assert max(want) > 0.005  # the yaw about the stand moves far walls by more than the translation alone
    assert e["normal_max_deg"] == pytest.approx(0.2, abs=1e-6)  # walls turn by the yaw error, the floor not at all
    assert e["normal_mean_deg"] == pytest.approx(0.2 * 4 / 5, abs=1e-6)
    assert e["truth_dist_max_m"] < 1e-9  # the planes themselves are exact: every error is the estimate's
    # Projector error: an item point p is rendered at T_est^-1 p and lit at T_true of that.
    errs = []
    for it in (i for i in lab.items if i.base_guid == truth.walls["north"][0]):
        pts = np.vstack([lab.true_outline(it), lab.true_outline(it).mean(0)])
        b = (pts - RELOC_STAND[:3, 3]) @ RELOC_STAND[:3, :3]  # base frame
        Di = np.linalg.inv(delta)
        errs.append(np.linalg.norm(b @ Di[:3, :3].T + Di[:3, 3] - b, axis=1) * 1000)
    errs = np.concatenate(errs)
    assert e["projector_err_mm_max"] == pytest.approx(errs.max(), rel=1e-6)
    assert e["projector_err_mm_mean"] == pytest.approx(errs.mean(), rel=1e-6)
    assert 5.0 < e["projector_err_mm_max"] < 5.0 + 3.0 * math.radians(0.2) * 1000  # 5 mm plus the yaw at < 3 m
    t = rep["thresholds"]
    assert not t["passed"] and any("projector_err_mm_max" in f for f in t["failed"]), t
    assert any("dist_max_m" in f for f in t["failed"]), t


def test_relocalization_thresholds_fail_when_a_goal_never_relocalises(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    """No RELOCALIZATION at all, or only a refused one, or no goals: the thresholds fail, never pass
    vacuously. A figure nothing measured (no items, so no projector error) fails too."""
    run = _reloc_run(lab, lab_ifc, tmp_path, RELOC_THRESHOLDS)
    t = report.build_report(run, "incomplete", 1.0)["thresholds"]
    assert not t["passed"] and t["failed"] == ["relocalization goal g1: never re-localised (0 attempts)"]
    refused = _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector, outcome=2, accepted=0)
    run.on_relocalization(msgs.channels.RELOCALIZATION, refused.encode())
    rep = report.build_report(run, "incomplete", 1.0)
    t = rep["thresholds"]
    assert rep["relocalization"][0]["outcome"] == "poor_fit" and not rep["relocalization"][0]["accepted"]
    assert not t["passed"] and "never re-localised (1 attempts: #1 poor_fit: inlier ratio 0.41 < 0.6)" in t["failed"][0]
    assert "**FAIL**" in report.markdown(rep)
    # A goal the plan does not have is not the plan's goal g1 either.
    other = _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector, goal="g7", attempt=2)
    run.on_relocalization(msgs.channels.RELOCALIZATION, other.encode())
    t = report.build_report(run, "incomplete", 1.0)["thresholds"]
    assert not t["passed"] and "goal g1: never re-localised" in t["failed"][0]
    g7 = next(x for x in report.build_report(run, "incomplete", 1.0)["relocalization"] if x["goal"] == "g7")
    assert g7["projector_err_mm_max"] is None and g7["items"] == 0  # g7 has no items in the plan
    checks = report.check_thresholds(run.sc.thresholds, None, [report.reloc_entry(run.scores.relocs[-1])], ["g7"])
    assert not checks["passed"] and checks["failed"] == [
        "relocalization goal g7 attempt 2: projector_err_mm_max = not measured (needs projector_err_mm_max <= 2)"]
    run.plan = None
    t = report.build_report(run, "incomplete", 1.0)["thresholds"]
    assert not t["passed"] and t["failed"] == ["relocalization: no plan goals, so nothing re-localised"]


def test_relocalization_refused_threshold_needs_every_goal_refused(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    """`refused: degenerate` (the corridor): no attempt fails, an accepted attempt fails, a refusal
    with another outcome fails, and only a degenerate refusal of every goal passes."""
    run = _reloc_run(lab, lab_ifc, tmp_path, "thresholds:\n  relocalization:\n    refused: degenerate\n")
    t = report.build_report(run, "incomplete", 1.0)["thresholds"]
    assert not t["passed"] and t["failed"] == ["relocalization goal g1: must be refused as degenerate (no attempt)"]
    poor = _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector, outcome=2, accepted=0)
    run.on_relocalization(msgs.channels.RELOCALIZATION, poor.encode())
    t = report.build_report(run, "incomplete", 1.0)["thresholds"]
    assert not t["passed"] and "#1 poor_fit" in t["failed"][0]
    run.scores.relocs.clear()
    deg = _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector, outcome=1, accepted=0)
    run.on_relocalization(msgs.channels.RELOCALIZATION, deg.encode())
    t = report.build_report(run, "incomplete", 1.0)["thresholds"]
    assert t["passed"], t
    ok = _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector, attempt=2)
    run.on_relocalization(msgs.channels.RELOCALIZATION, ok.encode())
    t = report.build_report(run, "incomplete", 1.0)["thresholds"]
    assert not t["passed"] and "accepted" in t["failed"][0]
    with pytest.raises(scenario.ScenarioError, match="refused"):
        scenario._thresholds({"relocalization": {"refused": "ok"}})


def test_relocalization_is_held_in_lockstep_and_scored_at_its_step(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    """In lockstep mode RELOCALIZATION waits with the daemon's other messages and is scored only once a
    STATUS shows the daemon's time has reached its utime."""
    run = _reloc_run(lab, lab_ifc, tmp_path)

    class Bus:
        def __init__(self) -> None:
            self.subs: dict[str, object] = {}

        def subscribe(self, channel: str, handler: object) -> None:
            self.subs[channel] = handler

        def fileno(self) -> int:
            return -1

    run.lc, run.lockstep = Bus(), True
    run.subscribe()
    m = _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector)
    run.lc.subs[msgs.channels.RELOCALIZATION](msgs.channels.RELOCALIZATION, m.encode())
    assert run.scores.relocs == [] and len(run.held) == 1 and run.held[0][0] == RELOC_UTIME
    run.daemon_now = RELOC_UTIME - 1
    assert run._lockstep_wait(None, 0.0) is None and run.scores.relocs == []  # not yet: stamped after the daemon's now
    run.daemon_now = RELOC_UTIME
    assert run._lockstep_wait(None, 0.0) is None and len(run.scores.relocs) == 1 and run.held == []


@pytest.mark.parametrize("body,needle", [
    ("thresholds: {relocalisation: {}}\n", "thresholds: unknown key(s) relocalisation"),
    ("thresholds: {relocalization: {dist_mean_cm: {max: 0.2}}}\n", "thresholds.relocalization: unknown key(s) dist_mean_cm"),
    ("thresholds: {relocalization: {dist_mean_m: 0.002}}\n", "thresholds.relocalization.dist_mean_m: expected a mapping"),
    ("thresholds: {relocalization: {dist_mean_m: {below: 0.002}}}\n", "dist_mean_m: unknown key(s) below"),
    ("thresholds: {relocalization: {dist_mean_m: {}}}\n", "dist_mean_m: expected {min: x} and/or {max: x}"),
    ("thresholds: {alignment: {ratio: {min: 0.9, max: 0.5}}}\n", "thresholds.alignment.ratio: min 0.9 is above max 0.5"),
    ("thresholds: {alignment: {ratio: {min: .nan}}}\n", "thresholds.alignment.ratio.min: expected a finite number"),
])
def test_invalid_thresholds_one_line(tmp_path: Path, body: str, needle: str) -> None:
    with pytest.raises(scenario.ScenarioError) as e:
        scenario.load(_write(tmp_path, "model: {generate: lab}\n" + body))
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_shipped_scenarios_carry_relocalization_thresholds() -> None:
    """Every shipped scenario the robot can re-localise in has issue 8's targets as thresholds; the lab's
    are the issue's numbers exactly; the stacked identical storeys instead require that nothing was
    accepted over the whole building (stacked_storeys_site) and be served inside the plan's work zone,
    the corridor that every stand is refused as degenerate; the symmetric room (the door
    decides) that a claim is the right one."""
    sc = {f.stem: scenario.load(f) for f in shipped_scenarios()}
    assert sc["lab"].thresholds["relocalization"] == {"dist_mean_m": {"max": 0.002}, "dist_max_m": {"max": 0.005},
                                                      "projector_err_mm_max": {"max": 2.0}}
    for name, s in sc.items():
        if name == "symmetric_room":
            assert s.thresholds["alignment"] == {"matched_wrong": {"max": 0}, "pose_err_m": {"max": 0.03}}
            assert s.thresholds["relocalization"] == sc["lab"].thresholds["relocalization"]
        elif name == "stacked_storeys_site":  # the whole-building search: identical storeys, nothing claimed
            assert "relocalization" not in s.thresholds and s.thresholds["alignment"] == {"accepted": {"max": 0}}
            assert ("align.zone", "site") in s.daemon_config
        elif name == "stacked_storeys":  # the plan's work zone holds the middle storey: served (issue 12)
            assert s.thresholds["alignment"] == {"accepted": {"min": 1}, "ratio": {"min": 0.95},
                                                 "map_centre_err_m": {"max": 0.03}, "matched_wrong": {"max": 0}}
            assert s.thresholds["relocalization"] == sc["lab"].thresholds["relocalization"]
        elif name == "corridor":  # no end wall in view: every stand must be refused, never projected from
            assert s.thresholds["relocalization"] == {"refused": "degenerate"}
        elif name in ("lab_faults", "lab_sigkills"):  # the lit frames' invariants under injected faults (issue 13)
            assert s.thresholds == {"faults": {"stale_pose_frames": {"max": 0}, "moving_lit_frames": {"max": 0},
                                               "misplaced_lit_frames": {"max": 0}}}
        elif name == "mirrored_house_off_plan":  # walls 5-10 cm off in view: refuse rather than light off
            assert s.thresholds["relocalization"] == {"refused": "poor_fit"}
            assert s.thresholds["alignment"]["matched_wrong"] == {"max": 0}
        elif name == "mirrored_house":  # every wall up to 2 cm off: the as-built bounds of rooms3_living (a
            # room built shifted from its drawing, both opposite walls out the same way, shifts every stand
            # by as much: no registration to the BIM can see it; per-seed shifts in the file)
            assert s.thresholds["relocalization"] == {"dist_mean_m": {"max": 0.012}, "dist_max_m": {"max": 0.025},
                                                      "projector_err_mm_max": {"max": 25.0}}
            assert s.thresholds["alignment"]["matched_wrong"] == {"max": 0}
        else:
            assert set(s.thresholds["relocalization"]) >= {"dist_mean_m", "dist_max_m", "projector_err_mm_max"}, name


def test_projector_error_rigid_and_on_the_surface() -> None:
    """A 10 cm item 3 m straight ahead on a wall (y = 3): an estimate 5 mm off along the wall's normal
    moves every point by 5 mm, but its light lands almost where it should (only the ray's slope at the
    corners shows); 5 mm along the wall lands 5 mm off. A ray parallel to the wall never lands."""
    s = 0.05
    outline = np.array([[-s, 3.0, 1 - s], [s, 3.0, 1 - s], [s, 3.0, 1 + s], [-s, 3.0, 1 + s]])
    items = [("G", "item", outline, np.array([0.0, -1.0, 0.0]))]
    T_true = transform.from_xyz_rpy([0.0, 0.0, 1.0], [-math.pi / 2, 0.0, 0.0])  # optical z along +y
    assert np.allclose(T_true[:3, 2], [0, 1, 0])
    e = scoring.projector_error(transform.from_xyz_rpy([0, 0.005, 0], [0, 0, 0]) @ T_true, T_true, items)
    assert e.err_mm_max == pytest.approx(5.0, abs=1e-9) and e.err_mm_mean == pytest.approx(5.0)
    # The estimate is 5 mm nearer the wall, so the light leaves 5 mm short of it: a corner's ray from the
    # true centre through p - 5 mm y meets the wall at its radial offset r times 3 / 2.995.
    r = math.hypot(s, s)
    assert e.surface_err_mm_max == pytest.approx(1000 * r * (3.0 / 2.995 - 1), rel=1e-6)
    assert e.items[0].points == 5
    e = scoring.projector_error(transform.from_xyz_rpy([0.005, 0, 0], [0, 0, 0]) @ T_true, T_true, items)
    assert e.surface_err_mm_max == pytest.approx(5.0, abs=1e-9)
    side = [("G", "item", outline, np.array([1.0, 0.0, 0.0]))]  # a base plane containing the projector's rays
    assert scoring.projector_error(T_true, T_true, side).surface_err_mm_max == math.inf
    assert scoring.projector_error(T_true, T_true, []).err_mm_max is None


def test_relocalization_reports_the_body_motion_during_its_scan(lab: world.World, lab_ifc, tmp_path: Path) -> None:
    """true_motion_mm_max: how far the goal's item points moved with the true projector over the scan's
    sweeps before the utime (here a 0.1 deg roll half a sweep period earlier; earlier steps not counted)."""
    run = _reloc_run(lab, lab_ifc, tmp_path)
    run.base_hist = {RELOC_UTIME: RELOC_STAND}
    roll = RELOC_STAND @ transform.from_xyz_rpy([0, 0, 0], [math.radians(0.1), 0, 0])
    period = int(1e6 / run.sc.lidar_rate_hz)
    run.base_hist[RELOC_UTIME - period // 2] = roll
    run.base_hist[RELOC_UTIME - 5 * period - runner.STEP_US] = RELOC_STAND @ transform.from_xyz_rpy([1, 0, 0], [0, 0, 0])
    run.on_relocalization(msgs.channels.RELOCALIZATION, _reloc_msg(lab, lab_ifc, RELOC_STAND, run.sc.T_base_projector).encode())
    (e,) = report.build_report(run, "ok", 1.0)["relocalization"]
    Tp = RELOC_STAND @ run.sc.T_base_projector
    want = scoring.projector_error(roll @ run.sc.T_base_projector, Tp,
                                   [(i.guid, i.name, lab.true_outline(i), i.normal) for i in lab.items
                                    if i.base_guid == lab_ifc[2].walls["north"][0]]).err_mm_max
    assert want is not None and 1.0 < want < 10.0  # 0.1 deg at a few metres
    assert e["true_motion_mm_max"] == pytest.approx(want, rel=1e-9) and e["projector_err_mm_max"] < 1e-6
