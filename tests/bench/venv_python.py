# SPDX-License-Identifier: Apache-2.0
"""The benchmark-peer venv (Open3D, small_gicp...) the benches run their peers in, or why not."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def bench_venv_python() -> tuple[Path | None, str]:
    """Its interpreter, or None and the reason it is missing (shown as the peer's skip reason)."""
    venv = Path(os.environ.get("BIMPROJ_BENCH_VENV") or ROOT / ".venv-bench")
    if (venv / ".ok").is_file():
        return venv / "bin" / "python", ""
    why = (venv / ".failed").read_text().strip() if (venv / ".failed").is_file() else \
        f"no benchmark-peer venv at {venv} (make bench creates it: tools/setup-bench-venv.sh)"
    return None, why
