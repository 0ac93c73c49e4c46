"""Eliminating the foot equalities (``mpc/elimination.py``) against DAQP on the full least-distance QP.

* The reduced QP's solution, mapped back, is the full QP's; so are the multipliers of every row,
  the eliminated ones recovered from stationarity (KKT residual of the full QP checked directly).
* Q has orthonormal columns and the eliminated equalities hold exactly for any reduced point.
* Cases: the sine terrain (slope in x), a 2D sine (slopes in x and y: the x and y columns of a
  foothold are orthogonalised), a pin inside a run (phases 1-4 of the left foot, pinned in 2),
  pins on one axis only, and a redundant pin (on the committed run: no reduction, the full QP).
* Closed loop: 1.5 s of paper-sim1 with and without the reduction, the same states; the row
  patterns of a walk analysed once each (cached), and a cached pattern whose constant row turns.
* DAQP's model per row pattern (the reduced QPs change pattern at each phase): reused when a
  pattern comes back, with the solutions of a fresh model.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cases import Case, closed_loop_difference, make_case
from vhwalkgen import WalkingGenerator
from vhwalkgen.mpc.elimination import FootElimination
from vhwalkgen.qp import QPStatus, make_backend
from vhwalkgen.terrain import Sine2DTerrain


def _pinned(case: Case, phase: int, side: int, axes: tuple[int, ...]) -> Case:
    """``case`` with the foot ``side`` of ``phase`` pinned (on ``axes``) a little off its reference."""
    h = case.horizon
    pins = np.full((h.phases, 2, 2), np.nan)
    for axis in axes:
        pins[phase, side, axis] = h.foot_reference[phase, side, axis] + 0.01
    return replace(case, horizon=replace(h, feet_pinned=pins))


SINE = make_case(45, steps=16, phases=5, terrain="sine", zmp=0.1, start="single")
CASES = [
    SINE,
    make_case(46, steps=20, phases=5, terrain="flat", zmp=0.1, start="double"),
    make_case(47, steps=16, phases=4, terrain="sine", zmp=0.05, start="double").with_config(
        terrain=Sine2DTerrain()
    ),
    _pinned(SINE, 2, 0, (0, 1)),
    _pinned(SINE, 3, 1, (0,)),
    _pinned(SINE, 3, 0, (1,)),
]
IDS = ["sine", "flat-double", "sine2d", "pin-both", "pin-x", "pin-y"]


def _linearised(case: Case, seed: int) -> tuple[WalkingGenerator, np.ndarray]:
    """The case's QP linearised at a perturbed initial guess; returns the generator and ``v``."""
    generator = WalkingGenerator(case.config)
    goal, cons = generator.goal, generator.constraints
    h = case.horizon
    goal.set_tick(h.com_state, h.com_reference, h.foot_reference)
    cons.set_tick(h)
    chi = generator.initial_guess(h)
    layout = generator.layout
    rng = np.random.default_rng(seed)
    chi[layout.foot_offset :] += rng.normal(scale=0.02, size=chi.size - layout.foot_offset)
    cons.evaluate(chi)
    cons.linearize()
    return generator, cons.factor.linear(goal.linear)


