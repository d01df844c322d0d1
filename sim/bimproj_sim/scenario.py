# SPDX-License-Identifier: Apache-2.0
"""Scenario files (YAML, documented in sim/README.md): loaded into plain dataclasses and checked.

Every problem is reported as one ScenarioError whose message is one line naming the key.
"""

from __future__ import annotations

import datetime as dt
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .faults import Faults, key_names
from .faults import parse as parse_faults

LIDAR_PROFILES = ("os1-32", "os1-64", "os1-128")
DEVIATIONS = ("wall_moved", "wall_missing", "clutter", "door", "walls_jitter")
GENERATED_MODELS = ("lab", "hall", "symmetric", "corridor", "stacked", "mirrored")
# Keys each deviation type takes; an element is named by exactly one of guid, name or role.
_REF = {"guid", "name", "role"}
_DEVIATION_KEYS = {"wall_moved": {"type", "offset_m"} | _REF, "wall_missing": {"type"} | _REF,
                   "door": {"type", "state"} | _REF, "clutter": {"type", "count", "boxes"},
                   "walls_jitter": {"type", "few_cm_m", "large_count", "large_m"}}


class ScenarioError(ValueError):
    """An invalid scenario; str() is one line."""


def _xyz_rpy(d: Any, key: str) -> np.ndarray:
    from bimproj import transform

    if not isinstance(d, dict) or set(d) - {"xyz", "rpy_deg"}:
        raise ScenarioError(f"{key}: expected {{xyz: [x, y, z], rpy_deg: [r, p, y]}}")
    xyz = _vec(d.get("xyz", [0, 0, 0]), 3, f"{key}.xyz")
    rpy = _vec(d.get("rpy_deg", [0, 0, 0]), 3, f"{key}.rpy_deg")
    return transform.from_xyz_rpy(xyz, np.radians(rpy))


