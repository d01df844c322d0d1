# SPDX-License-Identifier: Apache-2.0
"""Writes the PLAN seeds of bimprojd_fuzz_plan (tests/fuzz/seeds/plan/) from a generated plan.

The planner plans the paper's lab (labmodel.generate_lab, the model of config/scenarios/lab.yaml)
for its task date, and each seed is the plan_t that `bimproj publish` would send, behind the
target's prefix (one length byte + the align-command arguments): one without a hint, one with a
hint naming a zone region of the plan, one with a hint at a point. Re-run it when plan_t or the
planner's output changes (a seed with a stale fingerprint is only rejected, not wrong):

  BIMPROJ_LIBRARY=build/lib/libbimproj.so.0 BIMPROJ_LCMTYPES_DIR=build/python/bimproj \\
    PYTHONPATH=bindings/python .venv/bin/python tests/fuzz/write_plan_seeds.py tests/fuzz/seeds/plan
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
from pathlib import Path


def main(out: Path) -> int:
    from bimproj import cli
    from bimproj.planning.labmodel import LabParams, generate_lab
    from bimproj.planning.publish import load_plan_dir, plan_message

    with tempfile.TemporaryDirectory() as tmp:
        ifc = Path(tmp) / "lab.ifc"
        _, truth = generate_lab(ifc, LabParams())
        plan_dir = Path(tmp) / "plan"
        with contextlib.redirect_stdout(io.StringIO()):  # the plan summary; only the files are wanted
            rc = cli.main(["plan", str(ifc), "--date", truth.params.task_date.isoformat(), "--out", str(plan_dir)])
        if rc != 0:
            print(f"write_plan_seeds: bimproj plan exited {rc}", file=sys.stderr)
            return 1
        data, _site = load_plan_dir(plan_dir)
        body = plan_message(data).encode()
    msg = plan_message(data)
    out.mkdir(parents=True, exist_ok=True)
    hints = {"lab.plan": b""}
    if msg.num_zone:
        hints["lab-near-space.plan"] = f"near={msg.zone[0].guid}\nradius=1.5".encode()
    hints["lab-near-point.plan"] = b"near=2.0,1.5,35\nradius=0.5"
    for name, args in hints.items():
        (out / name).write_bytes(bytes([len(args)]) + args + body)
    print(f"write_plan_seeds: {len(hints)} seeds of {len(body)} bytes: {msg.num_goals} goals, {msg.num_items} items, "
          f"{msg.num_zone} zone regions")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "seeds" / "plan"))
