r"""Footsteps from a velocity command: forward, lateral and yaw rate, piecewise constant in time.

A body frame (position :math:`p`, heading :math:`\theta`) integrates the commanded velocity from
the start; the speeds are in the body frame (forward along the heading, lateral to its left), so
a constant command with a yaw rate walks a circle of radius :math:`v_x / \omega`. Each step lands
the swinging foot beside the body at its landing time, half a step ahead of it, the usual
feed-forward placement of linear-MPC walking generators:

.. math::
    \psi = \theta(t_l) + \omega(t_l)\, T/2, \qquad
    \text{foot} = p(t_l) + R(\theta(t_l))\, v(t_l)\, T/2 + R(\psi)\,(0, \pm w/2),

with :math:`T` the step period, :math:`w` the step width and :math:`\psi` the foot's yaw. A zero
command steps in place, so a walk can start, stop, reverse and turn on the spot. Sideways the
landing is kept at least half the step width to its own side of the standing foot, in the frame
of the two feet's mean yaw (the frame in which plans refuse crossed feet): walking to the right,
the left foot then steps in beside the right one while the right foot steps out (otherwise the
feet would cross on the first step).

:class:`VelocityCommand` is a whole profile known in advance (a scenario);
:class:`~vhwalkgen.footsteps.online.OnlineFootstepPlanner` takes the command as it comes (a
joystick) and replans the steps that have not landed yet.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import Footstep, check_gait, mean_yaw
from vhwalkgen.footsteps.support import FOOT_NAMES, LEFT

__all__ = ["VelocityCommand", "advance_pose", "place_footstep", "initial_feet", "MAX_TURN_PER_STEP"]

#: Largest turn of a landing foot against the standing one [rad] (45 deg): the yaw rate is limited
#: to it per step period, and a landing whose heading ran further ahead (a turn commanded while
#: standing) is held to it; the heading catches up over the next steps.
MAX_TURN_PER_STEP = math.pi / 4

Array = NDArray[np.float64]


def advance_pose(pose: ArrayLike, velocity: ArrayLike, span: float) -> Array:
    r"""``(3,)`` body pose (x [m], y [m], heading [rad]) after ``span`` [s] at a constant ``velocity``.

    ``velocity`` is (forward [m/s], lateral [m/s], yaw rate [rad/s]) in the body frame; the body
    moves along the exact arc (a straight line when the yaw rate is 0).
    """
    x, y, theta = np.asarray(pose, dtype=float).tolist()
    vx, vy, wz = np.asarray(velocity, dtype=float).tolist()
    turn = wz * span
    if abs(turn) < 1e-9:  # straight: the arc's limit (exact to the turn's second order)
        s, c = span * (1.0 - turn * turn / 6.0), span * turn / 2.0
    else:
        s, c = math.sin(turn) / wz, (1.0 - math.cos(turn)) / wz
    # Displacement in the starting body frame, then turned into the world.
    dx, dy = vx * s - vy * c, vx * c + vy * s
    cos, sin = math.cos(theta), math.sin(theta)
    return np.array([x + cos * dx - sin * dy, y + sin * dx + cos * dy, theta + turn])


def place_footstep(
    side: int,
    pose: ArrayLike,
    velocity: ArrayLike,
    period: float,
    width: float,
    stance: ArrayLike | None = None,
) -> tuple[float, float, float]:
    """Landing (x [m], y [m], yaw [rad]) of foot ``side`` for the body ``pose`` at its landing time.

    The feed-forward placement of the module docstring: half a period of the command ahead, half
    the ``width`` [m] to the side of the foot; with ``stance`` (x, y, yaw of the other foot),
    turned at most ``MAX_TURN_PER_STEP`` from it and no closer sideways to it than ``width / 2``
    in the frame of the two feet's mean yaw.
    """
    vx, vy, wz = np.asarray(velocity, dtype=float).tolist()
    px, py, theta = np.asarray(pose, dtype=float).tolist()
    cos, sin = math.cos(theta), math.sin(theta)
    ahead = 0.5 * period
    yaw = theta + wz * ahead
    if stance is not None:
        sx, sy, syaw = np.asarray(stance, dtype=float).tolist()
        turn = math.remainder(yaw - syaw, 2.0 * math.pi)
        if abs(turn) > MAX_TURN_PER_STEP:
            yaw = syaw + math.copysign(MAX_TURN_PER_STEP, turn)
    lateral = width / 2 if side == LEFT else -width / 2
    x = px + ahead * (cos * vx - sin * vy) - math.sin(yaw) * lateral
    y = py + ahead * (sin * vx + cos * vy) + math.cos(yaw) * lateral
    if stance is not None:
        mean = mean_yaw(yaw, syaw) if side == LEFT else mean_yaw(syaw, yaw)
        across = (-math.sin(mean), math.cos(mean))  # the feet's left
        sideways = across[0] * (x - sx) + across[1] * (y - sy)
        if (side == LEFT and sideways < lateral) or (side != LEFT and sideways > lateral):
            x += (lateral - sideways) * across[0]
            y += (lateral - sideways) * across[1]
    return float(x), float(y), float(yaw)


def initial_feet(pose: ArrayLike, width: float) -> list[tuple[float, float, float]]:
    """Left and right foot (x [m], y [m], yaw [rad]) standing half ``width`` [m] beside ``pose``."""
    x, y, theta = np.asarray(pose, dtype=float).tolist()
    c, s = math.cos(theta), math.sin(theta)
    half = width / 2
    return [(x - s * half, y + c * half, theta), (x + s * half, y - c * half, theta)]


def check_yaw_rate(field: str, yaw_rate: float, period: float) -> None:
    """Refuse a yaw rate that turns the feet more than ``MAX_TURN_PER_STEP`` per step."""
    limit = MAX_TURN_PER_STEP / period
    if abs(yaw_rate) > limit:
        raise ConfigError(field, yaw_rate, f"a yaw rate of magnitude <= {limit:.4g} rad/s for this gait")


@dataclass(frozen=True)
class VelocityCommand:
    """A speed profile to walk.

    Attributes:
        segments: ``(start time [s], forward speed [m/s], lateral speed [m/s], yaw rate [rad/s])``
            rows in the body frame, the first at 0, times increasing; each holds until the next.
            Rows of three (no yaw rate) are accepted and read as a yaw rate of 0.
        duration: Walking time [s]: steps are planned until it.
        step_width: Lateral distance between the feet [m].
        single_support: [s].
        double_support: [s].
        initial_double_support: Standing time before the first step [s].
        first_swing: ``"left"`` or ``"right"``.
        online: In closed-loop runs, give the segments to an
            :class:`~vhwalkgen.footsteps.online.OnlineFootstepPlanner` at their start times, as
            a joystick would (the generator learns of a change only when it happens, and the
            walk goes on stepping after ``duration``), instead of planning every step in advance.
    """

    segments: tuple[tuple[float, ...], ...] = ((0.0, 0.25, 0.0, 0.0),)
    duration: float = 14.0
    step_width: float = 0.2
    single_support: float = 0.8
    double_support: float = 0.2
    initial_double_support: float = 1.0
    first_swing: str = "left"
    online: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.online, bool):
            raise ConfigError("velocity.online", self.online, "true or false")
        allowed = "[time, vx, vy] or [time, vx, vy, yaw_rate] rows from time 0, times increasing"
        try:
            widths = {len(s) for s in self.segments}
        except TypeError:
            raise ConfigError("velocity.segments", self.segments, allowed) from None
        width = widths.pop() if len(widths) == 1 else 0
        if width not in (3, 4):
            raise ConfigError("velocity.segments", self.segments, allowed)
        rows = v.array("velocity.segments", [list(s) for s in self.segments], (len(self.segments), width))
        if width == 3:
            rows = np.column_stack([rows, np.zeros(len(rows))])
        if len(rows) == 0 or rows[0, 0] != 0.0 or np.any(np.diff(rows[:, 0]) <= 0):
            raise ConfigError("velocity.segments", self.segments, allowed)
        object.__setattr__(self, "segments", tuple(tuple(float(c) for c in row) for row in rows))
        v.real("velocity.duration", self.duration, minimum=0.0, exclusive=True)
        check_gait("velocity", self)
        for k, row in enumerate(self.segments):
            check_yaw_rate(f"velocity.segments[{k}][3]", row[3], self.period)

    @property
    def period(self) -> float:
        """Step period [s]: one single and one double support."""
        return self.single_support + self.double_support

    def _row(self, t: float) -> int:
        times = [s[0] for s in self.segments]
        return max(int(np.searchsorted(times, t, side="right")) - 1, 0)

    def speed(self, t: float) -> Array:
        """``(3,)`` commanded velocity at time ``t``: forward [m/s], lateral [m/s], yaw rate [rad/s]."""
        return np.array(self.segments[self._row(t)][1:])

    def pose(self, t: float, start: Sequence[float] = (0.0, 0.0, 0.0)) -> Array:
        """``(3,)`` body pose (x [m], y [m], heading [rad]) at ``t`` [s] from ``start`` at time 0."""
        pose = np.asarray(start, dtype=float)
        ends = [s[0] for s in self.segments[1:]] + [math.inf]
        for (begin, *velocity), end in zip(self.segments, ends, strict=True):
            if t <= begin:
                break
            pose = advance_pose(pose, velocity, min(t, end) - begin)
        return pose

    def body(self, t: float) -> Array:
        """``(2,)`` position [m] of the body at ``t`` from the origin (heading 0 at the start)."""
        return self.pose(t)[:2]

    def footsteps(self, start: Sequence[float] = (0.0, 0.0), yaw: float = 0.0) -> list[Footstep]:
        """The steps, from feet standing at ``start`` +- half the width across the heading ``yaw``."""
        period = self.period
        origin = (float(start[0]), float(start[1]), float(yaw))
        side = FOOT_NAMES.index(self.first_swing)
        feet = initial_feet(origin, self.step_width)
        out: list[Footstep] = []
        t = self.initial_double_support + self.single_support  # first landing
        while t <= self.duration:
            pose = self.pose(t, origin)
            landing = place_footstep(side, pose, self.speed(t), period, self.step_width, feet[1 - side])
            x, y, foot_yaw = landing
            out.append(Footstep(FOOT_NAMES[side], x, y, self.single_support, self.double_support, foot_yaw))
            feet[side] = landing
            side = 1 - side
            t += period
        return out
