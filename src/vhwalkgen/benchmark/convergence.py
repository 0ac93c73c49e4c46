"""Converged SQP versus the 2-iteration real-time setting, on the same horizons.

"Converged" runs the SQP until the step and every violation are at most ``tolerance`` (1e-6),
from the start the walk gave the 2-iteration solve. Its KKT residual is then measured at the
solution: one more QP linearised there gives the multipliers, and

* stationarity is ``|H (chi - chi_QP)|_inf`` (the Lagrangian gradient with those multipliers),
  relative to ``max(1, |grad f|_inf)``;
* the primal residual is the worst violation; complementarity ``max |lambda_i| * slack_i``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.benchmark.closed_loop import RecordedTick
from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.qp.base import QPStatus
from vhwalkgen.sqp.settings import SQPSettings

__all__ = ["ConvergenceResult", "converged_settings", "compare_convergence", "kkt_residual"]

Array = NDArray[np.float64]


def converged_settings(base: SQPSettings, tolerance: float = 1e-6, max_iterations: int = 200) -> SQPSettings:
    """``base`` iterated until step and violations are at most ``tolerance`` (no extra iterations)."""
    return dataclasses.replace(
        base,
        max_iterations=max_iterations,
        step_tolerance=tolerance,
        violation_tolerance=tolerance,
        extra_iterations=0,
    )


def kkt_residual(generator: WalkingGenerator, chi: Array) -> tuple[float, float, float]:
    """``(stationarity, primal, complementarity)`` of ``chi`` for the tick loaded in ``generator``.

    Stationarity is relative to ``max(1, |H chi + q|_inf)``. Uses (and moves) the QP warm start.
    """
    cons, goal = generator.constraints, generator.goal
    cons.evaluate(chi)
    primal = max(cons.violations().values())
    cons.linearize()
    result = generator.backend.solve(goal.linear, cons.A, cons.lower, cons.upper, cons.equality)
    if result.status is not QPStatus.SOLVED or result.multipliers is None:
        return float("nan"), primal, float("nan")
    gradient = goal.gradient(chi)
    stationarity = float(np.max(np.abs(goal.hessian @ (chi - result.x)))) / max(
        1.0, float(np.max(np.abs(gradient)))
    )
    rows = cons.A @ chi
    lam = result.multipliers
    slack = np.where(lam > 0, cons.upper - rows, np.where(lam < 0, rows - cons.lower, 0.0))
    slack = np.where(np.isfinite(slack), slack, 0.0)
    complementarity = float(np.max(np.abs(lam * slack))) if lam.size else 0.0
    return stationarity, primal, complementarity


@dataclass
class ConvergenceResult:
    """Per horizon: the converged solve and the 2-iteration plan of the walk.

    Attributes:
        converged_ms: Wall time of the converged ``solve`` call [ms].
        iterations: SQP iterations it took.
        converged: Whether it met the tolerance.
        objective: Converged goal value.
        realtime_objective: The 2-iteration plan's goal value.
        realtime_violation: The 2-iteration plan's worst violation.
        stationarity, primal, complementarity: KKT residual of the converged solution.
        decisions: ``(k, n)`` converged decision vectors (for comparing with other solvers).
    """

    converged_ms: Array
    iterations: Array
    converged: NDArray[np.bool_]
    objective: Array
    realtime_objective: Array
    realtime_violation: Array
    stationarity: Array
    primal: Array
    complementarity: Array
    decisions: Array

    @property
    def objective_gap(self) -> Array:
        """``(f_2it - f_conv) / |f_conv|`` per horizon."""
        return (self.realtime_objective - self.objective) / np.maximum(np.abs(self.objective), 1e-12)


def compare_convergence(
    generator: WalkingGenerator,
    ticks: Sequence[RecordedTick],
    realtime_objective: Array,
    realtime_violation: Array,
    tolerance: float = 1e-6,
) -> ConvergenceResult:
    """Solve each recorded horizon to ``tolerance`` and measure it against its 2-iteration plan."""
    settings = converged_settings(generator.config.sqp, tolerance)
    k = len(ticks)
    ms, its, obj, st, pr, co = (np.zeros(k) for _ in range(6))
    ok = np.zeros(k, dtype=bool)
    decisions = np.zeros((k, generator.layout.size))
    for i, tick in enumerate(ticks):
        t0 = time.perf_counter()
        plan = generator.solve(tick.horizon, start=tick.start, settings=settings)
        ms[i] = 1e3 * (time.perf_counter() - t0)
        its[i], obj[i], ok[i] = plan.iterations, plan.objective, plan.status.value == "converged"
        decisions[i] = plan.decision
        st[i], pr[i], co[i] = kkt_residual(generator, plan.decision)
    return ConvergenceResult(
        ms,
        its,
        ok,
        obj,
        np.asarray(realtime_objective, float),
        np.asarray(realtime_violation, float),
        st,
        pr,
        co,
        decisions,
    )
