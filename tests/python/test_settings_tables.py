# SPDX-License-Identifier: Apache-2.0
"""One settings table per component, every other home checked against it (issue #15 point 4).

The tables: libcore's, one per component (``bimproj_settings_describe``, read through
:mod:`bimproj.settings`), which its setters validate against; and the daemon's key table
(daemon/src/config.cpp, printed by ``bimprojd --describe-config``), whose forwarded keys take
range, type and unit from libcore's. Checked against them here:

* the shipped config/bimprojd.conf: every key once, with the table's default (the conf man
  page is generated from that file, so it follows);
* the key table of daemon/README.md: each default and numeric range;
* bimproj.h's lists of settings by name: every setting named, each ``name (default`` right;
* forwarded keys: the daemon's range is libcore's, its default libcore's unless the row says
  why not (``own_default``);
* ``--check-config`` names the table's range; the planner config refuses a fractional count;
* the built bimprojd.conf(5) shows each key's limits from the table;
* config/planner.yaml: each planning setting it sets is libcore's default unless PLANNER_OWN
  says why, and its stop tolerances are at least the daemon's arrival tolerances.

The comparison functions return the differences; ``test_the_checks_see_drift`` feeds them
altered copies and asserts each alteration is reported, so the checks cannot pass by seeing
nothing.
"""

from __future__ import annotations

import math
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
CONF = ROOT / "config/bimprojd.conf"
README = ROOT / "daemon/README.md"
HEADER = ROOT / "libcore/include/bimproj/bimproj.h"
KEY_LINE = re.compile(r"^(#\s*)?([a-z]+\.[A-Za-z0-9_]+)\s*=\s*(.*)$")  # as tools/gen-conf-man.py reads it
NUMBER = r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?"
Tables = dict[str, dict[str, Any]]  # component -> setting name -> bimproj.settings.Setting


@dataclass(frozen=True)
class Key:
    name: str
    type: str  # real | integer | flag | text
    default: str
    min: float | None
    max: float | None
    unit: str
    libcore: str  # "component.setting" or ""
    own_default: str


def describe_config(bimprojd: Path) -> list[Key]:
    r = subprocess.run([str(bimprojd), "--describe-config"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].split("\t") == ["key", "type", "default", "min", "max", "unit", "libcore", "own_default"]
    out = []
    for line in lines[1:]:
        f = line.split("\t")
        assert len(f) == 8, line
        out.append(Key(f[0], f[1], f[2], float(f[3]) if f[3] else None, float(f[4]) if f[4] else None, f[5], f[6], f[7]))
    return out


@pytest.fixture(scope="module")
def keys(bin_dir: Path) -> list[Key]:
    return describe_config(bin_dir / "bimprojd")


def _numbers(text: str) -> list[float] | None:
    try:
        return [float(t) for t in text.split()]
    except ValueError:
        return None


def same_value(key: Key, written: str) -> bool:
    """Whether a value as a file or a doc writes it is the key's default."""
    written = written.strip().strip("`")
    if key.type == "flag":
        return {"0": "0", "false": "0", "1": "1", "true": "1"}.get(written) == key.default
    a, b = _numbers(written), _numbers(key.default)
    if key.type != "text" or (a is not None and b is not None and a and b):
        return a is not None and b is not None and len(a) == len(b) and all(
            math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12) for x, y in zip(a, b, strict=True))
    return written == key.default


# ================================================================================ the conf file ===


def conf_drift(text: str, keys: list[Key]) -> list[str]:
    table = {k.name: k for k in keys}
    seen: dict[str, int] = {}
    problems = []
    for n, raw in enumerate(text.splitlines(), 1):
        m = KEY_LINE.match(raw.strip())
        if not m:
            continue
        commented, name, value = bool(m.group(1)), m.group(2), m.group(3).partition("#")[0].strip()
        if name not in table:
            if not commented:
                problems.append(f"bimprojd.conf:{n}: {name} is not a key of the daemon")
            continue
        if name in seen:
            problems.append(f"bimprojd.conf:{n}: {name} again (line {seen[name]})")
        seen[name] = n
        k = table[name]
        if commented:
            if k.default != "":
                problems.append(f"bimprojd.conf:{n}: {name} is commented out but has the default {k.default!r}")
        elif not same_value(k, value):
            problems.append(f"bimprojd.conf:{n}: {name} = {value!r}, the table's default is {k.default!r}")
    problems += [f"bimprojd.conf: {k.name} is missing" for k in keys if k.name not in seen]
    return problems


