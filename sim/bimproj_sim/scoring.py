# SPDX-License-Identifier: Apache-2.0
"""Scoring against ground truth (DESIGN.md §6): the paper's Table-1 alignment metrics, pose errors,
and per projected object the IoU and worst outline error of the light the camera saw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from scipy import ndimage
from scipy.spatial import cKDTree

from .records import (
    TABLE1_KEYS,
    AlignmentMsg,
    AlignmentScore,
    DaemonAlignment,
    DaemonReloc,
    DegenerateDirection,
    MapPlane,
    MatchScore,
    PlaneMatch,
    PoseError,
    ProjectorError,
    ProjectorItemError,
    RelocMsg,
    Residuals,
    SurfaceResidual,
    Table1,
)

F = np.ndarray

# The paper's plane-consistency gates (section 3.2.2): cos(theta) >= 0.98, distance <= 0.2 m.
MATCH_COS = 0.98
MATCH_DIST_M = 0.2

PAPER_TABLE1 = {
    "alignment": {"detected": 19, "matched": 17, "ratio": 0.8945, "dist_mean_m": 0.1251, "dist_rmse_m": 0.2150,
                  "dist_max_m": 0.4765, "normal_mean_deg": 2.09, "normal_rmse_deg": 5.18, "normal_max_deg": 9.46},
    "relocalization": {"detected": 6, "matched": 6, "ratio": 1.0, "dist_mean_m": 0.0048, "dist_rmse_m": 0.0071,
                       "dist_max_m": 0.0149, "normal_mean_deg": 0.30, "normal_rmse_deg": 0.34, "normal_max_deg": 0.51},
}
PAPER_IOU = [0.9898, 0.6623, 0.5341]

# TABLE1_KEYS (records.Table1's report.json keys): the alignment block's, mirrored by every relocalization entry.
# What a scenario's `thresholds:` may bound, per report block (scenario.py checks the names).
THRESHOLD_KEYS = {
    "alignment": (*TABLE1_KEYS, "pose_err_m", "yaw_err_deg", "rot_err_deg", "map_centre_err_m", "matched_wrong",
                  "accepted"),
    "relocalization": (*TABLE1_KEYS, "pose_err_m", "yaw_err_deg", "rot_err_deg", "map_centre_err_m", "matched_wrong",
                       "projector_err_mm_mean", "projector_err_mm_max", "projector_surface_err_mm_max"),
    # per plan item of the run's goals: every scored projection of it (report.json `projection`)
    "projection": ("iou", "max_outline_err_mm", "visible_fraction"),
    # report.json `faults` (scenario `faults`): the invariants of every lit frame
    "faults": ("lit_frames", "stale_pose_frames", "moving_lit_frames", "misplaced_lit_frames", "worst_lit_age_s",
               "worst_lit_error_mm"),
}


@dataclass
class Plane:
    """A plane by unit normal and a point on it (its centroid), in some frame."""

    normal: F
    centroid: F


def _T_apply(T: F, p: F) -> F:
    return T[:3, :3] @ p + T[:3, 3]


def pose_error(T_est: F, T_true: F) -> PoseError:
    """Translation [m], yaw [deg] and full rotation angle [deg] of T_true^-1 T_est."""
    D = np.linalg.inv(T_true) @ T_est
    ang = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(D[:3, :3]) - 1) / 2))))
    yaw_e = math.degrees(math.atan2(T_est[1, 0], T_est[0, 0]) - math.atan2(T_true[1, 0], T_true[0, 0]))
    yaw_e = (yaw_e + 180.0) % 360.0 - 180.0
    return PoseError(float(np.linalg.norm(T_est[:3, 3] - T_true[:3, 3])), float(abs(yaw_e)), float(ang))


def table1(planes_map: Sequence[Plane], matches: Sequence[tuple[int, int]], bim_planes: Sequence[tuple[F, float]],
           T_bim_map_est: F, T_bim_map_true: F) -> Table1:
    """Table-1 metrics of an alignment (its pose error: :func:`pose_error`).

    ``planes_map``: the planes the daemon detected, in its map frame. ``matches``: its (plane, BIM
    surface) pairs. ``bim_planes``: the BIM surfaces as (unit normal, offset) with n.p = offset.
    A match counts only if it is right by the truth: the plane, placed with the TRUE T_bim_map,
    passes the paper's gates against that surface. Distances and normal errors are the paper's,
    measured with the ESTIMATED T_bim_map: point-to-plane distance of the plane's centroid to the
    matched surface, and the angle between the normals (sign-free: plane normals have no side).
    """
    R_e, R_t = T_bim_map_est[:3, :3], T_bim_map_true[:3, :3]
    dists, angs, correct = [], [], 0
    for i, j in matches:
        pl = planes_map[i]
        n_s, d_s = np.asarray(bim_planes[j][0], float), float(bim_planes[j][1])
        n_true = R_t @ pl.normal
        c_true = _T_apply(T_bim_map_true, pl.centroid)
        if abs(n_true @ n_s) >= MATCH_COS and abs(n_s @ c_true - d_s) <= MATCH_DIST_M:
            correct += 1
        n_e = R_e @ pl.normal
        c_e = _T_apply(T_bim_map_est, pl.centroid)
        dists.append(abs(n_s @ c_e - d_s))
        angs.append(math.degrees(math.acos(min(1.0, abs(float(n_e @ n_s))))))
    det = len(planes_map)
    return Table1(det, correct, (correct / det) if det else None, Residuals.of(dists, angs))


# ----------------------------------------------------------------------------- polygons

def plane_basis(normal: F) -> tuple[F, F]:
    n = normal / np.linalg.norm(normal)
    a = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(a, n)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _polygon(rings: Sequence[F]) -> shapely.Polygon:
    """A shapely polygon from an outer ring and holes, each (M, 2) vertices (closed implicitly)."""
    return shapely.Polygon(np.asarray(rings[0], float), [np.asarray(r, float) for r in rings[1:]])


def points_in_polygon(pts: F, rings: Sequence[F]) -> np.ndarray:
    """Which 2-D points (N, 2) lie inside the polygon of ``rings`` (outer + holes, each (M, 2))."""
    poly = _polygon(rings)
    shapely.prepare(poly)
    pts = np.asarray(pts, float)
    return np.asarray(shapely.contains_xy(poly, pts[:, 0], pts[:, 1]), dtype=bool)


def polygon_area(ring: F) -> float:
    return float(_polygon([ring]).area)


def polygon_iou(a: F, b: F) -> float:
    """IoU of two simple 2-D polygons: exact areas of their intersection over their union."""
    pa, pb = shapely.make_valid(_polygon([a])), shapely.make_valid(_polygon([b]))
    u = float(shapely.union(pa, pb).area)
    return float(shapely.intersection(pa, pb).area) / u if u > 0.0 else 0.0


def ring_distance(p: F, ring: F) -> F:
    """Distance of points (N, 2) to the nearest edge of the closed ring (M, 2)."""
    pts = np.asarray(p, float)
    return np.asarray(shapely.distance(shapely.LinearRing(np.asarray(ring, float)), shapely.points(pts)), float)


# ----------------------------------------------------------------------------- projection

@dataclass
class ProjectionScore:
    iou: float | None
    max_outline_err_mm: float | None
    visible_fraction: float
    grid_step_mm: float
    lit_area_m2: float
    true_area_m2: float


def _bilinear(img: F, u: F, v: F) -> F:
    h, w = img.shape
    ok = (u >= 0) & (v >= 0) & (u <= w - 1) & (v <= h - 1)
    uc, vc = np.clip(u, 0, w - 1.000001), np.clip(v, 0, h - 1.000001)
    u0, v0 = np.floor(uc).astype(int), np.floor(vc).astype(int)
    au, av = uc - u0, vc - v0
    val = ((1 - au) * (1 - av) * img[v0, u0] + au * (1 - av) * img[v0, u0 + 1] + (1 - au) * av * img[v0 + 1, u0]
           + au * av * img[v0 + 1, u0 + 1])
    return np.where(ok, val, np.nan)


def distort_normalised(a: F, b: F, distortion: F | None) -> tuple[F, F]:
    """OpenCV's lens model (k1 k2 p1 p2 k3) on ideal normalised coordinates x/z, y/z, as cv::projectPoints."""
    if distortion is None or not np.any(distortion):
        return a, b
    k1, k2, p1, p2, k3 = (float(x) for x in distortion)
    r2 = a * a + b * b
    rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    return a * rad + 2 * p1 * a * b + p2 * (r2 + 2 * a * a), b * rad + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b


