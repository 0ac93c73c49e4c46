r"""The SQP loop (eq. 31-32).

At iterate :math:`\chi_k` the constraints are linearised and the QP

.. math::
    \min_\chi \tfrac12 \chi^T H \chi + q^T \chi \quad\text{s.t.}\quad
    l \le A_k \chi \le u_k

is solved for the next iterate directly (the paper's :math:`\delta = \chi_{k+1} - \chi_k`). The
Hessian is the goal's, constant, so the backend factorises it once. A fixed point satisfies the
KKT conditions of the QCQP, whatever (positive-definite) Hessian the QPs use.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.mpc.constraints import HorizonConstraints
from vhwalkgen.mpc.goal import QuadraticGoal
from vhwalkgen.qp.base import QPBackend, QPStatus
from vhwalkgen.sqp.settings import SQPSettings
from vhwalkgen.sqp.status import IterationStats, SolveStatus

__all__ = ["SQPSolver", "SQPResult"]

Array = NDArray[np.float64]


class SQPResult(NamedTuple):
    """Result of one SQP call.

    Attributes:
        chi: ``(n,)`` final iterate (the start when the first QP failed).
        status: Outcome.
        iterations: SQP iterations done.
        objective: Goal at ``chi``.
        violations: Worst violation per constraint family at ``chi``.
        multipliers: ``(m,)`` multipliers of the last successful QP, or ``None``.
        stats: One row per iteration.
        linearize_ms: Total time evaluating and linearising [ms].
        qp_ms: Total time in the QP backend [ms].
    """

    chi: Array
    status: SolveStatus
    iterations: int
    objective: float
    violations: dict[str, float]
    multipliers: Array | None
    stats: list[IterationStats]
    linearize_ms: float
    qp_ms: float

    @property
    def max_violation(self) -> float:
        """Worst violation over all families."""
        return max(self.violations.values())


class SQPSolver:
    """Full-step SQP over a goal and a constraint set that share one layout.

    Args:
        goal: The goal (its Hessian is given to ``backend.setup`` here, once).
        constraints: The constraint rows.
        backend: QP backend.
    """

    def __init__(self, goal: QuadraticGoal, constraints: HorizonConstraints, backend: QPBackend) -> None:
        self.goal, self.constraints, self.backend = goal, constraints, backend
        backend.setup(goal.hessian)

    def run(self, start: Array, settings: SQPSettings) -> SQPResult:
        """Iterate from ``start`` (``(n,)``); the goal and constraints must be set for the tick."""
        goal, cons, backend = self.goal, self.constraints, self.backend
        chi = np.array(start, dtype=float)
        stats: list[IterationStats] = []
        status = SolveStatus.ITERATION_LIMIT
        multipliers = None
        t0 = time.perf_counter()
        cons.evaluate(chi)
        lin_s, qp_s = time.perf_counter() - t0, 0.0
        for iteration in range(1, settings.max_iterations + 1):
            t0 = time.perf_counter()
            cons.linearize()
            t1 = time.perf_counter()
            result = backend.solve(goal.linear, cons.A, cons.lower, cons.upper, cons.equality)
            t2 = time.perf_counter()
            qp_s += t2 - t1
            if result.status is not QPStatus.SOLVED or not np.all(np.isfinite(result.x)):
                status = SolveStatus.INFEASIBLE if result.status is QPStatus.INFEASIBLE else SolveStatus.QP_FAILURE
                lin_s += t1 - t0
                break
            step = float(np.max(np.abs(result.x - chi)))
            chi = result.x
            multipliers = result.multipliers
            cons.evaluate(chi)
            violations = cons.violations()
            worst = max(violations.values())
            t3 = time.perf_counter()
            lin_s += (t1 - t0) + (t3 - t2)
            stats.append(
                IterationStats(
                    iteration,
                    goal.value(chi),
                    worst,
                    step,
                    result.iterations,
                    result.status.value,
                    1e3 * ((t1 - t0) + (t3 - t2)),
                    1e3 * (t2 - t1),
                )
            )
            if step <= settings.step_tolerance * (1.0 + float(np.max(np.abs(chi)))) and (
                worst <= settings.violation_tolerance
            ):
                status = SolveStatus.CONVERGED
                break
        if not stats:
            cons.evaluate(chi)
        return SQPResult(
            chi=chi,
            status=status,
            iterations=len(stats),
            objective=goal.value(chi),
            violations=cons.violations(),
            multipliers=multipliers,
            stats=stats,
            linearize_ms=1e3 * lin_s,
            qp_ms=1e3 * qp_s,
        )
