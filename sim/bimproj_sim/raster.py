# SPDX-License-Identifier: Apache-2.0
"""A small CPU rasteriser: layout outlines (bim polygons) drawn into a projector image from a pose.

Used as the stand-in "perfect projector" (a frame rendered from the TRUE pose), and for overlays.
Edges are subdivided before projection so lens distortion bends them as the real lens does;
each pixel's value is its coverage of the polygon (an anti-aliased fill).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .scoring import distort_normalised, points_in_polygon, ring_distance

F = np.ndarray


def project(points_world: F, T_world_cam: F, K: F, distortion: F | None = None) -> tuple[F, F]:
    """Pixel coordinates (N, 2) of world points and whether each is in front of the camera."""
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    pc = (np.asarray(points_world, float) - t) @ R
    front = pc[:, 2] > 1e-9
    z = np.where(front, pc[:, 2], 1.0)
    a, b = distort_normalised(pc[:, 0] / z, pc[:, 1] / z, distortion)
    return np.stack([K[0, 0] * a + K[0, 1] * b + K[0, 2], K[1, 1] * b + K[1, 2]], -1), front


def densify(ring: F, step: float) -> F:
    out = []
    for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        out.append(a + np.arange(k)[:, None] / k * (b - a))
    return np.concatenate(out)


def render_outlines(polygons_world: Sequence[F], T_world_projector: F, K: F, size: tuple[int, int],
                    distortion: F | None = None, value: int = 255) -> np.ndarray:
    """Filled polygons as an 8-bit gray projector image of ``size`` = (width, height)."""
    w, h = size
    img = np.zeros((h, w), dtype=np.float64)
    for poly in polygons_world:
        uv, front = project(densify(np.asarray(poly, float), 0.002), T_world_projector, K, distortion)
        if not front.all():
            continue  # behind the projector: nothing of it can be lit
        lo = np.floor(uv.min(0)).astype(int) - 1
        hi = np.ceil(uv.max(0)).astype(int) + 1
        lo = np.maximum(lo, 0)
        hi = np.minimum(hi, [w - 1, h - 1])
        if (hi < lo).any():
            continue
        xs = np.arange(lo[0], hi[0] + 1)
        ys = np.arange(lo[1], hi[1] + 1)
        px, py = np.meshgrid(xs, ys)
        centres = np.stack([px.ravel(), py.ravel()], -1).astype(float)
        # Coverage from the signed distance of the pixel centre to the outline [px]:
        # clamp(0.5 + d) is exact for a straight edge crossing a pixel along an axis and, unlike
        # a regular sub-sample grid, unbiased for any edge position.
        inside = points_in_polygon(centres, [uv])
        d = ring_distance(centres, uv)
        cov = np.clip(0.5 + np.where(inside, d, -d), 0.0, 1.0).reshape(px.shape)
        sub = img[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
        np.maximum(sub, cov, out=sub)
    return np.clip(np.rint(img * value), 0, 255).astype(np.uint8)
