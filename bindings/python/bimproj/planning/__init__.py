# SPDX-License-Identifier: Apache-2.0
"""The planning host (DESIGN.md §3, paper §3.1): IFC import, the 4D schedule, the lab model and
site-map extraction. Geometry-heavy steps (contacts, projection, goal search) live in libcore.
"""

from __future__ import annotations

from .errors import (
    EXIT_MODEL_FORMAT,
    EXIT_MODEL_MISSING,
    EXIT_SELECTION,
    ModelFormatError,
    ModelNotFoundError,
    NoTasksOnDateError,
    PlanningError,
    SelectionError,
    UnknownGuidError,
    UnknownTaskError,
)
from .ifcmodel import Element, IfcModel, Storey, TessellationSettings, load_model, open_ifc

__all__ = [
    "EXIT_MODEL_FORMAT",
    "EXIT_MODEL_MISSING",
    "EXIT_SELECTION",
    "Element",
    "IfcModel",
    "ModelFormatError",
    "ModelNotFoundError",
    "NoTasksOnDateError",
    "PlanningError",
    "SelectionError",
    "Storey",
    "TessellationSettings",
    "UnknownGuidError",
    "UnknownTaskError",
    "load_model",
    "open_ifc",
]