def _vec(v: Any, k: int, key: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ScenarioError(f"{key}: expected {k} numbers") from None
    if a.shape != (k,) or not np.all(np.isfinite(a)):
        raise ScenarioError(f"{key}: expected {k} finite numbers, got {v!r}")
    return a


def _num(d: dict[str, Any], key: str, default: float, path: str, lo: float | None = 0.0, hi: float | None = None,
         strict: bool = False) -> float:
    v = d.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ScenarioError(f"{path}.{key}: expected a finite number, got {v!r}")
    if lo is not None and (v < lo or (strict and v == lo)):
        raise ScenarioError(f"{path}.{key}: must be {'>' if strict else '>='} {lo}, got {v}")
    if hi is not None and v > hi:
        raise ScenarioError(f"{path}.{key}: must be <= {hi}, got {v}")
    return float(v)


# Set by the sim itself for a --daemon run: overriding them would cut the daemon off the run.
# lcm.robot_id too: the daemon must use the channels the sim uses (the scenario's robot_id / --robot).
_SIM_OWNED_DAEMON_KEYS = {"lcm.url", "lcm.robot_id", "auth.key_file", "state.dir"}


def _daemon_config(cfg: Any) -> list[tuple[str, str]]:
    """`daemon.config`: bimprojd.conf keys -> scalar values (bimprojd --check-config judges them)."""
    cfg = cfg or {}
    if not isinstance(cfg, dict):
        raise ScenarioError("daemon.config: expected a mapping of bimprojd.conf keys to values")
    out = []
    for k, v in cfg.items():
        # Key names as bimprojd.conf spells them: robot.T_base_projector, camera.T_projector_camera.
        if not isinstance(k, str) or not re.fullmatch(r"[a-z0-9_]+(\.[A-Za-z0-9_]+)+", k):
            raise ScenarioError(f"daemon.config: {k!r} is not a bimprojd.conf key (section.name)")
        if k in _SIM_OWNED_DAEMON_KEYS:
            raise ScenarioError(f"daemon.config: {k} is set by the sim for its own run")
        if isinstance(v, bool):
            v = int(v)
        if not isinstance(v, (int, float, str)) or any(c in str(v) for c in "\n#"):
            raise ScenarioError(f"daemon.config.{k}: expected one number or word, got {v!r}")
        out.append((k, str(v)))
    return out


def _section(raw: dict[str, Any], key: str, known: set[str]) -> dict[str, Any]:
    d = raw.get(key) or {}
    if not isinstance(d, dict):
        raise ScenarioError(f"{key}: expected a mapping")
    unknown = set(d) - known
    if unknown:
        raise ScenarioError(f"{key}: unknown key(s) {key_names(unknown)}")
    return d


@dataclass
class Pinhole:
    width: int
    height: int
    K: np.ndarray  # 3x3
    distortion: np.ndarray = field(default_factory=lambda: np.zeros(5))


@dataclass
class Scenario:
    name: str
    path: Path
    model: dict[str, Any]  # {"ifc": Path, "cache_dir": Path | None} | {"generate": name, "params": {}} | {"site_map": Path}
    date: dt.date | None  # lay out the tasks active on this day (IFC models)
    guids: list[str]  # and/or these elements
    start_xy_yaw: tuple[float, float, float] | None  # bim; None = random from seed
    start_z: float | None  # bim height near which the start's floor is searched; None = the world's floor
    seed: int
    time_limit_s: float
    time_scale: float  # 0 = as fast as possible, 1 = real time
    answer_timeout_s: float  # sim seconds to wait for any daemon message before giving up
    lcm_url: str
    # lidar
    lidar_profile: str
    lidar_columns: int
    lidar_rate_hz: float
    range_noise_m: float
    dropout: float
    range_max_m: float
    # odometry
    odom_rate_hz: float
    scale_error: float
    yaw_drift_deg_per_m: float
    map_frame_random: bool
    # robot
    max_speed: float
    max_yaw_rate_deg: float
    radius_m: float
    stop_error_m: float
    stop_error_deg: float
    sway_deg: float
    sway_m: float
    sway_hz: float
    T_base_lidar: np.ndarray
    T_base_projector: np.ndarray
    T_projector_camera: np.ndarray
    projector: Pinhole
    camera: Pinhole
    supersample: int
    deviations: list[dict[str, Any]]
    raw: dict[str, Any]
    # Extra bimprojd.conf lines for `--daemon` runs (key, value), after the sim's own.
    daemon_config: list[tuple[str, str]] = field(default_factory=list)
    lockstep: bool = True  # --daemon runs: sim time waits for the daemon (deterministic for a seed)
    # The robot's id on a site network shared with other robots: every channel is "ID/BIMPROJ_*"
    # (lcmtypes/channels.txt) and the daemon gets lcm.robot_id; "" = the bare names.
    robot_id: str = ""
    # `thresholds`: report block -> key -> {"min": x} and/or {"max": x}; report.json says pass or fail.
    thresholds: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    faults: Faults = field(default_factory=Faults)  # scenario `faults` (sim/README.md "Faults")
    operator: str = "sim"  # daemon.operator: who drives the goals with --daemon unless --operator says


def _flag(d: dict[str, Any], key: str, default: bool, path: str) -> bool:
    v = d.get(key, default)
    if not isinstance(v, bool):
        raise ScenarioError(f"{path}.{key}: expected true or false, got {v!r}")
    return v


def _keys(d: Any, key: str, known: set[str]) -> dict[str, Any]:
    """``d`` as a mapping with only ``known`` keys (None = empty), else one ScenarioError line."""
    if d is None:
        return {}
    if not isinstance(d, dict):
        raise ScenarioError(f"{key}: expected a mapping")
    unknown = set(d) - known
    if unknown:
        raise ScenarioError(f"{key}: unknown key(s) {key_names(unknown)}")
    return d


def _pinhole(d: dict[str, Any] | None, key: str, default: dict[str, Any]) -> Pinhole:
    d = {**default, **_keys(d, key, {"width", "height", "fx", "fy", "cx", "cy", "distortion"})}
    w, h = d.get("width"), d.get("height")
    if not isinstance(w, int) or not isinstance(h, int) or w <= 0 or h <= 0:
        raise ScenarioError(f"{key}: width and height must be positive integers")
    fx = _num(d, "fx", 0, key, strict=True)
    fy = _num(d, "fy", fx, key, strict=True)
    cx = _num(d, "cx", (w - 1) / 2, key, lo=None)
    cy = _num(d, "cy", (h - 1) / 2, key, lo=None)
    dist = _vec(d.get("distortion", [0, 0, 0, 0, 0]), 5, f"{key}.distortion")
    return Pinhole(w, h, np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]), dist)


