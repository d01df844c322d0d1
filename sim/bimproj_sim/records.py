# SPDX-License-Identifier: Apache-2.0
"""Typed records the run loop keeps and the report reads (runner.SimRun -> report.build_report).

The report's JSON is unchanged by these types: a RunResult is written as its value ("ok", ...),
and the records' fields are the same values the report always read.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np


class RunResult(StrEnum):
    """How a run ended: report.json ``result`` (sim/README.md) and the process exit status."""

    OK = "ok"  # every plan goal projected and scored
    TIMEOUT = "timeout"  # the scenario's time limit came first
    NO_DAEMON = "no_daemon"  # nothing answered within answer_timeout_s
    INCOMPLETE = "incomplete"  # the mission ended (or lockstep broke) before every goal was scored
    DAEMON_DIED = "daemon_died"
    MISSION_FAILED = "mission_failed"  # --daemon: the daemon or the publisher could not be started
    INTERRUPTED = "interrupted"  # SIGTERM



@dataclass
class AlignmentRecord:
    """One ALIGNMENT the daemon published, with the sim's Table 1 of it."""

    msg: dict[str, Any]  # scoring.alignment_from_msg: the message's fields as plain values
    score: dict[str, Any]  # scoring.score_alignment against the truth at the message's utime
    t_s: float  # sim time it arrived [s]


@dataclass
class RelocRecord:
    """One RELOCALIZATION the daemon published, scored against the robot's true pose at its utime."""

    msg: dict[str, Any]  # scoring.relocalization_from_msg
    score: dict[str, Any]  # Table 1 placed with the estimate, pose and projector errors
    t_s: float
    T_bim_base_true: np.ndarray
    T_bim_projector_true: np.ndarray
    items: int  # how many of the goal's items the projector error was measured on
