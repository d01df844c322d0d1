# SPDX-License-Identifier: Apache-2.0
"""Planner configuration: ``config/planner.yaml`` and a projector profile (``config/projector/*.yaml``).

The shipped ``planner.yaml`` is the single source of the defaults; a user file (``--config``) is
merged over it key by key, so it only names what it changes. Unknown keys are errors (a typo
must not silently fall back to a default). Lengths are metres, angles degrees in the files and
radians once converted into :class:`bimproj.planning_core.PlanSettings`.
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import Status
from ..planning_core import PlanSettings
from ..settings import Component, SettingType, describe
from .errors import PlanningError, library_detail
from .floors import FloorSettings

EXIT_CONFIG = 2  #: a bad config is a usage error


class ConfigError(PlanningError):
    """The planner config or projector profile is missing, unreadable or invalid."""

    status = Status.OUT_OF_RANGE  # a bad value
    exit_code = EXIT_CONFIG


def config_dirs() -> list[Path]:
    """Where the shipped config is looked for: ``$BIMPROJ_CONFIG_DIR``, the checkout's
    ``config/``, ``<prefix>/etc/bimproj`` of an installed package, ``/etc/bimproj``."""
    here = Path(__file__).resolve()
    out = []
    env = os.environ.get("BIMPROJ_CONFIG_DIR")
    if env:
        out.append(Path(env))
    out.append(here.parents[4] / "config")  # checkout: bindings/python/bimproj/planning/config.py
    out.append(here.parents[5] / "etc" / "bimproj")  # installed: <prefix>/lib/bimproj/python/bimproj/planning
    out.append(Path("/etc/bimproj"))
    return out


def default_config_path() -> Path:
    for d in config_dirs():
        if (d / "planner.yaml").is_file():
            return d / "planner.yaml"
    raise ConfigError("planner.yaml not found in " + ", ".join(str(d) for d in config_dirs()))


def _read_yaml(path: Path) -> dict[str, Any]:
    from ..yamlfile import read_yaml

    data = read_yaml(path, ConfigError)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


def _merge(base: dict[str, Any], over: dict[str, Any], where: str) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if k not in base:
            raise ConfigError(f"{where}: unknown key {k!r} (known: {', '.join(sorted(base))})")
        if isinstance(base[k], dict) and base[k] is not None:
            if not isinstance(v, dict):
                raise ConfigError(f"{where}: {k} must be a mapping")
            out[k] = _merge(base[k], v, f"{where}.{k}")
        else:
            out[k] = v
    return out


def _radians(v: Any) -> Any:
    """Degrees to radians for a number; anything else as it is, so that the type check of
    plan_settings names the key (math.radians(None) would be a TypeError without it)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return v
    try:
        return math.radians(v)
    except OverflowError:  # an integer beyond the float range: the library's range check refuses inf
        return math.inf


def _num(d: dict[str, Any], key: str, where: str, *, lo: float | None = None, allow_none: bool = False) -> float | None:
    v = d.get(key)
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ConfigError(f"{where}.{key}: expected a finite number, got {v!r}")
    if lo is not None and float(v) < lo:
        raise ConfigError(f"{where}.{key}: must be >= {lo}, got {v}")
    return float(v)


@dataclass(frozen=True)
class ProjectorProfile:
    name: str
    width: int  #: [px]
    height: int  #: [px]
    K: tuple[float, float, float, float]  #: fx, fy, cx, cy [px]
    distortion: tuple[float, ...]  #: k1, k2, p1, p2, k3
    min_throw: float  #: [m]
    max_throw: float  #: [m]
    source: str  #: file it came from

    @property
    def hfov(self) -> float:
        """Full horizontal field of view [rad] (off-centre principal points: both halves)."""
        fx, _, cx, _ = self.K
        return math.atan(cx / fx) + math.atan((self.width - cx) / fx)

    @property
    def vfov(self) -> float:
        _, fy, _, cy = self.K
        return math.atan(cy / fy) + math.atan((self.height - cy) / fy)

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "resolution": [self.width, self.height], "K": list(self.K),
                "distortion": list(self.distortion), "min_throw": self.min_throw, "max_throw": self.max_throw,
                "hfov_deg": math.degrees(self.hfov), "vfov_deg": math.degrees(self.vfov), "source": self.source}


