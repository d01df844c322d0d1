# SPDX-License-Identifier: Apache-2.0
"""Alignment quality on realistic scans (issue #5, DESIGN.md §6): OS1-32 sweeps ray-cast with the
sim's LiDAR model on the lab site map from labmodel -> sitemap_build, drifting odometry, an unknown
random T_bim_map, 1/2/5/10 sweeps from three robot poses; and the scenario families (mirrored units,
stacked identical storeys, an upper storey, as-built wall offsets; align_quality.FAMILIES), with the
confident wrong alignments of each condition in ``by_condition``. Prints ONE JSON object (per-config rows,
totals for ours and for the peer: the same planes decided by the S margin alone, verify = 0);
``--table`` also prints the Markdown table to stderr.

    python tests/bench/bench_align_quality.py [--seeds N] [--table]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import align_quality as aq  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6, help="random starts per robot pose (default 6)")
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--conditions", default=",".join(aq.CONDITIONS), help="comma-separated (default: all)")
    ap.add_argument("--table", action="store_true", help="Markdown table on stderr")
    a = ap.parse_args()
    t0 = time.perf_counter()
    rows, build_s = aq.run_harness(range(a.first_seed, a.first_seed + a.seeds), a.conditions.split(","))
    rows_s = [r.summary() for r in rows]
    runs = sum(r["runs"] for r in rows_s)
    claimed = [x for r in rows for x in r.attempts
               if x.outcome == "ALIGNED" and not x.wrong and not aq.CONDITIONS[r.condition].get("symmetric")]
    total = {
        "runs": runs,
        "aligned": sum(r["aligned"] for r in rows_s),
        "false_confident": sum(r["false_confident"] for r in rows_s),
        "false_confident_rate": sum(r["false_confident"] for r in rows_s) / runs if runs else 0.0,
        "peer_aligned": sum(r["peer_aligned"] for r in rows_s),
        "peer_false_confident": sum(r["peer_false_confident"] for r in rows_s),
        "peer_false_confident_rate": sum(r["peer_false_confident"] for r in rows_s) / runs if runs else 0.0,
        "min_matched_ratio_aligned": min((x.matched_ratio for x in claimed), default=None),
        "max_dist_mean_cm_aligned": max((100 * x.dist_mean_m for x in claimed), default=None),
    }
    # Confident wrong alignments per condition / scenario family (issue 12: zero in every family).
    by_condition: dict[str, dict[str, int]] = {}
    for r in rows_s:
        b = by_condition.setdefault(r["condition"], {"runs": 0, "aligned": 0, "ambiguous": 0, "false_confident": 0,
                                                     "peer_false_confident": 0})
        for k in b:
            b[k] += r[k]
    out = {
        "what": "BIM-SLAM alignment on OS1-32 sim scans of the lab (labmodel IFC -> sitemap_build)",
        "conditions": {k: aq.CONDITIONS[k] for k in a.conditions.split(",")},
        "odometry": {"scale_error": 0.01, "yaw_drift_deg_per_m": 0.2},
        "seeds": a.seeds, "site_map_build_s": build_s, "wall_s": time.perf_counter() - t0,
        "wrong_if": {"m": aq.WRONG_M, "deg": aq.WRONG_DEG}, "total": total, "by_condition": by_condition, "rows": rows_s,
    }
    print(json.dumps(out))
    if a.table:
        print(aq.markdown(rows), file=sys.stderr)
        print(json.dumps(total), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
