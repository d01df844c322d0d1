# SPDX-License-Identifier: Apache-2.0
"""Re-localisation against known truth (issue #8's acceptance tests).

Static scans are ray-cast with the sim's OS1-32 model (3 sweeps, sigma 1.5 cm) in the sim's IFC
lab and in synthetic rooms; the prior is the truth perturbed as the aligned pose would be.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from bimproj import Label, SiteMap, simcore, transform
from bimproj.relocalization import Relocalizer, RelocOutcome

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "sim"))

import _reloc_synth as rs  # noqa: E402
from bimproj.planning import labmodel  # noqa: E402
from bimproj_sim import ifcworld, world  # noqa: E402


@pytest.fixture(scope="module")
def lab_ifc(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("reloc-lab")
    labmodel.generate_lab(d / "lab.ifc")
    return d / "lab.ifc", d / "cache"


def _lab(lab_ifc: tuple[Path, Path]) -> world.World:
    return ifcworld.from_ifc(lab_ifc[0], "lab", lab_ifc[1], labmodel.LabParams().task_date)


def _stands(w: world.World, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    out = []
    for _ in range(n):
        xy = rng.uniform(w.interior_min + 0.8, w.interior_max - 0.8)
        out.append(transform.from_xyz_rpy([xy[0], xy[1], w.floor_z], [0, 0, rng.uniform(-math.pi, math.pi)]))
    return out


def _relocalizer(site: SiteMap) -> Relocalizer:
    rl = Relocalizer(sensor_z=float(rs.T_BASE_LIDAR[2, 3]))
    rl.set_site_map(site)
    return rl


def test_lab_from_starts_up_to_30cm_5deg_within_2mm_005deg(lab_ifc) -> None:
    w = _lab(lab_ifc)
    rl = _relocalizer(w.site_map)
    rng = np.random.default_rng(11)
    for k, T in enumerate(_stands(w, rng, 6)):
        pts = rs.static_scan(w, T, seed=k)
        r = rl.run(pts, rs.perturbed(T, rng, 0.3, 5.0))
        assert r.outcome == RelocOutcome.OK, r.reason
        dt, dr = rs.pose_error(r.T_bim_base, T)
        assert dt <= 0.002 and dr <= 0.05, (k, dt, dr)
        assert r.metrics["inlier_ratio"] > 0.8 and r.metrics["rms"] < 0.02
        assert np.all(np.isfinite(r.covariance)) and np.all(np.diag(r.covariance) > 0)
        # The covariance is optimistic (points are not independent) but of the right order.
        assert math.sqrt(np.trace(r.covariance[:3, :3])) < 0.002


def test_lab_with_a_fifth_of_the_points_on_clutter_within_3mm(lab_ifc) -> None:
    w = _lab(lab_ifc)
    base = len(w.elements)
    world.apply_deviations(w, [{"type": "clutter", "count": 8}], np.random.default_rng(3))
    v, t, te, guids = w.mesh_arrays()
    rc = simcore.Raycaster(v, t, te)
    rl = _relocalizer(w.site_map)
    rng = np.random.default_rng(5)
    shares = []
    for k, T in enumerate(_stands(w, rng, 5)):
        s = simcore.Lidar("os1-32", range_noise_m=0.015).scan(rc, T @ rs.T_BASE_LIDAR, seed=k)
        shares.append(float(np.mean(s.element >= base)))
        pts = rs.static_scan(w, T, seed=k)
        r = rl.run(pts, rs.perturbed(T, rng, 0.3, 5.0))
        assert r.outcome == RelocOutcome.OK, r.reason
        dt, dr = rs.pose_error(r.T_bim_base, T)
        assert dt <= 0.003 and dr <= 0.05, (k, dt, dr)
    assert np.mean(shares) >= 0.2, shares  # the test really is 20 % clutter


@pytest.mark.parametrize("prior", [(0.01, 0.1), (0.3, 5.0)])
def test_lab_moved_wall_is_named_and_does_not_pull_the_pose(lab_ifc, prior) -> None:
    """The north wall 5 cm into the room. From the aligned pose (1 cm) and from far off (0.3 m):
    the closed door leaf in the south wall sides with the south wall, so the pose that blames the
    north wall alone is the better explanation."""
    w = _lab(lab_ifc)
    north = w.roles["wall-north"]
    world.apply_deviations(w, [{"type": "wall_moved", "guid": north, "offset_m": 0.05}], np.random.default_rng(0))
    rl = _relocalizer(w.site_map)
    rng = np.random.default_rng(7)
    for k, T in enumerate(_stands(w, rng, 4)):
        r = rl.run(rs.static_scan(w, T, seed=k), rs.perturbed(T, rng, *prior))
        assert r.outcome == RelocOutcome.OK, r.reason
        dt, _ = rs.pose_error(r.T_bim_base, T)
        assert dt <= 0.003, (k, dt)
        flagged = [s for s in r.surfaces if s.flagged]
        assert [s.guid for s in flagged] == [north], [(s.guid, s.mean) for s in flagged]
        assert abs(flagged[0].mean - 0.05) < 0.005


def test_two_explanations_without_a_tie_breaker_are_refused(lab_ifc) -> None:
    """Door open (no leaf to side with either wall) and a far prior: a moved north wall and a
    moved south wall explain the scan equally; the run must refuse, never pick one."""
    w = _lab(lab_ifc)
    world.apply_deviations(w, [{"type": "wall_moved", "guid": w.roles["wall-north"], "offset_m": 0.05},
                               {"type": "door", "guid": w.roles["door"], "state": "open"}], np.random.default_rng(0))
    rl = _relocalizer(w.site_map)
    rng = np.random.default_rng(8)
    outcomes = []
    for k, T in enumerate(_stands(w, rng, 4)):
        r = rl.run(rs.static_scan(w, T, seed=k), rs.perturbed(T, rng, 0.3, 5.0))
        dt, _ = rs.pose_error(r.T_bim_base, T)
        outcomes.append(r.outcome)
        assert r.outcome != RelocOutcome.OK or dt <= 0.003, (k, dt, r.reason)  # never a wrong claim
    assert RelocOutcome.POOR_FIT in outcomes  # and the ambiguity is seen, not luck


def _scene(quads: dict[str, tuple[Label, list[tuple[float, float, float]]]], inside: np.ndarray):
    sm = SiteMap()
    verts, tris = [], []
    for name, (label, q) in quads.items():
        v = np.asarray(q, float)
        nrm = np.cross(v[1] - v[0], v[2] - v[0])
        if nrm @ (inside - v.mean(axis=0)) < 0:  # normals towards the free side
            v = v[::-1].copy()
        sm.add_surface(name, label, v, ifc_class="IfcWall" if label == Label.WALL else "IfcSlab")
        base = 4 * len(verts)
        verts.append(v)
        tris += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return sm, simcore.Raycaster(np.concatenate(verts), np.asarray(tris, np.int64))


def _scan_in(rc: simcore.Raycaster, T: np.ndarray, sweeps: int = 3) -> np.ndarray:
    li = simcore.Lidar("os1-32", range_noise_m=0.015)
    Tl = rs.T_BASE_LIDAR
    return np.concatenate([li.scan(rc, T @ Tl, seed=k).points.astype(np.float64) @ Tl[:3, :3].T + Tl[:3, 3]
                           for k in range(sweeps)]).astype(np.float32)


def test_single_flat_wall_is_degenerate_along_it() -> None:
    L = 200.0  # a wall and a floor to the horizon: nothing fixes the position along the wall
    sm, rc = _scene({
        "floor": (Label.FLOOR, [(-L, -L, 0), (L, -L, 0), (L, 3, 0), (-L, 3, 0)]),
        "wall": (Label.WALL, [(-L, 3, 0), (L, 3, 0), (L, 3, 3), (-L, 3, 3)]),
    }, inside=np.array([0.0, 0.0, 1.0]))
    T = transform.from_xyz_rpy([0.0, 0.0, 0.0], [0, 0, 0.3])
    r = _relocalizer(sm).run(_scan_in(rc, T), rs.perturbed(T, np.random.default_rng(1), 0.05, 1.0))
    assert r.outcome == RelocOutcome.DEGENERATE, r.reason
    assert any(d.kind == "translation" and abs(d.direction[0]) > 0.95 for d in r.degenerate), r.degenerate
    assert "translation along (1.00, 0.00, 0.00)" in r.reason


def test_featureless_corridor_is_degenerate_along_its_axis() -> None:
    L, W, H = 300.0, 2.0, 2.6
    sm, rc = _scene({
        "floor": (Label.FLOOR, [(-L, 0, 0), (L, 0, 0), (L, W, 0), (-L, W, 0)]),
        "ceiling": (Label.CEILING, [(-L, 0, H), (L, 0, H), (L, W, H), (-L, W, H)]),
        "left": (Label.WALL, [(-L, 0, 0), (L, 0, 0), (L, 0, H), (-L, 0, H)]),
        "right": (Label.WALL, [(-L, W, 0), (L, W, 0), (L, W, H), (-L, W, H)]),
    }, inside=np.array([0.0, W / 2, H / 2]))
    T = transform.from_xyz_rpy([0.0, 1.0, 0.0], [0, 0, 0.1])
    r = _relocalizer(sm).run(_scan_in(rc, T), rs.perturbed(T, np.random.default_rng(2), 0.05, 1.0))
    assert r.outcome == RelocOutcome.DEGENERATE, r.reason
    assert any(d.kind == "translation" and abs(d.direction[0]) > 0.95 for d in r.degenerate), r.degenerate


def test_bad_scans_give_an_outcome_and_a_reason_never_a_pose(lab_ifc) -> None:
    w = _lab(lab_ifc)
    rl = _relocalizer(w.site_map)
    T = _stands(w, np.random.default_rng(4), 1)[0]
    for pts in (np.zeros((0, 3), np.float32), np.full((5000, 3), np.nan, np.float32)):
        r = rl.run(pts, T)
        assert r.outcome == RelocOutcome.NO_DATA and "usable points" in r.reason and r.T_bim_base is None
    # No surface in range: a scan of something 500 m away from the site.
    far = rs.static_scan(w, T, seed=1) + np.float32(500.0)
    r = rl.run(far, T)
    assert r.outcome == RelocOutcome.NO_DATA and r.reason
    # A site map without the surfaces the scan sees: a box room elsewhere.
    other, _ = _scene({"floor": (Label.FLOOR, [(100, 100, 0), (104, 100, 0), (104, 104, 0), (100, 104, 0)]),
                       "wall": (Label.WALL, [(100, 104, 0), (104, 104, 0), (104, 104, 3), (100, 104, 3)])},
                      inside=np.array([102.0, 102.0, 1.0]))
    rl2 = _relocalizer(other)
    r = rl2.run(rs.static_scan(w, T, seed=2), T)
    assert r.outcome == RelocOutcome.NO_DATA and "site-map surface" in r.reason
