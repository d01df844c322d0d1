# SPDX-License-Identifier: Apache-2.0
"""Top-down plan picture: walls, objects and goals land where the bim coordinates say."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from bimproj.planning import load_model
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.plan_png import DOOR, GOAL, OBJECT, WALL, WINDOW, Goal, render_plan
from bimproj.planning.sitemap_build import build_site_map


def test_lab_plan_picture(tmp_path: Path) -> None:
    from PIL import Image

    origin = (500000.0, 5300000.0, 0.0)
    _, truth = generate_lab(tmp_path / "lab.ifc", LabParams(origin=origin))
    model = load_model(tmp_path / "lab.ifc")
    b = build_site_map(model)
    objs = [model.element(o.guid) for o in truth.objects]
    ox, oy = origin[0], origin[1]
    goal = Goal(ox + 3.0, oy + 2.5, math.pi / 4, math.radians(60))
    img = render_plan(b.surfaces, objs, goals=[goal], samples=[(ox + 1.0, oy + 1.0, True)])
    px = img.image.load()
    assert px[img.pixel(ox + 4.0, oy + 0.0)] == WALL  # south wall's inner face
    assert px[img.pixel(ox + 1.45, oy - 0.08)] == DOOR  # the door in the south wall
    assert px[img.pixel(ox - 0.09, oy + 2.1)] == WINDOW  # the window in the west wall
    assert px[img.pixel(ox + 3.0, oy + 2.5)] == GOAL
    assert px[img.pixel(ox + 2.5, oy + 2.5)] == (255, 255, 255)  # free floor
    g = truth.objects[2].box  # grille footprint outline on the east wall
    hits = sum(px[img.pixel(g.min[0], y)] == OBJECT or px[img.pixel(g.min[0], y)[0] - 1, img.pixel(g.min[0], y)[1]] == OBJECT
               for y in (g.min[1] + 0.1, g.min[1] + 0.3, g.min[1] + 0.5))
    assert hits == 3
    img.save(tmp_path / "plan.png")
    assert Image.open(tmp_path / "plan.png").size == img.image.size
    with pytest.raises(ValueError):
        render_plan([], [])


def test_overdrawn_segments_are_drawn_once_with_the_same_picture(tmp_path: Path) -> None:
    """render_plan draws each distinct wall segment once (the last copy): stacked storeys repeat
    every segment, and the picture must be the one drawing every copy in order gives — here with
    door and window segments drawn between copies of the walls they overlap."""
    import dataclasses

    import numpy as np
    from bimproj import Label
    from PIL import Image, ImageDraw

    _, truth = generate_lab(tmp_path / "lab.ifc", LabParams())
    b = build_site_map(load_model(tmp_path / "lab.ifc"))
    lifted = [dataclasses.replace(s, rings=tuple(r + [0.0, 0.0, 3.2] for r in s.rings)) for s in b.surfaces]
    # the doors and windows, storeys 0 and 1 (whose walls cover them), the doors and windows
    # again: drawing only the first copy of each would leave the walls on top
    openings = [s for s in b.surfaces if s.label in (Label.DOOR, Label.WINDOW)]
    surfaces = openings + list(b.surfaces) + lifted + openings
    img = render_plan(surfaces, [])
    ref = Image.new("RGB", img.image.size, (255, 255, 255))
    d = ImageDraw.Draw(ref)
    colour = {Label.DOOR: DOOR, Label.WINDOW: WINDOW}
    for s in surfaces:  # every copy, in order: what render_plan drew before it skipped any
        if abs(s.normal[2]) >= 0.2:
            continue
        ring = s.rings[0][:, :2]
        t = ring @ np.array([-s.normal[1], s.normal[0]])
        a, c = ring[int(np.argmin(t))], ring[int(np.argmax(t))]
        d.line([img.pixel(*a), img.pixel(*c)], fill=colour.get(s.label, WALL), width=max(1, int(img.px_per_m * 0.05)))
    assert np.array_equal(np.asarray(img.image), np.asarray(ref))
    assert (np.asarray(img.image) == DOOR).all(axis=2).any() and (np.asarray(img.image) == WINDOW).all(axis=2).any()