# The head camera's lens unless a scenario gives its own (camera.distortion): OpenCV k1 k2 p1 p2 k3 of
# a wide colour lens of the D435's class (mild barrel at mid field, slightly decentred); an assumed
# model, not a calibration. The camera image carries it and the scorer undoes it.
DEFAULT_CAMERA_DISTORTION = np.array([0.12, -0.25, 0.0015, -0.001, 0.1])

# Projector tilted 10 degrees up from the base x axis; optical frame x right, y down, z forward.
_DEFAULT_T_BASE_PROJECTOR = {"xyz": [0.15, 0.0, 0.55], "rpy_deg": [-80.0, 0.0, -90.0]}
_DEFAULT_T_PROJECTOR_CAMERA = {"xyz": [0.06, 0.0, 0.0], "rpy_deg": [0.0, 0.0, 0.0]}


# `model: {ifc: ${BIMPROJ_IFC_DIR}/x.ifc}`: a path naming an environment variable (a third-party
# model kept outside the repository)
_ENV_REF = re.compile(r"\$\{(\w+)\}|\$(\w+)")


# The values `load` expands variables in (through _rel): the model's paths, nothing else. An IFC
# GUID may hold a `$` (its alphabet is 0-9 A-Z a-z _ $): `guid: "3WyG$Pp7D4bOi78IL9mIS5"` names a
# door, not the variable Pp7D4bOi78IL9mIS5.
_PATH_KEYS = ("ifc", "cache_dir", "site_map")


def unset_variables(scenario: Path) -> list[str]:
    """The environment variables a scenario file's paths (`model.ifc`, `model.cache_dir`,
    `model.site_map`) name that are not set, in order: such a scenario cannot load here. `make
    scenarios` reports it as SKIP and the tests leave it out; `load` says which variable is
    missing. A file that is not YAML names none here (`load` reports it)."""
    try:
        raw = yaml.safe_load(Path(scenario).read_text(errors="replace"))
    except yaml.YAMLError:
        return []
    model = raw.get("model") if isinstance(raw, dict) else None
    names: list[str] = []
    for k in _PATH_KEYS:
        v = model.get(k) if isinstance(model, dict) else None
        for a, b in _ENV_REF.findall(v) if isinstance(v, str) else []:
            if (a or b) not in os.environ and (a or b) not in names:
                names.append(a or b)
    return names


def _rel(base: Path, v: Any, key: str) -> Path:
    if not isinstance(v, str) or not v:
        raise ScenarioError(f"{key}: expected a path")
    q = Path(os.path.expandvars(os.path.expanduser(v)))
    unset = _ENV_REF.findall(str(q))
    if unset:  # expandvars leaves an unset variable as written: say so, not "file not found"
        name = unset[0][0] or unset[0][1]
        raise ScenarioError(f"{key}: ${name} is not set (the path {v} names a folder outside the repository, "
                            "e.g. BIMPROJ_IFC_DIR for the third-party IFC models)")
    return q if q.is_absolute() else (base.parent / q).resolve()


