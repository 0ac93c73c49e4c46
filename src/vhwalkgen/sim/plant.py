"""The paper's pendulum-cart plant: the COM driven by the planned jerk, exactly integrated."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.mapping import Forms, Table, register
from vhwalkgen.model.integrator import transition

__all__ = ["PendulumCart", "Impulse", "Force", "disturbance_from_dict"]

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

    @classmethod
    def from_impulse(cls, time: float, impulse: tuple[float, float, float], mass: float) -> Impulse:
        """A push of ``impulse`` [N s] on a robot of ``mass`` [kg]: ``dv = impulse / mass``."""
        m = v.real("disturbance.mass", mass, minimum=0.0, exclusive=True)
        j = v.array("disturbance.impulse", impulse, (3,))
        return cls(time, (float(j[0] / m), float(j[1] / m), float(j[2] / m)))

    def to_dict(self) -> dict[str, object]:
        """``{"time": .., "velocity_change": [..]}``, the file's form."""
        return dict(DISTURBANCES.encode(self))


@dataclass(frozen=True)
class Force:
    """A constant external force on the COM from ``start`` to ``end``.

    It adds ``force / mass`` to the COM's acceleration over the interval (the plant integrates it
    exactly, tick by tick); the controller only sees its effect on the measured state.

    Attributes:
        start: [s].
        end: [s], > start.
        force: ``(3,)`` [N].
        mass: Robot mass [kg].
    """

    start: float
    end: float
    force: tuple[float, float, float]
    mass: float

    def __post_init__(self) -> None:
        v.real("disturbance.start", self.start, minimum=0.0)
        if not v.real("disturbance.end", self.end) > self.start:
            raise ConfigError("disturbance.end", self.end, f"a time after start = {self.start}")
        f = v.array("disturbance.force", self.force, (3,))
        object.__setattr__(self, "force", (float(f[0]), float(f[1]), float(f[2])))
        v.real("disturbance.mass", self.mass, minimum=0.0, exclusive=True)

    @property
    def acceleration(self) -> Array:
        """``(3,)`` the acceleration it adds [m/s^2]."""
        return np.array(self.force) / self.mass

    def to_dict(self) -> dict[str, object]:
        """``{"start": .., "end": .., "force": [..], "mass": ..}``, the file's form."""
        return dict(DISTURBANCES.encode(self))


#: A disturbance in a file: ``{time, velocity_change}``, ``{time, impulse, mass}`` or
#: ``{start, end, force, mass}``, each read by the constructor whose keys it has.
DISTURBANCES = Forms(
    Table(Impulse),
    Table(Impulse.from_impulse),
    Table(Force),
    what="{time, velocity_change [m/s]}, {time, impulse [N s], mass [kg]}"
    " or {start, end [s], force [N], mass [kg]}",
)
register(Impulse | Force, DISTURBANCES)


def disturbance_from_dict(data: dict[str, object]) -> Impulse | Force:
    """``{time, velocity_change}``, ``{time, impulse, mass}`` or ``{start, end, force, mass}``."""
    disturbance: Impulse | Force = DISTURBANCES.decode(data, "disturbance")
    return disturbance


class PendulumCart:
    """COM state ``(3, 3)`` (rows x, y, z; columns p [m], v [m/s], a [m/s^2]) under piecewise-constant jerk.

    Args:
        state: Initial state.
        tick: Control period [s]; each :meth:`advance` integrates exactly over it.
        disturbances: Pushes applied when the clock passes their time.
    """

    def __init__(self, state: Array, tick: float, disturbances: Sequence[Impulse | Force] = ()) -> None:
        self.state = np.array(state, dtype=float)
        self.time = 0.0
        self.tick = tick
        self._A, self._B = transition(tick)
        self._pending = sorted((d for d in disturbances if isinstance(d, Impulse)), key=lambda d: d.time)
        self._forces = [d for d in disturbances if isinstance(d, Force)]

    def advance(self, jerk: Array) -> None:
        """Apply ``jerk`` ``(3,)`` [m/s^3] for one tick, then any push that falls due."""
        previous = self.time
        self.state = self.state @ self._A.T + np.asarray(jerk)[:, None] * self._B
        for force in self._forces:
            # Exact for a force constant over the part of the tick it acts on.
            inside = max(0.0, min(self.time + self.tick, force.end) - max(previous, force.start))
            if inside > 0.0:
                after = self.time + self.tick - min(self.time + self.tick, force.end)
                extra = force.acceleration
                self.state[:, 1] += extra * inside
                self.state[:, 0] += extra * inside * (0.5 * inside + after)
        self.time += self.tick
        while self._pending and self._pending[0].time <= self.time + 1e-12:
            self.state[:, 1] += self._pending.pop(0).velocity_change
