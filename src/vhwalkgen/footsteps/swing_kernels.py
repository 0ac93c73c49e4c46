"""Compiled loops of the swing's apex (Numba): the sole's points along the move, and the least apex.

:meth:`vhwalkgen.footsteps.swing.SwingProfile.apex` runs whenever a swing's landing moves (planning
from a measured state moves it a little at most ticks of a swing): :func:`sole_points` poses the
sole's points at every sampled progress value, the terrain (any terrain, through its own
``height``) is asked for the ground under them in one call, and :func:`least_apex` gives the least
apex that keeps each of them ``clearance`` above it. ``tests/test_swing.py`` checks the result
against a per-sample reference written with NumPy. Loaded through
:class:`vhwalkgen._compiled.KernelSet`.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._compiled import KernelSet

__all__ = ["load"]

Array = NDArray[np.float64]


# Plain Python written for Numba (nopython mode); jitted by load().
def sole_points(
    p0: Array,
    p1: Array,
    n0: Array,
    n1: Array,
    yaw0: float,
    yaw_change: float,
    blend: Array,
    points: Array,
    xy: Array,
    height: Array,
) -> None:
    """The sole's points in the world at each sampled progress value of the horizontal move.

    At sample ``k`` with horizontal blend ``h = blend[k]`` the sole origin is at
    ``xy0 + h (xy1 - xy0)``, its normal ``(1 - h) n0 + h n1`` normalised, its heading
    ``yaw0 + h yaw_change`` made orthogonal to the normal (:func:`~vhwalkgen.footsteps.swing.sole_rotation`).

    Args:
        p0: ``(3,)`` lift-off [m].
        p1: ``(3,)`` landing [m].
        n0: ``(3,)`` the sole's unit normal at lift-off.
        n1: ``(3,)`` at the landing.
        yaw0: The lift-off yaw [rad].
        yaw_change: The landing's yaw minus it, wrapped to [-pi, pi) [rad].
        blend: ``(S,)`` the horizontal blend at each sample, in [0, 1].
        points: ``(P, 3)`` the sole's points in the sole frame (z = 0) [m].
        xy: ``(2, S, P)`` output: each point's x and y in the world [m].
        height: ``(S, P)`` output: each point's height above the sole origin [m].
    """
    for k in range(blend.shape[0]):
        h = blend[k]
        ox = p0[0] + h * (p1[0] - p0[0])
        oy = p0[1] + h * (p1[1] - p0[1])
        nx = (1.0 - h) * n0[0] + h * n1[0]
        ny = (1.0 - h) * n0[1] + h * n1[1]
        nz = (1.0 - h) * n0[2] + h * n1[2]
        scale = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
        nx, ny, nz = nx * scale, ny * scale, nz * scale
        yaw = yaw0 + h * yaw_change
        hx, hy = math.cos(yaw), math.sin(yaw)
        along = hx * nx + hy * ny
        xx, xy_, xz = hx - along * nx, hy - along * ny, -along * nz
        scale = 1.0 / math.sqrt(xx * xx + xy_ * xy_ + xz * xz)
        xx, xy_, xz = xx * scale, xy_ * scale, xz * scale
        yx, yy, yz = ny * xz - nz * xy_, nz * xx - nx * xz, nx * xy_ - ny * xx  # n x x
        for q in range(points.shape[0]):
            a, b = points[q, 0], points[q, 1]
            xy[0, k, q] = ox + a * xx + b * yx
            xy[1, k, q] = oy + a * xy_ + b * yy
            height[k, q] = a * xz + b * yz


def least_apex(
    ground: Array,
    height: Array,
    progress: Array,
    z0: float,
    z1: float,
    clearance: float,
    nominal: float,
) -> float:
    """The least apex [m] (at least ``nominal``) that keeps every point ``clearance`` above the ground.

    At progress ``s`` the sole origin's height is ``base + (apex - base) phi`` (``base`` the
    lift-off's height up to mid-swing, the landing's after; ``phi`` the minimum-jerk blend of
    ``2 s`` or ``2 - 2 s``): affine in the apex, so each sample's least apex is closed form.

    Args:
        ground: ``(S, P)`` the terrain's height under each point [m].
        height: ``(S, P)`` each point's height above the sole origin [m].
        progress: ``(S,)`` the samples' swing progress in (0, 1).
        z0: Lift-off height [m].
        z1: Landing height [m].
        clearance: Least height of a point above the ground [m].
        nominal: The apex without obstacles [m].
    """
    apex = nominal
    for k in range(progress.shape[0]):
        need = -np.inf
        for q in range(ground.shape[1]):
            need = max(need, ground[k, q] + clearance - height[k, q])  # the sole origin's least height
        s = progress[k]
        rising = s <= 0.5
        tau = min(max(2.0 * s if rising else 2.0 - 2.0 * s, 0.0), 1.0)
        phi = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        if phi > 1e-9:
            base = z0 if rising else z1
            apex = max(apex, base + (need - base) / phi)
    return apex


def _warm_up(k: SimpleNamespace) -> None:
    """Call the kernels on the hot path's types (compiles or loads them)."""
    p, n = np.zeros(3), np.array([0.0, 0.0, 1.0])
    blend, points = np.array([0.0, 1.0]), np.zeros((3, 3))
    xy, height = np.zeros((2, 2, 3)), np.zeros((2, 3))
    k.sole_points(p, p, n, n, 0.0, 0.0, blend, points, xy, height)
    k.least_apex(height, height, np.array([0.25, 0.75]), 0.0, 0.0, 0.01, 0.05)


_KERNEL_SET = KernelSet(
    {"sole_points": sole_points, "least_apex": least_apex}, "the swing apex's kernels are", _warm_up
)


def load() -> SimpleNamespace:
    """The compiled loops."""
    return _KERNEL_SET.load()
