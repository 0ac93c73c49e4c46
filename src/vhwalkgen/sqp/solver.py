r"""The SQP loop (eq. 31-32).

At iterate :math:`\chi_k` the constraints are linearised and the QP

.. math::
    \min_\chi \tfrac12 \chi^T H \chi + q^T \chi \quad\text{s.t.}\quad
    l \le A_k \chi \le u_k

is solved for the next iterate directly (the paper's :math:`\delta = \chi_{k+1} - \chi_k`). The
Hessian is the goal's, constant, so the backend factorises it once. A fixed point satisfies the
KKT conditions of the QCQP, whatever (positive-definite) Hessian the QPs use.

When the backend solves least-distance problems and the constraints keep their rows in the
goal's factored coordinates (``constraints.M = A R^{-1}``, built from the rows' structure), each
QP is passed in that form, ``min 1/2 |y|^2 + (R^{-T} q)^T y`` s.t. ``l <= M y <= u``, and its
solution mapped back by ``chi = R^{-1} y``: the same QP, without the backend's own O(m n^2)
product. ``SQPSolver.least_distance = False`` passes the general form instead.

In that form the foot coordinates that equality rows tie (committed, no-slide, pinned, terrain)
are first solved for (:mod:`vhwalkgen.mpc.elimination`): the backend gets a smaller QP with the
same solution and multipliers. ``SQPSolver.eliminate_feet = False`` passes the whole QP.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.mpc.constraints import HorizonConstraints
from vhwalkgen.mpc.elimination import FootElimination
from vhwalkgen.mpc.goal import QuadraticGoal
from vhwalkgen.qp.base import QPBackend, QPResult, QPStatus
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
        linearize_ms: Total time evaluating and linearising, and preparing the QPs and mapping their
            solutions back (the foot reduction, chi = R^-1 y) [ms].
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

    Attributes:
        least_distance: Pass the QPs in the goal's factored coordinates when the backend solves
            least-distance problems and the constraints keep ``M`` (default); ``False`` always
            passes the general form ``(q, A)``.
        eliminate_feet: In the factored form, solve for the equality-tied foot coordinates before
            the QP (default); ``False`` passes the whole QP.
    """

    def __init__(self, goal: QuadraticGoal, constraints: HorizonConstraints, backend: QPBackend) -> None:
        self.goal, self.constraints, self.backend = goal, constraints, backend
        self.least_distance = True
        self.eliminate_feet = True
        self._elimination: FootElimination | None = None
        self._backend_s = 0.0
        self._elastic_backend: QPBackend | None = None
        self._elastic_penalty = 0.0
        backend.setup(goal.hessian)

    def run(self, start: Array, settings: SQPSettings) -> SQPResult:
        """Iterate from ``start`` (``(n,)``); the goal and constraints must be set for the tick.

        On return the constraints hold their evaluation at the result's ``chi``.
        """
        goal, cons, backend = self.goal, self.constraints, self.backend
        self._penalty = 0.0
        chi = np.array(start, dtype=float)
        stats: list[IterationStats] = []
        status = SolveStatus.ITERATION_LIMIT
        multipliers = None
        t0 = time.perf_counter()
        cons.evaluate(chi)
        self._objective: float | None = None  # goal at chi, once known (the line search computes it)
        self._gradient: Array | None = None  # and its gradient (known with the line search's objective)
        lin_s, qp_s = time.perf_counter() - t0, 0.0
        iteration, cap = 0, settings.max_iterations
        relaxed = False
        started, slowest = t0, 0.0
        budget = None if settings.deadline_ms is None else 1e-3 * settings.deadline_ms
        factor = cons.factor if self.least_distance and cons.M is not None else None
        factored_linear = None if factor is None else factor.linear(goal.linear)  # R^{-T} q
        while iteration < cap:
            if budget is not None and stats and time.perf_counter() - started + slowest > budget:
                status = SolveStatus.DEADLINE
                break
            iteration += 1
            t0 = time.perf_counter()
            cons.linearize()
            self._backend_s = 0.0  # time inside the backend (the rest of _solve_qp is our preparation)
            try:
                result = self._solve_qp(backend, factored_linear)
            except Exception:  # noqa: BLE001 - a backend that raises is a failed QP, not a crash
                result = QPResult(chi, QPStatus.FAILED, 0)
            elastic = None
            if result.status is QPStatus.INFEASIBLE and not stats and settings.soft_constraints:
                elastic = self._elastic(settings.soft_penalty)
            if elastic is not None:
                # Elastic mode from here on: the least-violating plan instead of none.
                backend, relaxed = elastic, True
                try:
                    result = self._solve_qp(backend, factored_linear)
                except Exception:  # noqa: BLE001
                    result = QPResult(chi, QPStatus.FAILED, 0)
            t2 = time.perf_counter()
            qp_s += self._backend_s
            lin_s += t2 - t0 - self._backend_s
            if result.status is not QPStatus.SOLVED or not np.isfinite(result.x).all():
                if not stats:
                    if result.status is QPStatus.INFEASIBLE:
                        status = SolveStatus.INFEASIBLE
                    elif result.status is QPStatus.SOLVED:
                        status = SolveStatus.NUMERICAL_FAILURE
                    else:
                        status = SolveStatus.QP_FAILURE
                # After a successful iteration the last iterate stands (status: iteration limit).
                break
            if settings.line_search:
                chi_next, self._penalty = self._line_search(chi, result.x, result.multipliers, settings)
            else:
                chi_next = result.x
                cons.evaluate(chi_next)
                self._objective = self._gradient = None
            # (a NaN or inf anywhere in the constraints' values makes their l1 residual one)
            if not (math.isfinite(cons.l1_residual()) and math.isfinite(self._objective or 0.0)):
                # NaN or Inf in the constraints at the new point: keep the last good iterate.
                cons.evaluate(chi)
                self._objective = self._gradient = None
                if not stats:
                    status = SolveStatus.NUMERICAL_FAILURE
                break
            step = float(np.abs(chi_next - chi).max())
            chi = chi_next
            multipliers = result.multipliers
            worst = cons.worst_violation()
            if self._objective is None:
                self._objective = goal.value(chi)
            t3 = time.perf_counter()
            lin_s += t3 - t2
            slowest = max(slowest, t3 - t0)
            stats.append(
                IterationStats(
                    iteration,
                    self._objective,
                    worst,
                    step,
                    result.iterations,
                    result.status.value,
                    1e3 * ((t3 - t0) - self._backend_s),
                    1e3 * self._backend_s,
                )
            )
            if worst <= settings.violation_tolerance and (
                step <= settings.step_tolerance * (1.0 + float(np.abs(chi).max()))
            ):
                status = SolveStatus.CONVERGED
                break
            if (
                iteration == cap
                and cap < settings.max_iterations + settings.extra_iterations
                and cons.sample_excursion() > settings.sample_tolerance
            ):
                cap += 1  # the executed next tick is still out of its box: one more iteration
        if relaxed and stats and status.ok:
            status = SolveStatus.RELAXED
        if not stats or not status.ok:
            cons.evaluate(chi)
            self._objective = None
        return SQPResult(
            chi=chi,
            status=status,
            iterations=len(stats),
            objective=goal.value(chi) if self._objective is None else self._objective,
            violations=cons.violations(),
            multipliers=multipliers,
            stats=stats,
            linearize_ms=1e3 * lin_s,
            qp_ms=1e3 * qp_s,
        )

    def _solve_qp(self, backend: QPBackend, factored_linear: Array | None) -> QPResult:
        """The linearised QP by ``backend``: in factored coordinates when it and the constraints can.

        ``factored_linear`` is ``R^{-T} q`` (``None``: the general form). The result's ``x`` is chi.
        The time inside the backend alone is added to ``_backend_s`` (the QP time of the stats; the
        reduction and the maps between coordinates count as linearisation).
        """
        goal, cons = self.goal, self.constraints
        if factored_linear is not None and backend.solves_least_distance:
            assert cons.factor is not None and cons.M is not None
            reduced = None
            if self.eliminate_feet and backend is self.backend:
                if self._elimination is None:
                    self._elimination = FootElimination(cons)
                reduced = self._elimination.reduce(factored_linear)
            whole = (factored_linear, cons.M, cons.lower, cons.upper, cons.equality)
            qp = whole if reduced is None else reduced
            t0 = time.perf_counter()
            try:
                result = backend.solve_least_distance(*qp)
            finally:
                self._backend_s += time.perf_counter() - t0
            if reduced is not None:
                assert self._elimination is not None
                return self._elimination.expand_to_decision(result)  # (chi, mapped back in the same loop)
            x, status, iterations, multipliers = result
            return QPResult(cons.factor.from_factored(x), status, iterations, multipliers)
        t0 = time.perf_counter()
        try:
            return backend.solve(goal.linear, cons.A, cons.lower, cons.upper, cons.equality)
        finally:
            self._backend_s += time.perf_counter() - t0

    def _elastic(self, penalty: float) -> QPBackend | None:
        """The elastic-mode backend (built on first use, its enlarged Hessian factorised once).

        ``None`` when the backend is not one of the registry's (a user's own or a test double):
        there is no second instance to solve the enlarged QP with, so no relaxation.
        """
        if self._elastic_backend is None or self._elastic_penalty != penalty:
            from vhwalkgen.errors import SolverError
            from vhwalkgen.qp import make_backend
            from vhwalkgen.qp.elastic import ElasticBackend

            try:
                inner = make_backend(self.backend.name)
            except SolverError:
                return None
            soft = np.zeros(self.constraints.A.shape[0], dtype=bool)
            for name in self.constraints.soft_families:
                soft[self.constraints.blocks[name].rows] = True
            self._elastic_backend = ElasticBackend(inner, soft, penalty)
            self._elastic_backend.setup(self.goal.hessian)
            self._elastic_penalty = penalty
        return self._elastic_backend

    def infeasible_families(self) -> tuple[str, ...]:
        """Constraint families whose rows, dropped alone, make the current linearised QP feasible.

        Called after an infeasible first QP (the rows are still those of that QP). Costs one QP per
        family; the backend's warm start is reset afterwards.
        """
        goal, cons, backend = self.goal, self.constraints, self.backend
        lower, upper = cons.lower.copy(), cons.upper.copy()
        found = []
        try:
            for name, block in cons.blocks.items():
                if block.stop == block.start:
                    continue
                cons.lower[block.rows], cons.upper[block.rows] = -np.inf, np.inf
                equality = cons.lower == cons.upper
                try:
                    result = backend.solve(goal.linear, cons.A, cons.lower, cons.upper, equality)
                except Exception:  # noqa: BLE001
                    result = QPResult(np.zeros(0), QPStatus.FAILED, 0)
                if result.status is QPStatus.SOLVED:
                    found.append(name)
                cons.lower[:], cons.upper[:] = lower, upper
        finally:
            cons.lower[:], cons.upper[:] = lower, upper
            backend.reset()
        return tuple(found)

    def _line_search(
        self, chi: Array, target: Array, multipliers: Array | None, settings: SQPSettings
    ) -> tuple[Array, float]:
        """Backtrack from the full step ``target - chi`` on the l1 merit function (Armijo).

        The penalty weight only grows: ``mu >= 1.5 max |lambda|`` of the QP. The constraint set
        holds the evaluation at ``chi`` on entry and at the returned point on exit; ``_objective``
        and ``_gradient`` then hold the goal and its gradient at the returned point (on entry, at
        ``chi`` when known).
        """
        goal, cons = self.goal, self.constraints
        penalty = self._penalty
        if multipliers is not None and multipliers.size:
            penalty = max(penalty, 1.5 * float(np.abs(multipliers).max()))
        residual = cons.l1_residual()
        if self._objective is None or self._gradient is None:
            self._objective, self._gradient = goal.value_and_gradient(chi)
        merit = self._objective + penalty * residual
        step = target - chi
        slope = float(self._gradient @ step) - penalty * residual
        alpha = 1.0
        for _ in range(settings.max_backtracks + 1):
            trial = chi + alpha * step
            cons.evaluate(trial)
            self._objective, self._gradient = goal.value_and_gradient(trial)
            if self._objective + penalty * cons.l1_residual() <= merit + 1e-4 * alpha * min(slope, 0.0):
                return trial, penalty
            alpha *= 0.5
        return trial, penalty
