"""Assembly of one horizon's QCQP: decision layout, goal, and constraint rows."""

from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.layout import DecisionLayout
from vhwalkgen.mpc.weights import Weights

__all__ = ["Bounds", "DecisionLayout", "HorizonInput", "Weights"]