def score_projection(camera_image: F, T_world_camera: F, K_camera: F, caster: Any, outline_true: F, normal: F,
                     ambient: float = 0.05, margin_m: float | None = None, max_cells: int = 1000,
                     camera_distortion: F | None = None) -> ProjectionScore:
    """IoU and worst outline error of one object.

    The camera image is back-projected onto the TRUE base surface: a grid over the object's
    neighbourhood on the surface, each grid point looked up in the camera (sub-pixel, bilinear)
    where the camera really sees it (a ray cast from the camera must reach that point). Stroked
    outlines are measured at their stroke centre lines from profiles across each true edge
    (:func:`_stroke_polygon`); where that finds no stroke near some edge, and for a filled drawing,
    the projected region is what the light marks out on the grid (:func:`_outline_region`): a
    filled area as it is, strokes up to their centre lines, marks beside the outline left out.
    Truth is the outline polygon on the same grid; equal grid cells are equal areas on the
    surface, so oblique views are weighed correctly. The grid covers the
    outline plus a margin (default half its size, at least 5 cm): light beyond it is not seen.
    ``camera_distortion`` (k1 k2 p1 p2 k3): the camera's lens, applied to every lookup, so a distorted
    image is read where each surface point really appears in it.
    """
    n = normal / np.linalg.norm(normal)
    u, v = plane_basis(n)
    o = outline_true.mean(0)
    ring2 = np.stack([(outline_true - o) @ u, (outline_true - o) @ v], -1)
    lo, hi = ring2.min(0), ring2.max(0)
    size = float((hi - lo).max())
    m = margin_m if margin_m is not None else max(0.05, 0.5 * size)
    lo, hi = lo - m, hi + m
    step = max(0.0005, float((hi - lo).max()) / max_cells)
    xs = np.arange(lo[0] + step / 2, hi[0], step)
    ys = np.arange(lo[1] + step / 2, hi[1], step)
    gx, gy = np.meshgrid(xs, ys)
    g2 = np.stack([gx, gy], -1).reshape(-1, 2)
    g3 = o + g2[:, :1] * u + g2[:, 1:] * v
    image = np.asarray(camera_image, float)
    look = _CameraLookup(image, T_world_camera, K_camera, camera_distortion, caster)
    val, seen = look(g3, max(0.005, 3 * step))
    thr = ambient + 0.5 * (1.0 - ambient)
    lit = seen & (val > thr)
    H, W = gx.shape
    lit_g = lit.reshape(H, W)
    truth = points_in_polygon(g2, [ring2]).reshape(H, W)
    vis = float(seen.reshape(H, W)[truth].mean()) if truth.any() else 0.0
    # Stroked (the light encloses dark area; strokes near the camera's resolution may peak under
    # the half level in places, so a lower level decides): measure the centre lines directly.
    faint = (seen & (val > ambient + 0.25 * (1.0 - ambient))).reshape(H, W)
    if (_fill_enclosed(faint) & ~faint).any():
        meas = _stroke_polygon(look, o, u, v, ring2, ambient)
        if meas is not None:
            poly, stroke_err = meas
            return ProjectionScore(polygon_iou(poly, ring2), stroke_err * 1000.0, vis, step * 1000.0, polygon_area(poly),
                                   polygon_area(ring2))
    region = _outline_region(lit_g, truth)
    inter = (region & truth).sum()
    union = (region | truth).sum()
    cell = step * step
    iou = float(inter / union) if union else None
    err: float | None = None
    if region.any():
        pb = _boundary(region)
        pts_pred = np.stack([gx[pb], gy[pb]], -1)
        ra, rb = ring2, np.roll(ring2, -1, axis=0)
        d1 = ring_distance(pts_pred, ring2).max()
        # The other direction: true outline samples to the nearest predicted boundary point.
        samples = np.concatenate([a + np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / step)))[:, None] * (b - a)
                                  for a, b in zip(ra, rb, strict=False)])
        d2 = float(cKDTree(pts_pred).query(samples)[0].max())
        # Boundary cells sit half a cell inside the region's true edge: remove that bias.
        err = max(0.0, max(float(d1), d2) - step / 2) * 1000.0
    return ProjectionScore(iou, err, vis, step * 1000.0, float(region.sum() * cell), float(truth.sum() * cell))


