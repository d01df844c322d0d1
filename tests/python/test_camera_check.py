# SPDX-License-Identifier: Apache-2.0
"""The closed-loop camera check through its binding, fed the sim's own light and camera model
(simcore.LightModel, the sim's default camera and mount) with frames from the real renderer:
a wall and the floor in one frame, a 5 mm / 0.2 deg projector error measured against the
geometry and removed by the refinement; a camera with lens distortion; a blank image and bad
inputs."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from bimproj import StateError, simcore
from bimproj.camera_check import CameraCheck, CheckOutcome
from bimproj.errors import GeometryError, InvalidArgumentError, NotFiniteError
from bimproj.render import Renderer

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "sim"))

from bimproj_sim import scenario  # noqa: E402

# The sim's defaults, as a scenario without camera/projector sections gets them.
PROJ = scenario._pinhole({}, "projector", {"width": 1280, "height": 720, "fx": 1100.0})
CAM = scenario._pinhole({}, "camera", {"width": 1280, "height": 720, "fx": 920.0})
T_PC = scenario._xyz_rpy(scenario._DEFAULT_T_PROJECTOR_CAMERA, "camera.T_projector_camera")

WALL_Y = 2.5
WALL_N, FLOOR_N = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])


def rect(centre: list[float], a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c = np.asarray(centre, float)
    return np.array([c - a - b, c + a - b, c + a + b, c - a + b])


ITEMS = [  # (outline vertices, plane normal): three on the wall, two on the floor
    (rect([-0.8, WALL_Y, 0.75], np.array([0.12, 0, 0]), np.array([0, 0, 0.1])), WALL_N),
    (rect([0.0, WALL_Y, 0.6], np.array([0.15, 0, 0]), np.array([0, 0, 0.12])), WALL_N),
    (rect([0.8, WALL_Y, 0.8], np.array([0.1, 0, 0]), np.array([0, 0, 0.1])), WALL_N),
    (rect([-0.5, 2.0, 0.0], np.array([0.12, 0, 0]), np.array([0, 0.1, 0])), FLOOR_N),
    (rect([0.5, 1.9, 0.0], np.array([0.1, 0, 0]), np.array([0, 0.12, 0])), FLOOR_N),
]


def look(eye: list[float], target: list[float]) -> np.ndarray:
    z = np.subtract(target, eye)
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(z, x), z], 1)
    T[:3, 3] = eye
    return T


T_BEL = look([0.1, 0.0, 1.2], [0.0, WALL_Y, 0.3])


def pose_error(mm: float, direction: list[float], deg: float, axis: list[float]) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    th = math.radians(deg)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    D = np.eye(4)
    D[:3, :3] = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
    D[:3, 3] = 1e-3 * mm * np.asarray(direction, float) / np.linalg.norm(direction)
    return D


def landing(T_render: np.ndarray, T_true: np.ndarray, X: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Where light rendered for the bim points X from T_render lands from T_true, on X's plane."""
    d = (X - T_render[:3, 3]) @ T_render[:3, :3] @ T_true[:3, :3].T
    o = T_true[:3, 3]
    s = ((X - o) @ n) / (d @ n)
    return o + s[:, None] * d


def boundary(v: np.ndarray, step: float = 0.002) -> np.ndarray:
    out = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        k = int(np.linalg.norm(b - a) / step)
        out.append(a + (np.arange(k)[:, None] + 0.5) / k * (b - a))
    return np.concatenate(out)


def axes(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u = np.array([1.0, 0, 0]) if abs(n[2]) > 0.9 else np.cross([0, 0, 1.0], n)
    u = u - (u @ n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def true_offset(T_bel: np.ndarray, T_true: np.ndarray, v: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, float]:
    """Rigid in-plane fit (Procrustes) of the outline to where its light lands: offset [mm], rotation [deg]."""
    X = boundary(v)
    Y = landing(T_bel, T_true, X, n)
    u, w = axes(n)
    a, b = X - X.mean(0), Y - Y.mean(0)
    rot = math.degrees(math.atan2(float(np.sum(np.cross(a, b) @ n)), float(np.sum(a * b))))
    d = Y.mean(0) - X.mean(0)
    return 1e3 * np.array([d @ u, d @ w]), rot


def worst_landing_mm(T_render: np.ndarray, T_true: np.ndarray) -> float:
    return max(1e3 * float(np.linalg.norm(landing(T_render, T_true, boundary(v), n) - boundary(v), axis=1).max())
               for v, n in ITEMS)


@pytest.fixture(scope="module")
def rig() -> dict[str, object]:
    try:
        r = Renderer(PROJ.width, PROJ.height, PROJ.K)
    except Exception as e:  # no EGL/GLES 3 on this machine
        pytest.skip(f"layout renderer unavailable: {e}")
    r.set_line_width_mm(5.0)  # 2+ projector px at these throws: the unsmoothed raster's centre stays close
    for i, (v, n) in enumerate(ITEMS):
        r.add_outline(i, n, v)
    mesh_v = np.array([[-5, WALL_Y, 0], [5, WALL_Y, 0], [5, WALL_Y, 3], [-5, WALL_Y, 3],
                       [-5, -1, 0], [5, -1, 0], [5, WALL_Y, 0], [-5, WALL_Y, 0]], float)
    mesh_t = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], np.uint32)
    r.set_occluder(mesh_v, mesh_t)
    caster = simcore.Raycaster(mesh_v, mesh_t)
    return {"renderer": r, "caster": caster}


