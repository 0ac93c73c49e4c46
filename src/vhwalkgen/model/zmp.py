r"""The zero-moment point of a COM over a support of varying height (eq. 2).

.. math::
    x_{zmp} = x_{com} - \frac{z_{com} - z_{sup}}{\ddot z_{com} + g}\,\ddot x_{com}

The formula holds while :math:`\ddot z_{com} + g > 0` (the feet can only push); the generator
enforces that with a positive margin.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["zmp_from_state", "clamp_next_zmp"]


def zmp_from_state(
    com_position: ArrayLike, com_acceleration: ArrayLike, support_height: ArrayLike, gravity: float = 9.81
) -> NDArray[np.float64]:
    """ZMP from COM states by eq. 2.

    Args:
        com_position: ``(..., 3)`` COM position [m].
        com_acceleration: ``(..., 3)`` COM acceleration [m/s^2].
        support_height: ``(...)`` height of the support centre [m].
        gravity: [m/s^2].

    Returns:
        ``(..., 2)`` ZMP x, y [m]; inf or nan where ``z'' + g = 0`` (the feet carry no load).
    """
    p = np.asarray(com_position, dtype=float)
    a = np.asarray(com_acceleration, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):  # z'' + g = 0: no ZMP (inf or nan), a fall
        lever = (p[..., 2] - np.asarray(support_height, dtype=float)) / (a[..., 2] + gravity)
        return p[..., :2] - lever[..., None] * a[..., :2]


def clamp_next_zmp(
    state: NDArray[np.float64],
    jerk: NDArray[np.float64],
    tau: float,
    centre: NDArray[np.float64],
    bounds: tuple[tuple[float, float], tuple[float, float]],
    gravity: float = 9.81,
    yaw: float = 0.0,
) -> NDArray[np.float64]:
    r"""The jerk closest to ``jerk`` whose ZMP after ``tau`` seconds lies in the box around ``centre``.

    With the vertical jerk fixed, the ZMP at :math:`\tau` is affine in the horizontal jerk of its
    axis, with slope :math:`\tau^3/6 - \tau (z(\tau) - z_{sup}) / (\ddot z(\tau) + g)` (non-zero
    for any real robot), so each axis is clamped in closed form. This removes the linearisation
    residual that a capped SQP leaves on the next tick's ZMP rows. A box turned by ``yaw`` is
    clamped the same way in its own frame (the slope is the same scalar on both axes, so turning
    the horizontal jerk into the box frame keeps the axes separate).

    Args:
        state: ``(3, 3)`` COM state now (rows x, y, z; columns p, v, a).
        jerk: ``(3,)`` planned jerk [m/s^3].
        tau: Tick [s].
        centre: ``(3,)`` support centre at ``tau`` [m].
        bounds: ``((x_min, x_max), (y_min, y_max))`` of ZMP minus centre [m], in the box frame.
        gravity: [m/s^2].
        yaw: Orientation of the box [rad] (0: aligned with x and y).

    Returns:
        ``(3,)`` jerk; equal to ``jerk`` when its ZMP is already inside.
    """
    out = np.array(jerk, dtype=float)
    p = state[:, 0] + state[:, 1] * tau + state[:, 2] * tau * tau / 2  # position at tau with zero jerk
    a = state[:, 2]
    z = p[2] + out[2] * tau**3 / 6
    zdd = a[2] + out[2] * tau + gravity
    if zdd <= 0:
        return out
    lever = (z - centre[2]) / zdd
    slope = tau**3 / 6 - lever * tau
    if slope == 0.0:
        return out
    cos, sin = np.cos(yaw), np.sin(yaw)
    world_to_box = np.array([[cos, sin], [-sin, cos]])
    base = world_to_box @ (p[:2] - lever * a[:2] - centre[:2])  # ZMP offset with zero horizontal jerk
    jerk_box = world_to_box @ out[:2]
    offset = base + slope * jerk_box
    target = np.clip(offset, [bounds[0][0], bounds[1][0]], [bounds[0][1], bounds[1][1]])
    if np.array_equal(target, offset):
        return out
    jerk_box += (target - offset) / slope
    out[:2] = world_to_box.T @ jerk_box
    return out
