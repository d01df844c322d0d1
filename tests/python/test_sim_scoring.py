# SPDX-License-Identifier: Apache-2.0
"""The sim's scorer on shapely / scipy gives the answers of the hand-rolled loops it replaced.

The former implementations are kept here, and only here, as the reference: even-odd point in
polygon, grid-sampled IoU, nearest-segment and nearest-point loops, run-wise flood fills, shifted
erosions and the rolled robot-radius inflation. Random polygons and random blobby grids, fixed seeds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from bimproj_sim import robot, scoring

F = np.ndarray


# ----------------------------------------------------------------------------- the former code

def old_points_in_polygon(pts: F, rings: Sequence[F]) -> np.ndarray:
    inside = np.zeros(len(pts), dtype=bool)
    x, y = pts[:, 0], pts[:, 1]
    for ring in rings:
        xj, yj = np.roll(ring[:, 0], 1), np.roll(ring[:, 1], 1)
        for (xa, ya, xb, yb) in zip(ring[:, 0], ring[:, 1], xj, yj, strict=False):
            cond = (ya > y) != (yb > y)
            with np.errstate(divide="ignore", invalid="ignore"):
                xc = (xb - xa) * (y - ya) / (yb - ya) + xa
            inside ^= cond & (x < xc)
    return inside


def old_polygon_area(ring: F) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * abs(float(x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def old_polygon_iou(a: F, b: F, step: float | None = None) -> float:
    lo = np.minimum(a.min(0), b.min(0))
    hi = np.maximum(a.max(0), b.max(0))
    step = step or float((hi - lo).max() / 1000)
    xs = np.arange(lo[0] + step / 2, hi[0], step)
    ys = np.arange(lo[1] + step / 2, hi[1], step)
    g = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    ia, ib = old_points_in_polygon(g, [a]), old_points_in_polygon(g, [b])
    u = (ia | ib).sum()
    return float((ia & ib).sum() / u) if u else 0.0


def old_seg_dist(p: F, segs_a: F, segs_b: F) -> F:
    best = np.full(len(p), np.inf)
    for a, b in zip(segs_a, segs_b, strict=False):
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(ab @ ab, 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (a + t[:, None] * ab), axis=1))
    return best


def old_nearest_max(samples: F, pts: F) -> float:
    d2 = 0.0
    for chunk in np.array_split(samples, max(1, len(samples) // 512)):
        dd = np.sqrt(((chunk[:, None, :] - pts[None, :, :]) ** 2).sum(-1)).min(1)
        d2 = max(d2, float(dd.max()))
    return d2


def old_along_rows(out: np.ndarray, fr: np.ndarray) -> np.ndarray:
    H, W = fr.shape
    run = np.cumsum(~fr, axis=1) + np.arange(H)[:, None] * (W + 1)
    has = np.bincount(run[out & fr], minlength=H * (W + 1)) > 0
    return fr & has[run]


def old_flood(seed: np.ndarray, mask: np.ndarray) -> np.ndarray:
    out = seed & mask
    while True:
        new = old_along_rows(out, mask)
        new = old_along_rows(new.T.copy(), mask.T.copy()).T
        if (new == out).all():
            return out
        out = new


def old_dilate4(a: np.ndarray) -> np.ndarray:
    d = a.copy()
    d[1:] |= a[:-1]
    d[:-1] |= a[1:]
    d[:, 1:] |= a[:, :-1]
    d[:, :-1] |= a[:, 1:]
    return d


def old_erode(a: np.ndarray, passes: int) -> np.ndarray:
    for k in range(passes):
        p = np.pad(a, 1)
        e = p[1:-1, 1:-1] & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
        if k % 2:
            e &= p[:-2, :-2] & p[:-2, 2:] & p[2:, :-2] & p[2:, 2:]
        a = e
    return a


def old_fill_enclosed(lit: np.ndarray) -> np.ndarray:
    free = ~lit
    outside = np.zeros_like(lit)
    outside[0, :] |= free[0, :]
    outside[-1, :] |= free[-1, :]
    outside[:, 0] |= free[:, 0]
    outside[:, -1] |= free[:, -1]
    while True:
        new = old_along_rows(outside, free)
        new = old_along_rows(new.T.copy(), free.T.copy()).T
        if (new == outside).all():
            return ~outside
        outside = new


def old_boundary(region: np.ndarray) -> np.ndarray:
    p = np.pad(region, 1)
    inner = p[1:-1, 1:-1] & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return region & ~inner


def old_inflate(occ: np.ndarray, r: int) -> np.ndarray:
    inflated = occ.copy()
    for di in range(-r, r + 1):
        for dj in range(-r, r + 1):
            if di * di + dj * dj <= r * r:
                inflated |= np.roll(np.roll(occ, di, 0), dj, 1)
    return inflated


# ----------------------------------------------------------------------------- inputs

def star_polygon(rng: np.random.Generator, n: int) -> F:
    """A random simple polygon: n vertices at increasing angles, random radii (star-shaped)."""
    ang = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = rng.uniform(0.3, 1.0, n)
    return np.stack([r * np.cos(ang), r * np.sin(ang)], -1) * rng.uniform(0.05, 2.0) + rng.uniform(-1, 1, 2)


def blobs(rng: np.random.Generator, shape: tuple[int, int], k: int) -> np.ndarray:
    """A grid of random discs and rings (rings enclose holes, so fills and floods have work)."""
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W]
    m = np.zeros(shape, dtype=bool)
    for _ in range(k):
        cy, cx, r = rng.uniform(0, H), rng.uniform(0, W), rng.uniform(2, max(3.0, 0.3 * min(H, W)))
        d = np.hypot(yy - cy, xx - cx)
        m |= (d < r) & (d > r - rng.uniform(1, r)) if rng.random() < 0.5 else d < r
    return m


# ----------------------------------------------------------------------------- polygons

def test_points_in_polygon_matches_even_odd() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        ring = star_polygon(rng, int(rng.integers(3, 20)))
        pts = rng.uniform(ring.min(0) - 0.1, ring.max(0) + 0.1, (2000, 2))
        away = scoring.ring_distance(pts, ring) > 1e-9  # on the boundary either answer is right
        new, old = scoring.points_in_polygon(pts, [ring]), old_points_in_polygon(pts, [ring])
        assert away.sum() > 1900
        np.testing.assert_array_equal(new[away], old[away])
        assert new.any() and (~new).any()
    # A hole: outer ring plus an inner one, as the even-odd rule reads two rings.
    outer, hole = np.array([[0, 0], [4, 0], [4, 4], [0, 4.0]]), np.array([[1, 1], [3, 1], [3, 3], [1, 3.0]])
    pts = rng.uniform(-0.5, 4.5, (3000, 2))
    np.testing.assert_array_equal(scoring.points_in_polygon(pts, [outer, hole]),
                                  old_points_in_polygon(pts, [outer, hole]))


def test_polygon_iou_exact_on_analytic_cases() -> None:
    a = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    assert scoring.polygon_iou(a, a + [0.5, 0]) == pytest.approx(1 / 3, abs=1e-12)
    assert scoring.polygon_iou(a, a + [0.25, 0.25]) == pytest.approx(0.5625 / 1.4375, abs=1e-12)
    assert scoring.polygon_iou(a, a[::-1]) == pytest.approx(1.0, abs=1e-12)  # orientation does not matter
    assert scoring.polygon_iou(a, a + [2, 0]) == 0.0
    assert scoring.polygon_iou(a, np.array([[0, 0], [1, 0], [0, 1.0]])) == pytest.approx(0.5, abs=1e-12)
    # A square in its circumscribed-then-rotated copy: IoU of a square and itself turned 45 deg.
    c = a - 0.5
    rot = c @ np.array([[math.cos(math.pi / 4), -math.sin(math.pi / 4)], [math.sin(math.pi / 4), math.cos(math.pi / 4)]])
    inter = 2 * (math.sqrt(2) - 1)  # the regular octagon of side sqrt(2) - 1 inside both
    assert scoring.polygon_iou(c, rot) == pytest.approx(inter / (2 - inter), abs=1e-12)
    assert scoring.polygon_area(a) == 1.0


def test_polygon_iou_and_area_match_the_former_grid_estimate() -> None:
    rng = np.random.default_rng(2)
    diffs = []
    for k in range(12):
        a = star_polygon(rng, int(rng.integers(3, 12)))
        b = a + rng.normal(0, 0.05, a.shape) * np.ptp(a, 0)  # a measured outline near the true one
        assert scoring.polygon_area(a) == pytest.approx(old_polygon_area(a), rel=1e-12)
        # The former default grid (1000 cells across) for two of them, a 400-cell one for speed.
        step = None if k < 2 else float(np.ptp(np.vstack([a, b]), 0).max() / 400)
        diffs.append(abs(scoring.polygon_iou(a, b) - old_polygon_iou(a, b, step)))
    # The grid estimated each area to within a fraction of its boundary cells.
    assert max(diffs) < 2e-3, diffs


def test_ring_distance_and_nearest_point_match_the_loops() -> None:
    rng = np.random.default_rng(3)
    for _ in range(30):
        ring = star_polygon(rng, int(rng.integers(3, 16)))
        pts = rng.uniform(ring.min(0) - 0.3, ring.max(0) + 0.3, (500, 2))
        np.testing.assert_allclose(scoring.ring_distance(pts, ring), old_seg_dist(pts, ring, np.roll(ring, -1, 0)),
                                   rtol=1e-12, atol=1e-14)
        other = rng.uniform(-1, 1, (int(rng.integers(1, 600)), 2))
        from scipy.spatial import cKDTree

        assert float(cKDTree(other).query(pts)[0].max()) == pytest.approx(old_nearest_max(pts, other), rel=1e-12)


# ----------------------------------------------------------------------------- grids

@pytest.mark.parametrize("seed", range(12))
def test_grid_operations_equal_the_former_loops(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    shape = (int(rng.integers(5, 120)), int(rng.integers(5, 120)))
    lit = blobs(rng, shape, int(rng.integers(1, 8)))
    np.testing.assert_array_equal(scoring._fill_enclosed(lit), old_fill_enclosed(lit))
    np.testing.assert_array_equal(scoring._boundary(lit), old_boundary(lit))
    np.testing.assert_array_equal(scoring._dilate4(lit), old_dilate4(lit))
    for passes in (0, 1, 2, 5):
        np.testing.assert_array_equal(scoring._erode(lit, passes), old_erode(lit, passes))
        np.testing.assert_array_equal(scoring._dilate(lit, passes), ~old_erode(~lit, passes))
    seed_cells = rng.random(shape) < 0.01
    np.testing.assert_array_equal(scoring._flood(seed_cells, lit), old_flood(seed_cells, lit))


@pytest.mark.parametrize("r", [0, 1, 3, 4])
def test_robot_inflation_equals_the_rolled_disk(r: int) -> None:
    rng = np.random.default_rng(r)
    occ = np.zeros((60, 80), dtype=bool)
    occ[10:50, 10:70] = rng.random((40, 60)) < 0.02  # the grid keeps a margin: nothing wraps around
    occ[20, 15:60] = True  # a wall
    new = robot.inflate(occ, r)
    np.testing.assert_array_equal(new, old_inflate(occ, r))
    assert new.sum() >= occ.sum()
