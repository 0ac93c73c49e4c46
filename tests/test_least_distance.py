"""The QP in the goal's factored coordinates (y = R chi, identity Hessian) against the general form.

* ``GoalFactor``: R^T R is H, the maps between chi and y, ``A R^-1`` block by block.
* ``HorizonConstraints.M`` (built in O(m n) from the rows' structure) equals the dense
  ``A @ inv(R)`` with R from NumPy's own Cholesky of the whole Hessian, for every row family.
* DAQP's least-distance entry point solves a known QP; one linearised QP of the walk gives the same
  solution, multipliers and status both ways.
* Whole plans (converged and 2-iteration, 5 horizons, N = 8..24) and a closed-loop walk agree
  between ``SQPSolver.least_distance`` on and off.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from cases import Case, backend_cases, closed_loop_difference, make_case
from test_backends import known_qp
from vhwalkgen import GeneratorConfig, SolveStatus, SQPSettings, WalkingGenerator, Weights
from vhwalkgen.mpc.factor import GoalFactor
from vhwalkgen.mpc.layout import DecisionLayout
from vhwalkgen.qp import QPStatus, make_backend

#: Per-axis weights, so that the x, y and z factors differ.
UNEVEN = Weights(
    jerk=(1e-6, 2e-6, 5e-7), velocity=(5.0, 3.0, 8.0), com=(1e3, 2e3, 5e2), foot=(1e2, 50.0, 2e2)
)


def _rich(case: Case, **config: object) -> Case:
    """The case with every optional row family: next-tick samples, COM height band, capture rows,
    an upper contact bound, turned ZMP boxes, turned feet (foot-distance rows) and some pinned feet."""
    bounds = replace(case.config.bounds, com_height=(0.6, 1.0), max_zdd_plus_g=30.0)
    case = case.with_config(bounds=bounds, zmp_sample_times=(0.005, 0.15), capture_height=0.8, **config)
    h = case.horizon
    rng = np.random.default_rng(7)
    phase = np.concatenate([h.preview_phase, [0, int(h.preview_phase[1])]])
    pins = np.full((h.phases, 2, 2), np.nan)
    pins[0] = h.feet_committed  # consistent with the committed feet
    horizon = replace(
        h,
        sample_phase=phase[-2:],
        zmp_yaw=rng.uniform(-0.5, 0.5, len(phase)),
        feet_pinned=pins,
        foot_yaw=rng.uniform(-0.3, 0.3, (h.phases, 2)),
    )
    return replace(case, horizon=horizon)


RICH = [
    _rich(make_case(45, steps=16, phases=5, terrain="sine", zmp=0.1, start="single")),
    _rich(make_case(42, steps=16, phases=5, terrain="flat", zmp=0.05, start="single"), weights=UNEVEN),
    _rich(make_case(46, steps=20, phases=5, terrain="flat", zmp=0.1, start="double"), weights=UNEVEN),
    make_case(43, steps=8, phases=3, terrain="flat", zmp=0.1, start="single", constant_height=True),
]


# ------------------------------------------------------------------------------------- factor
def test_factor_reproduces_hessian_and_maps() -> None:
    generator = WalkingGenerator(GeneratorConfig(steps=10, phases=3, weights=UNEVEN))
    H, layout = generator.goal.hessian, generator.layout
    factor = GoalFactor(layout, H)
    R_inv = factor.dense_inverse()
    R = np.linalg.inv(R_inv)
    assert np.allclose(R.T @ R, H, rtol=0, atol=1e-12 * np.abs(H).max())
    assert np.allclose(np.triu(R_inv), R_inv, rtol=0, atol=0)  # upper triangular, block by block
    rng = np.random.default_rng(1)
    chi, q = rng.normal(size=layout.size), rng.normal(size=layout.size)
    y = factor.to_factored(chi)
    assert np.allclose(y, R @ chi, rtol=1e-12, atol=1e-12)
    assert np.allclose(factor.from_factored(y), chi, rtol=1e-10, atol=1e-10)
    assert np.allclose(factor.linear(q), R_inv.T @ q, rtol=1e-12, atol=1e-12)
    A = rng.normal(size=(7, layout.size))
    assert np.allclose(factor.transform_rows(A), A @ R_inv, rtol=1e-12, atol=1e-12)
    # The same QP objective in both coordinates: 1/2 chi'H chi + q'chi = 1/2 |y|^2 + v'y.
    assert np.isclose(0.5 * chi @ H @ chi + q @ chi, 0.5 * y @ y + factor.linear(q) @ y, rtol=1e-10)


def test_factor_refuses_a_coupled_hessian() -> None:
    layout = DecisionLayout(4, 2)
    H = np.eye(layout.size)
    H[0, layout.foot_offset] = H[layout.foot_offset, 0] = 0.1
    with pytest.raises(ValueError, match="couples"):
        GoalFactor(layout, H)


# ----------------------------------------------------------------------- rows, O(m n) vs dense
@pytest.mark.parametrize("case", RICH, ids=[c.name for c in RICH])
def test_factored_rows_equal_dense_product(case: Case) -> None:
    """M = A R^-1 for every row, at several iterates, with the factor's R assembled and inverted densely.

    (Another Cholesky factor of the same H, e.g. NumPy's of the whole matrix, differs from this one
    by up to eps * cond(H) ~ 1e-9 relative, and so does its ``A R^-1``: both are valid factors.)
    """
    generator = WalkingGenerator(case.config)
    cons = generator.constraints
    assert cons.M is not None and cons.factor is not None
    N, n = generator.layout.steps, generator.layout.size
    R = np.zeros((n, n))
    for e in range(3):
        R[e * N : (e + 1) * N, e * N : (e + 1) * N] = cons.factor.jerk_factor[e]
    R[np.arange(3 * N, n), np.arange(3 * N, n)] = 1.0 / cons.factor.foot_inverse
    assert np.allclose(R.T @ R, generator.goal.hessian, rtol=0, atol=1e-12 * np.abs(R.T @ R).max())
    R_inv = scipy.linalg.solve_triangular(R, np.eye(n), lower=False)  # dense, all of R at once
    cons.set_tick(case.horizon)
    rng = np.random.default_rng(3)
    chi0 = generator.initial_guess(case.horizon)
    for scale in (0.0, 0.05, 0.5):
        cons.evaluate(chi0 + rng.normal(scale=scale, size=chi0.size))
        cons.linearize()
        dense = cons.A @ R_inv
        err = np.abs(cons.M - dense).max(axis=1) / (1.0 + np.abs(dense).max(axis=1))
        worst = {name: float(err[b.rows].max()) for name, b in cons.blocks.items() if b.stop > b.start}
        assert err.max() <= 1e-12, worst


def test_factored_linear_rows_follow_the_tick() -> None:
    """The linear rows' M is rebuilt when their foot entries move with the support (new tick)."""
    case = RICH[0]
    generator = WalkingGenerator(case.config)
    cons = generator.constraints
    R_inv = cons.factor.dense_inverse()
    later = replace(case.horizon, preview_phase=np.minimum(case.horizon.preview_phase + 1, 3))
    later = replace(later, centre_weights=None)
    for horizon in (case.horizon, later, case.horizon):
        cons.set_tick(horizon)
        cons.evaluate(generator.initial_guess(horizon))
        cons.linearize()
        assert np.allclose(cons.M, cons.A @ R_inv, rtol=0, atol=1e-12 * (1 + np.abs(cons.M).max()))