def shoot(rig: dict[str, object], T_render: np.ndarray, T_true: np.ndarray, T_camera: np.ndarray) -> np.ndarray:
    frame = rig["renderer"].render(T_render)  # type: ignore[attr-defined]
    light = simcore.LightModel(projector_size=(PROJ.width, PROJ.height), projector_K=PROJ.K,
                               camera_size=(CAM.width, CAM.height), camera_K=CAM.K,
                               T_projector_camera=np.linalg.inv(T_true) @ T_camera)
    view = light.render(rig["caster"], T_true, frame)  # type: ignore[arg-type]
    return np.clip(np.rint(view.image * 255), 0, 255).astype(np.uint8)  # as runner.handle_frame publishes it


def checker() -> CameraCheck:
    cc = CameraCheck()
    cc.set_camera(CAM.width, CAM.height, CAM.K, CAM.distortion, T_PC)
    for i, (v, n) in enumerate(ITEMS):
        cc.add_outline(i, f"guid-{i}", n, v)
    return cc


def test_injected_projector_error_is_measured_and_removed(rig: dict[str, object]) -> None:
    T_true = T_BEL @ pose_error(5.0, [-0.5, 0.7, 0.4], 0.2, [1.0, -0.4, 0.6])
    assert worst_landing_mm(T_BEL, T_true) > 5.0
    cc = checker()
    # The camera where the daemon believes it: the error is between projector and camera.
    r = cc.run(shoot(rig, T_BEL, T_true, T_BEL @ T_PC), T_BEL)
    assert len(r.outlines) == len(ITEMS)
    for o, (v, n) in zip(r.outlines, ITEMS, strict=True):
        assert o.measured, o.reason
        off, rot = true_offset(T_BEL, T_true, v, n)
        assert o.offset_mm is not None and o.rotation_deg is not None
        assert np.all(np.abs(o.offset_mm - off) < 1.0), (o.guid, o.offset_mm, off)
        # The rotation of a 20-30 cm item is the small part: held to what it moves its corners,
        # 0.5 mm (the frames are binary, so each edge's light is quantised to projector pixels).
        half_diagonal = float(np.linalg.norm(v - v.mean(0), axis=1).max())
        assert math.radians(abs(o.rotation_deg - rot)) * half_diagonal < 0.5e-3, (o.guid, o.rotation_deg, rot)
        print(f"{o.guid}: offset {o.offset_mm.round(2)} mm (true {off.round(2)}), rotation {o.rotation_deg:.3f} deg "
              f"(true {rot:.3f}), max error {o.max_error_mm:.2f} mm")
        assert o.guid == f"guid-{o.item}"
    assert r.T_bim_projector is not None, r.refine_reason
    assert r.observable, r.refine_reason
    after = worst_landing_mm(r.T_bim_projector, T_true)
    print(f"worst landing error {worst_landing_mm(T_BEL, T_true):.2f} mm before, {after:.2f} mm after refinement")
    assert after < 1.0
    # Re-rendered at the refined pose, the light passes the check.
    r2 = cc.run(shoot(rig, r.T_bim_projector, T_true, T_BEL @ T_PC), T_BEL)
    assert all(o.outcome == CheckOutcome.PASSED for o in r2.outlines), [o.reason for o in r2.outlines]
    assert r2.metrics["worst_error_mm"] < 1.5
    print(f"re-rendered: worst outline error {r2.metrics['worst_error_mm']:.2f} mm")


