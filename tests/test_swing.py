"""The swing foot's profile: its apex against a per-sample reference, the sole's clearance along
the path, and a swing that starts and ends at rest."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vhwalkgen.footsteps.swing import SwingProfile, min_jerk, sole_rotation, swing_blend
from vhwalkgen.scenario import load_scenario

TALOS_SOLE = ((-0.094, -0.062), (0.110, -0.062), (0.110, 0.062), (-0.094, 0.062))


def reference_apex(profile: SwingProfile, terrain, p0, p1, yaw0: float, yaw1: float) -> float:
    """The apex one progress value at a time: the least apex each sample needs, the largest kept."""
    z0, z1 = float(p0[2]), float(p1[2])
    apex = max(z0, z1) + profile.height
    n0, n1 = profile.normal(terrain, p0[0], p0[1]), profile.normal(terrain, p1[0], p1[1])
    lo, hi = np.min(profile.sole, axis=0), np.max(profile.sole, axis=0)
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 5), np.linspace(lo[1], hi[1], 3))
    points = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    move = 1.0 - profile.lift - profile.lower
    turn = (yaw1 - yaw0 + math.pi) % (2 * math.pi) - math.pi
    for s in np.linspace(profile.lift, profile.lift + move, profile.samples + 2)[1:-1]:
        h = swing_blend(float(s), profile.lift, profile.lower)
        xy = p0[:2] + h * (p1[:2] - p0[:2])
        R = sole_rotation((1 - h) * n0 + h * n1, yaw0 + h * turn)
        world = points @ R.T
        ground = terrain.height(xy[0] + world[:, 0], xy[1] + world[:, 1])
        need = float(np.max(ground + profile.clearance - world[:, 2]))
        base, phi = (z0, min_jerk(2 * s)[0]) if s <= 0.5 else (z1, min_jerk(2 - 2 * s)[0])
        if phi > 1e-9:
            apex = max(apex, base + (need - base) / phi)
    return apex


def _swings(terrain, count: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        p0 = np.array([rng.uniform(0.0, 3.0), rng.uniform(-0.2, 0.2), 0.0])
        p1 = p0 + np.array([rng.uniform(-0.1, 0.4), rng.uniform(-0.1, 0.1), 0.0])
        for p in (p0, p1):
            p[2] = float(terrain.height(p[:1], p[1:2])[0])
        yield p0, p1, float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))


@pytest.mark.parametrize("scenario", ["paper-sim1", "stairs", "heightmap", "flat"])
@pytest.mark.parametrize("tilt", [True, False])
def test_apex_equals_the_per_sample_reference(scenario: str, tilt: bool) -> None:
    terrain = load_scenario(scenario).generator.terrain
    profile = SwingProfile(tilt=tilt, sole=TALOS_SOLE)
    raised = 0
    for p0, p1, yaw0, yaw1 in _swings(terrain, 60, seed=len(scenario) + 7 * tilt):
        apex = profile.apex(terrain, p0, p1, yaw0, yaw1)
        assert apex == pytest.approx(reference_apex(profile, terrain, p0, p1, yaw0, yaw1), abs=1e-12)
        raised += apex > max(p0[2], p1[2]) + profile.height + 1e-9
    if scenario == "flat":
        assert raised == 0
    elif scenario == "stairs" or not tilt:  # stair edges and flat soles on slopes raise apexes
        assert raised > 0


def test_the_whole_sole_clears_the_stairs_at_every_sample() -> None:
    terrain = load_scenario("stairs").generator.terrain
    profile = SwingProfile(tilt=False, sole=TALOS_SOLE)
    lo, hi = np.min(TALOS_SOLE, axis=0), np.max(TALOS_SOLE, axis=0)
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 5), np.linspace(lo[1], hi[1], 3))
    for p0, p1, yaw0, _ in _swings(terrain, 40, seed=3):
        apex = profile.apex(terrain, p0, p1, yaw0, yaw0)
        move = 1 - profile.lift - profile.lower
        for s in np.linspace(profile.lift, profile.lift + move, profile.samples + 2)[1:-1]:
            origin = profile.position(p0, p1, apex, float(s))
            c, w = math.cos(yaw0), math.sin(yaw0)
            x = origin[0] + c * gx.ravel() - w * gy.ravel()
            y = origin[1] + w * gx.ravel() + c * gy.ravel()
            assert np.min(origin[2] - terrain.height(x, y)) >= profile.clearance - 1e-9


def test_the_swing_starts_and_ends_at_rest() -> None:
    profile = SwingProfile()
    p0, p1 = np.array([0.0, 0.1, 0.0]), np.array([0.3, 0.12, 0.05])
    apex = 0.12
    e = 1e-4
    for s in (0.0, 1.0 - 2 * e):
        a, b, c = (profile.position(p0, p1, apex, s + k * e) for k in (0, 1, 2))
        velocity = (b - a) / e  # per unit of progress
        assert np.max(np.abs(velocity)) < 1e-5
        assert np.max(np.abs((c - 2 * b + a) / e**2)) < 0.05  # acceleration near zero as well
    assert np.allclose(profile.position(p0, p1, apex, 0.0), p0)
    assert np.allclose(profile.position(p0, p1, apex, 1.0), p1)
    assert profile.position(p0, p1, apex, 0.5)[2] == pytest.approx(apex)


def test_sole_rotation_is_a_rotation_with_the_normal_as_z_and_the_heading_as_x() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        normal = rng.normal(size=3)
        normal[2] = abs(normal[2]) + 0.2
        yaw = float(rng.uniform(-4.0, 4.0))
        R = sole_rotation(normal, yaw)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(R[:, 2], normal / np.linalg.norm(normal), atol=1e-12)
        heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        # x is the heading made orthogonal to the normal: in the plane of heading and normal, forwards
        expected = heading - (heading @ R[:, 2]) * R[:, 2]
        np.testing.assert_allclose(R[:, 0], expected / np.linalg.norm(expected), atol=1e-12)
