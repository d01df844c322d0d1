# SPDX-License-Identifier: Apache-2.0
"""Issue 13 "Fuzzing", the Python side: property-based tests (Hypothesis) of the two loaders a
person feeds files to.

- the planner config loader (``bimproj plan --config FILE``: ``planning.config.load_config``),
- the simulator's scenario loader (``bimproj-sim check FILE``: ``bimproj_sim.scenario.load``).

Whatever the file holds — any bytes, any text, or one of the shipped files with keys deleted,
added, retyped or replaced by NaN, infinities, huge numbers, dates, nested lists — the loader
either returns its object or raises its documented error (``ConfigError``, ``ScenarioError``)
with a one-line message. Any other exception is a bug, and Hypothesis shrinks it to the smallest
file that shows it. Every input that once failed here is kept as an ``@example``.

The example count is ``BIMPROJ_HYPOTHESIS_EXAMPLES`` (default 100 per test);
`make fuzz` runs them with many more and a random seed (tools/fuzz.py). Without the variable the
run is derandomized, so `make test` tries the same inputs every time.
"""

from __future__ import annotations

import datetime as dt
import math
import os
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import shipped_scenarios
from hypothesis import HealthCheck, example, given, settings  # bindings/python/requirements.txt
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = int(os.environ.get("BIMPROJ_HYPOTHESIS_EXAMPLES", "100"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, database=None,
                    derandomize="BIMPROJ_HYPOTHESIS_EXAMPLES" not in os.environ,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

PLANNER_BASES = [ROOT / "config" / "planner.yaml", *sorted((ROOT / "config" / "examples").glob("*.yaml"))]
SCENARIO_BASES = shipped_scenarios()

# Values a person (or a broken editor) can put in a YAML file.
SCALARS = (st.none() | st.booleans() | st.integers(min_value=-(2**70), max_value=2**70)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=24) | st.dates()
           | st.sampled_from([0, 1, -1, 0.0, 1e308, -1e-308, "", "nan", "2026-02-30", "wall", "lab", "ifc"]))
# Mapping keys: mostly text, but YAML also has integer, boolean and null keys.
KEYS = st.text(max_size=12) | st.integers(-3, 3) | st.booleans() | st.none()
VALUES = st.recursive(SCALARS, lambda c: st.lists(c, max_size=4) | st.dictionaries(KEYS, c, max_size=3),
                      max_leaves=10)


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path in a parsed YAML document (mapping keys and list indices)."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _paths(v, (*prefix, i))
    return out


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def mutated(draw: st.DrawFn, bases: list[Path]) -> bytes:
    """A shipped file with 1-4 changes: a value replaced, a key deleted or added, a value wrapped."""
    doc = yaml.safe_load(draw(st.sampled_from(bases)).read_text())
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(doc)
        path = draw(st.sampled_from(paths))
        if not path:
            doc = draw(VALUES) if draw(st.integers(0, 9)) == 0 else doc
            continue
        parent, key = _get(doc, path[:-1]), path[-1]
        op = draw(st.sampled_from(["replace", "replace", "delete", "add", "wrap"]))
        if op == "replace":
            parent[key] = draw(VALUES)
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(KEYS | st.sampled_from(sorted(map(str, parent))))] = draw(VALUES)
        else:
            parent[key] = [parent[key]]
    text = yaml.safe_dump(doc, allow_unicode=draw(st.booleans()), sort_keys=False)  # keys of mixed types
    return text.encode()


FILES = mutated(PLANNER_BASES) | st.binary(max_size=512) | st.text(max_size=512).map(str.encode)
SCENARIO_FILES = mutated(SCENARIO_BASES) | st.binary(max_size=512) | st.text(max_size=512).map(str.encode)


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz-loaders")


def _one_line(e: BaseException) -> None:
    msg = str(e)
    assert msg.strip(), f"{type(e).__name__} without a message"
    assert "\n" not in msg, f"{type(e).__name__} message is not one line: {msg!r}"


def test_bases_load() -> None:
    """The shipped files themselves load: the mutations start from valid documents."""
    from bimproj.planning.config import load_config
    from bimproj_sim import scenario

    for p in PLANNER_BASES:
        load_config(p)
    for p in SCENARIO_BASES:
        scenario.load(p)
    assert len(PLANNER_BASES) >= 2 and len(SCENARIO_BASES) >= 10


@SETTINGS
@given(body=FILES)
@example(body=b"search:\n  grid_resolution: .nan\n")
@example(body=b"[" * 5000 + b"]" * 5000)
@example(body=b"\xff\xfe")
@example(body=b"robot:\n  footprint: [[0, 0], [1, 0], [1, 1e400]]\n")
# Found by this test (each was a TypeError / OverflowError traceback of `bimproj plan --config`):
@example(body=b"bases:\n  coplanar_angle_deg: null\n")
@example(body=b"search:\n  max_distance: far\n")
@example(body=b"search:\n  yaw_step_deg: 1" + b"0" * 400 + b"\n")
def test_planner_config_loader(work: Path, body: bytes) -> None:
    from bimproj.planning.config import ConfigError, PlannerConfig, load_config

    p = work / "planner-fuzz.yaml"
    p.write_bytes(body)
    try:
        cfg = load_config(p)
    except ConfigError as e:
        _one_line(e)
        return
    assert isinstance(cfg, PlannerConfig)
    assert all(math.isfinite(float(x)) for x in cfg.T_base_projector.ravel())


@SETTINGS
@given(body=SCENARIO_FILES)
@example(body=b"name: x\ndate: 2026-02-30\n")
@example(body=b"- 1\n")
@example(body=b"name: lab\nmodel: {generate: lab}\nseed: .inf\n")
# Found by this test (make fuzz, 5000 examples): a key with a newline made a two-line message.
# Then, from reading the same code: a non-string key (1:) was a TypeError from str.join.
@example(body=b'"\\n": null\nname: lab\nmodel: {generate: lab}\n')
@example(body=b"1: 2\nname: lab\nmodel: {generate: lab}\n")
@example(body=b"name: lab\nmodel: {generate: lab}\nrobot: {1: 2, x: 3}\n")
@example(body=b"name: lab\nmodel: {generate: lab}\nfaults: {null: 1}\n")
def test_scenario_loader(work: Path, body: bytes) -> None:
    from bimproj_sim import scenario

    p = work / "scenario-fuzz.yaml"
    p.write_bytes(body)
    try:
        sc = scenario.load(p)
    except scenario.ScenarioError as e:
        _one_line(e)
        return
    assert isinstance(sc, scenario.Scenario)
    assert isinstance(sc.date, (dt.date, type(None)))
