r"""The swing foot's trajectory: lift, move, lower, with the whole sole clear of the terrain.

A swing from lift-off ``p0`` to landing ``p1`` over a single support of duration ``T`` is
parametrised by its progress ``s = (t - start) / T`` in [0, 1]. With the minimum-jerk blend
:math:`\phi(\tau) = 10\tau^3 - 15\tau^4 + 6\tau^5` (zero velocity and acceleration at both ends):

* horizontally, :math:`xy(s) = xy_0 + \phi((s - s_l) / (1 - s_l - s_d)) (xy_1 - xy_0)`, clipped:
  the foot only rises during the first ``lift`` fraction ``s_l`` and only descends during the last
  ``lower`` fraction ``s_d``;
* vertically, :math:`z = z_0 + (a - z_0) \phi(2 s)` up to the apex ``a`` at mid-swing, then
  :math:`z = z_1 + (a - z_1) \phi(2 - 2 s)` down;
* yaw, and the sole's tilt (its normal, when the soles follow the terrain's slope), blend from
  lift-off to landing with the horizontal blend.

So position, velocity and acceleration are continuous, and velocity and acceleration are zero at
lift-off and at touchdown (in time: divide the ``s``-derivatives by ``T`` and ``T^2``).
The apex is ``height`` above the higher foothold, raised where needed so that, while the foot
moves horizontally, every point of the sole (a grid over its polygon's box: corners, edge
midpoints and inside) is at least ``clearance`` above the terrain's height under it, checked at
``samples`` progress values (stair nosings included: the terrain's own height function is used).
The apex is affine in each sampled point's height, so the smallest sufficient apex is found in
closed form. While the foot only rises or descends it moves vertically over its own footprint
with its footprint's orientation, so it cannot meet the terrain there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps import swing_kernels as _swing_kernels
from vhwalkgen.terrain.base import Terrain

__all__ = ["SwingProfile", "min_jerk", "sole_rotation", "swing_blend", "DEFAULT_SOLE"]

Array = NDArray[np.float64]

#: The sole used without a robot: a 0.2 m x 0.12 m rectangle centred on the foot [m].
DEFAULT_SOLE: tuple[tuple[float, float], ...] = ((-0.1, -0.06), (0.1, -0.06), (0.1, 0.06), (-0.1, 0.06))


def min_jerk(tau: float) -> tuple[float, float, float]:
    """The minimum-jerk blend at ``tau`` (clipped to [0, 1]) and its first two derivatives."""
    t = min(max(tau, 0.0), 1.0)
    return (
        t**3 * (10.0 - 15.0 * t + 6.0 * t * t),
        30.0 * t * t * (1.0 - t) ** 2,
        60.0 * t * (1.0 - t) * (1.0 - 2.0 * t),
    )


def sole_rotation(normal: Array, yaw: float) -> Array:
    """``(3, 3)`` orientation of a sole whose z axis is ``normal`` and whose toes point along ``yaw``.

    The x axis is the heading ``(cos yaw, sin yaw, 0)`` made orthogonal to the normal. (Scalar
    arithmetic: NumPy's per-call cost is most of a 3-vector's cross product; the whole-body and
    physics loops call this several times a tick.)
    """
    nx, ny, nz = (float(c) for c in normal)
    scale = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx * scale, ny * scale, nz * scale
    hx, hy = math.cos(yaw), math.sin(yaw)
    along = hx * nx + hy * ny
    xx, xy, xz = hx - along * nx, hy - along * ny, -along * nz
    scale = 1.0 / math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx * scale, xy * scale, xz * scale
    yx, yy, yz = ny * xz - nz * xy, nz * xx - nx * xz, nx * xy - ny * xx  # n x x
    return np.array([[xx, yx, nx], [xy, yy, ny], [xz, yz, nz]])


def terrain_normal(terrain: Terrain, x: float, y: float) -> Array:
    """``(3,)`` unit normal of the terrain at ``x``, ``y`` [m]."""
    gx, gy = terrain.gradient(float(x), float(y))
    nx, ny = -float(gx), -float(gy)
    scale = 1.0 / math.sqrt(nx * nx + ny * ny + 1.0)
    return np.array([nx * scale, ny * scale, scale])


def swing_blend(s: float, lift: float, lower: float) -> float:
    """The horizontal blend in [0, 1] at swing progress ``s`` (0 during the lift, 1 during the lowering)."""
    return min_jerk((s - lift) / (1.0 - lift - lower))[0]


@dataclass(frozen=True)
class SwingProfile:
    """How a swing foot moves between its footholds (see the module's description).

    Attributes:
        height: Apex above the higher of the two footholds [m] (before any raise for clearance).
        clearance: Least height of every point of the sole above the terrain while the foot moves
            horizontally [m].
        sole: ``(K, 2)`` corners of the sole polygon in the sole frame [m].
        lift: Fraction of the swing spent rising before the foot moves horizontally.
        lower: Fraction spent descending after it has arrived.
        tilt: The soles follow the terrain's slope (their normal is the terrain's at the
            foothold); ``False``: flat soles.
        samples: Progress values at which the clearance is checked.
    """

    height: float = 0.05
    clearance: float = 0.01
    sole: tuple[tuple[float, float], ...] = DEFAULT_SOLE
    lift: float = 0.2
    lower: float = 0.2
    tilt: bool = True
    samples: int = 24

    def __post_init__(self) -> None:
        v.real("swing.height", self.height, minimum=0.0)
        v.real("swing.clearance", self.clearance, minimum=0.0)
        v.real("swing.lift", self.lift, minimum=0.0, maximum=0.45)
        v.real("swing.lower", self.lower, minimum=0.0, maximum=0.45)
        v.integer("swing.samples", self.samples, minimum=2)
        if not isinstance(self.tilt, bool):
            raise ConfigError("swing.tilt", self.tilt, "true or false")
        polygon = np.asarray(self.sole, dtype=float)
        if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
            raise ConfigError("swing.sole", self.sole, "three or more (x, y) corners [m]")
        object.__setattr__(self, "sole", tuple((float(x), float(y)) for x, y in polygon))
        lo, hi = polygon.min(axis=0), polygon.max(axis=0)
        gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 5), np.linspace(lo[1], hi[1], 3))
        grid = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
        object.__setattr__(self, "_points", grid)  # (15, 3) sole points checked for clearance
        move = 1.0 - self.lift - self.lower
        progress = np.linspace(self.lift, self.lift + move, self.samples + 2)[1:-1]  # inside the move
        object.__setattr__(self, "_progress", progress)  # (samples,) where the clearance is checked
        object.__setattr__(self, "_blend", _min_jerk_values((progress - self.lift) / move))  # (samples,)

    def normal(self, terrain: Terrain, x: float, y: float) -> Array:
        """The sole's normal at a foothold: the terrain's (``tilt``) or vertical."""
        return terrain_normal(terrain, x, y) if self.tilt else np.array([0.0, 0.0, 1.0])

    def orientation(self, n0: Array, n1: Array, yaw: float, blend: float) -> Array:
        """``(3, 3)`` sole orientation between footholds of normals ``n0``, ``n1`` at ``blend``."""
        return sole_rotation((1.0 - blend) * n0 + blend * n1, yaw)

    def apex(self, terrain: Terrain, p0: Array, p1: Array, yaw0: float, yaw1: float) -> float:
        """The apex height [m] of the swing from ``p0`` to ``p1`` ``(3,)`` (yaws in rad).

        All ``samples`` progress values at once (:mod:`vhwalkgen.footsteps.swing_kernels`): the
        sole's pose at each, the terrain under its points in one query, and the least apex each
        needs (the largest of them and the nominal one is kept).
        """
        z0, z1 = float(p0[2]), float(p1[2])
        nominal = max(z0, z1) + self.height
        n0, n1 = self.normal(terrain, p0[0], p0[1]), self.normal(terrain, p1[0], p1[1])
        points: Array = self._points  # type: ignore[attr-defined]
        blend: Array = self._blend  # type: ignore[attr-defined]
        kernels = _swing_kernels.load()
        xy = np.empty((2, blend.size, len(points)))
        height = np.empty((blend.size, len(points)))
        start, end = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
        kernels.sole_points(start, end, n0, n1, float(yaw0), _wrap(yaw1 - yaw0), blend, points, xy, height)
        ground = np.ascontiguousarray(terrain.height(xy[0], xy[1]), dtype=float).reshape(height.shape)
        progress: Array = self._progress  # type: ignore[attr-defined]
        return float(kernels.least_apex(ground, height, progress, z0, z1, self.clearance, nominal))

    def position(self, p0: Array, p1: Array, apex: float, s: float) -> Array:
        """``(3,)`` position of the sole frame at progress ``s`` of the swing from ``p0`` to ``p1`` [m]."""
        h = swing_blend(s, self.lift, self.lower)
        out = p0 + h * (p1 - p0)
        if s <= 0.5:
            out[2] = p0[2] + (apex - p0[2]) * min_jerk(2.0 * s)[0]
        else:
            out[2] = p1[2] + (apex - p1[2]) * min_jerk(2.0 - 2.0 * s)[0]
        return out


def _min_jerk_values(tau: Array) -> Array:
    """The minimum-jerk blend of :func:`min_jerk` at every ``tau`` (clipped to [0, 1])."""
    t = np.clip(tau, 0.0, 1.0)
    return t**3 * (10.0 - 15.0 * t + 6.0 * t * t)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
