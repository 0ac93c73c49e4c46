"""Exceptions raised by vhwalkgen.

All of them derive from :class:`WalkingError`, so one ``except`` catches any of ours::

    WalkingError
    ├── ConfigError (also a ValueError)   bad parameter, problem file or scenario field
    ├── InfeasibleStepError               a horizon whose constraints cannot all hold
    └── SolverError                       a QP backend that is missing or failed

Numerical trouble inside a control tick is never raised: the generator returns a plan with a
status instead (see :class:`vhwalkgen.SolveStatus`). These exceptions are for the boundaries:
building a generator, reading files, choosing a backend.
"""

from __future__ import annotations

from typing import Any

__all__ = ["WalkingError", "ConfigError", "InfeasibleStepError", "SolverError"]


class WalkingError(Exception):
    """Root of every error raised by vhwalkgen."""


class ConfigError(WalkingError, ValueError):
    """A parameter, problem-file key or scenario field is missing or out of range.

    Attributes:
        field: Dotted name of the offending field, e.g. ``"weights.jerk"``.
        value: The value that was given (``None`` when the field is missing).
        allowed: What would have been accepted, in words.
    """

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        shown = repr(value)
        if len(shown) > 120:
            shown = shown[:117] + "..."
        super().__init__(f"{field}: got {shown}; expected {allowed}")


class InfeasibleStepError(WalkingError):
    """A horizon whose constraints contradict each other.

    Raised only when asked to, by :meth:`vhwalkgen.Plan.raise_for_status`; the per-tick call
    itself returns a status.
    """


class SolverError(WalkingError):
    """A QP backend is unavailable or failed outside of the per-tick call.

    Attributes:
        last_iterate: The last SQP iterate, when there was one.
    """

    def __init__(self, message: str, last_iterate: Any = None) -> None:
        super().__init__(message)
        self.last_iterate = last_iterate