def test_blank_image_is_not_found_and_bad_inputs_are_refused(rig: dict[str, object]) -> None:
    cc = checker()
    r = cc.run(np.full((CAM.height, CAM.width), 13, np.uint8), T_BEL)
    for o in r.outlines:
        assert o.outcome == CheckOutcome.NOT_FOUND and "no light found" in o.reason
        assert o.offset_mm is None and o.max_error_mm is None
    assert r.T_bim_projector is None and r.refine_reason
    with pytest.raises(InvalidArgumentError):
        cc.run(np.zeros((0, 0), np.uint8), T_BEL)
    with pytest.raises(InvalidArgumentError, match="camera model"):
        cc.run(np.zeros((CAM.height, CAM.width // 2), np.uint8), T_BEL)
    bad = T_BEL.copy()
    bad[0, 3] = np.nan
    with pytest.raises(NotFiniteError):
        cc.run(np.zeros((CAM.height, CAM.width), np.uint8), bad)
    with pytest.raises(GeometryError, match="no vertices"):
        cc.add_outline(9, "empty", WALL_N, np.empty((0, 3)))
    fresh = CameraCheck()
    with pytest.raises(StateError):
        fresh.run(np.zeros((CAM.height, CAM.width), np.uint8), T_BEL)


def distort_image(img: np.ndarray, K: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """The pinhole image ``img`` as a camera with OpenCV distortion ``dist`` (same K) sees it:
    each output pixel's ray undistorted (the fixed-point iteration cv::undistortPoints uses),
    then the pinhole image sampled there bilinearly."""
    h, w = img.shape
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    xd, yd = (u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1]
    k1, k2, p1, p2, k3 = dist
    x, y = xd.copy(), yd.copy()
    for _ in range(30):
        r2 = x * x + y * y
        rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        x = (xd - (2 * p1 * x * y + p2 * (r2 + 2 * x * x))) / rad
        y = (yd - (p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)) / rad
    su, sv = K[0, 0] * x + K[0, 2], K[1, 1] * y + K[1, 2]
    u0, v0 = np.clip(np.floor(su).astype(int), 0, w - 2), np.clip(np.floor(sv).astype(int), 0, h - 2)
    au, av = np.clip(su - u0, 0, 1), np.clip(sv - v0, 0, 1)
    f = img.astype(float)
    out = ((1 - au) * (1 - av) * f[v0, u0] + au * (1 - av) * f[v0, u0 + 1] + (1 - au) * av * f[v0 + 1, u0]
           + au * av * f[v0 + 1, u0 + 1])
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def test_camera_lens_distortion_is_modelled(rig: dict[str, object]) -> None:
    """A check camera with a real lens (barrel distortion of a wide webcam): the same error is
    measured through K and k1 k2 p1 p2 k3 as given on CAMERA_FRAME."""
    dist = np.array([-0.12, 0.03, 0.001, -0.0008, 0.0])
    T_true = T_BEL @ pose_error(5.0, [-0.5, 0.7, 0.4], 0.2, [1.0, -0.4, 0.6])
    img = distort_image(shoot(rig, T_BEL, T_true, T_BEL @ T_PC), CAM.K, dist)
    cc = CameraCheck()
    cc.set_camera(CAM.width, CAM.height, CAM.K, dist, T_PC)
    for i, (v, n) in enumerate(ITEMS):
        cc.add_outline(i, f"guid-{i}", n, v)
    r = cc.run(img, T_BEL)
    for o, (v, n) in zip(r.outlines, ITEMS, strict=True):
        assert o.measured, o.reason
        off, _ = true_offset(T_BEL, T_true, v, n)
        assert o.offset_mm is not None and np.all(np.abs(o.offset_mm - off) < 1.0), (o.guid, o.offset_mm, off)
    assert r.T_bim_projector is not None and worst_landing_mm(r.T_bim_projector, T_true) < 1.0
    # Ignoring the lens puts the light millimetres off: the distortion is not negligible here.
    cc.set_camera(CAM.width, CAM.height, CAM.K, None, T_PC)
    r0 = cc.run(img, T_BEL)
    errs = [float(np.abs(o.offset_mm - true_offset(T_BEL, T_true, v, n)[0]).max())
            for o, (v, n) in zip(r0.outlines, ITEMS, strict=True) if o.offset_mm is not None]
    assert not errs or max(errs) > 2.0


def test_marks_crossing_the_outlines_do_not_bias_them(rig: dict[str, object]) -> None:
    """Each item with its centre cross (arms longer than the item, so they cross its outline, as
    the planner's do) and a label inside: their strokes are not taken for the outline."""
    r = Renderer(PROJ.width, PROJ.height, PROJ.K)
    r.set_line_width_mm(5.0)
    for i, (v, n) in enumerate(ITEMS):
        r.add_outline(i, n, v)
        c, d = v.mean(0), (v[1] - v[0]) / np.linalg.norm(v[1] - v[0])
        r.add_mark(i, "cross", c, d, n, 1.3 * float(np.linalg.norm(v[1] - v[0])))
        r.add_mark(i, "label", c + 0.03 * np.cross(n, d), d, n, 0.04, f"S{i}")
    marked = {"renderer": r, "caster": rig["caster"]}
    T_true = T_BEL @ pose_error(5.0, [-0.5, 0.7, 0.4], 0.2, [1.0, -0.4, 0.6])
    res = checker().run(shoot(marked, T_BEL, T_true, T_BEL @ T_PC), T_BEL)
    for o, (v, n) in zip(res.outlines, ITEMS, strict=True):
        assert o.measured, o.reason
        off, _ = true_offset(T_BEL, T_true, v, n)
        assert o.offset_mm is not None and np.all(np.abs(o.offset_mm - off) < 1.0), (o.guid, o.offset_mm, off)
        print(f"{o.guid}: {o.found} of {o.in_view} samples found, {o.used} used")
    assert res.T_bim_projector is not None and worst_landing_mm(res.T_bim_projector, T_true) < 1.0


def test_georeferenced_site_far_from_the_origin() -> None:
    """The same check with the whole site 5,700 km from the bim origin (UTM-like coordinates):
    nothing may lose its millimetres to floating point."""
    origin = np.array([412345.0, 5712345.0, 120.0])
    try:
        r = Renderer(PROJ.width, PROJ.height, PROJ.K)
    except Exception as e:
        pytest.skip(f"layout renderer unavailable: {e}")
    r.set_line_width_mm(5.0)
    items = [(v + origin, n) for v, n in ITEMS]
    for i, (v, n) in enumerate(items):
        r.add_outline(i, n, v)
    mesh_v = np.array([[-5, WALL_Y, 0], [5, WALL_Y, 0], [5, WALL_Y, 3], [-5, WALL_Y, 3],
                       [-5, -1, 0], [5, -1, 0], [5, WALL_Y, 0], [-5, WALL_Y, 0]], float) + origin
    mesh_t = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], np.uint32)
    rig = {"renderer": r, "caster": simcore.Raycaster(mesh_v, mesh_t)}
    T_bel = T_BEL.copy()
    T_bel[:3, 3] += origin
    T_true = T_bel @ pose_error(5.0, [-0.5, 0.7, 0.4], 0.2, [1.0, -0.4, 0.6])
    cc = CameraCheck()
    cc.set_camera(CAM.width, CAM.height, CAM.K, None, T_PC)
    for i, (v, n) in enumerate(items):
        cc.add_outline(i, f"guid-{i}", n, v)
    res = cc.run(shoot(rig, T_bel, T_true, T_bel @ T_PC), T_bel)
    for o, (v, n) in zip(res.outlines, items, strict=True):
        assert o.measured, o.reason
        off, _ = true_offset(T_bel, T_true, v, n)
        assert o.offset_mm is not None and np.all(np.abs(o.offset_mm - off) < 1.0), (o.guid, o.offset_mm, off)
    assert res.T_bim_projector is not None
    worst = max(1e3 * float(np.linalg.norm(landing(res.T_bim_projector, T_true, boundary(v), n) - boundary(v),
                                           axis=1).max()) for v, n in items)
    assert worst < 1.0


def test_filled_stand_in_frame_is_not_found(rig: dict[str, object]) -> None:
    """The sim's stand-in projector fills the outlines (raster.render_outlines): a step, not the
    renderer's stroke, so the check finds no outline in it rather than measuring a wrong one."""
    from bimproj_sim import raster

    frame = raster.render_outlines([v for v, _ in ITEMS], T_BEL, PROJ.K, (PROJ.width, PROJ.height))
    light = simcore.LightModel(projector_size=(PROJ.width, PROJ.height), projector_K=PROJ.K,
                               camera_size=(CAM.width, CAM.height), camera_K=CAM.K, T_projector_camera=T_PC)
    img = np.clip(np.rint(light.render(rig["caster"], T_BEL, frame).image * 255), 0, 255).astype(np.uint8)  # type: ignore[arg-type]
    assert img.max() > 200  # the light is there
    r = checker().run(img, T_BEL)
    for o in r.outlines:
        assert o.outcome == CheckOutcome.NOT_FOUND and o.offset_mm is None, (o.guid, o.outcome, o.found, o.in_view)
