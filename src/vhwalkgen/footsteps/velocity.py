r"""Footsteps from a velocity command: forward and lateral speed, piecewise constant in time.

A body point integrates the commanded velocity from the start; each step lands the swinging foot
beside that point at its landing time, half a step ahead of it
(:math:`\text{foot} = p(t_{land}) + v(t_{land})\, T / 2 \pm w/2` sideways, with :math:`T` the step
period), the usual feed-forward placement of linear-MPC walking generators. A zero command steps
in place, so a walk can start, stop and reverse. Turning (yaw) is not covered yet.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import Footstep, check_gait
from vhwalkgen.footsteps.support import FOOT_NAMES, LEFT

__all__ = ["VelocityCommand"]


@dataclass(frozen=True)
class VelocityCommand:
    """A speed profile to walk.

    Attributes:
        segments: ``(start time [s], forward speed [m/s], lateral speed [m/s])`` rows, the first
            at 0, times increasing; each holds until the next.
        duration: Walking time [s]: steps are planned until it.
        step_width: Lateral distance between the feet [m].
        single_support: [s].
        double_support: [s].
        initial_double_support: Standing time before the first step [s].
        first_swing: ``"left"`` or ``"right"``.
    """

    segments: tuple[tuple[float, float, float], ...] = ((0.0, 0.25, 0.0),)
    duration: float = 14.0
    step_width: float = 0.2
    single_support: float = 0.8
    double_support: float = 0.2
    initial_double_support: float = 1.0
    first_swing: str = "left"

    def __post_init__(self) -> None:
        rows = v.array("velocity.segments", [list(s) for s in self.segments], (len(self.segments), 3))
        if len(rows) == 0 or rows[0, 0] != 0.0 or np.any(np.diff(rows[:, 0]) <= 0):
            raise ConfigError(
                "velocity.segments", self.segments, "[time, vx, vy] rows from time 0, times increasing"
            )
        object.__setattr__(self, "segments", tuple((float(t), float(x), float(y)) for t, x, y in rows))
        v.real("velocity.duration", self.duration, minimum=0.0, exclusive=True)
        check_gait("velocity", self)

    def speed(self, t: float) -> np.ndarray:
        """``(2,)`` commanded velocity at time ``t`` [m/s]."""
        times = np.array([s[0] for s in self.segments])
        row = self.segments[int(np.searchsorted(times, t, side="right")) - 1]
        return np.array(row[1:])

    def body(self, t: float) -> np.ndarray:
        """``(2,)`` position [m] of the body point at ``t``: the integral of the command from 0."""
        out, times = np.zeros(2), [s[0] for s in self.segments] + [np.inf]
        for k, (start, vx, vy) in enumerate(self.segments):
            span = max(0.0, min(t, times[k + 1]) - start)
            out += span * np.array([vx, vy])
        return out

    def footsteps(self, start: Sequence[float] = (0.0, 0.0)) -> list[Footstep]:
        """The steps, from feet standing at ``start`` +- half the width."""
        period = self.single_support + self.double_support
        origin = np.asarray(start, dtype=float)
        side = FOOT_NAMES.index(self.first_swing)
        out: list[Footstep] = []
        t = self.initial_double_support + self.single_support  # first landing
        while t <= self.duration:
            speed = self.speed(t)
            centre = origin + self.body(t) + speed * period / 2
            lateral = self.step_width / 2 if side == LEFT else -self.step_width / 2
            out.append(
                Footstep(
                    FOOT_NAMES[side],
                    float(centre[0]),
                    float(centre[1] + lateral),
                    self.single_support,
                    self.double_support,
                )
            )
            side = 1 - side
            t += period
        return out
