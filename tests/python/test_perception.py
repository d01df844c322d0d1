# SPDX-License-Identifier: Apache-2.0
"""Perception through the Python bindings: a synthetic room scanned into a local map,
segmented, aligned to its site map; bad input raises the documented errors."""

from __future__ import annotations

import math

import bimproj
import numpy as np
import pytest
from bimproj import Label, SiteMap, transform
from bimproj.perception import Alignment, LocalMap, OpeningType, Orientation, Outcome, PlaneSet

L, W, H = 7.5, 4.8, 2.7
X0, Y0 = 520.0, 140.0
DOOR = (1.2, 2.1, 0.9)  # start along wall 0, end, height... (u0, u1) and height below
WIN = (1.0, 2.4, 1.0, 2.0)  # wall 1: u0, u1, z0, z1


def _room_site(door: bool = True, window: bool = True) -> SiteMap:
    m = SiteMap()
    c = np.array([[X0, Y0], [X0 + L, Y0], [X0 + L, Y0 + W], [X0, Y0 + W]])
    for w in range(4):
        a, b = c[w], c[(w + 1) % 4]
        # counter-clockwise seen from inside the room: normal points inwards
        ring = [[*a, 0], [*a, H], [*b, H], [*b, 0]]
        rings = None
        d = (b - a) / np.linalg.norm(b - a)
        if w == 0 and door:
            p0, p1 = a + d * 1.2, a + d * 2.1
            ring += [[*p0, 0], [*p1, 0], [*p1, 2.1], [*p0, 2.1]]
            rings = [0, 4]
        if w == 1 and window:
            p0, p1 = a + d * WIN[0], a + d * WIN[1]
            ring += [[*p0, WIN[2]], [*p1, WIN[2]], [*p1, WIN[3]], [*p0, WIN[3]]]
            rings = [0, 4]
        m.add_surface(f"w{w}", Label.WALL, np.array(ring, float), ring_start=rings)
    m.add_surface("floor", Label.FLOOR, np.array([[*p, 0] for p in c], float))
    m.add_surface("ceiling", Label.CEILING, np.array([[*p, H] for p in c[::-1]], float))
    return m


def _sample(site: SiteMap, rng: np.random.Generator, density: float = 250.0, sigma: float = 0.02) -> np.ndarray:
    pts = []
    for s in site:
        nrm = s.normal
        ref = np.array([0, 0, 1.0]) if abs(nrm[2]) < 0.9 else np.array([1.0, 0, 0])
        u = np.cross(ref, nrm)
        u /= np.linalg.norm(u)
        v = np.cross(nrm, u)
        o = s.vertices[0]
        uv = (s.vertices - o) @ np.stack([u, v], 1)
        rings = list(s.ring_start) + [len(uv)]
        outer = uv[rings[0]:rings[1]]
        lo, hi = outer.min(0), outer.max(0)
        k = int(np.prod(hi - lo) * density)
        q = lo + rng.random((k, 2)) * (hi - lo)
        keep = np.ones(k, bool)
        for r in range(1, len(rings) - 1):
            hole = uv[rings[r]:rings[r + 1]]
            hlo, hhi = hole.min(0), hole.max(0)
            keep &= ~np.all((q > hlo) & (q < hhi), axis=1)
        q = q[keep]
        pts.append(o + q[:, :1] * u + q[:, 1:] * v + rng.normal(0, sigma, (len(q), 3)))
    return np.concatenate(pts)


def test_scan_segment_align_recovers_truth() -> None:
    rng = np.random.default_rng(8)
    site = _room_site()
    T_bim_map = transform.from_xyz_rpy([X0 + 13.0, Y0 - 7.0, 0.2], [0, 0, 2.6])
    T_map_bim = transform.inverse(T_bim_map)
    pts_map = transform.apply(T_map_bim, _sample(site, rng))
    lm = LocalMap(voxel_size=0.04)
    base = transform.apply(T_map_bim, np.array([[X0 + 3, Y0 + 2, 0.6]]))[0]
    T_map_base = transform.from_xyz_rpy(base, [0, 0, 0.3])
    lm.add_odometry(1_000_000, T_map_base)
    lm.add_scan(1_000_000, transform.apply(transform.inverse(T_map_base), pts_map))
    assert lm.stats()["scans_added"] == 1
    np.testing.assert_allclose(lm.pose(), T_map_base, atol=1e-9)
    planes = PlaneSet()
    planes.segment_local_map(lm)
    walls = [p for p in planes if p.label == Label.WALL]
    assert len(walls) == 4
    assert sum(p.label == Label.FLOOR for p in planes) == 1
    assert sum(p.label == Label.CEILING for p in planes) == 1
    assert all(p.orientation == Orientation.VERTICAL for p in walls)
    kinds = sorted(o.type for p in walls for o in p.openings)
    assert kinds == [OpeningType.DOOR, OpeningType.WINDOW]
    res = Alignment().run(planes, site)
    assert res.outcome == Outcome.ALIGNED, res.reason
    assert res.T_bim_map is not None
    ang, dist = transform.distance(res.T_bim_map, T_bim_map)
    assert dist < 0.05 and ang < math.radians(0.5)
    assert res.metrics["matched"] == 6 and res.metrics["distance_mean"] < 0.03
    assert res.best is not None and math.isclose(res.best.score, res.best.n_geom + 0.6 * res.best.n_sem)