def _model(m: Any, p: Path) -> dict[str, Any]:
    """``model: file.ifc`` | ``{ifc: file.ifc, cache_dir: DIR}`` | ``{generate: lab, params: {...}}`` | ``{site_map: f}``."""
    if m is None:
        raise ScenarioError("model: missing (give an IFC path, {generate: lab} or {site_map: file})")
    if isinstance(m, str):
        m = {"ifc": m}
    if not isinstance(m, dict):
        raise ScenarioError("model: expected a path or a mapping")
    unknown = set(m) - {"ifc", "cache_dir", "generate", "params", "site_map"}
    if unknown:
        raise ScenarioError(f"model: unknown key(s) {key_names(unknown)}")
    kinds = [k for k in ("ifc", "generate", "site_map") if k in m]
    if len(kinds) != 1:
        raise ScenarioError("model: give exactly one of ifc, generate or site_map")
    if "params" in m and "generate" not in m:
        raise ScenarioError("model.params: only with model.generate")
    if "cache_dir" in m and "ifc" not in m:
        raise ScenarioError("model.cache_dir: only with model.ifc")
    if "generate" in m:
        if m["generate"] not in GENERATED_MODELS:
            raise ScenarioError(f"model.generate: unknown model '{m['generate']}' (known: {', '.join(GENERATED_MODELS)})")
        params = m.get("params") or {}
        if not isinstance(params, dict):
            raise ScenarioError("model.params: expected a mapping")
        if params and m["generate"] != "lab":
            raise ScenarioError(f"model.params: only the lab takes parameters, not '{m['generate']}'")
        if params:
            from .ifcworld import WorldError, lab_params

            try:
                lab_params(params)
            except (WorldError, ValueError, TypeError) as e:
                raise ScenarioError(str(e).splitlines()[0]) from None
        return {"generate": m["generate"], "params": params}
    if "ifc" in m:
        f = _rel(p, m["ifc"], "model.ifc")
        if not f.is_file():
            raise ScenarioError(f"model.ifc: file not found: {f}")
        cache = m.get("cache_dir", "default")
        if cache == "default":
            from bimproj.planning.ifcmodel import default_cache_dir

            cdir: Path | None = default_cache_dir()
        elif cache is None or cache is False:
            cdir = None
        else:
            cdir = _rel(p, cache, "model.cache_dir")
        return {"ifc": f, "cache_dir": cdir}
    f = _rel(p, m["site_map"], "model.site_map")
    if not f.is_file():
        raise ScenarioError(f"model.site_map: file not found: {f}")
    return {"site_map": f}


def _selection(raw: dict[str, Any]) -> tuple[dt.date | None, list[str]]:
    day = raw.get("date")
    if day is not None and not isinstance(day, dt.date):
        try:
            day = dt.date.fromisoformat(str(day))
        except ValueError:
            raise ScenarioError(f"date: expected YYYY-MM-DD, got {day!r}") from None
    if isinstance(day, dt.datetime):
        day = day.date()
    guids = raw.get("guids") or []
    if not isinstance(guids, list) or not all(isinstance(g, str) and g for g in guids):
        raise ScenarioError("guids: expected a list of IFC GlobalIds")
    if (day is not None or guids) and "site_map" in (raw.get("model") or {}):
        raise ScenarioError("date/guids: need an IFC model (a site-map file has no schedule)")
    return day, list(guids)


def _deviations(devs: Any) -> list[dict[str, Any]]:
    devs = devs or []
    if not isinstance(devs, list):
        raise ScenarioError("deviations: expected a list")
    for i, d in enumerate(devs):
        if not isinstance(d, dict) or d.get("type") not in DEVIATIONS:
            raise ScenarioError(f"deviations[{i}]: type must be one of {', '.join(DEVIATIONS)}")
        unknown = set(d) - _DEVIATION_KEYS[d["type"]]
        if unknown:
            raise ScenarioError(f"deviations[{i}]: unknown key(s) {key_names(unknown)} for {d['type']}")
        if d["type"] in ("wall_moved", "wall_missing", "door"):
            refs = [k for k in ("guid", "name", "role") if k in d]
            if len(refs) != 1 or not isinstance(d[refs[0]], str) or not d[refs[0]]:
                raise ScenarioError(f"deviations[{i}]: {d['type']} needs exactly one of guid, name or role")
        if d["type"] == "wall_moved":
            if "offset_m" not in d:
                raise ScenarioError(f"deviations[{i}]: wall_moved needs offset_m")
            _num(d, "offset_m", 0, f"deviations[{i}]", lo=-1.0, hi=1.0)
        if d["type"] == "door" and d.get("state") not in ("open", "closed"):
            raise ScenarioError(f"deviations[{i}]: door state must be open or closed")
        if d["type"] == "walls_jitter":
            where = f"deviations[{i}]"
            _num(d, "few_cm_m", 0.02, where, lo=0.0, hi=0.2)
            c = d.get("large_count", 0)
            if isinstance(c, bool) or not isinstance(c, int) or not 0 <= c <= 50:
                raise ScenarioError(f"{where}.large_count: expected an integer 0-50, got {c!r}")
            lm = _vec(d.get("large_m", [0.05, 0.10]), 2, f"{where}.large_m")
            if not 0 <= lm[0] <= lm[1] <= 1.0:
                raise ScenarioError(f"{where}.large_m: expected [min, max] with 0 <= min <= max <= 1 m")
        if d["type"] == "clutter":
            c = d.get("count", 0)
            if isinstance(c, bool) or not isinstance(c, int):
                raise ScenarioError(f"deviations[{i}].count: expected an integer, got {c!r}")
            _num(d, "count", 0, f"deviations[{i}]", hi=50)
            boxes = d.get("boxes", [])
            if not isinstance(boxes, list):
                raise ScenarioError(f"deviations[{i}].boxes: expected a list")
            for j, bx in enumerate(boxes):
                where = f"deviations[{i}].boxes[{j}]"
                if not isinstance(bx, dict) or set(bx) - {"center", "size", "yaw_deg"} or not {"center", "size"} <= set(bx):
                    raise ScenarioError(f"{where}: expected {{center: [x, y], size: [sx, sy, sz], yaw_deg}}")
                _vec(bx["center"], 2, f"{where}.center")
                if np.any(_vec(bx["size"], 3, f"{where}.size") <= 0):
                    raise ScenarioError(f"{where}.size: must be positive")
                _num(bx, "yaw_deg", 0.0, where, lo=None)
    return list(devs)


