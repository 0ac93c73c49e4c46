"""Sequential quadratic programming with the goal's constant Hessian (eq. 31-32)."""

from vhwalkgen.sqp.settings import SQPSettings
from vhwalkgen.sqp.solver import SQPResult, SQPSolver
from vhwalkgen.sqp.status import IterationStats, SolveStatus

__all__ = ["SQPSettings", "SQPSolver", "SQPResult", "SolveStatus", "IterationStats"]
