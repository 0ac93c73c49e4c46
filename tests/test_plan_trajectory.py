"""A plan's COM trajectory and ZMP (computed on first use) against jerks integrated step by step here."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from cases import make_case
from vhwalkgen import WalkingGenerator


def _integrate(state: np.ndarray, jerk: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Position, velocity, acceleration ``(N, 3)`` after each step of piecewise-constant jerk."""
    p, v, a = (state[:, k].astype(float).copy() for k in range(3))
    out = []
    for u in jerk:
        p = p + v * dt + a * dt**2 / 2 + u * dt**3 / 6
        v = v + a * dt + u * dt**2 / 2
        a = a + u * dt
        out.append((p, v, a))
    return tuple(np.array([row[k] for row in out]) for k in range(3))


def test_plan_trajectory_and_zmp_follow_from_its_jerks() -> None:
    for seed, terrain in ((3, "sine"), (8, "flat")):
        case = make_case(seed, steps=16, phases=4, terrain=terrain, zmp=0.1, start="single")
        plan = WalkingGenerator(case.config).solve(case.horizon)
        assert plan.status.ok
        position, velocity, acceleration = _integrate(case.horizon.com_state, plan.jerk, case.config.dt)
        for got, expected in (
            (plan.com_position, position),
            (plan.com_velocity, velocity),
            (plan.com_acceleration, acceleration),
        ):
            assert got.shape == expected.shape == (16, 3)
            assert np.max(np.abs(got - expected)) <= 1e-12 * (1.0 + np.abs(expected).max())
        # eq. 2, with the support centre's height at each step
        lever = (position[:, 2] - plan.support_centre[:, 2]) / (acceleration[:, 2] + case.config.gravity)
        zmp = position[:, :2] - lever[:, None] * acceleration[:, :2]
        assert np.max(np.abs(plan.zmp - zmp)) <= 1e-12
        # the state it starts from is the horizon's, and a replaced plan recomputes the same
        np.testing.assert_array_equal(plan.com_state, case.horizon.com_state)
        again = replace(plan, status=plan.status)
        np.testing.assert_array_equal(again.com_position, plan.com_position)
        np.testing.assert_array_equal(again.zmp, plan.zmp)


def test_support_centre_from_the_decision_and_horizon_alone():
    """The plan's support centre, computed from its feet and its horizon's weights, is the one its
    constraint rows were evaluated with (turned boxes, moving weights and extra samples included)."""
    from test_least_distance import RICH

    for case in RICH:
        generator = WalkingGenerator(case.config)
        plan = generator.solve(case.horizon)
        cons = generator.constraints
        cons.evaluate(plan.decision)
        N = case.config.steps
        np.testing.assert_allclose(plan.support_centre, cons.centre[:, :N].T, rtol=0, atol=1e-15)
        assert plan.support_centre.shape == (N, 3)