REFUSAL_OUTCOMES = ("degenerate", "poor_fit", "no_data")


def _thresholds(raw: Any) -> dict[str, dict[str, dict[str, float]]]:
    """``thresholds: {alignment|relocalization: {key: {min: x, max: y}}}`` (sim/README.md "Thresholds")."""
    from .scoring import THRESHOLD_KEYS

    d = _keys(raw, "thresholds", set(THRESHOLD_KEYS))
    out: dict[str, dict[str, dict[str, float]]] = {}
    for block, keys in d.items():
        allowed = set(THRESHOLD_KEYS[block]) | ({"refused"} if block == "relocalization" else set())
        for k, bound in _keys(keys, f"thresholds.{block}", allowed).items():
            where = f"thresholds.{block}.{k}"
            if k == "refused":
                # A stand the daemon must refuse (a featureless corridor): the outcome it must give.
                if bound not in REFUSAL_OUTCOMES:
                    raise ScenarioError(f"{where}: expected one of {', '.join(REFUSAL_OUTCOMES)}, got {bound!r}")
                out.setdefault(block, {})[k] = bound
                continue
            b = _keys(bound, where, {"min", "max"})
            if not b:
                raise ScenarioError(f"{where}: expected {{min: x}} and/or {{max: x}}")
            lim = {op: _num(b, op, 0, where, lo=None) for op in b}
            if "min" in lim and "max" in lim and lim["min"] > lim["max"]:
                raise ScenarioError(f"{where}: min {lim['min']} is above max {lim['max']}")
            out.setdefault(block, {})[k] = lim
    return out


def _check_lens(cam: Pinhole, key: str) -> None:
    """A lens the light model can film through: one ray per pixel of the image (no fold-over)."""
    from bimproj import BimprojError, simcore

    try:
        simcore.LightModel(projector_size=(1, 1), projector_K=np.eye(3), camera_size=(cam.width, cam.height),
                           camera_K=cam.K, camera_distortion=cam.distortion, T_projector_camera=np.eye(4))
    except BimprojError as e:
        why = str(e).rsplit("distortion has ", 1)[-1]  # the library's "camera: distortion has ..."
        raise ScenarioError(f"{key}: {why} (the lens model folds over inside the image)") from None


def check_robot_id(v: Any, where: str) -> str:
    """A robot id as lcmtypes/channels.txt defines it, else ScenarioError naming `where`."""
    from bimproj import msgs

    try:
        return str(msgs.channels.validate_robot_id(v))
    except ValueError as e:
        raise ScenarioError(f"{where}: {e}") from None