@pytest.mark.parametrize("case", CASES, ids=IDS)
@pytest.mark.parametrize("seed", [0, 1])
def test_reduced_qp_gives_the_full_solution_and_multipliers(case: Case, seed: int) -> None:
    generator, v = _linearised(case, seed)
    cons = generator.constraints
    full = make_backend("daqp").solve_least_distance(v, cons.M, cons.lower, cons.upper, cons.equality)
    assert full.status is QPStatus.SOLVED
    elimination = FootElimination(cons)
    reduced = elimination.reduce(v)
    assert reduced is not None
    m, n = cons.M.shape
    assert reduced.M.shape[1] < n - 20 and reduced.M.shape[0] < m  # really smaller
    result = make_backend("daqp").solve_least_distance(*reduced)
    assert result.status is QPStatus.SOLVED
    back = elimination.expand(result)
    # The decision vector the SQP steps to, mapped back in the same loop: chi = R^-1 y.
    decision = elimination.expand_to_decision(result)
    chi = cons.factor.from_factored(back.x)
    assert np.max(np.abs(decision.x - chi)) <= 1e-14 * (1.0 + np.abs(chi).max())
    assert np.array_equal(decision.multipliers, back.multipliers) and decision.status is back.status
    scale = 1.0 + np.abs(full.x).max()
    assert np.max(np.abs(back.x - full.x)) <= 1e-9 * scale
    lam_scale = 1.0 + np.abs(full.multipliers).max()
    assert np.max(np.abs(back.multipliers - full.multipliers)) <= 1e-7 * lam_scale
    # The full QP's KKT conditions at the expanded point, checked directly.
    stationarity = back.x + v + cons.M.T @ back.multipliers
    assert np.max(np.abs(stationarity)) <= 1e-9 * (scale + lam_scale)
    rows = cons.M @ back.x
    assert np.all(rows >= cons.lower - 1e-9) and np.all(rows <= cons.upper + 1e-9)
    assert np.max(np.abs(rows[cons.equality] - cons.lower[cons.equality])) <= 1e-10


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_reduction_basis_is_orthonormal_and_keeps_the_equalities(case: Case) -> None:
    generator, v = _linearised(case, 3)
    cons = generator.constraints
    elimination = FootElimination(cons)
    reduced = elimination.reduce(v)
    assert reduced is not None
    structure = elimination._structure
    columns = reduced.M.shape[1] - 3 * generator.layout.steps
    Q = structure.Q[:, :columns]
    assert np.allclose(Q.T @ Q, np.eye(columns), rtol=0, atol=1e-12)
    # Any reduced point maps to a y on the eliminated equality rows (and the objective's split holds).
    rng = np.random.default_rng(5)
    z = rng.normal(size=reduced.M.shape[1])
    y = elimination.expand(_fake_result(z, reduced.M.shape[0])).x
    kept = np.zeros(cons.M.shape[0], dtype=bool)
    kept[structure.kept] = True
    eliminated = cons.equality & ~kept
    assert eliminated.sum() >= 10
    rows = cons.M @ y
    assert np.max(np.abs(rows[eliminated] - cons.lower[eliminated])) <= 1e-10
    kept_lower, kept_upper = cons.lower[structure.kept], cons.upper[structure.kept]
    with np.errstate(invalid="ignore"):  # (rows without a lower bound take the upper one's shift)
        shift = np.where(np.isfinite(kept_lower), kept_lower - reduced.lower, kept_upper - reduced.upper)
    assert np.allclose(reduced.M @ z + shift, rows[structure.kept], rtol=0, atol=1e-10)
    full_objective = 0.5 * y @ y + v @ y
    reduced_objective = 0.5 * z @ z + reduced.v @ z
    y0 = np.concatenate([np.zeros(3 * generator.layout.steps), structure.y0])
    assert np.isclose(full_objective - reduced_objective, 0.5 * y0 @ y0 + v @ y0, rtol=1e-10, atol=1e-10)


def _fake_result(z: np.ndarray, rows: int):  # type: ignore[no-untyped-def]
    from vhwalkgen.qp.base import QPResult

    return QPResult(z, QPStatus.SOLVED, 0, np.zeros(rows))


def test_redundant_pin_is_not_reduced_and_the_plan_still_solves() -> None:
    """A pin on a committed foot repeats its equality: no reduction, the full QP, the same plan."""
    h = SINE.horizon
    pins = np.full((h.phases, 2, 2), np.nan)
    pins[0] = h.feet_committed
    case = replace(SINE, horizon=replace(h, feet_pinned=pins))
    generator, v = _linearised(case, 0)
    assert FootElimination(generator.constraints).reduce(v) is None
    plans = []
    for eliminate in (False, True):
        generator = WalkingGenerator(case.config)
        generator.sqp.eliminate_feet = eliminate
        plans.append(generator.solve(case.horizon))
    assert plans[0].status.ok and plans[1].status.ok
    assert np.array_equal(plans[0].decision, plans[1].decision)


def test_closed_loop_walk_unchanged_by_the_reduction() -> None:
    """1.5 s of paper-sim1 (default mode): the same COM states with and without the reduction."""
    worst, controllers = closed_loop_difference(
        "paper-sim1", lambda generator, k: setattr(generator.sqp, "eliminate_feet", k == 1)
    )
    assert worst <= 1e-9
    assert controllers[1].generator.sqp._elimination._structure is not None  # it was used


def test_rows_on_fixed_feet_are_checked_not_passed() -> None:
    """The foot distance of phase 0 (both feet committed) is a constant: not passed while it holds,
    and when the committed feet break it the full QP goes to the backend (which says infeasible)."""
    generator, v = _linearised(SINE, 0)
    cons = generator.constraints
    elimination = FootElimination(cons)
    assert elimination.reduce(v) is not None
    block = cons.blocks["foot_distance"]
    phase0 = [block.start, block.start + generator.layout.phases]  # x and y rows of phase 0
    assert set(phase0) <= set(elimination._structure.constant.tolist())
    assert not set(phase0) & set(elimination._structure.kept.tolist())
    gap = cons.M[phase0[1]] @ cons.factor.to_factored(generator.initial_guess(SINE.horizon))
    cons.lower[phase0[1]] = gap + 0.05  # the committed feet are now 5 cm too close
    assert elimination.reduce(v) is None
    full = make_backend("daqp").solve_least_distance(v, cons.M, cons.lower, cons.upper, cons.equality)
    assert full.status is QPStatus.INFEASIBLE


