"""The multibody ZMP of a joint trajectory, from inverse dynamics.

With finite-difference velocities and accelerations, the free-flyer RNEA's first six entries
are the wrench the base joint would need: with no actuator there, it is the total contact
wrench the feet must supply. Its ZMP on the horizontal plane at height ``h`` (the support
centre's) is the point where that wrench's horizontal moment vanishes:
``x = (h f_x - n_y) / f_z``, ``y = (n_x + h f_y) / f_z`` (moment ``n`` about the world origin).
This is a measurement: the generator bounds the point mass's ZMP, not this one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.robot.model import RobotModel

__all__ = ["finite_differences", "multibody_zmp"]

Array = NDArray[np.float64]


def finite_differences(robot: RobotModel, q: Array, tick: float) -> tuple[Array, Array]:
    """``(T, nv)`` velocities and accelerations of ``q`` ``(T, nq)`` sampled every ``tick`` [s].

    Central differences on the configuration manifold (``pinocchio.difference``); the first and
    last rows copy their neighbours.
    """
    pin, m = robot.pin, robot.model
    n = len(q)
    step = np.array([pin.difference(m, q[i], q[i + 1]) for i in range(n - 1)]) / tick  # (T-1, nv)
    v = np.zeros((n, m.nv))
    a = np.zeros((n, m.nv))
    if n >= 3:
        v[1:-1] = 0.5 * (step[:-1] + step[1:])
        a[1:-1] = (step[1:] - step[:-1]) / tick
        v[0], v[-1], a[0], a[-1] = v[1], v[-2], a[1], a[-2]
    return v, a


def multibody_zmp(robot: RobotModel, q: Array, v: Array, a: Array, height: Array) -> tuple[Array, Array]:
    """The multibody ZMP ``(T, 2)`` [m] on the planes at ``height`` ``(T,)``, and the contact wrench.

    Returns:
        The ZMP, and ``(T, 6)`` the total contact wrench in the world: force [N], then moment
        about the world origin [N m].
    """
    pin, m = robot.pin, robot.model
    d = m.createData()
    n = len(q)
    zmp = np.zeros((n, 2))
    wrench = np.zeros((n, 6))
    for i in range(n):
        tau = pin.rnea(m, d, q[i], v[i], a[i])
        base = pin.XYZQUATToSE3(q[i, :7])  # (rnea does not update data.oMi)
        f = base.rotation @ tau[:3]
        moment = base.rotation @ tau[3:6] + np.cross(base.translation, f)
        wrench[i, :3], wrench[i, 3:] = f, moment
        h = float(height[i])
        zmp[i] = ((h * f[0] - moment[1]) / f[2], (moment[0] + h * f[1]) / f[2])
    return zmp, wrench