class _CameraLookup:
    """Camera value at surface points (sub-pixel, bilinear, through the camera's lens), and whether
    the camera really sees each point (a ray cast from it must reach the point)."""

    def __init__(self, image: F, T_world_camera: F, K: F, distortion: F | None, caster: Any) -> None:
        self.image, self.T, self.K, self.dist, self.caster = image, T_world_camera, K, distortion, caster

    def __call__(self, g3: F, tol_m: float) -> tuple[F, F]:
        Rc, tc = self.T[:3, :3], self.T[:3, 3]
        pc = (g3 - tc) @ Rc
        front = pc[:, 2] > 1e-6
        z = np.where(front, pc[:, 2], 1.0)
        a, b = distort_normalised(pc[:, 0] / z, pc[:, 1] / z, self.dist)
        uu = self.K[0, 0] * a + self.K[0, 1] * b + self.K[0, 2]
        vv = self.K[1, 1] * b + self.K[1, 2]
        val = _bilinear(self.image, np.where(front, uu, -1.0), np.where(front, vv, -1.0))
        d = g3 - tc
        dist = np.linalg.norm(d, axis=1)
        hits = self.caster.cast(tc, d / dist[:, None])
        return val, front & np.isfinite(val) & (np.abs(hits.t - dist) < tol_m)


# Stroke-profile measurement (_stroke_polygon): profiles across each true edge every PROFILE_STEP_M,
# PROFILE_HALF_M either side of it in PROFILE_DT_M steps, none within CORNER_M of a corner (there the
# two strokes of the corner merge); a profile whose lit run is wider or narrower than the edge's
# median by more than WIDTH_TOL of it is not a bare outline stroke (a cross end or a mark touches it).
PROFILE_STEP_M, PROFILE_HALF_M, PROFILE_DT_M, CORNER_M, WIDTH_TOL = 0.001, 0.025, 0.00025, 0.015, 0.3
SMOOTH_M = 0.005  # the outline error along an edge is its centre line averaged over this length