def test_shipped_conf_matches_the_key_table(keys: list[Key]) -> None:
    assert conf_drift(CONF.read_text(), keys) == []


# ============================================================================ the README table ===


def readme_rows(text: str) -> list[tuple[list[str], list[str], str, int]]:
    """(keys, defaults, range cell, line) of each row of the configuration key table."""
    rows = []
    for n, line in enumerate(text.splitlines(), 1):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 4 or not re.fullmatch(r"(`[a-z]+\.[A-Za-z0-9_]+`(, )?)+", cells[0]):
            continue
        names = re.findall(r"`([a-z]+\.[A-Za-z0-9_]+)`", cells[0])
        defaults = [""] if cells[1] == "(empty)" else [d.strip() for d in cells[1].split(", ")] if len(names) > 1 else [cells[1]]
        rows.append((names, defaults, cells[2], n))
    return rows


def readme_drift(text: str, keys: list[Key]) -> list[str]:
    table = {k.name: k for k in keys}
    problems = []
    for names, defaults, rng, n in readme_rows(text):
        if len(defaults) != len(names):
            problems.append(f"README.md:{n}: {len(names)} keys but {len(defaults)} defaults")
            continue
        ranges = [r.strip() for r in re.sub(r"\(.*?\)", "", rng).split(", ")]
        if len(ranges) == 1:
            ranges = ranges * len(names)
        for name, default, r in zip(names, defaults, ranges if len(ranges) == len(names) else [""] * len(names), strict=True):
            k = table.get(name)
            if k is None:
                problems.append(f"README.md:{n}: {name} is not a key of the daemon")
                continue
            if not same_value(k, default):
                problems.append(f"README.md:{n}: {name} default {default!r}, the table's is {k.default!r}")
            m = re.fullmatch(rf"({NUMBER})\s*-\s*({NUMBER})", r)
            if m and k.min is not None and k.max is not None:
                lo, hi = float(m.group(1)), float(m.group(2))
                if not (math.isclose(lo, k.min, rel_tol=1e-9) and math.isclose(hi, k.max, rel_tol=1e-9)):
                    problems.append(f"README.md:{n}: {name} range {r}, the table's is {k.min:g}-{k.max:g}")
            elif r == "0/1" and k.type != "flag":
                problems.append(f"README.md:{n}: {name} is documented 0/1 but is a {k.type}")
    return problems


#: Keys daemon/README.md's table does not list yet (config/bimprojd.conf and bimprojd.conf(5)
#: document them). The set may only shrink: a new key goes into the table.
NOT_IN_README = frozenset({
    "auth.key_file", "auth.replay_window_s",
    "camera.T_projector_camera", "camera.backend", "camera.buffers", "camera.device", "camera.distortion", "camera.format", "camera.frame_rate_hz", "camera.height", "camera.intrinsics", "camera.width",
    "display.backend", "display.connector", "display.device", "display.frame_rate_hz", "display.height", "display.mode", "display.width",
    "gpio.backend", "gpio.blank_active_low", "gpio.blank_line", "gpio.chip", "gpio.interlock_active_low", "gpio.interlock_line", "gpio.power_active_low", "gpio.power_line",
    "input.max_camera_bytes", "input.max_mesh_triangles", "input.max_plan_bytes", "input.max_plan_goals", "input.max_plan_items", "input.max_scan_points", "input.max_site_map_bytes", "input.max_site_surfaces",
    "nav.arrival_hold_s", "nav.position_tolerance_m", "nav.yaw_tolerance_rad",
    "robot.T_base_projector",
    "safety.odometry_timeout_s", "safety.pose_max_age_s", "safety.stationary_angular_rps", "safety.stationary_linear_mps",
    "state.dir",
    "status.period_s",
})