def load_projector(spec: str, config_dir: Path) -> ProjectorProfile:
    """A profile by name (``<config_dir>/projector/<name>.yaml``) or by path."""
    p = Path(spec)
    if not (spec.endswith((".yaml", ".yml")) or os.sep in spec):
        p = config_dir / "projector" / f"{spec}.yaml"
    elif not p.is_absolute():
        p = config_dir / p
    if not p.is_file():
        raise ConfigError(f"projector profile {spec!r} not found ({p})")
    d = _read_yaml(p)
    where = p.name
    res = d.get("resolution")
    if not (isinstance(res, list) and len(res) == 2 and all(isinstance(x, int) and x > 0 for x in res)):
        raise ConfigError(f"{where}.resolution: expected [width, height] in pixels, got {res!r}")
    w, h = res
    K = d.get("K")
    if K is None:
        tr = _num(d, "throw_ratio", where, lo=1e-3)
        assert tr is not None
        K = [tr * w, tr * w, w / 2.0, h / 2.0]
    if not (isinstance(K, list) and len(K) == 4 and all(isinstance(x, (int, float)) and math.isfinite(x) for x in K)):
        raise ConfigError(f"{where}.K: expected [fx, fy, cx, cy] in pixels, got {K!r}")
    if K[0] <= 0 or K[1] <= 0 or not (0 < K[2] < w and 0 < K[3] < h):
        raise ConfigError(f"{where}.K: fx, fy must be > 0 and (cx, cy) inside the {w}x{h} image")
    dist = d.get("distortion", [0.0] * 5)
    if not (isinstance(dist, list) and len(dist) == 5):
        raise ConfigError(f"{where}.distortion: expected 5 coefficients k1, k2, p1, p2, k3")
    mn = _num(d, "min_throw", where, lo=0.0)
    mx = _num(d, "max_throw", where, lo=0.01)
    assert mn is not None and mx is not None
    if mx <= mn:
        raise ConfigError(f"{where}: max_throw must exceed min_throw")
    return ProjectorProfile(str(d.get("name") or p.stem), w, h, tuple(float(x) for x in K),  # type: ignore[arg-type]
                            tuple(float(x) for x in dist), mn, mx, str(p))


def mount_matrix(xyz: Any, yaw_deg: float, pitch_up_deg: float) -> npt.NDArray[np.float64]:
    """T_base_projector for a projector whose optical axis has ``yaw``/``pitch_up`` in the base
    frame (x forward, y left, z up) and no roll; projector axes are OpenCV (x right, y down, z forward)."""
    y, p = math.radians(yaw_deg), math.radians(pitch_up_deg)
    z_axis = np.array([math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), math.sin(p)])
    x_axis = np.array([math.sin(y), -math.cos(y), 0.0])  # image right = base right, horizontal
    y_axis = np.cross(z_axis, x_axis)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x_axis, y_axis, z_axis
    T[:3, 3] = np.asarray(xyz, float)
    return T


#: libbimproj setting -> the planner.yaml key it comes from (error messages name the latter).
_YAML_KEY = {
    "contact_tolerance": "bases.contact_tolerance", "coplanar_angle": "bases.coplanar_angle_deg",
    "coplanar_distance": "bases.coplanar_distance", "min_contact_area": "bases.min_contact_area",
    "mark_offset": "marks.offset", "region_margin": "search.region_margin", "grid_resolution": "search.grid_resolution",
    "yaw_step": "search.yaw_step_deg", "max_samples": "search.max_samples", "floor_z": "search.floor_z",
    "robot_clearance": "robot.clearance", "robot_height": "robot.height", "max_distance": "search.max_distance",
    "max_incidence": "search.max_incidence_deg", "los_end_margin": "search.los_end_margin",
    "max_incidence_floor": "search.max_incidence_floor_deg", "pitch_min": "robot.body_pitch_range_deg",
    "pitch_max": "robot.body_pitch_range_deg", "pitch_step": "search.pitch_step_deg",
    "los_points": "search.los_points", "start_x": "search.start", "start_y": "search.start",
    "stop_position_tolerance": "robot.stop_tolerance.position", "stop_yaw_tolerance": "robot.stop_tolerance.yaw_deg",
}