def load(path: str | os.PathLike[str]) -> Scenario:
    p = Path(path)
    if not p.is_file():
        raise ScenarioError(f"scenario file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{p}: not a UTF-8 text file (byte {e.start})") from None
    except OSError as e:
        raise ScenarioError(f"{p}: cannot read: {e.strerror}") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0] if str(e) else "syntax error"
        raise ScenarioError(f"{p}: not valid YAML ({first})") from None
    except ValueError as e:  # YAML's own date type: 2026-02-30 parses as a date, then fails
        raise ScenarioError(f"{p}: an impossible value ({e}); dates are YYYY-MM-DD") from None
    except RecursionError:  # [[[[...: the parser recurses once per level
        raise ScenarioError(f"{p}: nested too deeply to be a scenario") from None
    if not isinstance(raw, dict):
        raise ScenarioError(f"{p}: expected a mapping at the top level")
    top = {"name", "model", "date", "guids", "robot", "lidar", "odometry", "projector", "camera", "deviations",
           "seed", "time_limit_s", "time_scale", "lcm_url", "light", "answer_timeout_s", "daemon", "thresholds", "robot_id",
           "faults"}
    unknown = set(raw) - top
    if unknown:
        raise ScenarioError(f"unknown top-level key(s): {key_names(unknown)}")

    model = _model(raw.get("model"), p)
    day, guids = _selection(raw)
    robot = _section(raw, "robot", {"start", "max_speed", "max_yaw_rate_deg", "radius_m", "stop_error", "sway",
                                    "T_base_lidar", "T_base_projector"})
    start = robot.get("start")
    start_t = None
    start_z = None
    if start is not None:
        if not isinstance(start, dict) or set(start) - {"x", "y", "yaw_deg", "z"}:
            raise ScenarioError("robot.start: expected {x, y, yaw_deg} and optionally z (the storey's floor height)")
        start_t = (_num(start, "x", 0, "robot.start", lo=None), _num(start, "y", 0, "robot.start", lo=None),
                   math.radians(_num(start, "yaw_deg", 0, "robot.start", lo=None)))
        if "z" in start:
            start_z = _num(start, "z", 0, "robot.start", lo=None)
    stop = _keys(robot.get("stop_error"), "robot.stop_error", {"position_m", "yaw_deg"})
    sway = _keys(robot.get("sway"), "robot.sway", {"amplitude_deg", "amplitude_m", "frequency_hz"})
    _keys(raw.get("camera"), "camera", {"width", "height", "fx", "fy", "cx", "cy", "distortion", "T_projector_camera"})
    lidar = _section(raw, "lidar", {"profile", "columns", "rate_hz", "range_noise_m", "dropout", "range_max_m"})
    prof = lidar.get("profile", "os1-32")
    if prof not in LIDAR_PROFILES:
        raise ScenarioError(f"lidar.profile: unknown profile '{prof}' (known: {', '.join(LIDAR_PROFILES)})")
    cols = lidar.get("columns", 1024)
    if cols not in (512, 1024, 2048):
        raise ScenarioError(f"lidar.columns: must be 512, 1024 or 2048, got {cols!r}")
    rate = lidar.get("rate_hz", 10)
    if rate not in (10, 20) or (cols == 2048 and rate == 20):
        raise ScenarioError(f"lidar.rate_hz: must be 10 or 20 (2048 columns: 10 only), got {rate!r}")
    odo = _section(raw, "odometry", {"rate_hz", "scale_error", "yaw_drift_deg_per_m", "random_map_frame"})
    light = _section(raw, "light", {"supersample"})
    ss = light.get("supersample", 3)
    if not isinstance(ss, int) or not 1 <= ss <= 16:
        raise ScenarioError("light.supersample: must be an integer in [1, 16]")

    daemon = _section(raw, "daemon", {"config", "lockstep", "operator"})
    if daemon.get("operator", "sim") not in ("sim", "run"):
        raise ScenarioError(f"daemon.operator: expected sim or run, got {daemon.get('operator')!r}")
    flt = parse_faults(raw.get("faults"), ScenarioError)
    if flt.message_faults and _flag(daemon, "lockstep", True, "daemon"):
        raise ScenarioError("faults: lost, spoilt, reordered or back-dated messages need daemon: {lockstep: false} "
                            "(lockstep waits for the daemon to reach each step's time)")
    devs = _deviations(raw.get("deviations"))
    seed = raw.get("seed", 1)
    if not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"seed: expected an integer >= 0, got {seed!r}")
    lcm_url = raw.get("lcm_url", "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")
    if not isinstance(lcm_url, str) or ("ttl=0" not in lcm_url and lcm_url.startswith("udpm")):
        raise ScenarioError("lcm_url: a udpm URL must keep ttl=0 (host only, DESIGN.md §5)")
    robot_id = check_robot_id(raw.get("robot_id", ""), "robot_id")

    # RealSense D435 colour stream at 1280x720 (~69 x 42 deg).
    camera = _pinhole({k: v for k, v in (raw.get("camera") or {}).items() if k != "T_projector_camera"}, "camera",
                      {"width": 1280, "height": 720, "fx": 920.0, "distortion": DEFAULT_CAMERA_DISTORTION.tolist()})
    _check_lens(camera, "camera.distortion")
    return Scenario(
        name=str(raw.get("name", p.stem)), path=p, model=model, date=day, guids=guids, start_xy_yaw=start_t, start_z=start_z,
        seed=seed,
        time_limit_s=_num(raw, "time_limit_s", 300, "scenario", strict=True),
        time_scale=_num(raw, "time_scale", 1.0, "scenario"),
        answer_timeout_s=_num(raw, "answer_timeout_s", 30.0, "scenario", strict=True),
        lcm_url=lcm_url,
        lidar_profile=prof, lidar_columns=cols, lidar_rate_hz=float(rate),
        range_noise_m=_num(lidar, "range_noise_m", 0.015, "lidar", hi=1.0),
        dropout=_num(lidar, "dropout", 0.0, "lidar", hi=1.0),
        range_max_m=_num(lidar, "range_max_m", 120.0, "lidar", strict=True),
        odom_rate_hz=_num(odo, "rate_hz", 50.0, "odometry", strict=True, hi=1000),
        scale_error=_num(odo, "scale_error", 0.01, "odometry", lo=-0.4, hi=0.4),
        yaw_drift_deg_per_m=_num(odo, "yaw_drift_deg_per_m", 0.2, "odometry", lo=-20, hi=20),
        map_frame_random=_flag(odo, "random_map_frame", True, "odometry"),
        max_speed=_num(robot, "max_speed", 0.6, "robot", strict=True, hi=3.0),
        max_yaw_rate_deg=_num(robot, "max_yaw_rate_deg", 60.0, "robot", strict=True, hi=360),
        radius_m=_num(robot, "radius_m", 0.35, "robot", strict=True, hi=2.0),
        stop_error_m=_num(stop, "position_m", 0.10, "robot.stop_error"),
        stop_error_deg=_num(stop, "yaw_deg", 3.0, "robot.stop_error"),
        sway_deg=_num(sway, "amplitude_deg", 0.0, "robot.sway", hi=10),
        sway_m=_num(sway, "amplitude_m", 0.0, "robot.sway", hi=0.1),
        sway_hz=_num(sway, "frequency_hz", 1.2, "robot.sway", strict=True, hi=20),
        T_base_lidar=_xyz_rpy(robot.get("T_base_lidar", {"xyz": [0.1, 0.0, 0.45]}), "robot.T_base_lidar"),
        T_base_projector=_xyz_rpy(robot.get("T_base_projector", _DEFAULT_T_BASE_PROJECTOR), "robot.T_base_projector"),
        T_projector_camera=_xyz_rpy((raw.get("camera") or {}).get("T_projector_camera", _DEFAULT_T_PROJECTOR_CAMERA),
                                    "camera.T_projector_camera"),
        projector=_pinhole(raw.get("projector"), "projector", {"width": 1280, "height": 720, "fx": 1100.0}),
        camera=camera,
        supersample=ss,
        deviations=devs, raw=raw, daemon_config=_daemon_config(daemon.get("config")),
        lockstep=_flag(daemon, "lockstep", True, "daemon"),
        robot_id=robot_id,
        thresholds=_thresholds(raw.get("thresholds")),
        faults=flt,
        operator=str(daemon.get("operator", "sim")),
    )
