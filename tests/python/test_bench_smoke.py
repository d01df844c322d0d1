# SPDX-License-Identifier: Apache-2.0
"""`make bench` is not run by CI: keep its Python benchmarks runnable (a renamed helper once
broke bench_sim.py unnoticed). Quick mode measures everything once; only the shape is checked."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import BUILD, ROOT, SANITIZED, SLOWDOWN

# Benchmarks measure time, which means nothing under ASan, and their brute-force peers (ray
# casting, relocalisation peers) ran past 300 s there (issue 13). The code they drive is covered
# by the unit and process tests, which do run under the sanitizer; the plain suite keeps the
# benchmark scripts runnable.
pytestmark = pytest.mark.skipif(SANITIZED, reason="timing-only: benchmarks are not run under the sanitizer")


def test_bench_sim_runs_and_prints_one_json_object() -> None:
    env = dict(os.environ, BIMPROJ_BUILD_DIR=str(BUILD))
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "bench" / "bench_sim.py"), "--quick"], capture_output=True,
                       text=True, timeout=120 * SLOWDOWN, env=env)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["quick"] is True and d["lab_scan_points"] > 20000 and d["bvh_matches_bruteforce_on_sample"] is True
    assert d["fine_lab_triangles"] > d["lab_triangles"] and d["light_1280x720_ss3_ms_median"] > 0
    # The Embree peer: measured when the benchmark-peer venv is there, else skipped with the reason.
    emb = d["peer_embree_same_rays"]
    assert set(emb) == {"lab", "fine_lab", "hall_os1_128"}
    for e in emb.values():
        assert e["rays"] > 0 and e["bimproj_ms_per_million_rays"] > 0
        if "skipped" in e["embree"]:
            assert e["embree"]["skipped"]
            continue
        # Same rays, same mesh: float32 Embree and the double BVH find the same first surfaces.
        assert e["embree"]["ms_per_million_rays"] > 0 and e["embree"]["hit_miss_agree"] > 0.99, e
        assert e["embree"]["same_element_of_both_hit"] > 0.99 and e["embree"]["t_diff_m_median"] < 1e-4, e


def test_bench_relocalization_quick_writes_one_entry_per_method_and_case(tmp_path) -> None:
    """bimproj and small_gicp (the one peer of --quick) on one case; every method has an entry,
    measured or skipped with the reason; bimproj is always measured."""
    out = tmp_path / "relocalization.json"
    env = dict(os.environ, BIMPROJ_BUILD_DIR=str(BUILD))
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "bench" / "bench_relocalization.py"), "--quick", "--out",
                        str(out)], capture_output=True, text=True, timeout=120 * SLOWDOWN, env=env)
    assert r.returncode == 0, r.stderr
    entries = json.loads(out.read_text())
    assert json.loads(r.stdout)["entries"] == entries
    by = {e["method"]: e for e in entries}
    assert set(by) == {"bimproj", "small_gicp", "kiss_icp", "kiss_icp_fine", "pcl_gicp", "pcl_icp_point_to_plane"}
    assert {e["case"] for e in entries} == {"lab/os1-32x1024/sigma15mm"}
    measured = ("median_ms", "p95_ms", "trans_err_mm_median", "rot_err_deg_median", "success_rate", "n_trials")
    for e in entries:
        assert "skipped" in e and e["skipped"] or all(k in e for k in measured), e
    assert by["kiss_icp"]["skipped"] == "--quick: not run"
    assert "skipped" not in by["bimproj"] and by["bimproj"]["n_trials"] == 2, by["bimproj"]
    if "skipped" in by["small_gicp"]:
        pytest.skip(f"small_gicp peer not measured: {by['small_gicp']['skipped']}")
    assert by["small_gicp"]["n_trials"] == 2 and by["small_gicp"]["median_ms"] > 0


def test_bench_planning_cli_quick_measures_plans_beside_the_iterator() -> None:
    """--quick: the lab and a 10-storey model once each; every case has the plan's medians, the
    geometry iterator's beside them and their ratio (the figures themselves are make bench's)."""
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "bench" / "bench_planning_cli.py"), "--quick"],
                       capture_output=True, text=True, timeout=120 * SLOWDOWN)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["target_uncached_over_iterator"] == 1.3
    for case in ("lab", "multi_storey"):
        c = d[case]
        assert c["outcome"] == "complete" and c["iterator_median_s"] > 0 and c["cached_median_s"] > 0
        assert c["uncached_over_iterator"] == pytest.approx(c["uncached_median_s"] / c["iterator_median_s"])
        assert c["uncached_steps_median_s"]["site_map"] > 0
    assert d["multi_storey"]["storeys"] == 10 and isinstance(d["multi_storey"]["meets_target"], bool)


def test_every_bench_script_is_a_benchmark() -> None:
    """tools/run-bench.sh runs every tests/bench/bench_*.py as a benchmark and merges its stdout as
    JSON: a helper module named bench_* printed nothing and broke the merge (`make bench` ended in
    a JSONDecodeError). Helpers take another name; each bench_* script has a __main__ entry."""
    scripts = sorted((ROOT / "tests" / "bench").glob("bench_*.py"))
    assert scripts
    not_benches = [p.name for p in scripts if '__name__ == "__main__"' not in p.read_text()]
    assert not not_benches, f"not benchmarks, rename them (run-bench.sh runs every bench_*.py): {not_benches}"
