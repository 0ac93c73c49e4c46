"""The per-leg reach rows (issue #14): Jacobian, switching, a converged solve, a Talos closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cases import make_case
from vhwalkgen import WalkingGenerator
from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.mpc.families import reach as reach_module
from vhwalkgen.mpc.families.reach import LegReach, Reach
from vhwalkgen.sqp.settings import SQPSettings

REACH = LegReach(((0.0, 0.09, -0.1), (0.0, -0.09, -0.1)), 0.3, 0.75)
STEP = np.finfo(float).eps ** (1.0 / 3.0)
CASES = [
    make_case(41, steps=16, phases=4, terrain="flat", zmp=0.1, start="single"),
    make_case(42, steps=12, phases=5, terrain="sine", zmp=0.1, start="double"),
]


def reach_family(cons) -> Reach:
    family = next(f for f in cons.families if f.name == "reach")
    assert isinstance(family, Reach)
    return family


def hip_distances(com, feet, phase, yaw, reach: LegReach) -> np.ndarray:
    """``(N, 2)`` hip-to-foot distance, computed here from the COM, the feet and the hips."""
    hips = np.array(reach.hips)
    out = np.empty((len(com), 2))
    for j in range(len(com)):
        c, s = np.cos(yaw[phase[j]]), np.sin(yaw[phase[j]])
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        for side in range(2):
            out[j, side] = np.linalg.norm(com[j] + turn @ hips[side] - feet[phase[j], side])
    return out


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
@pytest.mark.parametrize("seed", (1, 2))
def test_jacobian_rows_in_A_and_M_match_finite_differences(case, seed) -> None:
    generator = WalkingGenerator(case.with_config(reach=REACH, backend="daqp").config)
    cons = generator.constraints
    assert cons.M is not None and cons.factor is not None
    h = case.horizon
    if seed == 2:  # turned feet: the hips follow the mean yaw
        h = dataclasses.replace(h, foot_yaw=np.random.default_rng(seed).uniform(-0.5, 0.5, (h.phases, 2)))
    cons.set_tick(h)
    family, block = reach_family(cons), cons.blocks["reach"]
    rng = np.random.default_rng(seed)
    chi = generator.initial_guess(h) + rng.normal(0.0, 0.05, generator.layout.size)
    chi[: 3 * generator.layout.steps] = rng.normal(0.0, 2.0, 3 * generator.layout.steps)
    cons.evaluate(chi)
    cons.linearize()
    A, M = cons.A[block.rows], cons.M[block.rows]
    on = family.active.ravel()
    assert on.any() and not on.all()
    g = family.values(chi)
    np.testing.assert_allclose(g, family.g.ravel(), rtol=1e-12)
    # Central differences of g, column by column.
    fd = np.zeros_like(A)
    for i in range(len(chi)):
        step = STEP * max(1.0, abs(chi[i]))
        e = np.zeros_like(chi)
        e[i] = step
        fd[:, i] = (family.values(chi + e) - family.values(chi - e)) / (2 * step)
    scale = 1.0 + np.abs(fd).max()
    np.testing.assert_allclose(A[on], fd[on], atol=1e-7 * scale)
    assert not A[~on].any() and not M[~on].any()
    # M = A R^-1, against the dense product.
    dense = A @ cons.factor.dense_inverse()
    np.testing.assert_allclose(M, dense, atol=1e-10 * (1.0 + np.abs(dense).max()))
    # The shifted bounds: at chi itself the linear rows minus the bounds are g minus the limits.
    got = A @ chi
    np.testing.assert_allclose((got - cons.upper[block.rows])[on], g[on] - REACH.r_max**2, atol=1e-9)
    np.testing.assert_allclose((got - cons.lower[block.rows])[on], g[on] - REACH.r_min**2, atol=1e-9)
    # Re-linearised after a change of phases, the old foot entries are gone.
    cons.evaluate(chi)
    cons.linearize()
    np.testing.assert_array_equal(cons.A[block.rows], A)
    # The generator's own buffers have the types the kernels were compiled for: no tick compiles.
    kernels = reach_module._KERNELS.load()
    for name in ("tick_rows", "evaluate_rows", "linearize_rows", "factored_rows"):
        assert len(getattr(kernels, name).signatures) == 1, name


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_rows_of_swinging_feet_are_off(case) -> None:
    cons = WalkingGenerator(case.with_config(reach=REACH).config).constraints
    h = case.horizon
    cons.set_tick(h)
    block = cons.blocks["reach"]
    assert block.stop - block.start == 2 * h.steps
    contact = np.array([s.contact for s in h.support], dtype=bool)[h.preview_phase]  # (N, 2)
    np.testing.assert_array_equal(reach_family(cons).active, contact)
    cons.evaluate(cons.A[0] * 0.0 + 0.1)
    cons.linearize()
    lower, upper = cons.lower[block.rows], cons.upper[block.rows]
    off = ~contact.ravel()
    assert off.any()
    assert np.all(lower[off] == -np.inf) and np.all(upper[off] == np.inf)
    assert np.all(np.isfinite(lower[~off])) and np.all(np.isfinite(upper[~off]))
    assert not cons.equality[block.rows].any()


def test_without_reach_there_are_no_rows_and_no_report() -> None:
    case = CASES[0]
    plan = WalkingGenerator(case.config).solve(case.horizon)
    assert "reach" not in plan.violations
    block = WalkingGenerator(case.config).constraints.blocks["reach"]
    assert block.stop == block.start


def _out_of_reach(horizon):
    """``horizon`` with a COM reference 0.35 m above the walk's: the point mass rises out of reach."""
    return dataclasses.replace(horizon, com_reference=horizon.com_reference + np.array([0.0, 0.0, 0.35]))


