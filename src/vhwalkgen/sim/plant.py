"""The paper's pendulum-cart plant: the COM driven by the planned jerk, exactly integrated."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.model.integrator import transition

__all__ = ["PendulumCart", "Impulse"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Impulse:
    """A push: the COM velocity jumps by ``velocity_change`` at ``time``.

    Attributes:
        time: When [s].
        velocity_change: ``(3,)`` change of the COM velocity [m/s].
    """

    time: float
    velocity_change: tuple[float, float, float]

    def __post_init__(self) -> None:
        v.real("disturbance.time", self.time, minimum=0.0)
        dv = v.array("disturbance.velocity_change", self.velocity_change, (3,))
        object.__setattr__(self, "velocity_change", (float(dv[0]), float(dv[1]), float(dv[2])))


class PendulumCart:
    """COM state ``(3, 3)`` (rows x, y, z; columns p [m], v [m/s], a [m/s^2]) under piecewise-constant jerk.

    Args:
        state: Initial state.
        tick: Control period [s]; each :meth:`advance` integrates exactly over it.
        disturbances: Pushes applied when the clock passes their time.
    """

    def __init__(self, state: Array, tick: float, disturbances: Sequence[Impulse] = ()) -> None:
        self.state = np.array(state, dtype=float)
        self.time = 0.0
        self.tick = tick
        self._A, self._B = transition(tick)
        self._pending = sorted(disturbances, key=lambda d: d.time)

    def advance(self, jerk: Array) -> None:
        """Apply ``jerk`` ``(3,)`` [m/s^3] for one tick, then any push that falls due."""
        self.state = self.state @ self._A.T + np.asarray(jerk)[:, None] * self._B
        self.time += self.tick
        while self._pending and self._pending[0].time <= self.time + 1e-12:
            self.state[:, 1] += self._pending.pop(0).velocity_change
