r"""The swing foot's horizontal reference in physics, re-planned every tick to the moving landing.

The controller's swing (:class:`~vhwalkgen.footsteps.swing.SwingProfile`) is a fixed blend from
lift-off to the *current* landing: when the generator moves the landing late in the swing (a
push, reactive stepping), the blend moves the foot's target at once by most of the move, and a
real leg cannot follow a target that jumps (the stance foot tipped and slid under the swing
leg's reaction). :class:`SwingReplanner` keeps instead, for each swinging foot, a horizontal
reference state (position, velocity, acceleration) and every tick re-plans a quintic from it to
the landing, arriving with zero velocity and acceleration:

* during the swing's first ``lift`` fraction the foot only rises: the reference holds where the
  sole lifted off (measured);
* then a quintic to the landing, at rest at the end of the horizontal move, ``(1 - lower)`` of
  the swing: re-planned at every tick from the reference's own state, so that a landing that
  moves is followed without a jump. When the quintic's acceleration would exceed
  ``max_acceleration`` somewhere on the way (sampled at 11 points; a landing that moved by
  centimetres late in the move), it is given more time, by steps of 20 % up to the touchdown;
* at the end of the horizontal move the reference is put on the landing, whatever is left of
  the move (after a late move of the landing: a jump of a few centimetres, where a quintic
  given more time would still be moving at the touchdown), and the foot comes down vertically;
  a landing that moves in the lowering is followed in the same way (the generator's
  ``freeze_landing`` keeps it still there). Measured on forward pushes of 0.15 and 0.2 m/s at
  2.3, 2.4 and 2.5 s of the flat walk (4 s runs, docs/physics.md): with this rule all six
  complete with the measured ZMP at most 12 mm out of the sole; a quintic always arriving at
  the end of the move (no acceleration limit) tipped the stance foot by 29-536 mm after the
  four earliest pushes and fell once; a quintic given more time but no jump (still moving at
  the touchdown) tipped it by 114 mm after 0.2 m/s at 2.4 s; the profile's swing fell twice
  and tipped it by 77-269 mm in three more;
* the quintic from :math:`(p_0, v_0, a_0)` to :math:`(p_1, 0, 0)` over :math:`\tau`, with
  :math:`h = p_1 - p_0`: :math:`p(s) = p_0 + v_0 s + a_0 s^2 / 2 + c_3 s^3 + c_4 s^4 + c_5 s^5`,
  :math:`c_3 = (20 h - 12 v_0 \tau - 3 a_0 \tau^2) / (2 \tau^3)`,
  :math:`c_4 = (-30 h + 16 v_0 \tau + 3 a_0 \tau^2) / (2 \tau^4)`,
  :math:`c_5 = (12 h - 6 v_0 \tau - a_0 \tau^2) / (2 \tau^5)`; the reference moves along it by
  one tick.

The height and the orientation stay the profile's (they do not depend on where the landing is
on flat ground).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["SwingReplanner", "quintic", "swing_normal"]

Array = NDArray[np.float64]


def quintic(
    p0: Array, v0: Array, a0: Array, p1: Array, duration: float, s: float | Array
) -> tuple[Array, Array, Array]:
    """Position, velocity and acceleration at ``s`` [s] of the quintic of the module notes.

    Args:
        p0: ``(d,)`` start position [m].
        v0: ``(d,)`` start velocity [m/s].
        a0: ``(d,)`` start acceleration [m/s^2].
        p1: ``(d,)`` the end position [m] (reached at rest: zero velocity and acceleration).
        duration: ``tau`` [s], > 0.
        s: Time from the start [s] (or ``(k, 1)`` times: then ``(k, d)`` each).
    """
    T = float(duration)
    h = np.asarray(p1, float) - np.asarray(p0, float)
    v0, a0 = np.asarray(v0, float), np.asarray(a0, float)
    c3 = (20.0 * h - 12.0 * v0 * T - 3.0 * a0 * T**2) / (2.0 * T**3)
    c4 = (-30.0 * h + 16.0 * v0 * T + 3.0 * a0 * T**2) / (2.0 * T**4)
    c5 = (12.0 * h - 6.0 * v0 * T - a0 * T**2) / (2.0 * T**5)
    p = p0 + v0 * s + a0 * s**2 / 2.0 + c3 * s**3 + c4 * s**4 + c5 * s**5
    v = v0 + a0 * s + 3.0 * c3 * s**2 + 4.0 * c4 * s**3 + 5.0 * c5 * s**4
    a = a0 + 6.0 * c3 * s + 12.0 * c4 * s**2 + 20.0 * c5 * s**3
    return p, v, a


def swing_normal(lift_off: Array, landing: Array, fade: float) -> Array:
    """``(3,)`` the unit normal a swinging sole is turned to, blended between lift-off and landing.

    The terrain's normal at the lift-off at ``fade`` 1, the one at the landing at ``fade`` 0.

    Not the terrain's normal under the foot: over a stair's riser (smoothed in the generator's
    terrain) it tilts by up to 74 deg, and a sole turned to it mid-air swings the leg.

    Args:
        lift_off: ``(3,)`` the unit normal at the lift-off.
        landing: ``(3,)`` the unit normal at the landing.
        fade: The share of the swing left, in [0, 1].
    """
    normal = fade * np.asarray(lift_off, dtype=float) + (1.0 - fade) * np.asarray(landing, dtype=float)
    return normal / np.linalg.norm(normal)


class SwingReplanner:
    """Each foot's horizontal swing reference (module notes).

    Args:
        tick: Control period [s]: the reference moves by one tick per :meth:`step`.
        lift: Fraction of the swing spent rising before the foot moves horizontally.
        lower: Fraction spent descending after it has arrived.
        max_acceleration: ``A`` [m/s^2] (module notes).
    """

    def __init__(self, tick: float, lift: float, lower: float, max_acceleration: float = 20.0) -> None:
        self.tick, self.lift, self.lower, self.max_acceleration = tick, lift, lower, max_acceleration
        self._state: list[tuple[Array, Array, Array] | None] = [None, None]

    def start(self, foot: int, xy: Array) -> None:
        """Lift-off of ``foot`` (0 left, 1 right) from the measured ``xy`` ``(2,)`` [m], at rest."""
        self._state[foot] = (np.array(xy, dtype=float), np.zeros(2), np.zeros(2))

    def stop(self, foot: int) -> None:
        """``foot`` supports again."""
        self._state[foot] = None

    def swinging(self, foot: int) -> bool:
        """Whether ``foot`` has a swing reference."""
        return self._state[foot] is not None

    def step(self, foot: int, t: float, start: float, end: float, landing: Array) -> tuple[Array, Array]:
        """The reference one tick after ``t`` [s]: ``(2,)`` position [m] and velocity [m/s].

        Args:
            foot: 0 left, 1 right (its swing started with :meth:`start`).
            t: Now [s].
            start: Lift-off time [s].
            end: Touchdown time as planned now [s].
            landing: ``(2,)`` the plan's landing now [m].
        """
        state = self._state[foot]
        assert state is not None, "start() the swing first"
        p, v, a = state
        target = np.asarray(landing, dtype=float)[:2]
        duration = max(end - start, 1e-9)
        if t + self.tick <= start + self.lift * duration:  # (still rising)
            return p.copy(), v.copy()
        arrive = start + (1.0 - self.lower) * duration
        latest = end - t
        tau = min(arrive - t, latest)
        while self.tick < tau < latest:
            samples = np.linspace(0.0, tau, 11)[:, None]  # (11, 1): the accelerations (11, 2)
            peak = float(np.linalg.norm(quintic(p, v, a, target, tau, samples)[2], axis=1).max())
            if peak <= self.max_acceleration:
                break
            tau = min(1.2 * tau, latest)
        if tau <= self.tick:  # the end of the horizontal move: on the landing
            p, v, a = target.copy(), np.zeros(2), np.zeros(2)
        else:
            p, v, a = quintic(p, v, a, target, tau, self.tick)
        self._state[foot] = (p, v, a)
        return p.copy(), v.copy()