def test_symmetric_room_is_ambiguous_and_claims_nothing() -> None:
    rng = np.random.default_rng(9)
    site = _room_site(door=False, window=False)
    planes = PlaneSet()
    planes.segment(_sample(site, rng) - [X0, Y0, 0])
    res = Alignment().run(planes, site)
    assert res.outcome == Outcome.AMBIGUOUS
    assert res.T_bim_map is None and res.second is not None


def test_bad_input_raises_documented_errors() -> None:
    lm = LocalMap()
    with pytest.raises(bimproj.InvalidArgumentError):
        lm.add_scan(0, np.zeros((0, 3)))
    with pytest.raises(bimproj.StateError):  # no odometry yet
        lm.add_scan(0, np.ones((3, 3)))
    lm.add_odometry(0, np.eye(4))
    with pytest.raises(bimproj.NotFiniteError):
        lm.add_scan(0, np.full((4, 3), np.nan))
    assert lm.stats()["points_non_finite"] == 4
    with pytest.raises(bimproj.OutOfRangeError, match="jump"):
        lm.add_odometry(100_000, transform.from_xyz_rpy([5, 0, 0], [0, 0, 0]))
    with pytest.raises(bimproj.NotFoundError):
        lm.set_param("nope", 1)
    with pytest.raises(bimproj.InvalidArgumentError):
        lm.add_scan(0, np.ones((3, 2)))
    ps = PlaneSet()
    with pytest.raises(bimproj.NotFiniteError):
        ps.segment(np.full((10, 3), np.inf))
    with pytest.raises(bimproj.StateError):
        ps.segment_local_map(LocalMap())
    ps.add([0, 0, 1], [1, 0, 0], Label.WALL, [[0, -1, 0], [0, 1, 0], [0, 1, 2], [0, -1, 2]])
    res = Alignment().run(ps, _room_site())
    assert res.outcome == Outcome.INSUFFICIENT and res.T_bim_map is None and res.best is None
    al = Alignment(min_score=4.0)
    assert al.get_param("min_score") == 4.0
    with pytest.raises(bimproj.OutOfRangeError):
        al.set_param("min_cos", 2.0)


def test_a_plane_in_front_of_a_wall_does_not_pull_the_alignment() -> None:
    """A cabinet 9 cm in front of a wall passes the paper's match gates (<= 0.2 m) and is matched
    to it; the robust last refinement round keeps it from dragging the estimate (plain least
    squares, refine_robust_scale = 0, is ~3 cm off at the room centre)."""
    rng = np.random.default_rng(1)
    site = _room_site()
    pts = _sample(site, rng)
    behind = (pts[:, 0] > X0 + L - 0.05) & (pts[:, 1] > Y0 + 1.5) & (pts[:, 1] < Y0 + 3.5) & (pts[:, 2] < 2.0)
    k = 1000
    cabinet = np.stack([np.full(k, X0 + L - 0.09), Y0 + 1.5 + 2.0 * rng.random(k), 2.0 * rng.random(k)], 1)
    pts = np.concatenate([pts[~behind], cabinet + rng.normal(0, 0.02, (k, 3))])
    T_bim_map = transform.from_xyz_rpy([X0 + 13.0, Y0 - 7.0, 0.2], [0, 0, 2.6])
    planes = PlaneSet()
    planes.segment(transform.apply(transform.inverse(T_bim_map), pts))
    centre = np.array([[X0 + L / 2, Y0 + W / 2, 1.0]])
    centre_map = transform.apply(transform.inverse(T_bim_map), centre)

    def error_at_centre(**settings: float) -> float:
        res = Alignment(**settings).run(planes, site)
        assert res.outcome == Outcome.ALIGNED, res.reason
        assert res.metrics["matched"] == 7  # four walls, floor, ceiling and the cabinet (on the east wall)
        return float(np.linalg.norm(transform.apply(res.T_bim_map, centre_map) - centre))

    plain, robust = error_at_centre(refine_robust_scale=0.0), error_at_centre()
    assert plain > 0.02 and robust < 0.005, (plain, robust)
