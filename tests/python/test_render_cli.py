# SPDX-License-Identifier: Apache-2.0
"""`bimproj render` (issue #9, offline rendering) and the Python renderer binding: a plan of the
generated lab model rendered from its own goal pose lands its outlines where the pinhole model
(or OpenCV's distortion model, re-implemented here) puts them; bad input gives one error line
and the documented exit code.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bimproj.planning.labmodel import LabParams, generate_lab
from bimproj.planning.plan import PlanRequest, plan
from bimproj.render import Renderer, load_projector_profile, profile_from_dict
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
PROFILE = ROOT / "config" / "projector" / "st-1080p.yaml"


@pytest.fixture(scope="module")
def lab_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    d = tmp_path_factory.mktemp("render-lab")
    path = d / "lab.ifc"
    _, truth = generate_lab(path, LabParams())
    plan(PlanRequest(path, d / "plan", date=truth.params.task_date, cache_dir=d / "cache", png=False))
    data = json.loads((d / "plan" / "plan.json").read_text())
    assert data["goals"], "the lab plan has no goal to render from"
    return d / "plan", data


def run(bin_dir: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(bin_dir / "bimproj"), "render", *args], capture_output=True, text=True, timeout=120,
                          env=dict(os.environ))


def one_error_line(r: subprocess.CompletedProcess[str]) -> str:
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bimproj: error: "), r.stderr
    return lines[0]


def project(T_bim_projector: np.ndarray, K: np.ndarray, dist: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """cv::projectPoints with k1 k2 p1 p2 k3, in numpy (OpenCV itself is not a Python dependency)."""
    T = np.linalg.inv(T_bim_projector)
    pc = pts @ T[:3, :3].T + T[:3, 3]
    x, y = pc[:, 0] / pc[:, 2], pc[:, 1] / pc[:, 2]
    k1, k2, p1, p2, k3 = dist
    r2 = x * x + y * y
    rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.stack([K[0, 0] * xd + K[0, 2], K[1, 1] * yd + K[1, 2]], axis=1)


def outline_samples(data: dict[str, Any], item_status: str = "ok") -> np.ndarray:
    pts = []
    for it in data["items"]:
        if it["status"] != item_status:
            continue
        for o in it["outlines"]:
            for ring in [o["polygon"], *o["holes"]]:
                ring = np.asarray(ring)
                for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
                    for s in np.linspace(0.2, 0.8, 4):
                        pts.append(a * (1 - s) + b * s)
    return np.asarray(pts)


def lit_near(img: np.ndarray, uv: np.ndarray, r: int = 2) -> np.ndarray:
    h, w = img.shape
    out = []
    for u, v in uv:
        iu, iv = int(round(u)), int(round(v))
        if not (r <= iu < w - r and r <= iv < h - r):
            out.append(None)
            continue
        out.append(bool(img[iv - r:iv + r + 1, iu - r:iu + r + 1].max() > 0))
    return np.asarray(out, dtype=object)


@pytest.mark.parametrize("dist", [[0, 0, 0, 0, 0], [-0.06, 0.012, 0.0008, -0.0006, 0.0]])
def test_render_cli_draws_the_plan_where_the_model_says(bin_dir: Path, lab_plan: tuple[Path, dict[str, Any]],
                                                        tmp_path: Path, dist: list[float]) -> None:
    plan_dir, data = lab_plan
    g = data["goals"][0]
    T = np.asarray(g["T_bim_projector"])
    prof = tmp_path / "proj.yaml"
    prof.write_text(f"width: 1280\nheight: 720\nfx: 640\nfy: 640\ncx: 639.5\ncy: 359.5\ndist: {dist}\n"
                    "line_width_mm: 12\n")  # >= 2 px at the lab distances: thinner lines break up
    pose = tmp_path / "pose.json"
    pose.write_text(json.dumps({"T_bim_projector": T.tolist()}))
    out = tmp_path / "frame.png"
    r = run(bin_dir, "--plan", str(plan_dir), "--projector", str(prof), "--pose", str(pose), "--out", str(out))
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["items"] >= 1 and summary["lit_pixels"] > 500
    img = np.asarray(Image.open(out))
    assert img.shape == (720, 1280) and img.dtype == np.uint8
    K = np.array([[640, 0, 639.5], [0, 640, 359.5], [0, 0, 1.0]])
    served = [it for it in data["items"] if it["status"] == "ok" and it["goal_id"] == g["id"]]
    assert served, "goal 0 serves nothing"
    pts = outline_samples({"items": served})
    uv = project(T, K, np.asarray(dist), pts)
    hit = lit_near(img, uv)
    inside = [h for h in hit if h is not None]
    assert len(inside) >= 8, "the served outlines are out of the frame"
    assert sum(inside) == len(inside), f"{len(inside) - sum(inside)} of {len(inside)} outline points are dark"
    # And the frame is dark away from the layout: a pixel far from every sample is unlit.
    far = np.ones(img.shape, bool)
    for u, v in uv:
        iu, iv = int(round(u)), int(round(v))
        far[max(0, iv - 120):iv + 120, max(0, iu - 120):iu + 120] = False
    assert far.any() and img[far].max() == 0


def test_binding_renders_and_rejects_bad_input(lab_plan: tuple[Path, dict[str, Any]]) -> None:
    p = load_projector_profile(PROFILE)  # the shipped profile, planner keys
    assert (p.width, p.height) == (1920, 1080) and p.K[0] == 960.0
    r = Renderer(320, 200, [[200, 0, 160], [0, 200, 100], [0, 0, 1]])
    T = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 1.4], [0, 0, 0, 1]], float)
    r.set_line_width_mm(20)
    r.add_mark(0, "cross", [0, 2, 1.4], [1, 0, 0], [0, -1, 0], 0.3)
    img = r.render(T)
    assert img.shape == (200, 320) and img[100, 160] == 255 and img[5, 5] == 0
    assert r.stats() == (1, 2)
    import bimproj

    with pytest.raises(bimproj.NotFiniteError):
        r.render(np.full((4, 4), np.nan))
    with pytest.raises(bimproj.GeometryError):
        r.add_mark(0, "cross", [0, 2, 1.4], [0, 1, 0], [0, -1, 0], 0.3)
    with pytest.raises(bimproj.OutOfRangeError):
        Renderer(0, 10, np.eye(3))


def test_profile_formats() -> None:
    a = profile_from_dict({"width": 640, "height": 480, "fx": 500, "fy": 500, "cx": 320, "cy": 240,
                           "dist": [0.1, 0, 0, 0, 0], "brightness": [8, 200]})
    assert a.K == (500, 500, 320, 240) and a.dist[0] == 0.1 and a.brightness == (8, 200)
    b = profile_from_dict({"resolution": [1920, 1080], "throw_ratio": 0.5})
    assert b.K == (960, 960, 960, 540)


def test_render_cli_bad_input(bin_dir: Path, lab_plan: tuple[Path, dict[str, Any]], tmp_path: Path) -> None:
    plan_dir, data = lab_plan
    pose = tmp_path / "pose.json"
    pose.write_text(json.dumps({"T_bim_projector": data["goals"][0]["T_bim_projector"]}))
    out = str(tmp_path / "f.png")
    ok = ["--projector", str(PROFILE), "--pose", str(pose), "--out", out]

    r = run(bin_dir, "--plan", str(tmp_path / "nowhere"), *ok)
    assert r.returncode == 3 and "no plan.json" in one_error_line(r)
    bad = tmp_path / "badplan"
    bad.mkdir()
    (bad / "plan.json").write_text("{not json")
    r = run(bin_dir, "--plan", str(bad), *ok)
    assert r.returncode == 4 and "not valid JSON" in one_error_line(r)
    (bad / "plan.json").write_text(json.dumps({"format": "bimproj-plan", "items": [{"outlines": [{}]}]}))
    r = run(bin_dir, "--plan", str(bad), *ok[:-2], "--out", out, "--no-occluder")
    assert r.returncode == 4, r.stderr
    one_error_line(r)

    def with_pose(T: Any, name: str) -> subprocess.CompletedProcess[str]:
        p = tmp_path / name
        p.write_text(json.dumps(T))
        return run(bin_dir, "--plan", str(plan_dir), "--projector", str(PROFILE), "--pose", str(p), "--out", out)

    r = with_pose({"T_bim_projector": [[1, 0, 0], [0, 1, 0]]}, "p1.json")
    assert r.returncode == 2 and "4 rows of 4" in one_error_line(r)
    r = with_pose({"T": []}, "p2.json")
    assert r.returncode == 2 and "T_bim_projector" in one_error_line(r)
    r = with_pose({"T_bim_projector": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}, "p3.json")
    assert r.returncode == 2 and "rigid" in one_error_line(r)
    r = run(bin_dir, "--plan", str(plan_dir), "--projector", str(PROFILE), "--pose", str(tmp_path / "none.json"),
            "--out", out)
    assert r.returncode == 2 and "cannot read" in one_error_line(r)
    prof = tmp_path / "bad.yaml"
    prof.write_text("width: 640\nheight: 480\nfx: 500\nfy: 500\ncx: 320\ncy: 240\ndist: [0, 0]\n")
    r = run(bin_dir, "--plan", str(plan_dir), "--projector", str(prof), "--pose", str(pose), "--out", out)
    assert r.returncode == 2 and "dist" in one_error_line(r)
    r = run(bin_dir, "--plan", str(plan_dir), "--projector", str(PROFILE), "--pose", str(pose),
            "--out", str(tmp_path / "no" / "dir" / "f.png"))
    assert r.returncode == 1 and "cannot write" in one_error_line(r)
    assert not (tmp_path / "f.png").exists()
