# SPDX-License-Identifier: Apache-2.0
"""``bimproj-sim tables REPORT``: a run's Table 1 (alignment and re-localisation) and its IoU table,
each beside the paper's figures, as plain text for a terminal (tools/demo.sh prints them)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from . import scoring

# (report key, label, scale, unit) of the rows printed.
ROWS = [("detected", "planes detected", 1, ""), ("matched", "planes matched", 1, ""),
        ("ratio", "matched ratio", 100, "%"), ("dist_mean_m", "plane distance mean", 100, "cm"),
        ("dist_rmse_m", "plane distance RMSE", 100, "cm"), ("dist_max_m", "plane distance max", 100, "cm"),
        ("normal_mean_deg", "normal error mean", 1, "deg"), ("normal_rmse_deg", "normal error RMSE", 1, "deg"),
        ("normal_max_deg", "normal error max", 1, "deg")]


def _v(x: Any, scale: float, unit: str) -> str:
    if x is None:
        return "-"
    if unit == "":
        return f"{int(x)}"
    return f"{x * scale:.2f} {unit}"


def text(rep: dict[str, Any]) -> str:
    a = rep.get("alignment") or {}
    rl = [r for r in rep.get("relocalization", []) if r.get("accepted") and r.get("source") == "RELOCALIZATION"]
    cols = ["", "alignment (ours)", "alignment (paper)"] + [f"re-loc {r['goal']} (ours)" for r in rl] + ["re-loc (paper)"]
    rows = [cols]
    for k, label, scale, unit in ROWS:
        row = [label, _v(a.get(k), scale, unit), _v(scoring.PAPER_TABLE1["alignment"].get(k), scale, unit)]
        row += [_v(r.get(k), scale, unit) for r in rl]
        row.append(_v(scoring.PAPER_TABLE1["relocalization"].get(k), scale, unit))
        rows.append(row)
    w = [max(len(r[i]) for r in rows) for i in range(len(cols))]
    L = [f"Table 1 — {rep.get('scenario')} (seed {rep.get('seed')}), result {rep.get('result')}"]
    L += ["  ".join(c.ljust(w[i]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(r)) for r in rows]
    L += ["", "Projection IoU (paper Fig. 4: two sockets and a grille)"]
    first: dict[str, dict[str, Any]] = {}
    for p in rep.get("projection", []):  # the first cast frame per object, as the tests judge it
        first.setdefault(p["name"], p)
    L.append(f"{'object':<12} {'goal':<6} {'IoU (ours)':>10} {'IoU (paper)':>11} {'worst outline err':>18}")
    # The paper's IoU figures are for its two sockets, then its grille: ours in that order.
    ordered = sorted(first.items(), key=lambda kv: ("socket" not in kv[0].lower(), kv[0]))
    for i, (name, p) in enumerate(ordered):
        paper = f"{100 * scoring.PAPER_IOU[i]:.2f} %" if i < len(scoring.PAPER_IOU) else "-"
        iou = "-" if p.get("iou") is None else f"{100 * p['iou']:.2f} %"
        err = "-" if p.get("max_outline_err_mm") is None else f"{p['max_outline_err_mm']:.1f} mm"
        L.append(f"{name:<12} {p.get('goal', ''):<6} {iou:>10} {paper:>11} {err:>18}")
    if not first:
        L.append("(no object was projected and scored)")
    m = rep.get("mission") or {}
    oc = m.get("outcomes") or {}
    if any("arrival_to_light_s" in o for o in oc.values()):
        L += ["", "Per goal (bimprojd's run summary)", f"{'goal':<6} {'outcome':<36} {'arrival->light':>14} {'computation':>12}"]
        for g, o in oc.items():
            a2l = "-" if o.get("arrival_to_light_s") is None else f"{o['arrival_to_light_s']:.3f} s"
            cs = "-" if o.get("compute_s") is None else f"{o['compute_s']:.3f} s"
            L.append(f"{g:<6} {o['result']:<36} {a2l:>14} {cs:>12}")
    return "\n".join(L)


def main(path: Path) -> int:
    try:
        rep = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        print(f"bimproj-sim: tables: cannot read {path}: {e}", file=sys.stderr)
        return 2
    print(text(rep))
    return 0