def test_readme_table_matches_the_key_table(keys: list[Key]) -> None:
    text = README.read_text()
    documented = {name for names, *_ in readme_rows(text) for name in names}
    assert len(documented) > 50, "the README's key table was not found"
    assert readme_drift(text, keys) == []
    missing = {k.name for k in keys} - documented
    assert missing <= NOT_IN_README, f"keys missing from daemon/README.md's table: {sorted(missing - NOT_IN_README)}"
    assert NOT_IN_README <= missing, f"documented now, drop from NOT_IN_README: {sorted(NOT_IN_README - missing)}"


# ===================================================================== libcore and the daemon ===


def forwarded_drift(keys: list[Key], tables: Tables) -> list[str]:
    """A forwarded key against its libcore row: the same range always, the same default unless
    the key says why not."""
    problems = []
    for k in keys:
        if not k.libcore:
            if k.own_default:
                problems.append(f"{k.name}: own_default on a key libcore does not check")
            continue
        comp, _, name = k.libcore.partition(".")
        s = tables.get(comp, {}).get(name)
        if s is None:
            problems.append(f"{k.name}: no libcore setting {k.libcore}")
            continue
        if (k.min, k.max) != (s.min, s.max):
            problems.append(f"{k.name}: range [{k.min}, {k.max}], libcore {k.libcore} [{s.min}, {s.max}]")
        same = same_value(k, f"{s.default:.12g}")
        if not same and not k.own_default:
            problems.append(f"{k.name}: default {k.default}, libcore {k.libcore} {s.default:.12g}, and no reason given")
        if same and k.own_default:
            problems.append(f"{k.name}: own_default given but the default is libcore's")
    return problems


@pytest.fixture(scope="module")
def libcore_tables() -> Tables:
    from bimproj.settings import Component, describe

    return {c.name.lower(): {s.name: s for s in describe(c)} for c in Component}


def test_forwarded_keys_are_libcore_settings(keys: list[Key], libcore_tables: Tables) -> None:
    forwarded = [k for k in keys if k.libcore]
    assert {k.name.partition(".")[0] for k in forwarded} >= {"align", "reloc", "map", "planes"}
    assert forwarded_drift(keys, libcore_tables) == []
    # What the issue found: the daemon and libcore disagreed on align.max_distance_m.
    k = next(k for k in keys if k.name == "align.max_distance_m")
    s = libcore_tables["alignment"]["max_distance"]
    assert (k.min, k.max) == (s.min, s.max) == (0.01, 2.0)