def _stroke_polygon(look: _CameraLookup, o: F, u: F, v: F, ring2: F, ambient: float) -> tuple[F, float] | None:
    """Where a stroked outline's centre lines lie, from the camera image: (polygon (N, 2) in the
    plane basis, worst outline error [m]), or None when some edge's stroke is not found near it.

    The light of one stroke across a profile is a run above half its own peak (over ``ambient``: a
    stroke about as wide as a camera pixel peaks lower where it straddles two); its two crossings
    (sub-sample, linear between samples of the bilinear camera image) give the stroke centre,
    half-way between them, whatever the stroke width and peak. Each true edge gets a line fitted
    through its centres; the polygon is the fitted lines intersected, the object's outline as the
    light draws it (corners included, which profiles cannot reach). The worst outline error is the larger of the polygon's
    corner errors and the largest offset of the centre line from the true edge, averaged over
    SMOOTH_M along it (camera pixels are 3-4 mm: single profiles carry pixel noise, not outline
    error)."""
    ring = ring2 if _signed_area(ring2) > 0 else ring2[::-1]
    nv = len(ring)
    dt = np.arange(-PROFILE_HALF_M, PROFILE_HALF_M + PROFILE_DT_M / 2, PROFILE_DT_M)
    edges = []
    for i in range(nv):
        a, b = ring[i], ring[(i + 1) % nv]
        L = float(np.linalg.norm(b - a))
        if L < 1e-6:
            return None
        d = (b - a) / L
        nout = np.array([d[1], -d[0]])  # outward for a counter-clockwise ring
        e = min(CORNER_M, 0.25 * L)
        ss = np.arange(e, L - e + 1e-12, PROFILE_STEP_M)
        if len(ss) < 3:
            return None
        q = a + ss[:, None, None] * d + dt[None, :, None] * nout  # (S, T, 2)
        q2 = q.reshape(-1, 2)
        val, seen = look(o + q2[:, :1] * u + q2[:, 1:] * v, 0.005)
        p = (np.where(seen, val, np.nan) - ambient).reshape(len(ss), len(dt))
        edges.append((a, d, nout, ss, _profile_runs(p, dt, 0.25 * (1.0 - ambient))))
    lines, offsets = [], []
    for a, d, nout, ss, (c, w) in edges:
        if not np.isfinite(w).any():
            return None
        # Per edge: the camera's blur widens a stroke near its resolution by how the edge lies on its pixels.
        w_med = float(np.nanmedian(w))
        ok = np.isfinite(c) & (np.abs(w - w_med) <= WIDTH_TOL * w_med)
        if ok.sum() < max(3, 0.3 * len(ss)):
            return None
        A = np.stack([np.ones(ok.sum()), ss[ok]], -1)
        c0, c1 = np.linalg.lstsq(A, c[ok], rcond=None)[0]
        lines.append((a + c0 * nout, d + c1 * nout))
        k = max(1, int(round(SMOOTH_M / PROFILE_STEP_M)))
        cs = c[ok]
        sm = np.convolve(cs, np.ones(k) / k, mode="valid") if len(cs) >= k else np.array([cs.mean()])
        offsets.append(float(np.abs(sm).max()))
    poly = np.empty((nv, 2))
    for i in range(nv):
        (p0, d0), (p1, d1) = lines[i - 1], lines[i]
        den = d0[0] * d1[1] - d0[1] * d1[0]
        if abs(den) < 0.09 * np.linalg.norm(d0) * np.linalg.norm(d1):  # under ~5 deg: no stable corner
            t0 = float((ring[i] - p0) @ d0 / (d0 @ d0))
            t1 = float((ring[i] - p1) @ d1 / (d1 @ d1))
            poly[i] = 0.5 * (p0 + t0 * d0 + p1 + t1 * d1)
        else:
            r = p1 - p0
            poly[i] = p0 + (r[0] * d1[1] - r[1] * d1[0]) / den * d0
    err = max(max(offsets), float(np.linalg.norm(poly - ring, axis=1).max()))
    return (poly if ring is ring2 else poly[::-1]), err


def _signed_area(ring: F) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(x @ np.roll(y, -1) - y @ np.roll(x, -1))


def _profile_runs(p: F, dt: F, floor: float) -> tuple[F, F]:
    """Per profile (row of ``p``, light over ambient at offsets ``dt``): centre and width at half its
    peak of the lit run (above ``floor``) nearest offset 0; NaN where there is none, it reaches the
    end of the profile or it has an unseen sample."""
    S, T = p.shape
    c, w = np.full(S, np.nan), np.full(S, np.nan)
    mid = T // 2
    for k in range(S):
        row = p[k]
        lit = row > floor
        if not lit.any():
            continue
        idx = np.flatnonzero(lit)
        j = idx[np.argmin(np.abs(idx - mid))]  # a lit sample of the run nearest the true edge
        lo = hi = j
        while lo > 0 and lit[lo - 1]:
            lo -= 1
        while hi < T - 1 and lit[hi + 1]:
            hi += 1
        j = lo + int(np.argmax(row[lo:hi + 1]))
        half = 0.5 * row[j]
        lo = hi = j
        while lo > 0 and row[lo - 1] > half:
            lo -= 1
        while hi < T - 1 and row[hi + 1] > half:
            hi += 1
        if lo == 0 or hi == T - 1 or not (np.isfinite(row[lo - 1]) and np.isfinite(row[hi + 1])):
            continue
        t_lo = dt[lo - 1] + (half - row[lo - 1]) / (row[lo] - row[lo - 1]) * (dt[lo] - dt[lo - 1])
        t_hi = dt[hi] + (half - row[hi]) / (row[hi + 1] - row[hi]) * (dt[hi + 1] - dt[hi])
        c[k], w[k] = 0.5 * (t_lo + t_hi), t_hi - t_lo
    return c, w


