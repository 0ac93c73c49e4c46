"""Statuses and per-iteration statistics of an SQP call."""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple

__all__ = ["SolveStatus", "IterationStats"]


class SolveStatus(str, Enum):
    """Outcome of one generator call.

    ``CONVERGED``: step and violation under their tolerances. ``ITERATION_LIMIT``: the cap was
    reached first (the paper's 2-iteration mode ends so; check ``max_violation``).
    ``QP_FAILURE``: a QP backend failed (or raised) on the first iteration. ``INFEASIBLE``: the
    first linearised problem has no solution (constraints contradict each other; see
    ``Plan.infeasible_families``). ``NUMERICAL_FAILURE``: NaN or Inf appeared in the first QP's
    solution or in the goal or constraints there. ``DEADLINE``: the time budget
    (``SQPSettings.deadline_ms``) ended the iterations; the plan is the last accepted iterate, and
    usable when at least one iteration was done. ``RELAXED``: the horizon was infeasible and
    ``SQPSettings.soft_constraints`` gave the least-violating plan (see ``max_violation``). A
    failure after a successful iteration keeps that iteration's plan and reports
    ``ITERATION_LIMIT`` (the iteration table shows the failure).
    """

    CONVERGED = "converged"
    ITERATION_LIMIT = "iteration_limit"
    DEADLINE = "deadline"
    RELAXED = "relaxed"
    QP_FAILURE = "qp_failure"
    INFEASIBLE = "infeasible"
    NUMERICAL_FAILURE = "numerical_failure"

    @property
    def ok(self) -> bool:
        """Whether the plan came from successful QP solves (at least one)."""
        return self in (
            SolveStatus.CONVERGED,
            SolveStatus.ITERATION_LIMIT,
            SolveStatus.DEADLINE,
            SolveStatus.RELAXED,
        )


class IterationStats(NamedTuple):
    """One SQP iteration, measured at the iterate it produced.

    Attributes:
        iteration: 1-based.
        objective: Goal value (constant terms included).
        max_violation: Worst constraint violation (see ``CONSTRAINT_FAMILIES``).
        step_norm: Largest absolute change of ``chi``.
        qp_iterations: Iterations of the QP backend.
        qp_status: The QP's status name.
        linearize_ms: Time to evaluate and linearise the constraints [ms].
        qp_ms: Time in the QP backend [ms].
    """

    iteration: int
    objective: float
    max_violation: float
    step_norm: float
    qp_iterations: int
    qp_status: str
    linearize_ms: float
    qp_ms: float
