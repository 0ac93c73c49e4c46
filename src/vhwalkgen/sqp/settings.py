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
    """

    max_iterations: int = 2
    step_tolerance: float = 1e-9
    violation_tolerance: float = 1e-9
    hot_start: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_iterations", v.integer("sqp.max_iterations", self.max_iterations, minimum=1))
        for name in ("step_tolerance", "violation_tolerance"):
            object.__setattr__(self, name, v.real(f"sqp.{name}", getattr(self, name), minimum=0.0, exclusive=True))

    @classmethod
    def converged(cls, max_iterations: int = 500, tolerance: float = 1e-10) -> SQPSettings:
        """Settings that iterate to convergence (the ``solve`` command's default)."""
        return cls(max_iterations=max_iterations, step_tolerance=tolerance, violation_tolerance=tolerance)
