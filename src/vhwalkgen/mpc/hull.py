r"""The ZMP region of one support as linear rows in the feet's positions: the sole, or the soles' hull.

Each foot's sole is the box ``[x_min, x_max] x [y_min, y_max]`` (``Bounds.zmp_x``, ``zmp_y``)
in its foot's frame: around the foot's position, turned by its yaw. A row reads

.. math::
    n^T \left(p_{zmp} - (w_L f_L + w_R f_R)\right) \le h ,

with ``n`` a unit normal [1], ``w_L``, ``w_R`` the left and right foot's weights [1] (summing to
1) and ``h`` [m]; multiplied by :math:`\ddot z + g > 0` it is the bilinear ZMP row of
:mod:`vhwalkgen.mpc.families.zmp` with that row's own centre ``w_L f_L + w_R f_R`` (also in z).

* **Single support**: the stance foot's sole, four rows (normals the foot's +x, -x, +y, -y;
  weight 1 on the stance foot; ``h`` the box's extents).
* **Double support**: the convex hull of the two soles' eight corners, placed at given feet
  positions and yaws (the horizon's reference footholds, :func:`support_rows`). Each hull edge is
  one row with its outward normal: an edge of one sole (both ends that sole's corners) is *owned*
  by that foot (weights 1 and 0, ``h`` the sole's extent along ``n``); a *bridging* edge from a
  corner of one sole to a corner of the other has weights 1/2 and 1/2 and ``h`` the mean of the
  two corners' offsets along ``n``, so the row passes through both corners. With equal yaws the
  bridging edges are parallel to the feet's offset (the hull is the sole swept from foot to foot).
  The hull of two rectangles has at most 8 edges, so 8 rows are exact for any placement and yaws.

Every support has :data:`HULL_ROWS` rows; rows a support does not need are off (flag 0). With the
normals, ownership and ``h`` fixed from the given feet, the rows are linear in the feet: exact at
the given feet, and a linearisation of the hull when a free foothold moves from them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.footsteps.support import Support

__all__ = [
    "HULL_ROWS",
    "RegionCache",
    "support_rows",
    "sole_corners",
    "NX",
    "NY",
    "W_LEFT",
    "W_RIGHT",
    "BOUND",
    "ON",
]

Array = NDArray[np.float64]

#: Rows per ZMP sample with the hull: the most edges a hull of two rectangles has.
HULL_ROWS = 8

#: Rows of :func:`support_rows`' output: normal x, normal y [1], left weight, right weight [1],
#: bound h [m], on (1.0) or off (0.0).
NX, NY, W_LEFT, W_RIGHT, BOUND, ON = range(6)

_BOX_CORNERS = ((0, 0), (1, 0), (1, 1), (0, 1))  # (x index, y index) counter-clockwise


def sole_corners(foot: Array, yaw: float, box: tuple[tuple[float, float], tuple[float, float]]) -> Array:
    """``(4, 2)`` corners [m] of the sole box ``box`` (foot frame) at ``foot`` ``(2,)`` [m].

    The box turned by ``yaw`` [rad]; counter-clockwise, from ``(x_min, y_min)``.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([[box[0][i], box[1][j]] for i, j in _BOX_CORNERS])
    return np.asarray(foot, dtype=float) + local @ np.array([[c, s], [-s, c]])