@dataclass(frozen=True)
class PlannerConfig:
    """The merged planner config (``raw``, as YAML data) and its projector profile."""

    raw: dict[str, Any]
    projector: ProjectorProfile
    sources: tuple[str, ...]  #: files merged, in order

    @property
    def candidate_classes(self) -> tuple[str, ...]:
        return tuple(self.raw["bases"]["candidate_classes"])

    @property
    def ignore_classes(self) -> tuple[str, ...]:
        return tuple(self.raw["obstacles"]["ignore_classes"] or ())

    @property
    def T_base_projector(self) -> npt.NDArray[np.float64]:
        m = self.raw["robot"]["projector_mount"]
        return mount_matrix(m["xyz"], m["yaw_deg"], m["pitch_up_deg"])

    @property
    def floor_settings(self) -> FloorSettings:
        f = self.raw["floors"]
        return FloorSettings(float(f["storey_tolerance"]), float(f["stack_gap"]), float(f["probe_offset"]))

    @property
    def max_distance(self) -> float:
        v = self.raw["search"]["max_distance"]
        return float(v) if v is not None else self.projector.max_throw

    def plan_settings(self) -> PlanSettings:
        """The libbimproj settings this config stands for (every value checked by the library too)."""
        r = self.raw
        b, s, rb, mk = r["bases"], r["search"], r["robot"], r["marks"]
        st = PlanSettings()
        rad = _radians
        values = {
            "contact_tolerance": b["contact_tolerance"], "coplanar_angle": rad(b["coplanar_angle_deg"]),
            "coplanar_distance": b["coplanar_distance"], "min_contact_area": b["min_contact_area"],
            "mark_offset": mk["offset"], "region_margin": s["region_margin"], "grid_resolution": s["grid_resolution"],
            "yaw_step": rad(s["yaw_step_deg"]), "max_samples": s["max_samples"],
            "floor_z": math.nan if s["floor_z"] is None else s["floor_z"],
            "robot_clearance": rb["clearance"], "robot_height": rb["height"],
            # The raw value, so that a wrong type is reported below with its key, not as a float() traceback.
            "max_distance": self.projector.max_throw if s["max_distance"] is None else s["max_distance"],
            "max_incidence": rad(s["max_incidence_deg"]), "los_end_margin": s["los_end_margin"],
            "max_incidence_floor": math.nan if s["max_incidence_floor_deg"] is None else rad(s["max_incidence_floor_deg"]),
            "pitch_min": rad(rb["body_pitch_range_deg"][0]), "pitch_max": rad(rb["body_pitch_range_deg"][1]),
            "pitch_step": rad(s["pitch_step_deg"]),
            "los_points": s["los_points"],
            "stop_position_tolerance": rb["stop_tolerance"]["position"],
            "stop_yaw_tolerance": rad(rb["stop_tolerance"]["yaw_deg"]),
            "start_x": math.nan if s["start"] is None else s["start"][0],
            "start_y": math.nan if s["start"] is None else s["start"][1],
        }
        # Counts are integers in the YAML too (libbimproj's table says which): 16.5 or 16.0 points is a typo.
        counts = {d.name for d in describe(Component.PLANNING) if d.type == SettingType.INTEGER}
        for k, v in values.items():
            key = _YAML_KEY.get(k, k)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(f"planner config: {key} must be a number, got {v!r}")
            if k in counts and not isinstance(v, int):
                raise ConfigError(f"planner config: {key} must be a whole number (an integer), got {v!r}")
            try:
                st[k] = float(v)
            except Exception as e:  # the library's range checks, as one line naming the YAML key
                raise ConfigError(f"planner config: {key} = {v}: {library_detail(e)}") from None
        try:
            st.footprint = np.asarray(rb["footprint"], float)
            st.T_base_projector = self.T_base_projector
            fx, fy, cx, cy = self.projector.K
            st.set_intrinsics(fx, fy, cx, cy, self.projector.width, self.projector.height)
        except ConfigError:
            raise
        except Exception as e:
            raise ConfigError(f"planner config: robot.footprint / projector_mount / {self.projector.name}: "
                              f"{library_detail(e)}") from None
        return st

    def as_dict(self) -> dict[str, Any]:
        """Everything that shaped the plan (written into plan.json)."""
        return {"planner": copy.deepcopy(self.raw), "projector": self.projector.as_dict(),
                "T_base_projector": self.T_base_projector.round(12).tolist(), "max_distance": self.max_distance,
                "sources": list(self.sources)}


def load_config(path: str | os.PathLike[str] | None = None) -> PlannerConfig:
    """The shipped defaults, with ``path`` (if given) merged over them."""
    default = default_config_path()
    raw = _read_yaml(default)
    sources = [str(default)]
    cfg_dir = default.parent
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"{p}: config file not found")
        raw = _merge(raw, _read_yaml(p), p.name)
        sources.append(str(p))
        cfg_dir_user = p.resolve().parent
        spec = str(raw["projector"])
        if (cfg_dir_user / "projector" / f"{spec}.yaml").is_file() or (cfg_dir_user / spec).is_file():
            cfg_dir = cfg_dir_user
    fp = raw["robot"]["footprint"]
    if not (isinstance(fp, list) and len(fp) >= 3 and all(isinstance(q, list) and len(q) == 2 for q in fp)):
        raise ConfigError("robot.footprint: expected a list of >= 3 [x, y] points [m]")
    pr = raw["robot"]["body_pitch_range_deg"]
    if not (isinstance(pr, list) and len(pr) == 2 and all(isinstance(q, (int, float)) and not isinstance(q, bool)
                                                          and math.isfinite(q) for q in pr) and pr[0] <= pr[1]):
        raise ConfigError(f"robot.body_pitch_range_deg = {pr!r}: expected [min, max] degrees with min <= max")
    st = raw["search"]["start"]
    if st is not None and not (isinstance(st, list) and len(st) == 2):
        raise ConfigError("search.start: expected [x, y] or null")
    for k in ("candidate_classes", "ignore_classes"):
        sect = "bases" if k == "candidate_classes" else "obstacles"
        v = raw[sect][k]
        if v is not None and not (isinstance(v, list) and all(isinstance(c, str) for c in v)):
            raise ConfigError(f"{sect}.{k}: expected a list of IFC class names")
    for k in ("storey_tolerance", "stack_gap", "probe_offset"):
        _num(raw["floors"], k, "floors", lo=0.0)
    _num(raw["zone"], "margin", "zone", lo=0.0)
    for k in ("position", "yaw_deg"):
        _num(raw["robot"]["stop_tolerance"], k, "robot.stop_tolerance", lo=0.0)
    proj = load_projector(str(raw["projector"]), cfg_dir)
    cfg = PlannerConfig(raw, proj, tuple(sources))
    cfg.plan_settings()  # validate now, with one clear line, not in the middle of planning
    return cfg
