r"""The zero-moment point of a COM over a support of varying height (eq. 2).

.. math::
    x_{zmp} = x_{com} - \frac{z_{com} - z_{sup}}{\ddot z_{com} + g}\,\ddot x_{com}

The formula holds while :math:`\ddot z_{com} + g > 0` (the feet can only push); the generator
enforces that with a positive margin.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["zmp_from_state", "clamp_next_zmp", "clamp_next_zmp_polygon", "project_on_polygon"]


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
    cx, cy, cz = np.asarray(centre, dtype=float).tolist()
    affine = _next_zmp_affine(state, out, tau, cz, gravity)
    if affine is None:
        return out
    zx, zy, slope = affine
    jx, jy = float(out[0]), float(out[1])
    cos, sin = math.cos(yaw), math.sin(yaw)
    # ZMP offset at tau with zero horizontal jerk, in the world, then in the box frame.
    bx, by = zx - cx, zy - cy
    jerk_u, jerk_v = cos * jx + sin * jy, -sin * jx + cos * jy
    offset_u = cos * bx + sin * by + slope * jerk_u
    offset_v = -sin * bx + cos * by + slope * jerk_v
    target_u = min(max(offset_u, bounds[0][0]), bounds[0][1])
    target_v = min(max(offset_v, bounds[1][0]), bounds[1][1])
    if target_u == offset_u and target_v == offset_v:
        return out
    jerk_u += (target_u - offset_u) / slope
    jerk_v += (target_v - offset_v) / slope
    out[0], out[1] = cos * jerk_u - sin * jerk_v, sin * jerk_u + cos * jerk_v
    return out


def _next_zmp_affine(
    state: NDArray[np.float64], jerk: NDArray[np.float64], tau: float, height: float, gravity: float
) -> tuple[float, float, float] | None:
    """The ZMP after ``tau`` as ``(zx, zy) + slope * (jx, jy)``, the vertical jerk fixed: ``(zx, zy, slope)``.

    ``height`` is the support's height at ``tau`` [m]. ``None`` when ``z'' + g <= 0`` or the
    horizontal jerk does not move the ZMP (``slope == 0``). Scalar arithmetic: a handful of
    numbers per call, every control tick.
    """
    (px, vx, ax), (py, vy, ay), (pz, vz, az) = np.asarray(state, dtype=float).tolist()
    jz = float(jerk[2])
    half_tau2, tau3 = tau * tau / 2, tau**3 / 6
    z = pz + vz * tau + az * half_tau2 + jz * tau3  # height at tau
    zdd = az + jz * tau + gravity
    if zdd <= 0:
        return None
    lever = (z - height) / zdd
    slope = tau3 - lever * tau
    if slope == 0.0:
        return None
    return px + vx * tau + ax * half_tau2 - lever * ax, py + vy * tau + ay * half_tau2 - lever * ay, slope


def project_on_polygon(
    point: NDArray[np.float64], normals: NDArray[np.float64], offsets: NDArray[np.float64]
) -> NDArray[np.float64]:
    r"""The point of the convex polygon :math:`\{p : n_r^T p \le o_r\}` closest to ``point``.

    Args:
        point: ``(2,)`` [m].
        normals: ``(R, 2)`` unit outward normals [1].
        offsets: ``(R,)`` [m]; the polygon must be bounded and not empty.

    Returns:
        ``(2,)`` [m]: ``point`` itself when inside; else its projection on an edge or a vertex.
    """
    p = np.asarray(point, dtype=float)
    gap = normals @ p - offsets
    if np.all(gap <= 0.0):
        return p.copy()
    tolerance = 1e-12 * (1.0 + float(np.abs(offsets).max()))
    best, best_distance = p, np.inf
    candidates = [p - gap[r] * normals[r] for r in range(len(offsets)) if gap[r] > 0.0]
    for r in range(len(offsets)):
        for q in range(r + 1, len(offsets)):
            pair = normals[[r, q]]
            if abs(np.linalg.det(pair)) > 1e-12:
                candidates.append(np.linalg.solve(pair, offsets[[r, q]]))
    for c in candidates:
        distance = float(np.hypot(*(c - p)))
        if distance < best_distance and np.all(normals @ c - offsets <= tolerance):
            best, best_distance = c, distance
    return np.asarray(best, dtype=float)


def clamp_next_zmp_polygon(
    state: NDArray[np.float64],
    jerk: NDArray[np.float64],
    tau: float,
    height: float,
    normals: NDArray[np.float64],
    offsets: NDArray[np.float64],
    gravity: float = 9.81,
) -> NDArray[np.float64]:
    r"""The jerk closest to ``jerk`` whose ZMP after ``tau`` seconds lies in a convex polygon.

    :func:`clamp_next_zmp` for a region given by its edges, :math:`n_r^T p \le o_r` (the soles'
    hull in double support, :mod:`vhwalkgen.mpc.hull`): with the vertical jerk fixed, the ZMP at
    :math:`\tau` is ``base + slope * (jx, jy)`` with one scalar slope for both axes, so the closest
    horizontal jerk moves the ZMP to its projection on the polygon (:func:`project_on_polygon`).

    Args:
        state: ``(3, 3)`` COM state now (rows x, y, z; columns p, v, a).
        jerk: ``(3,)`` planned jerk [m/s^3].
        tau: Tick [s].
        height: Height of the support at ``tau`` [m] (the ZMP's plane).
        normals: ``(R, 2)`` the polygon's unit outward normals [1].
        offsets: ``(R,)`` its edges' offsets [m] (world frame).
        gravity: [m/s^2].

    Returns:
        ``(3,)`` jerk; equal to ``jerk`` when its ZMP is already inside.
    """
    out = np.array(jerk, dtype=float)
    affine = _next_zmp_affine(state, out, tau, height, gravity)
    if affine is None:
        return out
    zx, zy, slope = affine
    zmp = np.array([zx + slope * float(out[0]), zy + slope * float(out[1])])
    target = project_on_polygon(zmp, normals, offsets)
    if target[0] == zmp[0] and target[1] == zmp[1]:
        return out
    out[0] += (target[0] - zmp[0]) / slope
    out[1] += (target[1] - zmp[1]) / slope
    return out
