# SPDX-License-Identifier: Apache-2.0
"""Errors of the planning host. Each class carries the CLI exit code that reports it.

They derive from :class:`bimproj.BimprojError`, so one ``except`` catches library and planning
failures alike; the message is one line meant for a person (the CLI prints it as is).
"""

from __future__ import annotations

from ..errors import BimprojError, Status

#: Exit codes of the ``bimproj`` planning commands (also listed in bindings/python/README.md).
EXIT_FAILED = 1  #: any other failure (e.g. a site map that cannot be written)
EXIT_USAGE = 2  #: bad command line (argparse)
EXIT_MODEL_MISSING = 3  #: the model file does not exist or cannot be read
EXIT_MODEL_FORMAT = 4  #: the file is not IFC, truncated, or of an unsupported schema
EXIT_SELECTION = 5  #: the selection is empty: no task on the date, unknown GUID or task name


class PlanningError(BimprojError):
    """A planning step failed; ``exit_code`` is what the CLI returns for it."""

    exit_code: int = EXIT_FAILED


class ModelNotFoundError(PlanningError, FileNotFoundError):
    """The model path does not exist, is not a regular file, or cannot be read."""

    status = Status.IO
    exit_code = EXIT_MODEL_MISSING


class ModelFormatError(PlanningError):
    """The file is not an IFC STEP file, is truncated, or its schema is not supported."""

    status = Status.FORMAT
    exit_code = EXIT_MODEL_FORMAT


class SelectionError(PlanningError, LookupError):
    """The requested tasks/products are not in the model."""

    status = Status.NOT_FOUND
    exit_code = EXIT_SELECTION


class NoTasksOnDateError(SelectionError):
    """No IfcTask of any work schedule is active on the requested date."""


class UnknownTaskError(SelectionError):
    """No IfcTask has the requested name."""


class UnknownGuidError(SelectionError):
    """No product with the requested GlobalId exists in the model."""


# ``bimproj plan`` / ``bimproj publish`` (bimproj.planning.plan, bimproj.planning.publish).
EXIT_NO_BASE = 6  #: no selected object has a base surface (or none has geometry): nothing to lay out
EXIT_NO_POSE = 7  #: the robot footprint fits nowhere in the feasible region
EXIT_NOT_SERVED = 8  #: free stand poses exist, but none serves any object (view, distance, angle, sight)
EXIT_INCOMPLETE = 9  #: plan written, but some selected objects are not served (see plan.json)
EXIT_NOT_ACKED = 10  #: publish --repeat-until-acked: the daemon never reported the site/plan ids
EXIT_PARTIAL = 11  #: plan written and publishable, serving some objects; the rest are in plan.json rejected_objects


class NoBaseError(PlanningError):
    """None of the selected objects touches a candidate base element (e.g. MEP-only models)."""

    status = Status.GEOMETRY
    exit_code = EXIT_NO_BASE


class NoFreePoseError(PlanningError):
    """The robot footprint collides at every sample of the feasible region."""

    status = Status.GEOMETRY
    exit_code = EXIT_NO_POSE


class NotServedError(PlanningError):
    """No collision-free stand pose serves any object."""

    status = Status.GEOMETRY
    exit_code = EXIT_NOT_SERVED


class PlanIncompleteError(PlanningError):
    """``plan --strict``: some objects are not served; the plan is written for diagnosis only
    (``publish`` refuses it)."""

    status = Status.GEOMETRY
    exit_code = EXIT_INCOMPLETE


class PlanDirError(PlanningError, FileNotFoundError):
    """A plan directory lacks plan.json or site.bpmap, or they cannot be read."""

    status = Status.IO
    exit_code = EXIT_MODEL_MISSING


class NotAckedError(PlanningError):
    """The daemon did not report the published site map and plan in its STATUS in time."""

    status = Status.STATE
    exit_code = EXIT_NOT_ACKED


def library_detail(err: BaseException) -> str:
    """A libbimproj error's text without the status name the C API puts first ("out of range: ..."):
    the status is for programs, the person reads what is wrong and what to change."""
    from .. import _native

    msg = str(err)
    status = getattr(err, "status", -1)
    if isinstance(status, int) and status > 0:
        name = (_native.status_str(status) or b"").decode()
        if name and msg.startswith(name):
            msg = msg[len(name):].lstrip(": ").strip()
    return msg or type(err).__name__
