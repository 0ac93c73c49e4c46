"""The support polygon of the whole-body check (``vhwalkgen.wholebody.support``), against SciPy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from vhwalkgen.wholebody.support import convex_hull, outside_distance, polygon_excursion


def test_hull_is_scipys_and_counter_clockwise():
    rng = np.random.default_rng(3)
    for _ in range(50):
        points = rng.normal(size=(rng.integers(3, 20), 2))
        hull = convex_hull(points)
        reference = points[ConvexHull(points).vertices]
        assert {tuple(p) for p in hull} == {tuple(p) for p in reference}
        edge = np.roll(hull, -1, axis=0) - hull
        area = 0.5 * np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1])
        assert area > 0 and np.all(
            edge[:, 0] * np.roll(edge, -1, axis=0)[:, 1] - edge[:, 1] * np.roll(edge, -1, axis=0)[:, 0] > 0
        )


def test_outside_distance_by_brute_force():
    rng = np.random.default_rng(4)
    points = rng.uniform(-1, 1, size=(12, 2))
    hull = convex_hull(points)
    dense = np.concatenate(  # the boundary, sampled finely
        [
            a + np.linspace(0, 1, 2001)[:, None] * (b - a)
            for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True)
        ]
    )
    equations = ConvexHull(points).equations
    for p in rng.uniform(-2, 2, size=(200, 2)):
        inside = np.all(equations[:, :2] @ p + equations[:, 2] <= 0)
        d = outside_distance(p, hull)
        if inside:
            assert d == 0.0
        else:
            assert d == pytest.approx(np.linalg.norm(dense - p, axis=1).min(), abs=2e-3)


def test_polygon_excursion_uses_the_supporting_soles():
    sole = np.array([[-0.1, -0.05, 0.0], [0.1, -0.05, 0.0], [0.1, 0.05, 0.0], [-0.1, 0.05, 0.0]])
    corners = np.stack([sole + [0.0, 0.1, 0.0], sole + [0.0, -0.1, 0.0]])[None].repeat(
        3, axis=0
    )  # (3, 2, 4, 3)
    contact = np.array([[True, True], [True, False], [False, True]])
    point = np.array([[0.0, 0.0]] * 3)  # between the feet: inside the hull of both, out of either
    out = polygon_excursion(point, corners, contact)
    np.testing.assert_allclose(out, [0.0, 0.05, 0.05])
    assert polygon_excursion(point[:1], corners[:1], np.array([[False, False]]))[0] == np.inf
