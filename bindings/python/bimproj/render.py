# SPDX-License-Identifier: Apache-2.0
"""The layout renderer of libbimproj (``bimproj_renderer_*``): plan items drawn as the projector
sees them, lens distortion pre-applied, occluded by the site mesh, as a gray8 image.

Typical use::

    prof = load_projector_profile("config/projector/st-1080p.yaml")
    r = Renderer.for_profile(prof)
    r.set_site_mesh(SiteMap.load("plan/site.bpmap"))
    add_plan_items(r, json.load(open("plan/plan.json")))
    img = r.render(T_bim_projector)          # (height, width) uint8, top row first

The profile and pose file formats are documented in docs/render.md.
"""

from __future__ import annotations

import ctypes
import enum
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native as n
from .sitemap import _H as _SiteH
from .sitemap import SiteMap


class MarkKind(enum.IntEnum):
    """Values pinned: equal to lcmtypes mark_t.KIND_* and bimproj_mark_kind."""

    CROSS = 1
    LABEL = 2
    ELEMENT_ID = 3


_MARK_NAMES = {"cross": MarkKind.CROSS, "label": MarkKind.LABEL, "element_id": MarkKind.ELEMENT_ID}


class _RH(ctypes.Structure):
    pass


_RHp = ctypes.POINTER(_RH)
_i, _sz, _d, _cp = ctypes.c_int, ctypes.c_size_t, ctypes.c_double, ctypes.c_char_p
_dp, _u32p = n.c_double_p, n.c_uint32_p
_ip = ctypes.POINTER(ctypes.c_int)

_new = n.declare("bimproj_renderer_new", _i, ctypes.POINTER(_RHp))
_open = n.declare("bimproj_renderer_open", _i, _RHp, _i, _i, _dp, _dp)
_free = n.declare("bimproj_renderer_free", None, _RHp)
_err = n.declare("bimproj_renderer_last_error", _cp, _RHp)
_info = n.declare("bimproj_renderer_info", _i, _RHp, _ip, _ip, _ip, _ip, ctypes.POINTER(_cp))
_lw = n.declare("bimproj_renderer_set_line_width_mm", _i, _RHp, _d)
_minpx = n.declare("bimproj_renderer_set_min_line_px", _i, _RHp, _d)
_bright = n.declare("bimproj_renderer_set_brightness", _i, _RHp, _i, _i)
_occ = n.declare("bimproj_renderer_set_occluder", _i, _RHp, _dp, _sz, _u32p, _sz)
_site = n.declare("bimproj_renderer_set_site_mesh", _i, _RHp, _SiteH)
_clear = n.declare("bimproj_renderer_clear_items", _i, _RHp)
_outline = n.declare("bimproj_renderer_add_outline", _i, _RHp, ctypes.c_uint32, _dp, _dp, _sz, _u32p, _sz)
_mark = n.declare("bimproj_renderer_add_mark", _i, _RHp, ctypes.c_uint32, _i, _dp, _dp, _dp, _d, _cp)
_visible = n.declare("bimproj_renderer_set_item_visible", _i, _RHp, ctypes.c_uint32, _i)
_stats = n.declare("bimproj_renderer_stats", _i, _RHp, n.c_size_t_p, n.c_size_t_p)
_render = n.declare("bimproj_renderer_render", _i, _RHp, _dp)
_read = n.declare("bimproj_renderer_read_gray8", _i, _RHp, ctypes.POINTER(ctypes.c_uint8), _sz)


def _vec3(v: Any, name: str) -> npt.NDArray[np.float64]:
    a = np.ascontiguousarray(v, dtype=np.float64)
    if a.shape != (3,):
        n.check(n.Status.INVALID_ARGUMENT, f"{name} must be 3 numbers, got shape {a.shape}")
    return a


@dataclass(frozen=True)
class ProjectorProfile:
    """What the renderer needs of a projector profile (config/projector/*.yaml)."""

    width: int
    height: int
    K: tuple[float, float, float, float]  #: fx, fy, cx, cy [px]
    dist: tuple[float, float, float, float, float]  #: k1, k2, p1, p2, k3 (OpenCV)
    line_width_mm: float = 3.0
    brightness: tuple[int, int] = (0, 255)  #: gray levels of background and layout
    name: str = ""

    @property
    def K_matrix(self) -> npt.NDArray[np.float64]:
        fx, fy, cx, cy = self.K
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


class ProfileError(ValueError):
    """A projector profile or pose file that cannot be used (the message names the key)."""


def _num(d: dict[str, Any], key: str, where: str) -> float:
    v = d.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ProfileError(f"{where}: {key} must be a finite number, got {v!r}")
    return float(v)


