"""Closed-loop walking: the receding-horizon controller, the pendulum-cart plant and its log."""

from vhwalkgen.sim.controller import TickOutcome, WalkingController
from vhwalkgen.sim.mode import LoopMode
from vhwalkgen.sim.plant import Impulse, PendulumCart
from vhwalkgen.sim.result import SimulationResult
from vhwalkgen.sim.run import simulate

__all__ = [
    "WalkingController",
    "TickOutcome",
    "LoopMode",
    "PendulumCart",
    "Impulse",
    "simulate",
    "SimulationResult",
]