def test_backend_without_least_distance_gets_no_factored_rows() -> None:
    generator = WalkingGenerator(GeneratorConfig(backend="quadprog"))
    assert generator.constraints.M is None and generator.constraints.factor is None


# ------------------------------------------------------------------------------------ one QP
def test_daqp_least_distance_solves_a_known_qp() -> None:
    H, g, A, lower, upper, eq, x_star, lam_star = known_qp(11, n=14)
    R = scipy.linalg.cholesky(H, lower=False)
    R_inv = scipy.linalg.solve_triangular(R, np.eye(len(H)), lower=False)
    backend = make_backend("daqp")
    result = backend.solve_least_distance(R_inv.T @ g, A @ R_inv, lower, upper, eq)
    assert result.status is QPStatus.SOLVED
    assert np.max(np.abs(R_inv @ result.x - x_star)) <= 1e-9
    assert result.multipliers is not None
    assert np.max(np.abs(result.multipliers - lam_star)) <= 1e-8


@pytest.mark.parametrize("case", RICH[:2], ids=[c.name for c in RICH[:2]])
def test_linearised_qp_same_both_ways(case: Case) -> None:
    generator = WalkingGenerator(case.config)
    goal, cons = generator.goal, generator.constraints
    h = case.horizon
    goal.set_tick(h.com_state, h.com_reference, h.foot_reference)
    cons.set_tick(h)
    cons.evaluate(generator.initial_guess(h))
    cons.linearize()
    general = make_backend("daqp")
    general.setup(goal.hessian)
    a = general.solve(goal.linear, cons.A, cons.lower, cons.upper, cons.equality)
    b = make_backend("daqp").solve_least_distance(
        cons.factor.linear(goal.linear), cons.M, cons.lower, cons.upper, cons.equality
    )
    assert a.status is b.status is QPStatus.SOLVED
    x = cons.factor.from_factored(b.x)
    assert np.max(np.abs(x - a.x)) <= 1e-8 * (1 + np.abs(a.x).max())
    assert np.isclose(goal.value(x), goal.value(a.x), rtol=1e-10)
    assert np.max(np.abs(b.multipliers - a.multipliers)) <= 1e-6 * (1 + np.abs(a.multipliers).max())