def profile_from_dict(d: Any, where: str = "profile") -> ProjectorProfile:
    """Flat keys (``width height fx fy cx cy dist``) or the planner's (``resolution``, ``K`` or
    ``throw_ratio``, ``distortion``); optional ``line_width_mm`` and ``brightness: [min, max]``."""
    if not isinstance(d, dict):
        raise ProfileError(f"{where}: expected a mapping at the top level")
    if "width" in d or "height" in d:
        w, h = d.get("width"), d.get("height")
    else:
        res = d.get("resolution")
        if not (isinstance(res, list) and len(res) == 2):
            raise ProfileError(f"{where}: needs width and height (or resolution: [width, height])")
        w, h = res
    if not (isinstance(w, int) and isinstance(h, int) and not isinstance(w, bool) and 0 < w <= 8192 and 0 < h <= 8192):
        raise ProfileError(f"{where}: width and height must be integers in [1, 8192], got {w!r}, {h!r}")
    if "fx" in d:
        K = tuple(_num(d, k, where) for k in ("fx", "fy", "cx", "cy"))
    elif isinstance(d.get("K"), list):
        K = d["K"]
        if not (len(K) == 4 and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in K)):
            raise ProfileError(f"{where}: K must be [fx, fy, cx, cy], got {K!r}")
        K = tuple(float(x) for x in K)
    elif "throw_ratio" in d:
        tr = _num(d, "throw_ratio", where)
        K = (tr * w, tr * w, w / 2.0, h / 2.0)
    else:
        raise ProfileError(f"{where}: needs fx, fy, cx, cy (or K, or throw_ratio)")
    if not (K[0] > 0 and K[1] > 0):
        raise ProfileError(f"{where}: fx and fy must be > 0")
    dist = d.get("dist", d.get("distortion", [0.0] * 5))
    if not (isinstance(dist, list) and len(dist) == 5
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in dist)):
        raise ProfileError(f"{where}: dist must be 5 finite numbers k1, k2, p1, p2, k3, got {dist!r}")
    lw = _num(d, "line_width_mm", where) if "line_width_mm" in d else 3.0
    if not 0 < lw <= 1000:
        raise ProfileError(f"{where}: line_width_mm must be in (0, 1000], got {lw}")
    br = d.get("brightness", [0, 255])
    if not (isinstance(br, list) and len(br) == 2 and all(isinstance(x, int) and 0 <= x <= 255 for x in br)):
        raise ProfileError(f"{where}: brightness must be [background, foreground] gray levels 0..255, got {br!r}")
    return ProjectorProfile(w, h, K, tuple(float(x) for x in dist), lw, (br[0], br[1]),  # type: ignore[arg-type]
                            str(d.get("name", "")))


def load_projector_profile(path: str | os.PathLike[str]) -> ProjectorProfile:
    from .yamlfile import read_yaml

    p = Path(path)
    return profile_from_dict(read_yaml(p, ProfileError), str(p))


