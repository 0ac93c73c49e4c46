"""The robot model: a COM moved by piecewise-constant jerks (eq. 7-16) and the ZMP of eq. 2."""

from vhwalkgen.model.integrator import PredictionMatrices, prediction_matrices, propagate
from vhwalkgen.model.zmp import zmp_from_state

__all__ = ["PredictionMatrices", "prediction_matrices", "propagate", "zmp_from_state"]