def _hull_ring(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the convex hull of ``points`` (P pairs, [m]), counter-clockwise.

    Andrew's monotone chain, in plain floats (8 points: faster than arrays); collinear and
    coincident points are dropped (turns within 1e-12 of the points' spread squared).
    """
    order = sorted(range(len(points)), key=lambda i: points[i])
    spread = max(max(abs(x - points[0][0]), abs(y - points[0][1])) for x, y in points)
    tolerance = 1e-12 * max(spread * spread, 1e-300)

    def turn(o: int, a: int, b: int) -> float:
        (ox, oy), (ax, ay), (bx, by) = points[o], points[a], points[b]
        return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)

    ring: list[int] = []
    for sequence in (order, order[::-1]):
        chain: list[int] = []
        for i in sequence:
            while len(chain) >= 2 and turn(chain[-2], chain[-1], i) <= tolerance:
                chain.pop()
            chain.append(i)
        ring += chain[:-1]
    return ring


def support_rows(
    support: Support,
    feet: Array,
    yaw: Array,
    box: tuple[tuple[float, float], tuple[float, float]],
) -> Array:
    """``(6, HULL_ROWS)`` the region's rows (module docstring) for one support.

    Args:
        support: The support state.
        feet: ``(2, 2)`` x, y [m] of the left and right foot, where the normals and ownership
            are decided (the stance foot alone in single support).
        yaw: ``(2,)`` the left and right foot's yaw [rad].
        box: ``((x_min, x_max), (y_min, y_max))`` the sole box in its foot's frame [m].

    Returns:
        Rows ``NX, NY, W_LEFT, W_RIGHT, BOUND, ON`` (the module's constants) by columns, one
        column per region row; unused columns are zero.
    """
    out = np.zeros((6, HULL_ROWS))
    (x0, x1), (y0, y1) = box
    if support is not Support.DOUBLE:
        side = 0 if support is Support.LEFT else 1
        c, s = np.cos(yaw[side]), np.sin(yaw[side])
        out[NX, :4] = (c, -c, -s, s)
        out[NY, :4] = (s, -s, c, -c)
        out[W_LEFT + side, :4] = 1.0
        out[BOUND, :4] = (x1, -x0, y1, -y0)
        out[ON, :4] = 1.0
        return out
    (lx, ly), (rx, ry) = (float(v) for v in feet[0]), (float(v) for v in feet[1])
    centre = ((lx, ly), (rx, ry))
    corners: list[tuple[float, float]] = []  # left's four, then right's, each counter-clockwise
    for (fx, fy), psi in zip(centre, (float(yaw[0]), float(yaw[1])), strict=True):
        c, s = math.cos(psi), math.sin(psi)
        for i, j in _BOX_CORNERS:
            u, v = box[0][i], box[1][j]
            corners.append((fx + c * u - s * v, fy + s * u + c * v))
    ring = _hull_ring(corners)
    for r, (i, j) in enumerate(zip(ring, ring[1:] + ring[:1], strict=True)):
        dx, dy = corners[j][0] - corners[i][0], corners[j][1] - corners[i][1]
        length = math.hypot(dx, dy)
        nx, ny = dy / length, -dx / length  # outward: the ring turns left
        side_i, side_j = i // 4, j // 4
        (ix, iy), (jx, jy) = centre[side_i], centre[side_j]
        out[NX, r], out[NY, r] = nx, ny
        out[W_LEFT + side_i, r] += 0.5
        out[W_LEFT + side_j, r] += 0.5
        out[BOUND, r] = 0.5 * (
            nx * (corners[i][0] - ix)
            + ny * (corners[i][1] - iy)
            + nx * (corners[j][0] - jx)
            + ny * (corners[j][1] - jy)
        )
        out[ON, r] = 1.0
    return out


class RegionCache:
    """:func:`support_rows` kept by its arguments (a walk's supports repeat for many ticks).

    Args:
        box: ``((x_min, x_max), (y_min, y_max))`` the sole box in its foot's frame [m].
        size: Entries kept (the cache is emptied when full).
    """

    def __init__(self, box: tuple[tuple[float, float], tuple[float, float]], size: int = 64) -> None:
        self.box, self.size = box, size
        self._rows: dict[bytes, Array] = {}

    def rows(self, support: Support, feet: Array, yaw: Array) -> Array:
        """:func:`support_rows` of ``support``, ``feet`` ``(2, 2)`` [m], ``yaw`` ``(2,)`` [rad].

        The returned array is read-only (shared by later calls with the same arguments).
        """
        feet = np.ascontiguousarray(feet, dtype=float)
        yaw = np.ascontiguousarray(yaw, dtype=float)
        key = support.value.encode() + feet.tobytes() + yaw.tobytes()
        out = self._rows.get(key)
        if out is None:
            if len(self._rows) >= self.size:
                self._rows.clear()
            out = self._rows[key] = support_rows(support, feet, yaw, self.box)
            out.setflags(write=False)
        return out
