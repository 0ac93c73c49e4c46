"""ZMP boxes turned by a yaw (a box in the support foot's frame): values, gradients, solutions."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from cases import make_case
from vhwalkgen import SQPSettings, WalkingGenerator

G = 9.81


def yawed(case, yaw):
    return replace(case.horizon, zmp_yaw=np.asarray(yaw, dtype=float))


def constraint_set(case, horizon, chi):
    generator = WalkingGenerator(case.config)
    generator.goal.set_tick(horizon.com_state, horizon.com_reference, horizon.foot_reference)
    cons = generator.constraints
    cons.set_tick(horizon)
    cons.evaluate(chi)
    cons.linearize()
    return generator, cons


def test_rotated_rows_match_central_differences():
    rng = np.random.default_rng(4)
    case = make_case(11, steps=10, phases=4, terrain="sine")
    horizon = yawed(case, rng.uniform(-np.pi, np.pi, case.config.steps))
    generator = WalkingGenerator(case.config)
    chi = generator.initial_guess(horizon) + rng.normal(scale=0.05, size=generator.layout.size)
    _, cons = constraint_set(case, horizon, chi)
    rows = cons.blocks["zmp"]
    J = cons.A[rows.start : rows.stop]
    h = 1e-6
    fd = np.empty_like(J)
    for k in range(chi.size):
        step = np.zeros_like(chi)
        step[k] = h
        up = cons.nonlinear_values(chi + step)[: rows.stop - rows.start]
        down = cons.nonlinear_values(chi - step)[: rows.stop - rows.start]
        fd[:, k] = (up - down) / (2 * h)
    assert np.max(np.abs(J - fd)) <= 1e-5 * (1 + np.max(np.abs(J)))
    # The linearised bounds: J chi_k - g(chi_k).
    g = cons.nonlinear_values(chi)[: rows.stop - rows.start]
    assert np.allclose(cons.upper[rows.start : rows.stop], J @ chi - g, rtol=1e-10, atol=1e-10)


def test_rotated_values_are_the_zmp_offset_in_the_box_frame():
    """g = (R(yaw)^T (zmp - centre))_axis (z'' + g) - bound (z'' + g), from eq. 2 computed here."""
    rng = np.random.default_rng(5)
    case = make_case(12, steps=8, phases=4)
    yaw = rng.uniform(-1.0, 1.0, case.config.steps)
    horizon = yawed(case, yaw)
    generator = WalkingGenerator(case.config)
    chi = generator.initial_guess(horizon) + rng.normal(scale=0.05, size=generator.layout.size)
    _, cons = constraint_set(case, horizon, chi)
    position, acceleration, centre = cons.position, cons.acceleration, cons.centre
    b = acceleration[2] + G
    zmp = position[:2] - (position[2] - centre[2]) / b * acceleration[:2]
    offset = zmp - centre[:2]
    in_box = np.stack(
        [
            np.cos(yaw) * offset[0] + np.sin(yaw) * offset[1],
            -np.sin(yaw) * offset[0] + np.cos(yaw) * offset[1],
        ]
    )
    values = cons.nonlinear_values(chi)[: 4 * case.config.steps].reshape(2, 2, -1)
    high = np.array([case.config.bounds.zmp_x[1], case.config.bounds.zmp_y[1]])[:, None]
    assert np.allclose(values[:, 0], (in_box - high) * b, atol=1e-10)


def test_a_square_box_turned_a_quarter_turn_is_the_same_box():
    case = make_case(3)
    config = replace(case.config, sqp=SQPSettings.converged())
    plain = WalkingGenerator(config).solve(case.horizon)
    turned = WalkingGenerator(config).solve(yawed(case, np.full(config.steps, np.pi / 2)))
    assert plain.status.value == turned.status.value == "converged"
    assert np.allclose(plain.decision, turned.decision, atol=1e-7)


def test_converged_plan_keeps_the_zmp_in_the_turned_box():
    case = make_case(3)
    yaw = np.full(case.config.steps, np.pi / 4)
    plan = WalkingGenerator(replace(case.config, sqp=SQPSettings.converged())).solve(yawed(case, yaw))
    assert plan.status.value == "converged"
    offset = plan.zmp - plan.support_centre[:, :2]
    along = np.cos(yaw) * offset[:, 0] + np.sin(yaw) * offset[:, 1]
    across = -np.sin(yaw) * offset[:, 0] + np.cos(yaw) * offset[:, 1]
    assert np.max(np.abs(along)) <= 0.1 + 1e-8 and np.max(np.abs(across)) <= 0.1 + 1e-8
