"""The real support polygon of a whole-body trajectory, and a point's distance out of it.

The support polygon at a tick is the convex hull, in the horizontal plane, of the sole
polygon corners of every supporting sole (one sole in single support, both in double
support), placed by forward kinematics. :func:`polygon_excursion` is the distance by which a
point (the multibody ZMP) lies outside it: 0 inside, else the Euclidean distance to the hull.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["convex_hull", "outside_distance", "polygon_excursion"]

Array = NDArray[np.float64]


def convex_hull(points: Array) -> Array:
    """``(H, 2)`` the convex hull of ``points`` ``(P, 2)``, counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(np.asarray(points, dtype=float), axis=0)  # (sorted by x, then y)
    if len(pts) < 3:
        return pts

    def cross(o: Array, a: Array, b: Array) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[Array] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list[Array] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def outside_distance(point: Array, hull: Array) -> float:
    """Distance [m] of ``point`` ``(2,)`` out of the convex polygon ``hull`` ``(H, 2)`` (CCW); 0 inside."""
    a = hull
    b = np.roll(hull, -1, axis=0)
    edge = b - a  # (H, 2)
    rel = point - a
    cross = edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0]
    if len(hull) >= 3 and np.all(cross >= 0.0):
        return 0.0
    length2 = np.maximum(np.einsum("ij,ij->i", edge, edge), 1e-300)
    s = np.clip(np.einsum("ij,ij->i", rel, edge) / length2, 0.0, 1.0)
    nearest = a + s[:, None] * edge
    return float(np.linalg.norm(point - nearest, axis=1).min())


def polygon_excursion(points: Array, corners: Array, contact: NDArray[np.bool_]) -> Array:
    """``(T,)`` distance [m] of ``points`` ``(T, 2)`` out of each tick's support polygon.

    Args:
        points: ``(T, 2)`` horizontal points [m] (the multibody ZMP).
        corners: ``(T, 2, K, 3)`` world corners of the left and right sole polygons [m].
        contact: ``(T, 2)`` whether each sole supports; a tick with neither has no polygon
            (its distance is ``inf``).
    """
    out = np.zeros(len(points))
    for i in range(len(points)):
        feet = corners[i, contact[i]]  # (S, K, 3)
        if len(feet) == 0:
            out[i] = np.inf
            continue
        out[i] = outside_distance(points[i], convex_hull(feet[..., :2].reshape(-1, 2)))
    return out
