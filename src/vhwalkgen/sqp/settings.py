"""How hard the SQP works per call."""

from __future__ import annotations

from dataclasses import dataclass

from vhwalkgen import _validate as v

__all__ = ["SQPSettings"]


@dataclass(frozen=True)
class SQPSettings:
    """Iteration cap and convergence tolerances.

    The paper runs 2 iterations per control tick (Table II); ``SQPSettings.converged()`` runs
    until the tolerances hold.

    Attributes:
        max_iterations: Cap on SQP iterations per call, >= 1.
        step_tolerance: Converged when the largest change of ``chi`` is at most
            ``step_tolerance * (1 + max |chi|)`` ...
        violation_tolerance: ... and every constraint holds within this (metres for the ZMP
            excursion and the feet, m/s^2 for the contact margin).
        hot_start: Start from the previous call's solution when it fits this horizon.
        line_search: Globalise with a backtracking line search on the l1 merit function
            ``f + mu * sum(violations)`` instead of the paper's full steps (``False``). Full steps
            can cycle or diverge on aggressive horizons; the line search only ever shortens a step.
        max_backtracks: Cap on step halvings per iteration when ``line_search`` is on.
        extra_iterations: Iterations allowed beyond ``max_iterations`` while the ZMP at the
            generator's extra sample times (the next control tick, in the closed loop) is still
            more than ``sample_tolerance`` [m] outside its box. Bounded work: at most
            ``max_iterations + extra_iterations`` per call.
        sample_tolerance: [m], see ``extra_iterations``.
        deadline_ms: Time budget of one call [ms], or ``None``: before each iteration after the
            first, the SQP stops if the slowest iteration so far would not fit in what is left,
            and returns its last accepted iterate (status ``DEADLINE``).
        diagnose_infeasibility: After an infeasible first QP, find the constraint families at
            fault (one extra QP per family; ``Plan.infeasible_families``).
        soft_constraints: After an infeasible first QP, relax the inequality rows (ZMP, contact,
            COM height, foot distance, capturability) with slack variables at an exact l1 price
            and return the least-violating plan (status ``RELAXED``); equalities (feet committed,
            no sliding, terrain) stay hard. ``False``: the paper's behaviour, an ``INFEASIBLE``
            status (and the controller's fallback to the previous plan).
        soft_penalty: The price of one unit of violation (rho of :mod:`vhwalkgen.qp.elastic`).
    """

    max_iterations: int = 2
    step_tolerance: float = 1e-9
    violation_tolerance: float = 1e-9
    hot_start: bool = True
    line_search: bool = True
    max_backtracks: int = 8
    extra_iterations: int = 0
    sample_tolerance: float = 1e-4
    deadline_ms: float | None = None
    diagnose_infeasibility: bool = True
    soft_constraints: bool = True
    soft_penalty: float = 1e5

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "max_backtracks", v.integer("sqp.max_backtracks", self.max_backtracks, minimum=0)
        )
        object.__setattr__(
            self, "extra_iterations", v.integer("sqp.extra_iterations", self.extra_iterations, minimum=0)
        )
        object.__setattr__(
            self, "sample_tolerance", v.real("sqp.sample_tolerance", self.sample_tolerance, minimum=0.0)
        )
        if self.deadline_ms is not None:
            object.__setattr__(
                self, "deadline_ms", v.real("sqp.deadline_ms", self.deadline_ms, minimum=0.0, exclusive=True)
            )
        object.__setattr__(
            self, "max_iterations", v.integer("sqp.max_iterations", self.max_iterations, minimum=1)
        )
        for name in ("step_tolerance", "violation_tolerance"):
            object.__setattr__(
                self, name, v.real(f"sqp.{name}", getattr(self, name), minimum=0.0, exclusive=True)
            )

    @classmethod
    def paper(cls, max_iterations: int = 2) -> SQPSettings:
        """The paper's SQP: ``max_iterations`` full steps per call, nothing relaxed."""
        return cls(max_iterations=max_iterations, line_search=False, soft_constraints=False)

    @classmethod
    def converged(cls, max_iterations: int = 500, tolerance: float = 1e-10) -> SQPSettings:
        """Settings that iterate to convergence (the ``solve`` command's default).

        Full SQP steps and nothing relaxed: the reference solve of one horizon, whose iterations
        other solvers and implementations are compared with, and which reports an infeasible
        horizon as such.
        """
        return cls(
            max_iterations=max_iterations,
            step_tolerance=tolerance,
            violation_tolerance=tolerance,
            line_search=False,
            soft_constraints=False,
        )