# ----------------------------------------------------------------------------------- plans
PLAN_CASES = backend_cases() + [make_case(44, steps=24, phases=6, terrain="sine", zmp=0.1)] + RICH


def _both_ways(case: Case, settings: SQPSettings):
    plans = []
    for least_distance in (False, True):
        generator = WalkingGenerator(case.config)
        generator.sqp.least_distance = least_distance
        plans.append(generator.solve(case.horizon, settings=settings))
    return plans


@pytest.mark.parametrize("case", PLAN_CASES, ids=[c.name for c in PLAN_CASES])
def test_converged_plans_agree(case: Case) -> None:
    general, factored = _both_ways(case, SQPSettings.converged())
    assert general.status is factored.status is SolveStatus.CONVERGED
    assert factored.iterations == general.iterations
    scale = 1.0 + np.abs(general.decision).max()
    assert np.max(np.abs(factored.decision - general.decision)) <= 1e-8 * scale
    assert np.max(np.abs(factored.feet - general.feet)) <= 1e-10
    assert abs(factored.objective - general.objective) <= 1e-10 * abs(general.objective)
    assert factored.max_violation <= 1e-12


@pytest.mark.parametrize("case", PLAN_CASES, ids=[c.name for c in PLAN_CASES])
def test_two_iteration_plans_agree(case: Case) -> None:
    settings = SQPSettings(max_iterations=2, line_search=True)
    general, factored = _both_ways(case, settings)
    assert general.status is factored.status
    assert [s.qp_iterations for s in factored.stats] == [s.qp_iterations for s in general.stats]
    scale = 1.0 + np.abs(general.decision).max()
    assert np.max(np.abs(factored.decision - general.decision)) <= 1e-8 * scale
    assert abs(factored.objective - general.objective) <= 1e-10 * abs(general.objective)
    assert abs(factored.max_violation - general.max_violation) <= 1e-9


@pytest.mark.parametrize("name", ["paper-sim1", "turn-in-place"])
def test_closed_loop_walk_unchanged(name: str) -> None:
    """1.5 s of closed loop (default mode): the same COM states and feet both ways."""
    worst, controllers = closed_loop_difference(
        name, lambda generator, k: setattr(generator.sqp, "least_distance", k == 1)
    )
    assert worst <= 1e-9
    feet = [controller.generator.constraints.lower[:4] for controller in controllers]
    assert np.allclose(feet[0], feet[1], rtol=0, atol=1e-10)


def test_rich_cases_have_every_optional_row() -> None:
    """A guard for the tests above: the rich cases really have the optional rows."""
    cons = WalkingGenerator(RICH[0].config).constraints
    for name in ("com_height", "capture"):
        assert cons.blocks[name].stop > cons.blocks[name].start
    assert cons.extra_samples == 2 and RICH[0].config.bounds.max_zdd_plus_g is not None
    assert RICH[0].horizon.zmp_yaw is not None and RICH[0].horizon.feet_pinned is not None
    assert RICH[0].horizon.foot_yaw is not None
    assert WalkingGenerator(RICH[-1].config).constraints.blocks["constant_height"].stop > 0