_CROSS = ndimage.generate_binary_structure(2, 1)  # 4-neighbourhood
_SQUARE = ndimage.generate_binary_structure(2, 2)  # 8-neighbourhood


def _flood(seed: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Cells of ``mask`` 4-connected to ``seed`` through ``mask``."""
    return ndimage.binary_propagation(seed & mask, structure=_CROSS, mask=mask)


def _dilate4(a: np.ndarray) -> np.ndarray:
    """One 4-neighbour dilation; cells beyond the grid are empty."""
    return ndimage.binary_dilation(a, structure=_CROSS)


def _erode(a: np.ndarray, passes: int) -> np.ndarray:
    """``passes`` erosions alternating the 4- and 8-neighbourhood (an octagon, near a disk); cells
    beyond the grid count as empty, so the region also shrinks away from the grid's border."""
    for k in range(passes):
        a = ndimage.binary_erosion(a, structure=_SQUARE if k % 2 else _CROSS, border_value=0)
    return a


def _dilate(a: np.ndarray, passes: int) -> np.ndarray:
    """The dual of :func:`_erode`."""
    return ~_erode(~a, passes)


def _outline_region(lit: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """The area the projected light marks out for one object.

    Light drawn as a filled area is that area. Light drawn as strokes (bimprojd: outlines of a set
    width on the surface, a centre cross, a label above and an id below) marks the area its stroke
    CENTRE LINES enclose, which is where the layout puts the object's edge. The half stroke width
    is measured in the image: the stroke cells are split between the enclosed unlit cells and the
    outside, growing both one cell per pass (a geodesic split); where the two fronts meet, the
    outside front has crossed half a stroke. The filled light is then opened by that many cells:
    the outer edge moves onto the centre line, and stroke ends that stick out (a cross longer
    than the object) vanish, as strokes of one width do under an erosion by half of it. Of what
    remains only the parts touching the true outline count (labels and ids beside it are marks,
    not the object's outline); if none does, all of the light counts, so a misplaced outline is
    measured where it landed."""
    region = _fill_enclosed(lit)
    inside = region & ~lit
    if not inside.any():
        return region  # filled (or nothing enclosed): the light itself
    outside = ~region
    todo = region & lit
    reached = np.zeros(lit.shape, dtype=np.int32)  # pass at which the outside front took a cell
    k = 0
    while todo.any():
        k += 1
        gi = _dilate4(inside) & todo
        go = _dilate4(outside) & todo & ~gi  # both in one pass: on the centre line, inside
        if not gi.any() and not go.any():
            break
        inside |= gi
        outside |= go
        reached[go] = k
        todo &= ~(gi | go)
    meet = (reached > 0) & _dilate4(inside & lit)
    if not meet.any():
        return region
    half = int(round(float(np.median(reached[meet]))))
    # Erode a few cells further and grow those back (an opening): what is left of a stroke end
    # after the erosion by half its width (blur widens strokes unevenly) is gone, the rest stays.
    core = _dilate(_erode(region, half + 4), 4)
    comp = _flood(core & truth, core)
    return comp if comp.any() else region


def _fill_enclosed(lit: np.ndarray) -> np.ndarray:
    """Lit cells plus unlit cells not connected (4-neighbour) to the grid border through unlit cells."""
    return ndimage.binary_fill_holes(lit, structure=_CROSS)


def _boundary(region: np.ndarray) -> np.ndarray:
    """Cells of ``region`` with a 4-neighbour outside it (or beyond the grid)."""
    return region & ~ndimage.binary_erosion(region, structure=_CROSS, border_value=0)


# ----------------------------------------------------------------------------- ALIGNMENT message

def _outcome_name(type_name: str, value: Any) -> str:
    """alignment_t / relocalization_t OUTCOME_* by name ("aligned", "poor_fit", ...), from the LCM type."""
    from bimproj import msgs

    return msgs.constant_names(type_name, "OUTCOME_").get(int(value), str(value))


def _structural_labels() -> tuple[int, ...]:
    """Wall, floor, ceiling: what the daemon counts as detected."""
    from bimproj import Label

    return (Label.WALL, Label.FLOOR, Label.CEILING)


def _pose(p: Any) -> F:
    from bimproj import transform

    return transform.from_quaternion(list(p.position), list(p.orientation))


def _planes_from_msg(m: Any) -> tuple[list[MapPlane | None], int]:
    """The planes of an alignment_t or relocalization_t (the same map_plane_t fields), as plain values.
    Non-finite planes become None and are counted: the message is untrusted input."""
    planes: list[MapPlane | None] = []
    dropped = 0
    for p in m.planes:
        c, n = np.asarray(p.centroid, float), np.asarray(p.normal, float)
        hull = np.asarray(p.hull, float).reshape(-1, 3) if p.num_hull else np.zeros((0, 3))
        if not (np.isfinite(c).all() and np.isfinite(n).all() and np.isfinite(hull).all()) or np.linalg.norm(n) < 0.5:
            dropped += 1
            planes.append(None)
            continue
        planes.append(MapPlane(c, n / np.linalg.norm(n), int(p.label), int(p.orientation), hull, float(p.area),
                               int(p.num_inliers)))
    return planes, dropped


def _matches_from_msg(m: Any) -> list[PlaneMatch]:
    return [PlaneMatch(int(x.plane_index), int(x.surface_index), str(x.surface_guid), int(x.surface_label))
            for x in m.matches]


def _pose_or_none(p: Any) -> F | None:
    """A pose3d_t as a 4x4, or None when it is not finite or has no rotation (an unset field)."""
    q = np.asarray(list(p.orientation), float)
    if np.isfinite(q).all() and np.isfinite(np.asarray(list(p.position), float)).all() and np.linalg.norm(q) > 0.5:
        return _pose(p)
    return None


def _daemon_table1(m: Any) -> Table1:
    """The daemon's own Table 1 (the same fields on both messages), in the report's units."""
    deg = math.degrees
    return Table1(int(m.planes_detected), int(m.planes_matched), float(m.matched_ratio),
                  Residuals(float(m.distance_mean), float(m.distance_rmse), float(m.distance_max),
                            deg(m.normal_error_mean), deg(m.normal_error_rmse), deg(m.normal_error_max)))


def alignment_from_msg(m: Any) -> AlignmentMsg:
    """The fields of an alignment_t the scorer uses, as plain values (``T_bim_map`` None without a best
    hypothesis). Non-finite planes are dropped and counted: the message is untrusted input."""
    planes, dropped = _planes_from_msg(m)
    T = _pose_or_none(m.T_bim_map) if m.has_best else None
    return AlignmentMsg(
        utime=int(m.utime), attempt=int(m.attempt), outcome=_outcome_name("alignment_t", m.outcome),
        accepted=bool(m.accepted), reason=str(m.reason), T_bim_map=T, score=float(m.score),
        runner_up_score=float(m.runner_up_score) if m.has_runner_up else None,
        planes=planes, planes_dropped=dropped, matches=_matches_from_msg(m),
        daemon=DaemonAlignment(_daemon_table1(m), float(m.segment_time), float(m.align_time), int(m.map_points)))


def relocalization_from_msg(m: Any) -> RelocMsg:
    """The fields of a relocalization_t the scorer uses, as plain values; ``T_bim_base`` and
    ``T_bim_projector`` are None without an estimate. The daemon's own figures go to ``daemon``."""
    planes, dropped = _planes_from_msg(m)
    est = bool(m.has_estimate)
    n_deg = max(0, min(int(m.num_degenerate), len(m.degenerate_directions), len(m.degenerate_kinds)))
    daemon = DaemonReloc(
        table1=_daemon_table1(m),
        inlier_ratio=float(m.inlier_ratio), rms_m=float(m.rms), inliers=int(m.inliers),
        iterations=int(m.iterations), sweeps=int(m.sweeps), points_in=int(m.points_in),
        points_used=int(m.points_used), collect_time_s=float(m.collect_time),
        register_time_s=float(m.register_time), planes_time_s=float(m.planes_time),
        eigenvalues=[float(x) for x in m.eigenvalues],
        # 1-sigma per axis from the covariance's diagonal (x y z [m], rx ry rz [deg]).
        sigma=[math.sqrt(max(0.0, float(m.covariance[7 * k]))) * (1.0 if k < 3 else 180.0 / math.pi)
               for k in range(6)] if len(m.covariance) == 36 else None,
        degenerate=[DegenerateDirection([float(x) for x in m.degenerate_directions[k]],
                                        "translation" if int(m.degenerate_kinds[k]) == 0 else "rotation")
                    for k in range(n_deg)],
        surfaces=[SurfaceResidual(str(x.surface_guid), int(x.surface_index), int(x.surface_label), int(x.num_points),
                                  float(x.mean), float(x.rms), bool(x.flagged)) for x in m.surfaces])
    return RelocMsg(
        utime=int(m.utime), attempt=int(m.attempt), goal=str(m.goal_id), site_id=str(m.site_id),
        outcome=_outcome_name("relocalization_t", m.outcome), reason=str(m.reason), accepted=bool(m.accepted),
        T_bim_base=_pose_or_none(m.T_bim_base) if est else None,
        T_bim_projector=_pose_or_none(m.T_bim_projector) if est else None,
        T_bim_base_prior=_pose_or_none(m.T_bim_base_prior),
        planes=planes, planes_dropped=dropped, matches=_matches_from_msg(m), daemon=daemon)


def _outer(s: Any) -> F:
    return s.vertices[: (s.ring_start[1] if len(s.ring_start) > 1 else len(s.vertices))]


def _inside_surface(s: Any, p: F) -> bool:
    u, v = plane_basis(np.asarray(s.normal, float))
    ring = _outer(s)
    o = ring.mean(0)
    r2 = np.stack([(ring - o) @ u, (ring - o) @ v], -1)
    q = np.array([[(p - o) @ u, (p - o) @ v]])
    return bool(points_in_polygon(q, [r2])[0])


def score_alignment(T_e: F | None, planes: Sequence[MapPlane | None], matches: Sequence[PlaneMatch], site_map: Any,
                    true_plane: Any, T_bim_map_true: F, skip: set[str] | frozenset[str] = frozenset(),
                    placed_with: str = "truth") -> AlignmentScore:
    """Table-1 metrics of one daemon ALIGNMENT against the truth (sim/README.md "Scoring").

    ``T_e``, ``planes``, ``matches``: the message's estimate (None without one), planes and matches
    (:func:`alignment_from_msg`). ``site_map``: the site map the daemon aligned against.
    ``true_plane(surface) -> (n, d)``: where that surface really is (as-built). Each matched map
    plane is put into bim with the TRUE ``T_bim_map``; its distance is the point-to-plane distance
    of its centroid to the as-built plane of the matched surface, its normal error the sign-free
    angle between the normals. A match is correct when it passes the paper's gates (cos >= 0.98,
    <= 0.2 m). ``est``: the same residuals with the daemon's ESTIMATED T_bim_map against the
    designed surface (what the daemon itself reports).

    ``placed_with="estimate"`` (re-localisation, whose figures must measure the ESTIMATE, like the
    paper's post-re-localisation Table 1): the distances and normal errors of Table 1 place
    the planes with the estimate instead, still against the as-built surfaces; ``truth`` then
    holds the true-placement figures (the plane fitting's own noise floor). Matches are judged by
    the truth either way. Works for any pair of frames: ``T_e`` may be a T_bim_base.
    """
    if placed_with not in ("truth", "estimate"):
        raise ValueError(f"placed_with: 'truth' or 'estimate', not {placed_with!r}")
    by_est = placed_with == "estimate"
    R_t = T_bim_map_true[:3, :3]
    surfaces = list(site_map)
    dists: list[float] = []
    angs: list[float] = []
    est_d: list[float] = []
    est_a: list[float] = []
    rows: list[MatchScore] = []
    tru_d: list[float] = []
    tru_a: list[float] = []
    correct = wrong = 0
    for mt in matches:
        i = mt.plane_index
        pl = planes[i] if 0 <= i < len(planes) else None
        if pl is None:
            wrong += 1
            rows.append(MatchScore(mt, False, why="no such plane"))
            continue
        j = mt.surface_index
        n_e = T_e[:3, :3] @ pl.normal if T_e is not None else None
        if 0 <= j < len(surfaces) and surfaces[j].guid == mt.surface_guid and \
                (n_e is None or abs(float(n_e @ surfaces[j].normal)) >= 0.9):
            s = surfaces[j]
        else:  # another site map's indices: the surface of that element that fits the estimate best
            cands = [x for x in surfaces if x.guid == mt.surface_guid]
            if not cands or T_e is None:
                wrong += 1
                rows.append(MatchScore(mt, False, why="unknown surface"))
                continue
            n_e, c_e = T_e[:3, :3] @ pl.normal, _T_apply(T_e, pl.centroid)
            s = min(cands, key=lambda x: (1 - abs(float(n_e @ x.normal))) * 10 + abs(float(x.normal @ c_e - x.offset)))
        n_s, d_s = true_plane(s)
        n_t, c_t = R_t @ pl.normal, _T_apply(T_bim_map_true, pl.centroid)
        d_true = abs(float(n_s @ c_t) - d_s)
        a_true = math.degrees(math.acos(min(1.0, abs(float(n_t @ n_s)))))
        ok = abs(float(n_t @ n_s)) >= MATCH_COS and d_true <= MATCH_DIST_M
        correct += ok
        wrong += not ok
        # The row's Table-1 figures: by truth, or (by_est) the plane placed with the estimate
        # against where the surface really is, None when there is no estimate.
        dist: float | None = d_true
        ang: float | None = a_true
        if by_est:
            tru_d.append(d_true)
            tru_a.append(a_true)
            if T_e is None:
                dist = ang = None
            else:
                n_e, c_e = T_e[:3, :3] @ pl.normal, _T_apply(T_e, pl.centroid)
                dist = abs(float(n_s @ c_e) - d_s)
                ang = math.degrees(math.acos(min(1.0, abs(float(n_e @ n_s)))))
        if dist is not None and ang is not None:
            dists.append(dist)
            angs.append(ang)
        est_dist = est_ang = None
        if T_e is not None:
            n_e, c_e = T_e[:3, :3] @ pl.normal, _T_apply(T_e, pl.centroid)
            est_dist = abs(float(np.asarray(s.normal) @ c_e) - float(s.offset))
            est_ang = math.degrees(math.acos(min(1.0, abs(float(n_e @ np.asarray(s.normal))))))
            est_d.append(est_dist)
            est_a.append(est_ang)
        rows.append(MatchScore(mt, bool(ok), None, dist, ang, d_true if by_est else None, a_true if by_est else None,
                               est_dist, est_ang))
    # Planes that do lie on some real surface (by truth): what a perfect matcher could have matched.
    structural = [k for k, p in enumerate(planes) if p is not None and p.label in _structural_labels()]
    matchable = 0
    for k in structural:
        p = planes[k]
        assert p is not None
        n_t, c_t = R_t @ p.normal, _T_apply(T_bim_map_true, p.centroid)
        for s in surfaces:
            if s.guid in skip:
                continue
            n_s, d_s = true_plane(s)
            if abs(float(n_t @ n_s)) >= MATCH_COS and abs(float(n_s @ c_t) - d_s) <= MATCH_DIST_M and \
                    _inside_surface(s, c_t - (float(n_s @ c_t) - d_s) * n_s):
                matchable += 1
                break
    det = len(structural)
    pose = centre_err = None
    if T_e is not None:
        pose = pose_error(T_e, T_bim_map_true)
        # T_bim_map's translation error depends on where the odometry frame's origin happens to
        # be (a 0.1 deg yaw error moves an origin 30 m away by 5 cm); the error where the robot
        # actually mapped is what a projection inherits: at the mean of the planes' centroids.
        cs = [p.centroid for p in planes if p is not None]
        if cs:
            c = np.mean(np.asarray(cs, float), axis=0)
            centre_err = float(np.linalg.norm(_T_apply(T_e, c) - _T_apply(T_bim_map_true, c)))
    return AlignmentScore(
        table1=Table1(det, correct, (correct / det) if det else None, Residuals.of(dists, angs)),
        matched_claimed=len(matches), matched_wrong=wrong, matchable=matchable, est=Residuals.of(est_d, est_a),
        truth=Residuals.of(tru_d, tru_a) if by_est else None, pose=pose, map_centre_err_m=centre_err,
        planes_total=len(planes), matches=rows)


# ----------------------------------------------------------------------------- RELOCALIZATION message

def item_points(outline: F) -> F:
    """The points of one layout item the projector error is measured at: its outline's vertices and
    their centre (the marks people align to: corners, edges and the centre cross)."""
    o = np.asarray(outline, float).reshape(-1, 3)
    return np.vstack([o, o.mean(0)[None]])


def projector_error(T_bim_projector_est: F, T_bim_projector_true: F, items: Sequence[tuple[str, str, F, F]]
                    ) -> ProjectorError:
    """How far the projection of each item would land from where it belongs, from the projector pose
    alone (the render and the optics are exact in this figure).

    The daemon renders a point p from its estimate, i.e. at the projector-frame point
    q = T_est^-1 p; the light leaves the TRUE projector along that ray. ``err_mm``: the rigid
    displacement |T_true q - p| (the pose error at the item, independent of the surface);
    ``surface_err_mm``: where that ray really meets the item's base plane, against p (what a person
    measures on the wall; smaller than err_mm for an error along the surface normal, larger on
    oblique surfaces). ``items``: (guid, name, outline (N, 3) in bim, base normal)."""
    D = np.asarray(T_bim_projector_true, float) @ np.linalg.inv(np.asarray(T_bim_projector_est, float))
    c_t = np.asarray(T_bim_projector_true, float)[:3, 3]
    rows: list[ProjectorItemError] = []
    all_e, all_s = [], []
    for guid, name, outline, normal in items:
        p = item_points(outline)
        q = p @ D[:3, :3].T + D[:3, 3]  # T_true T_est^-1 p
        e = np.linalg.norm(q - p, axis=1) * 1000.0
        n = np.asarray(normal, float) / np.linalg.norm(normal)
        d = q - c_t
        den = d @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((p[-1] - c_t) @ n) / den
        hit = c_t + t[:, None] * d
        ok = np.isfinite(t) & (t > 0)  # a ray parallel to the surface, or away from it, never lands on it
        se = np.where(ok, np.linalg.norm(hit - p, axis=1) * 1000.0, np.inf)
        rows.append(ProjectorItemError(guid, name, len(p), float(e.mean()), float(e.max()), float(se.max())))
        all_e.append(e)
        all_s.append(se)
    if not rows:
        return ProjectorError()
    e, se = np.concatenate(all_e), np.concatenate(all_s)
    return ProjectorError(float(e.mean()), float(e.max()), float(se.max()), rows)