def test_a_row_that_turns_is_no_longer_taken_for_a_constant() -> None:
    """Both feet's x pinned in phases 3-4: their foot-distance x rows have no free coordinate while
    the feet are not turned (constants), but turned, the rows take the free y in (cos, sin): the
    cached pattern is the same, yet the reduction must see the change and still give the full QP."""
    h = SINE.horizon
    pins = np.full((h.phases, 2, 2), np.nan)
    pins[3, :, 0] = h.foot_reference[3, :, 0]  # left run 1-4 and right run 3-4: x fixed, y free
    case = replace(SINE, horizon=replace(h, feet_pinned=pins))
    generator, v = _linearised(case, 0)
    cons = generator.constraints
    elimination = FootElimination(cons)
    assert elimination.reduce(v) is not None
    block = cons.blocks["foot_distance"]
    x_rows = {block.start + 3, block.start + 4}  # phases 3 and 4
    assert x_rows <= set(elimination._structure.constant.tolist())
    turned = replace(case.horizon, foot_yaw=np.full((h.phases, 2), 0.2))
    generator.goal.set_tick(turned.com_state, turned.com_reference, turned.foot_reference)
    cons.set_tick(turned)
    cons.evaluate(generator.initial_guess(turned))
    cons.linearize()
    v = cons.factor.linear(generator.goal.linear)
    reduced = elimination.reduce(v)
    assert reduced is not None
    assert not x_rows & set(elimination._structure.constant.tolist())
    full = make_backend("daqp").solve_least_distance(v, cons.M, cons.lower, cons.upper, cons.equality)
    back = elimination.expand(make_backend("daqp").solve_least_distance(*reduced))
    assert full.status is back.status is QPStatus.SOLVED
    assert np.max(np.abs(back.x - full.x)) <= 1e-9 * (1.0 + np.abs(full.x).max())


def test_patterns_seen_before_come_from_the_cache() -> None:
    """A walk cycles through a few row patterns: each is analysed once."""
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.loop import closed_loop

    scenario = load_scenario("paper-sim1")
    controller, plant = closed_loop(scenario)
    analysed = []
    for i in range(1400):  # 7 s: several steps
        outcome = controller.tick(i * scenario.tick, plant.state)
        plant.advance(outcome.jerk)
        elimination = controller.generator.sqp._elimination
        if elimination is not None and (not analysed or analysed[-1] is not elimination._structure):
            analysed.append(elimination._structure)
    distinct = {id(s) for s in analysed}
    assert len(analysed) >= 10  # the pattern changed at every phase
    assert len(distinct) <= 6 < len(analysed)  # but only a few were ever built


def test_daqp_keeps_one_model_per_row_pattern_with_the_same_solutions() -> None:
    """Alternating between two row patterns (two support phases) reuses each pattern's DAQP model,
    warm-started from its own last solve, and solves as a fresh model does."""
    other = make_case(46, steps=16, phases=5, terrain="sine", zmp=0.1, start="double")
    problems = []
    for case, seed in ((SINE, 0), (other, 0), (SINE, 1), (other, 1), (SINE, 2)):
        generator, v = _linearised(case, seed)
        c = generator.constraints
        problems.append((v.copy(), c.M.copy(), c.lower.copy(), c.upper.copy(), c.equality.copy()))
    assert problems[0][2].tobytes() != problems[1][2].tobytes()  # really two patterns
    backend = make_backend("daqp")
    models = []
    for problem in problems:
        kept = backend.solve_least_distance(*problem)
        fresh = make_backend("daqp").solve_least_distance(*problem)
        assert kept.status is fresh.status is QPStatus.SOLVED
        assert np.max(np.abs(kept.x - fresh.x)) <= 1e-10 * (1.0 + np.abs(fresh.x).max())
        lam_scale = 1.0 + np.abs(fresh.multipliers).max()
        assert np.max(np.abs(kept.multipliers - fresh.multipliers)) <= 1e-7 * lam_scale
        models.append(backend._least_distance._active.model)
    assert models[0] is models[2] is models[4] and models[1] is models[3] and models[0] is not models[1]
