# SPDX-License-Identifier: Apache-2.0
"""Top-down picture of a plan (DESIGN.md §3 outputs): walls, object footprints and, once the
planner provides them, the feasible region, samples, goals and FOV wedges.

The image maps bim (x, y) to pixels with a fixed scale (``px_per_m``) and y up; ``PlanImage``
keeps that mapping so callers (and tests) can find where a point was drawn.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..sitemap import Label
from .ifcmodel import Element
from .sitemap_build import SurfaceRecord

WALL = (60, 60, 60)
DOOR = (150, 100, 40)
WINDOW = (70, 140, 220)
OBJECT = (220, 30, 30)
REGION = (200, 235, 200)
GOAL = (20, 120, 20)
SAMPLE_FREE, SAMPLE_BAD = (40, 160, 40), (170, 170, 170)
#: sample colours by the planner's reason (bimproj.planning_core.reason_str), when given as text
SAMPLE_COLOURS = {
    "ok": SAMPLE_FREE, "colliding": (200, 60, 60), "out of view": (240, 150, 20), "occluded": (140, 60, 170),
    "too oblique": (90, 170, 220), "too far": (40, 90, 200), "no base": SAMPLE_BAD,
}


@dataclass(frozen=True)
class Goal:
    x: float  #: bim [m]
    y: float  #: bim [m]
    yaw: float  #: bim [rad], 0 = +x
    hfov: float  #: projector horizontal field of view [rad]
    range: float = 3.0  #: wedge length drawn [m]


@dataclass
class PlanImage:
    image: Any  #: PIL.Image.Image
    lo: npt.NDArray[np.float64]  #: bim (x, y) of the lower-left corner [m]
    px_per_m: float

    def pixel(self, x: float, y: float) -> tuple[int, int]:
        """Pixel (column, row) of bim point (x, y)."""
        h = self.image.size[1]
        return int(round((x - self.lo[0]) * self.px_per_m)), int(round(h - 1 - (y - self.lo[1]) * self.px_per_m))

    def save(self, path: str | os.PathLike[str]) -> None:
        tmp = f"{os.fspath(path)}.{os.getpid()}.tmp.png"
        self.image.save(tmp, format="PNG")
        os.replace(tmp, path)


def render_plan(surfaces: Sequence[SurfaceRecord], objects: Iterable[Element] = (), *,
                region: Sequence[Sequence[float]] | None = None,
                samples: Sequence[tuple[float, float, bool | str]] = (), goals: Sequence[Goal] = (),
                px_per_m: float = 50.0, margin_m: float = 0.5, max_px: int = 4000, legend: bool = False) -> PlanImage:
    """Draw vertical surfaces (walls, doors, windows) as their footprint segments, objects as
    their xy footprint boxes, then the optional region polygon, samples and goals.

    A sample is (x, y, free) or (x, y, reason) with a reason text of ``SAMPLE_COLOURS``
    ("ok", "colliding", "out of view", ...); ``legend`` adds a key of the sample colours."""
    from PIL import Image, ImageDraw

    vertical = [s for s in surfaces if abs(s.normal[2]) < 0.2]
    objs = list(objects)
    pts = [r[:, :2] for s in vertical for r in s.rings[:1]] + [e.vertices[:, :2] for e in objs]
    if region is not None:
        pts.append(np.asarray(region, float)[:, :2])
    if not pts:
        raise ValueError("nothing to draw: no vertical surfaces and no objects")
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0) - margin_m, allp.max(axis=0) + margin_m
    scale = min(px_per_m, max_px / max(float(np.max(hi - lo)), 1e-6))
    w, h = (int(math.ceil(v * scale)) + 1 for v in (hi - lo))
    img = PlanImage(Image.new("RGB", (w, h), (255, 255, 255)), lo, scale)
    d = ImageDraw.Draw(img.image)
    if region is not None:
        d.polygon([img.pixel(float(x), float(y)) for x, y in np.asarray(region, float)[:, :2]], fill=REGION)
    colour = {Label.DOOR: DOOR, Label.WINDOW: WINDOW}
    # Each face's segment, drawn once: the faces of identical storeys fall on the same segments
    # (125 times over in the bench's tower), and a segment drawn again later covers every pixel
    # the earlier copy did, so only the last copy of each is drawn — the same picture.
    seg_of: dict[tuple[bytes, bytes], tuple[tuple[int, int], tuple[int, int]]] = {}
    segments: dict[tuple[tuple[int, int], tuple[int, int], tuple[int, int, int]], None] = {}
    for s in vertical:
        ring = s.rings[0][:, :2]
        key = (ring.tobytes(), s.normal[:2].tobytes())
        seg = seg_of.get(key)
        if seg is None:
            # a vertical face seen from above is a segment: its two extreme points along the face
            axis = np.array([-s.normal[1], s.normal[0]])
            t = ring @ axis
            a, b = ring[int(np.argmin(t))], ring[int(np.argmax(t))]
            seg = seg_of[key] = (img.pixel(*a), img.pixel(*b))
        drawn = (*seg, colour.get(s.label, WALL))
        segments.pop(drawn, None)  # moved to the end: drawn where its last copy was
        segments[drawn] = None
    width = max(1, int(scale * 0.05))
    for a_px, b_px, fill in segments:
        d.line([a_px, b_px], fill=fill, width=width)
    for e in objs:
        (x0, y0), (x1, y1) = e.vertices[:, :2].min(axis=0), e.vertices[:, :2].max(axis=0)
        p0, p1 = img.pixel(x0, y1), img.pixel(x1, y0)
        d.rectangle([p0[0] - 1, p0[1] - 1, p1[0] + 1, p1[1] + 1], outline=OBJECT, width=2)
    for x, y, free in samples:
        cx, cy = img.pixel(x, y)
        if isinstance(free, str):
            fill = SAMPLE_COLOURS.get(free, SAMPLE_BAD)
        else:
            fill = SAMPLE_FREE if free else SAMPLE_BAD
        d.ellipse([cx - 2, cy - 2, cx + 2, cy + 2], fill=fill)
    for g in goals:
        c = img.pixel(g.x, g.y)
        ends = [img.pixel(g.x + g.range * math.cos(g.yaw + k * g.hfov / 2), g.y + g.range * math.sin(g.yaw + k * g.hfov / 2))
                for k in (-1, 1)]
        d.polygon([c, *ends], outline=GOAL)
        d.ellipse([c[0] - 5, c[1] - 5, c[0] + 5, c[1] + 5], fill=GOAL)
    if legend:
        seen = [k for k in SAMPLE_COLOURS if any(isinstance(f, str) and f == k for _, _, f in samples)]
        for i, k in enumerate(seen):
            y0 = 4 + 12 * i
            d.ellipse([4, y0 + 2, 10, y0 + 8], fill=SAMPLE_COLOURS[k])
            d.text((14, y0), k, fill=(0, 0, 0))
    return img
