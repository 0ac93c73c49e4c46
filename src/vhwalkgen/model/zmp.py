r"""The zero-moment point of a COM over a support of varying height (eq. 2).

.. math::
    x_{zmp} = x_{com} - \frac{z_{com} - z_{sup}}{\ddot z_{com} + g}\,\ddot x_{com}

The formula holds while :math:`\ddot z_{com} + g > 0` (the feet can only push); the generator
enforces that with a positive margin.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["zmp_from_state"]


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
        ``(..., 2)`` ZMP x, y [m].
    """
    p = np.asarray(com_position, dtype=float)
    a = np.asarray(com_acceleration, dtype=float)
    lever = (p[..., 2] - np.asarray(support_height, dtype=float)) / (a[..., 2] + gravity)
    return p[..., :2] - lever[..., None] * a[..., :2]
