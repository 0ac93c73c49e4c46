"""Reliability: the per-tick call never raises for a numerical cause, a plan it calls converged
satisfies its constraints when checked independently, and the loop survives failing backends."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cases import make_case
from test_reference_ipopt import own_check
from vhwalkgen import Bounds, SolveStatus, SQPSettings, Weights
from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.qp.base import QPBackend, QPResult, QPStatus
from vhwalkgen.qp.daqp_ import DaqpBackend
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    steps=st.sampled_from([6, 10, 16]),
    phases=st.integers(3, 5),
    terrain=st.sampled_from(["flat", "sine"]),
    zmp=st.sampled_from([0.03, 0.06, 0.1]),
    start=st.sampled_from(["single", "double"]),
    iterations=st.sampled_from([1, 2, 50]),
    push=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-0.5, 0.5)),
)
def test_solve_always_returns_a_status_and_converged_plans_hold(
    seed, steps, phases, terrain, zmp, start, iterations, push
):
    try:
        case = make_case(
            seed,
            steps=steps,
            phases=phases,
            terrain=terrain,
            zmp=zmp,
            start=start,
            sqp=SQPSettings(max_iterations=iterations, step_tolerance=1e-10, violation_tolerance=1e-10),
        )
    except Exception:  # noqa: BLE001 - a builder limit (e.g. too few phases), not the generator
        return
    state = np.array(case.horizon.com_state)
    state[:, 1] += push  # a push: possibly an infeasible horizon
    horizon = replace(case.horizon, com_state=state)
    generator = WalkingGenerator(case.config)
    plan = generator.solve(horizon)
    assert isinstance(plan.status, SolveStatus)
    assert np.all(np.isfinite(plan.decision)) or not plan.status.ok
    if plan.status is SolveStatus.CONVERGED:
        check = own_check(replace(case, horizon=horizon), plan.jerk, plan.feet)
        assert check["zmp_excursion"] <= 1e-8
        assert check["contact"] <= 1e-8
        assert check["terrain"] <= 1e-8
        assert np.allclose(plan.feet[0, :, :2], horizon.feet_committed, atol=1e-9)
        for k in range(phases - 1):
            for side, in_contact in enumerate(horizon.support[k].contact):
                if in_contact:
                    assert np.allclose(plan.feet[k + 1, side, :2], plan.feet[k, side, :2], atol=1e-9)
        low, high = case.config.bounds.foot_distance_y
        dy = plan.feet[:, 0, 1] - plan.feet[:, 1, 1]
        assert np.all((dy >= low - 1e-9) & (dy <= high + 1e-9))


class FaultyBackend(QPBackend):
    """daqp, except on chosen solve calls: report failure, return NaN, or raise."""

    name = "faulty"

    def __init__(self, faults: dict[int, str]) -> None:
        self.inner = DaqpBackend()
        self.faults = faults
        self.calls = 0

    def setup(self, hessian):
        self.inner.setup(hessian)

    def reset(self):
        self.inner.reset()

    def solve(self, g, A, lower, upper, equality):
        self.calls += 1
        fault = self.faults.get(self.calls)
        if fault == "fail":
            return QPResult(np.zeros(A.shape[1]), QPStatus.FAILED, 0)
        if fault == "nan":
            return QPResult(np.full(A.shape[1], np.nan), QPStatus.SOLVED, 1)
        if fault == "raise":
            raise RuntimeError("injected")
        if fault == "infeasible":
            return QPResult(np.zeros(A.shape[1]), QPStatus.INFEASIBLE, 0)
        if fault == "timeout":  # the backend's own iteration or time limit
            return QPResult(np.zeros(A.shape[1]), QPStatus.ITERATION_LIMIT, 10_000)
        return self.inner.solve(g, A, lower, upper, equality)


@pytest.mark.parametrize(
    "fault, status",
    [
        ("fail", SolveStatus.QP_FAILURE),
        ("nan", SolveStatus.NUMERICAL_FAILURE),
        ("raise", SolveStatus.QP_FAILURE),
        ("infeasible", SolveStatus.INFEASIBLE),
    ],
)
def test_a_failing_first_qp_is_a_status(fault, status):
    case = make_case(3)
    generator = WalkingGenerator(case.config)
    generator.backend = FaultyBackend({1: fault})
    generator.sqp.backend = generator.backend
    generator.backend.setup(generator.goal.hessian)
    plan = generator.solve(case.horizon)
    assert plan.status is status
    assert not plan.status.ok


def test_loop_survives_injected_faults_and_reports_fallback(monkeypatch):
    scenario = load_scenario("flat").replace(duration=2.0)
    faults_by_tick = {40: "fail", 41: "nan", 42: "raise", 43: "timeout", 100: "infeasible"}
    backend = FaultyBackend({})
    monkeypatch.setattr("vhwalkgen.generator.make_backend", lambda name: backend)
    original = WalkingGenerator.solve
    ticks = [0]

    def solve(self, horizon, **kwargs):
        # Every QP of the faulty ticks fails; the others are daqp's.
        backend.faults = (
            {backend.calls + j: faults_by_tick[ticks[0]] for j in range(1, 10)}
            if ticks[0] in faults_by_tick
            else {}
        )
        ticks[0] += 1
        return original(self, horizon, **kwargs)

    monkeypatch.setattr(WalkingGenerator, "solve", solve)
    result = simulate(scenario)
    status = result.log["status"]
    assert ticks[0] == scenario.ticks
    assert [status[t] for t in sorted(faults_by_tick)] == ["fallback"] * 5
    solved = result.log["solve_status"]
    assert [solved[t] for t in sorted(faults_by_tick)] == [
        "qp_failure",
        "numerical_failure",
        "qp_failure",
        "qp_failure",
        "infeasible",
    ]
    assert result.summary["status_counts"]["fallback"] == 5
    assert np.all(np.isfinite(result.log["com_x"]))
    monkeypatch.undo()
    clean = simulate(scenario)
    # Five ticks on the previous plan barely change the walk.
    assert abs(result.log["com_x"][-1] - clean.log["com_x"][-1]) < 0.01
    assert abs(result.log["com_y"][-1] - clean.log["com_y"][-1]) < 0.01


def test_determinism_of_a_closed_loop_run():
    a = simulate(load_scenario("paper-sim2").replace(duration=1.5)).log
    b = simulate(load_scenario("paper-sim2").replace(duration=1.5)).log
    for column in ("com_x", "com_y", "com_z", "zmp_x", "left_x", "right_y"):
        assert np.array_equal(a[column], b[column])


def test_trusted_horizon_copies_the_state_and_keeps_the_rest_read_only():
    h = make_case(1).horizon
    state = np.array(h.com_state)  # writeable, the robot's: copied
    reference = np.array(h.com_reference)  # built for this horizon: handed over
    feet = np.round(1e3 * h.feet_committed).astype(int)  # [mm], not floats: converted
    trusted = HorizonInput.trusted(
        state, reference, h.support, np.array(h.preview_phase), h.foot_reference, feet
    )
    state[0, 0] += 1.0
    assert trusted.com_state[0, 0] == h.com_state[0, 0]
    assert trusted.com_reference is reference and not reference.flags.writeable
    np.testing.assert_array_equal(trusted.feet_committed, feet)
    assert trusted.feet_committed.dtype == np.float64 and feet.flags.writeable
    for name in ("com_state", "com_reference", "preview_phase", "foot_reference", "feet_committed"):
        assert not getattr(trusted, name).flags.writeable, name
    # not finite: the checking constructor, which names the field
    from vhwalkgen.errors import ConfigError

    with pytest.raises(ConfigError, match="com_reference"):
        HorizonInput.trusted(
            h.com_state,
            np.full_like(reference, np.nan),
            h.support,
            h.preview_phase,
            h.foot_reference,
            h.feet_committed,
        )


def test_bad_horizon_inputs_name_the_field():
    case = make_case(1)
    h = case.horizon
    from vhwalkgen.errors import ConfigError

    bad = {
        "com_state": np.full((3, 3), np.nan),
        "com_reference": np.zeros((h.steps, 2)),
        "support": ["left", "hop"] + ["double"] * (h.phases - 2),
        "preview_phase": np.arange(h.steps)[::-1],
        "feet_committed": [[0.0, 0.1]],
    }
    for field, value in bad.items():
        fields = {
            f: getattr(h, f)
            for f in (
                "com_state",
                "com_reference",
                "support",
                "preview_phase",
                "foot_reference",
                "feet_committed",
            )
        }
        fields[field] = value
        with pytest.raises(ConfigError) as error:
            HorizonInput(**fields)
        assert error.value.field.split("[")[0] == field


def test_deadline_stops_the_iterations_and_keeps_a_usable_plan():
    case = make_case(3)
    generous = WalkingGenerator(replace(case.config, sqp=SQPSettings(max_iterations=60)))
    full = generous.solve(case.horizon)
    assert full.iterations > 3
    tight = WalkingGenerator(replace(case.config, sqp=SQPSettings(max_iterations=60, deadline_ms=1e-3)))
    plan = tight.solve(case.horizon)
    assert plan.status is SolveStatus.DEADLINE and plan.status.ok
    assert plan.iterations == 1  # the first iteration always runs; none after it fits in 1 us


def test_infeasible_horizon_names_the_families_at_fault():
    case = make_case(3)
    bounds = replace(case.config.bounds, foot_distance_y=(0.5, 0.6))  # the committed feet are 0.2 m apart
    plan = WalkingGenerator(replace(case.config, bounds=bounds)).solve(case.horizon)
    assert plan.status is SolveStatus.INFEASIBLE
    assert "foot_distance" in plan.infeasible_families
    assert "zmp" not in plan.infeasible_families


def test_fallback_runs_out_and_says_so(monkeypatch):
    """Every solve fails from tick 50 on: the previous plan serves until its horizon has passed
    (1.6 s = 320 ticks) or the failure cap, then the status says the fallback is exhausted."""
    scenario = load_scenario("flat").replace(duration=2.5)
    original = WalkingGenerator.solve
    ticks = [0]

    def solve(self, horizon, **kwargs):
        ticks[0] += 1
        plan = original(self, horizon, **kwargs)
        return plan if ticks[0] <= 50 else replace(plan, status=SolveStatus.QP_FAILURE)

    monkeypatch.setattr(WalkingGenerator, "solve", solve)
    log = simulate(scenario).log
    status = list(log["status"])
    assert status[:50].count("fallback") == 0
    assert set(status[50:150]) == {"fallback"}  # 100 ticks: the default max_fallback_ticks
    assert set(status[150:]) == {"fallback_exhausted"}
    # Exhausted: the loop still runs and the ZMP is still kept in its box (default mode).
    assert np.all(np.isfinite(log["com_x"]))
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + 9.81)
    zmp_y = log["com_y"] - lever * log["com_ay"]
    assert np.max(np.abs(zmp_y - log["support_y"])[150:]) <= 0.1 + 1e-3


def test_soft_constraints_give_the_least_violating_plan():
    case = make_case(3)
    committed = case.horizon.feet_committed
    gap = committed[0, 1] - committed[1, 1]  # left minus right y of the committed feet
    bounds = replace(case.config.bounds, foot_distance_y=(gap + 0.04, 0.6))  # phase 0 cannot satisfy it
    hard = WalkingGenerator(
        replace(case.config, bounds=bounds, sqp=SQPSettings(max_iterations=20, soft_constraints=False))
    )
    assert hard.solve(case.horizon).status is SolveStatus.INFEASIBLE
    soft = WalkingGenerator(
        replace(case.config, bounds=bounds, sqp=SQPSettings(max_iterations=20, soft_constraints=True))
    )
    plan = soft.solve(case.horizon)
    assert plan.status is SolveStatus.RELAXED and plan.status.ok
    # The only violation is the one the committed feet force, and no more than it.
    assert plan.violations["foot_distance"] == pytest.approx(0.04, abs=1e-6)
    assert max(v for k, v in plan.violations.items() if k != "foot_distance") < 1e-6
    dy = plan.feet[:, 0, 1] - plan.feet[:, 1, 1]
    assert np.all(dy[1:] >= gap + 0.04 - 1e-6)  # later phases step out to satisfy the limit


def test_soft_constraints_leave_a_feasible_horizon_alone():
    case = make_case(5)
    a = WalkingGenerator(replace(case.config, sqp=SQPSettings(max_iterations=30))).solve(case.horizon)
    b = WalkingGenerator(
        replace(case.config, sqp=SQPSettings(max_iterations=30, soft_constraints=True))
    ).solve(case.horizon)
    assert a.status is b.status is SolveStatus.CONVERGED
    assert np.array_equal(a.decision, b.decision)


def test_raise_for_status_for_callers_who_prefer_exceptions():
    from vhwalkgen import InfeasibleStepError, SolverError

    case = make_case(3)
    good = WalkingGenerator(case.config).solve(case.horizon)
    assert good.raise_for_status() is good
    bounds = replace(case.config.bounds, foot_distance_y=(0.5, 0.6))
    bad = WalkingGenerator(replace(case.config, bounds=bounds)).solve(case.horizon)
    with pytest.raises(InfeasibleStepError, match="foot_distance"):
        bad.raise_for_status()
    failed = replace(good, status=SolveStatus.QP_FAILURE)
    with pytest.raises(SolverError) as error:
        failed.raise_for_status()
    assert np.array_equal(error.value.last_iterate, good.decision)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: Weights(com=1e300), "weights.com"),
        (lambda: Weights(jerk=(1e-6, 1e-6, 1e12)), "weights.jerk.z"),
        (lambda: Bounds(zmp_x=(-1e300, 0.1)), "zmp_x"),
        (lambda: Bounds(foot_distance_y=(0.1, 1e7)), "foot_distance_y"),
        (lambda: Bounds(min_zdd_plus_g=1e300), "min_zdd_plus_g"),
        (lambda: Bounds(max_zdd_plus_g=1e300), "max_zdd_plus_g"),
    ],
)
def test_absurd_weights_and_bounds_are_refused_by_name(build, field):
    """Magnitudes that would end as a numerical failure deep in the solver are refused up front."""
    from vhwalkgen.errors import ConfigError

    with pytest.raises(ConfigError) as error:
        build()
    assert error.value.field == field
    assert "<=" in str(error.value)


def test_largest_accepted_weight_still_solves():
    case = make_case(2)
    config = replace(case.config, weights=Weights(com=1e9))
    plan = WalkingGenerator(config).solve(case.horizon)
    assert plan.status.ok and np.all(np.isfinite(plan.decision))