def pose_from_json(data: Any, where: str = "pose") -> npt.NDArray[np.float64]:
    """``{"T_bim_projector": [[4 rows of 4]]}``; rigidity is checked by the renderer."""
    T = data.get("T_bim_projector") if isinstance(data, dict) else None
    if T is None:
        raise ProfileError(f"{where}: expected an object with key T_bim_projector")
    try:
        a = np.array(T, dtype=np.float64)
    except (TypeError, ValueError):
        raise ProfileError(f"{where}: T_bim_projector must be 4 rows of 4 numbers") from None
    if a.shape != (4, 4):
        raise ProfileError(f"{where}: T_bim_projector must be 4 rows of 4 numbers, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ProfileError(f"{where}: T_bim_projector has NaN or infinite entries")
    return a


class Renderer(n.OwnedHandle):
    """One projector's layout renderer (an EGL/GLES 3 context of its own)."""

    _free = staticmethod(_free)
    _last_error = staticmethod(_err)

    def __init__(self, width: int, height: int, K: Any, dist: Any = None) -> None:
        h = _RHp()
        n.check(_new(ctypes.byref(h)))
        self._h = h
        Km = np.ascontiguousarray(K, dtype=np.float64)
        if Km.shape != (3, 3):
            n.check(n.Status.INVALID_ARGUMENT, f"K must be 3x3, got shape {Km.shape}")
        D = None if dist is None else np.ascontiguousarray(dist, dtype=np.float64)
        if D is not None and D.shape != (5,):
            n.check(n.Status.INVALID_ARGUMENT, f"dist must be 5 numbers k1 k2 p1 p2 k3, got shape {D.shape}")
        self._check(_open(self._h, int(width), int(height), Km.ctypes.data_as(_dp),
                          None if D is None else D.ctypes.data_as(_dp)))
        self.width, self.height = int(width), int(height)

    @classmethod
    def for_profile(cls, p: ProjectorProfile) -> Renderer:
        r = cls(p.width, p.height, p.K_matrix, p.dist)
        r.set_line_width_mm(p.line_width_mm)
        r.set_brightness(*p.brightness)
        return r

    def info(self) -> dict[str, Any]:
        w, h, rw, rh = (ctypes.c_int() for _ in range(4))
        name = _cp()
        self._check(_info(self._h, ctypes.byref(w), ctypes.byref(h), ctypes.byref(rw), ctypes.byref(rh),
                          ctypes.byref(name)))
        return {"width": w.value, "height": h.value, "render_width": rw.value, "render_height": rh.value,
                "gl_renderer": (name.value or b"").decode(errors="replace")}

    def set_line_width_mm(self, mm: float) -> None:
        self._check(_lw(self._h, float(mm)))

    def set_min_line_px(self, px: float) -> None:
        """Widen lines thinner than ``px`` pixels across (default 1; 0 = exact surface width)."""
        self._check(_minpx(self._h, float(px)))

    def set_brightness(self, background: int, foreground: int) -> None:
        self._check(_bright(self._h, int(background), int(foreground)))

    def set_occluder(self, vertices: Any, triangles: Any) -> None:
        v = n.as_double_array(vertices, (3,), "vertices")
        t = np.ascontiguousarray(triangles, dtype=np.uint32).reshape(-1, 3)
        self._check(_occ(self._h, v.ctypes.data_as(_dp), len(v), t.ctypes.data_as(_u32p), len(t)))

    def set_site_mesh(self, site: SiteMap) -> None:
        self._check(_site(self._h, site._h))

    def clear_items(self) -> None:
        self._check(_clear(self._h))

    def add_outline(self, item: int, normal: Any, vertices: Any, ring_start: Any = None) -> None:
        v = n.as_double_array(vertices, (3,), "vertices")
        nn = _vec3(normal, "normal")
        rs = None if ring_start is None else np.ascontiguousarray(ring_start, dtype=np.uint32)
        self._check(_outline(self._h, int(item), nn.ctypes.data_as(_dp), v.ctypes.data_as(_dp), len(v),
                             None if rs is None else rs.ctypes.data_as(_u32p), 0 if rs is None else len(rs)))

    def add_mark(self, item: int, kind: int | str, position: Any, direction: Any, normal: Any, size: float,
                 text: str = "") -> None:
        k = _MARK_NAMES[kind] if isinstance(kind, str) else int(kind)
        p, d, nn = _vec3(position, "position"), _vec3(direction, "direction"), _vec3(normal, "normal")
        self._check(_mark(self._h, int(item), k, p.ctypes.data_as(_dp), d.ctypes.data_as(_dp),
                          nn.ctypes.data_as(_dp), float(size), text.encode("ascii", "replace")))

    def set_item_visible(self, item: int, visible: bool) -> None:
        self._check(_visible(self._h, int(item), 1 if visible else 0))

    def stats(self) -> tuple[int, int]:
        """(items, line quads)."""
        a, b = ctypes.c_size_t(), ctypes.c_size_t()
        self._check(_stats(self._h, ctypes.byref(a), ctypes.byref(b)))
        return a.value, b.value

    def render(self, T_bim_projector: Any) -> npt.NDArray[np.uint8]:
        """Render and read back: (height, width) uint8, top row first."""
        T = np.ascontiguousarray(T_bim_projector, dtype=np.float64)
        if T.shape != (4, 4):
            n.check(n.Status.INVALID_ARGUMENT, f"T_bim_projector must be 4x4, got shape {T.shape}")
        self._check(_render(self._h, T.ctypes.data_as(_dp)))
        img = np.empty((self.height, self.width), dtype=np.uint8)
        self._check(_read(self._h, img.ctypes.data_as(ctypes.POINTER(ctypes.c_uint8)), img.size))
        return img


def add_plan_items(r: Renderer, plan: dict[str, Any], only_served: bool = False) -> int:
    """Add every item of a plan.json (``bimproj plan``) to ``r``: outlines with holes on their
    base's plane normal, crosses, labels, ids. Item ids are the indices in ``plan["items"]``.
    Returns the number of items added. A plan without the expected keys is ``ValueError``."""
    added = 0
    try:
        items = plan["items"]
        for idx, it in enumerate(items):
            if only_served and it.get("status") != "ok":
                continue
            normals = {b["guid"]: b["plane"]["normal"] for b in it.get("bases", [])}
            drew = False
            for o in it.get("outlines", []):
                nrm = normals.get(o["base_guid"])
                if nrm is None:
                    raise ValueError(f"item {it.get('guid')}: outline on unknown base {o['base_guid']}")
                rings = [o["polygon"], *o.get("holes", [])]
                verts = [p for ring in rings for p in ring]
                if not verts:
                    continue
                starts = np.cumsum([0] + [len(ring) for ring in rings[:-1]])
                r.add_outline(idx, nrm, np.asarray(verts, dtype=np.float64).reshape(-1, 3), starts)
                drew = True
            for m in it.get("marks", []):
                nrm = normals.get(m["base_guid"])
                if nrm is None:
                    raise ValueError(f"item {it.get('guid')}: mark on unknown base {m['base_guid']}")
                r.add_mark(idx, m["kind"], m["position"], m["direction"], nrm, m["size"], m.get("text", ""))
                drew = True
            added += int(drew)
    except (KeyError, TypeError) as e:
        raise ValueError(f"plan.json is missing or has a malformed key: {e}") from None
    return added


__all__ = ["Renderer", "MarkKind", "ProjectorProfile", "ProfileError", "profile_from_dict",
           "load_projector_profile", "pose_from_json", "add_plan_items"]