def _converging(tolerance: float) -> SQPSettings:
    """SQP run to ``tolerance``, with the line search.

    Full steps (SQPSettings.converged) cycle between two iterates when the reach rows are strongly
    active (the goal-only Hessian has none of their curvature).
    """
    return SQPSettings(
        max_iterations=300,
        step_tolerance=tolerance,
        violation_tolerance=tolerance,
        line_search=True,
        soft_constraints=False,
        max_backtracks=20,
    )


@pytest.mark.parametrize("backend", ("daqp", "quadprog"))
def test_converged_solve_keeps_the_legs_in_reach(backend) -> None:
    case = CASES[0]
    h = case.horizon
    high = _out_of_reach(h)
    yaw = np.zeros(h.phases)
    changes: dict[str, object] = {"backend": backend, "sqp": _converging(1e-9)}
    free = WalkingGenerator(case.with_config(**changes).config).solve(high)
    assert free.status.ok
    d_free = hip_distances(free.com_position, free.feet, h.preview_phase, yaw, REACH)
    contact = np.array([s.contact for s in h.support], dtype=bool)[h.preview_phase]
    assert d_free[contact].max() > REACH.r_max + 0.02
    plan = WalkingGenerator(case.with_config(reach=REACH, **changes).config).solve(high)
    assert plan.status.ok, plan.status
    assert plan.violations["reach"] <= 1e-6
    d = hip_distances(plan.com_position, plan.feet, h.preview_phase, yaw, REACH)
    assert d[contact].max() <= REACH.r_max + 1e-5
    assert d[contact].min() >= REACH.r_min - 1e-5
    assert plan.max_violation <= 1e-5


def _reach_problem(backend: str = "daqp"):
    """A horizon whose point mass leaves the legs' reach, and our converged solve of it with reach."""
    case = CASES[0]
    high = _out_of_reach(case.horizon)
    config = case.with_config(reach=REACH, backend=backend, sqp=_converging(1e-10)).config
    plan = WalkingGenerator(config).solve(high)
    assert plan.status.ok and plan.violations["reach"] <= 1e-9
    return config, high, plan


def _active_reach_rows(config, horizon, chi) -> int:
    """Reach rows at their bound (within 1e-6 m^2) at ``chi``."""
    generator = WalkingGenerator(config)
    cons = generator.constraints
    cons.set_tick(horizon)
    family = reach_family(cons)
    g, (low, high) = family.values(chi), family.value_bounds()
    return int(np.sum((np.abs(g - high) < 1e-6) | (np.abs(g - low) < 1e-6)))