def test_check_config_names_the_table_range(bin_dir: Path, tmp_path: Path, keys: list[Key]) -> None:
    k = next(k for k in keys if k.name == "align.max_distance_m")
    assert k.max is not None
    conf = tmp_path / "c.conf"
    conf.write_text(f"{k.name} = {k.max * 1.5:g}\n")
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--check-config"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 3
    assert f"outside [{k.min:f}, {k.max:f}]" in r.stderr, r.stderr
    conf.write_text(f"{k.name} = {k.max:g}\n")
    r = subprocess.run([str(bin_dir / "bimprojd"), "--config", str(conf), "--check-config"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr


# ========================================================================== the header's lists ===

#: Where bimproj.h lists each component's settings by name: the comment that starts with this.
HEADER_LISTS = {
    "alignment": "Alignment settings by name",
    "relocalization": "Settings by name (default, unit), set before bimproj_relocalizer_set_site_map",
    "local_map": "Set a setting by name. Names (default, unit):",
    "segmentation": "Segmentation settings by name",
    "camera_check": "Settings by name (default, unit):\n *  - sample_step",
    "planning": "Create planning settings with their defaults:",
}


def header_drift(header: str, component: str, settings: dict[str, Any]) -> list[str]:
    start = header.find(HEADER_LISTS[component])
    if start < 0:
        return [f"bimproj.h: the {component} list was not found"]
    block = header[start:header.index("*/", start)]
    problems = [f"bimproj.h: {component} setting {name} is not in its list"
                for name in settings if not re.search(rf"\b{name}\b", block)]
    values: dict[str, float] = {}
    for a, b, x, y in re.findall(rf"\b(\w+) / (\w+) \(({NUMBER}) / ({NUMBER})", block):
        values[a], values[b] = float(x), float(y)
    for name, x in re.findall(rf"\b(\w+) \(({NUMBER})\b", block):
        values.setdefault(name, float(x))
    for name, x in values.items():
        s = settings.get(name)
        if s is not None and not math.isclose(x, s.default, rel_tol=1e-9):
            problems.append(f"bimproj.h: {component} {name} ({x:g}, the table's default is {s.default:g}")
    return problems


def test_header_lists_name_every_setting(libcore_tables: Tables) -> None:
    header = HEADER.read_text()
    assert [p for c in HEADER_LISTS for p in header_drift(header, c, libcore_tables[c])] == []


# =================================================================================== libcore ===


def test_libcore_tables_are_whole(libcore_tables: Tables) -> None:
    from bimproj.settings import SettingType

    for comp, table in libcore_tables.items():
        assert table, comp
        for s in table.values():
            assert s.min <= s.max, (comp, s)
            if s.type == SettingType.OPTIONAL and math.isnan(s.default):
                continue
            assert s.min <= s.default <= s.max, (comp, s)
            if s.type == SettingType.INTEGER:
                assert s.default == int(s.default), (comp, s)
    # Every setting the daemon forwards, and every alignment and planning one, says what it is.
    for comp in ("alignment", "planning"):
        assert all(s.doc for s in libcore_tables[comp].values()), comp


def test_setters_validate_against_the_table() -> None:
    from bimproj.errors import OutOfRangeError
    from bimproj.perception import Alignment
    from bimproj.planning_core import PlanSettings
    from bimproj.settings import Component, setting

    s = setting(Component.ALIGNMENT, "max_distance")
    al = Alignment()
    al.set_param("max_distance", s.max)
    with pytest.raises(OutOfRangeError):
        al.set_param("max_distance", s.max * 1.01)
    los = setting(Component.PLANNING, "los_points")
    assert los.type.name == "INTEGER" and los.default == 16
    st = PlanSettings()
    with pytest.raises(OutOfRangeError, match="whole number"):
        st["los_points"] = 16.5
    st["los_points"] = 17
    assert st["los_points"] == 17


def test_planner_config_counts_are_integers(tmp_path: Path) -> None:
    from bimproj.planning.config import ConfigError, load_config

    for key, value in (("los_points", "16.5"), ("los_points", "16.0"), ("max_samples", "15000.0")):
        p = tmp_path / "p.yaml"
        p.write_text(f"search:\n  {key}: {value}\n")
        with pytest.raises(ConfigError, match=f"search.{key} must be a whole number"):
            load_config(p)
    p.write_text("search:\n  los_points: 12\n")
    assert load_config(p).plan_settings()["los_points"] == 12


# ============================================================================= the checks work ===


def test_the_checks_see_drift(keys: list[Key], libcore_tables: Tables) -> None:
    conf = CONF.read_text()
    bumped = conf.replace("align.min_support = 0.75", "align.min_support = 0.7", 1)
    assert bumped != conf
    assert any("align.min_support" in p for p in conf_drift(bumped, keys))
    dropped = "\n".join(line for line in conf.splitlines() if not line.startswith("reloc.max_rms_m"))
    assert conf_drift(dropped, keys) == ["bimprojd.conf: reloc.max_rms_m is missing"]
    assert any("bogus.key" in p for p in conf_drift(conf + "bogus.key = 1\n", keys))
    assert any("again" in p for p in conf_drift(conf + "map.icp = 0\n", keys))

    readme = README.read_text()
    assert "| `align.max_distance_m` | 0.2 | 0.01-2 |" in readme
    wide = readme.replace("| `align.max_distance_m` | 0.2 | 0.01-2 |", "| `align.max_distance_m` | 0.2 | 0.001-10 |")
    assert any("align.max_distance_m range" in p for p in readme_drift(wide, keys))
    other = readme.replace("| `align.max_distance_m` | 0.2 |", "| `align.max_distance_m` | 0.25 |")
    assert any("align.max_distance_m default" in p for p in readme_drift(other, keys))

    header = HEADER.read_text()
    assert "min_support (0.75" in header and "verify_full" in header
    changed = header.replace("min_support (0.75", "min_support (0.7", 1)
    assert any("min_support" in p for p in header_drift(changed, "alignment", libcore_tables["alignment"]))
    lost = header.replace("verify_full", "verify_fill", 1)
    assert any("verify_full is not in its list" in p for p in header_drift(lost, "alignment", libcore_tables["alignment"]))

    k = next(k for k in keys if k.name == "align.max_distance_m")
    narrowed = [Key(k.name, k.type, k.default, k.min, 1.0, k.unit, k.libcore, "") if x is k else x for x in keys]
    assert any("align.max_distance_m: range" in p for p in forwarded_drift(narrowed, libcore_tables))
    own = [Key(k.name, k.type, "0.3", k.min, k.max, k.unit, k.libcore, "") if x is k else x for x in keys]
    assert any("no reason given" in p for p in forwarded_drift(own, libcore_tables))
    stale = [Key(k.name, k.type, k.default, k.min, k.max, k.unit, k.libcore, "why") if x is k else x for x in keys]
    assert any("own_default given" in p for p in forwarded_drift(stale, libcore_tables))


def test_conf_man_page_shows_the_table_ranges(bin_dir: Path, keys: list[Key]) -> None:
    """bimprojd.conf(5) takes each key's limits from --describe-config (tools/gen-conf-man.py --keys)."""
    page = bin_dir.parent / "man/bimprojd.conf.5"
    if not page.is_file():
        pytest.skip(f"{page} not built (the man target needs help2man)")
    text = page.read_text().replace("\\-", "-").replace("\\fB", "").replace("\\fR", "").replace("\\fI", "")
    entries = dict(re.findall(r"^([a-z]+\.[A-Za-z0-9_]+) (?:= .*|\(unset.*)\n((?:(?!\.TP|\.PP|\.SS).*\n)*)", text, re.M))
    for k in keys:
        if k.type not in ("real", "integer") or k.min is None or k.max is None:
            continue
        assert f"from {k.min:.12g} to {k.max:.12g}" in entries.get(k.name, ""), (k.name, entries.get(k.name))


#: planner.yaml values that are not libbimproj's defaults, and why. Every other planning setting
#: the shipped planner.yaml sets must equal libcore's default (one number, two files).
PLANNER_OWN = {
    "max_distance": "the projector profile's max_throw (search.max_distance: null)",
    "max_incidence_floor": "80 deg: from a lens ~0.5 m above the floor every floor line is seen grazing",
    "pitch_min": "a legged base pitches about +-20 deg standing (robot.body_pitch_range_deg)",
    "pitch_max": "a legged base pitches about +-20 deg standing (robot.body_pitch_range_deg)",
    "stop_yaw_tolerance": "2.9 deg: the daemon's nav.yaw_tolerance_rad (0.05 rad) rounded up, so never below it",
}


def planner_drift(values: dict[str, float], table: dict[str, Any]) -> list[str]:
    problems = []
    for name, s in table.items():
        v = values[name]
        same = (math.isnan(v) and math.isnan(s.default)) or math.isclose(v, s.default, rel_tol=1e-9, abs_tol=1e-12)
        if not same and name not in PLANNER_OWN:
            problems.append(f"planner.yaml sets {name} = {v:g}, libcore's default is {s.default:g}, and PLANNER_OWN says not why")
    return problems


def test_planner_yaml_against_libcore_and_the_daemon(keys: list[Key], libcore_tables: Tables) -> None:
    from bimproj.planning.config import load_config

    st = load_config().plan_settings()
    values = {name: st[name] for name in libcore_tables["planning"]}
    assert planner_drift(values, libcore_tables["planning"]) == []
    assert any("los_points" in p for p in planner_drift({**values, "los_points": 12.0}, libcore_tables["planning"]))
    # A stop the daemon counts as arrived must keep the outlines in view: the planner's stop
    # tolerances are at least the daemon's arrival tolerances (planner.yaml robot.stop_tolerance).
    nav = {k.name: float(k.default) for k in keys if k.name.startswith("nav.")}
    assert st["stop_position_tolerance"] >= nav["nav.position_tolerance_m"]
    assert st["stop_yaw_tolerance"] >= nav["nav.yaw_tolerance_rad"]
