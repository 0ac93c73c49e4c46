"""The multibody ZMP of a joint trajectory, from inverse dynamics.

With finite-difference velocities and accelerations, the free-flyer RNEA's first six entries
are the wrench the base joint would need: with no actuator there, it is the total contact
wrench the feet must supply. Its ZMP on the horizontal plane at height ``h`` (the support
centre's) is the point where that wrench's horizontal moment vanishes:
``x = (h f_x - n_y) / f_z``, ``y = (n_x + h f_y) / f_z`` (moment ``n`` about the world origin).
This is a measurement: the generator bounds the point mass's ZMP, not this one. The same RNEA,
split over the supporting soles, gives their contact wrenches and the joint torques
(:func:`contact_wrenches`), and the friction each sole needs (:func:`friction_ratio`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.robot.model import RobotModel

__all__ = ["finite_differences", "multibody_zmp", "contact_wrenches", "friction_ratio"]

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


def contact_wrenches(
    robot: RobotModel, q: Array, v: Array, a: Array, contact: NDArray[np.bool_]
) -> tuple[Array, Array]:
    """The soles' contact wrenches and the joint torques of a trajectory, from inverse dynamics.

    The free-flyer RNEA gives ``tau``; the supporting soles' wrenches ``f_k`` (each in its sole
    frame) must supply its base rows, ``sum_k J_k[:, :6]^T f_k = tau[:6]`` (``J_k`` the sole
    frame's LOCAL Jacobian). In single support this determines the one sole's wrench; in double
    support the split is the least-norm one (no internal wrench between the feet). The joint
    torques are then ``tau[6:] - sum_k J_k[:, 6:]^T f_k``.

    Args:
        robot: The robot.
        q: ``(T, nq)`` configurations.
        v: ``(T, nv)`` velocities.
        a: ``(T, nv)`` accelerations.
        contact: ``(T, 2)`` whether the left and right soles support (one at least per tick).

    Returns:
        ``(T, 2, 6)`` each sole's wrench in its own frame (force [N], then moment about the sole
        frame's origin [N m]; zeros for a swinging sole), and ``(T, nv - 6)`` the actuated joints'
        torques [N m].
    """
    pin, m = robot.pin, robot.model
    d = m.createData()
    n = len(q)
    wrenches = np.zeros((n, 2, 6))
    torques = np.zeros((n, m.nv - 6))
    for i in range(n):
        tau = pin.rnea(m, d, q[i], v[i], a[i]).copy()
        pin.computeJointJacobians(m, d, q[i])
        pin.updateFramePlacements(m, d)
        sides = [k for k in range(2) if contact[i, k]]
        if not sides:
            raise ValueError(f"tick {i}: no supporting sole")
        J = np.vstack([pin.getFrameJacobian(m, d, robot.sole_ids[k], pin.LOCAL) for k in sides])  # (6S, nv)
        f = np.linalg.lstsq(J[:, :6].T, tau[:6], rcond=None)[0]  # (6S,) least norm
        for s, k in enumerate(sides):
            wrenches[i, k] = f[6 * s : 6 * s + 6]
        torques[i] = tau[6:] - J[:, 6:].T @ f
    return wrenches, torques


def friction_ratio(wrenches: Array) -> Array:
    """``(T, 2)`` each sole's tangential-to-normal force ratio: the least friction coefficient it needs.

    ``wrenches`` ``(T, 2, 6)`` in the soles' frames (z: the sole's normal). 0 for a sole without
    load, ``inf`` for one pulled or pushed sideways without a normal force.
    """
    normal = wrenches[..., 2]
    tangential = np.linalg.norm(wrenches[..., :2], axis=-1)
    return np.where(
        normal > 1e-9, tangential / np.maximum(normal, 1e-9), np.where(tangential > 1e-9, np.inf, 0.0)
    )