def test_ipopt_with_the_reach_rows_finds_our_converged_solution() -> None:
    """CasADi + IPOPT, given the same reach rows (symbolic, exact Hessian), lands on our optimum."""
    pytest.importorskip("casadi")
    from vhwalkgen.benchmark.peers import IpoptPeer, score

    config, horizon, ours = _reach_problem()
    assert _active_reach_rows(config, horizon, ours.decision) > 0  # the rows shape the solution
    generator = WalkingGenerator(config)
    peer = IpoptPeer(generator, tolerance=1e-10)
    result = peer.solve(horizon, generator.initial_guess(horizon))
    assert result.success, result.message
    assert result.max_violation < 1e-7
    assert abs(result.objective - ours.objective) <= 1e-6 * abs(ours.objective)
    assert np.max(np.abs(result.chi - ours.decision)[3 * horizon.steps :]) < 1e-4  # the same footholds
    # Without the reach rows IPOPT's optimum is lower and leaves the reach.
    free = WalkingGenerator(dataclasses.replace(config, reach=None))
    unbounded = IpoptPeer(free, tolerance=1e-10).solve(horizon, free.initial_guess(horizon))
    assert unbounded.objective < ours.objective - 1e-6 * abs(ours.objective)
    prepare = WalkingGenerator(config)
    prepare.constraints.set_tick(horizon)
    prepare.goal.set_tick(horizon.com_state, horizon.com_reference, horizon.foot_reference)
    assert score(prepare, unbounded.chi)[1] > 0.01  # beyond the reach by centimetres


def test_finite_difference_sqp_with_the_reach_rows_converges_to_the_same_plan() -> None:
    """The reach rows' Jacobian by forward differences (the benchmark's variant): the same optimum."""
    from vhwalkgen.benchmark.finite_difference import use_finite_differences

    config, horizon, ours = _reach_problem()
    generator = WalkingGenerator(config)
    use_finite_differences(generator)
    plan = generator.solve(horizon)
    assert plan.status.ok and plan.violations["reach"] <= 1e-7
    assert abs(plan.objective - ours.objective) <= 1e-5 * abs(ours.objective)


# ------------------------------------------------------------------------------ Talos closed loop
def _talos_runs():
    pytest.importorskip("pinocchio")
    pytest.importorskip("example_robot_data")


@pytest.fixture(scope="module")
def talos_runs():
    _talos_runs()
    from vhwalkgen.robot import load_robot
    from vhwalkgen.robot import scenario as robot_scenario
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.run import simulate

    scenario = load_scenario("flat").replace(duration=3.0, robot="talos")
    description = load_robot("talos").description
    on = simulate(scenario)
    original = robot_scenario.with_robot
    try:  # the same run without the reach rows, in the same process
        robot_scenario.with_robot = lambda s, d: original(s, d).replace(reach=None)
        off = simulate(scenario)
    finally:
        robot_scenario.with_robot = original
    return description, on, off


def test_talos_flat_supporting_feet_within_reach(talos_runs) -> None:
    description, on, _ = talos_runs
    log = on.log
    reach = LegReach.of_robot(description)
    com = np.column_stack([log["com_x"], log["com_y"], log["com_z"]])
    feet = np.stack([np.column_stack([log[f"{s}_{a}"] for a in "xyz"]) for s in ("left", "right")], axis=1)
    support = np.asarray(log["support"]).astype(str)
    contact = np.column_stack([(support == s) | (support == "double") for s in ("left", "right")])
    yaw = mean_yaw(np.nan_to_num(log["left_yaw"]), np.nan_to_num(log["right_yaw"]))
    cos, sin, hips = np.cos(yaw), np.sin(yaw), np.array(reach.hips)
    turned = np.stack(
        [
            cos[:, None] * hips[:, 0] - sin[:, None] * hips[:, 1],
            sin[:, None] * hips[:, 0] + cos[:, None] * hips[:, 1],
            np.broadcast_to(hips[:, 2], (len(com), 2)),
        ],
        axis=-1,
    )  # (T, 2, 3): each hip in the world, the pelvis at the COM
    d = np.linalg.norm(com[:, None, :] + turned - feet, axis=-1)
    assert contact.any()
    worst_high = float((d[contact] - reach.r_max).max())
    worst_low = float((reach.r_min - d[contact]).max())
    print(f"talos flat: hip distance of supporting feet {d[contact].min():.4f}-{d[contact].max():.4f} m")
    assert worst_high <= 1e-3 and worst_low <= 1e-3


def test_talos_flat_walk_is_the_same_with_inactive_reach_rows(talos_runs) -> None:
    """On the flat walk no reach row is active (the COM leaves 0.2 m of reach): the rows must not
    change the walk (their cost is measured in ``vhwalkgen bench``'s robot rows, not here)."""
    _, on, off = talos_runs
    assert on.log.size == off.log.size >= 600
    for column in ("com_x", "com_y", "com_z", "left_x", "left_y", "right_x", "right_y"):
        assert np.abs(on.log[column] - off.log[column]).max() < 1e-9, column
    np.testing.assert_array_equal(on.log["iterations"], off.log["iterations"])
    assert on.summary["outcome"] == off.summary["outcome"] == "completed"
