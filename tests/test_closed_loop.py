"""Closed-loop walking, checked from the logged trajectory only (not from the generator's claims).

Every property is recomputed here from the logged columns with code independent of the
package: eq. 2 for the ZMP, the terrain formula for the feet, differences for foot sliding.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate

G = 9.81


def sine_floor(x):
    return 0.3 * np.sin(1.0 * x)


def zmp_eq2(log, axis):
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    return log[f"com_{axis}"] - lever * log[f"com_a{axis}"]


def box_excursion(log, zmp_x, zmp_y, bound):
    ex = np.maximum(np.abs(zmp_x - log["support_x"]), np.abs(zmp_y - log["support_y"])) - bound
    return np.maximum(ex, 0.0)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name, faithful in (
        ("paper-sim1", False),
        ("paper-sim1", True),
        ("paper-sim2", False),
        ("paper-sim2", True),
        ("flat", False),
    ):
        out[(name, faithful)] = simulate(load_scenario(name).replace(paper_faithful=faithful))
    return out


ALL = [
    ("paper-sim1", False),
    ("paper-sim1", True),
    ("paper-sim2", False),
    ("paper-sim2", True),
    ("flat", False),
]
DEFAULT_MODE = [("paper-sim1", False), ("paper-sim2", False), ("flat", False)]


@pytest.mark.parametrize("key", ALL)
def test_logged_zmp_is_eq2_of_logged_state(runs, key):
    log = runs[key].log
    for axis in "xy":
        assert np.max(np.abs(zmp_eq2(log, axis) - log[f"zmp_{axis}"])) < 1e-9


@pytest.mark.parametrize("key", DEFAULT_MODE)
def test_default_mode_keeps_zmp_inside_every_tick(runs, key):
    result = runs[key]
    bound = result.scenario.generator.bounds.zmp_x[1]
    log = result.log
    ex = box_excursion(log, zmp_eq2(log, "x"), zmp_eq2(log, "y"), bound)
    assert ex.max() <= 1e-3, f"worst excursion {ex.max() * 1e3:.2f} mm"
    assert result.summary["zmp_excursion"]["worst_m"] == pytest.approx(ex.max(), abs=1e-9)


def test_tight_run_zmp_inside_the_loose_bounds(runs):
    """Fig. 4: the 0.04 m run's ZMP stays inside the 0.1 m box (default mode)."""
    log = runs[("paper-sim2", False)].log
    ex = box_excursion(log, zmp_eq2(log, "x"), zmp_eq2(log, "y"), 0.1)
    assert ex.max() == 0.0
    loose = runs[("paper-sim1", False)].log
    reach = lambda lg: np.max(np.abs(zmp_eq2(lg, "x") - lg["support_x"]))  # noqa: E731
    assert reach(log) <= 0.04 + 1e-9 < reach(loose)


def test_paper_faithful_mode_leaves_the_box_and_reports_it(runs):
    """The paper's own loop leaves the box around phase switches; summary.json says by how much."""
    for name, bound in (("paper-sim1", 0.1), ("paper-sim2", 0.04)):
        result = runs[(name, True)]
        log = result.log
        ex = box_excursion(log, zmp_eq2(log, "x"), zmp_eq2(log, "y"), bound)
        stats = result.summary["zmp_excursion"]
        assert ex.max() > 0.01
        assert stats["worst_m"] == pytest.approx(ex.max(), abs=1e-9)
        assert stats["ticks_out"] == int(np.sum(ex > 1e-3))
        assert stats["longest_out_s"] > 0


@pytest.mark.parametrize("key", ALL)
def test_support_feet_still_and_on_terrain(runs, key):
    result = runs[key]
    log = result.log
    floor = sine_floor if result.scenario.generator.terrain.kind == "sine" else (lambda x: 0.0 * x)
    for side in ("left", "right"):
        contact = (log["support"] == side) | (log["support"] == "double")
        assert np.max(np.abs(log[f"{side}_z"][contact] - floor(log[f"{side}_x"][contact]))) < 1e-9
        both = np.flatnonzero(contact[1:] & contact[:-1]) + 1
        for axis in "xy":
            assert np.max(np.abs(np.diff(log[f"{side}_{axis}"])[both - 1])) < 1e-9


@pytest.mark.parametrize("key", DEFAULT_MODE)
def test_support_centre_between_the_feet(runs, key):
    log = runs[key].log
    centre = np.stack([log["support_x"], log["support_y"]], 1)
    left = np.stack([log["left_x"], log["left_y"]], 1)
    right = np.stack([log["right_x"], log["right_y"]], 1)
    single = {"left": left, "right": right}
    for side, foot in single.items():
        on = log["support"] == side
        assert np.max(np.linalg.norm(centre[on] - foot[on], axis=1)) < 1e-9
    ds = log["support"] == "double"
    seg = right[ds] - left[ds]
    s = np.sum((centre[ds] - left[ds]) * seg, 1) / np.sum(seg * seg, 1)
    assert np.all((s > -1e-9) & (s < 1 + 1e-9))
    assert np.max(np.linalg.norm(centre[ds] - (left[ds] + s[:, None] * seg), axis=1)) < 1e-9


@pytest.mark.parametrize("key", [("paper-sim1", False), ("paper-sim2", False)])
def test_com_height_follows_the_terrain(runs, key):
    log = runs[key].log
    height = log["com_z"] - log["support_z"]
    assert 0.6 <= height.min() and height.max() <= 1.0
    # The COM climbs with the floor: about 0.8 m above the floor under it, all the way.
    above_floor = log["com_z"] - sine_floor(log["com_x"])
    assert np.max(np.abs(above_floor - 0.8)) < 0.2
    assert np.mean(np.abs(above_floor - 0.8)) < 0.05
    assert log["com_z"].max() - log["com_z"].min() > 0.25


@pytest.mark.parametrize("key", ALL)
def test_walk_completes_all_planned_steps(runs, key):
    result = runs[key]
    log = result.log
    plan = result.scenario.footstep_plan()
    assert result.summary["steps_landed"] == result.summary["steps_planned"] == result.scenario.walk.steps
    # ... and did not fall on the way (sim/verdict.py), in either mode.
    assert result.summary["outcome"] == "completed" and "fall" not in result.summary
    # Every landing recorded in the log: the number of single->double switches equals the steps.
    support = log["support"]
    pairs = zip(support[:-1], support[1:], strict=True)
    landings = sum(1 for a, b in pairs if a != "double" and b == "double")
    assert landings == result.scenario.walk.steps
    # The robot got there: COM x ends near the middle of the last two footholds.
    last = plan.phases[-1].feet
    assert abs(log["com_x"][-1] - last[:, 0].mean()) < 0.08
    assert math.isclose(log["t"][-1], result.scenario.duration - result.scenario.tick, abs_tol=1e-9)


def test_feet_adapt_but_stay_near_references(runs):
    """Reactive stepping moves the footholds, within the foot-distance limits."""
    result = runs[("paper-sim1", False)]
    log = result.log
    plan = result.scenario.footstep_plan()
    final_ref = plan.phases[-1].feet
    assert np.max(np.abs(np.array([log["left_x"][-1], log["left_y"][-1]]) - final_ref[0, :2])) < 0.15
    dx = log["left_x"] - log["right_x"]
    dy = log["left_y"] - log["right_y"]
    ds = log["support"] == "double"
    assert np.all((dx[ds] >= -0.6 - 1e-6) & (dx[ds] <= 0.6 + 1e-6))
    assert np.all((dy[ds] >= 0.1 - 1e-6) & (dy[ds] <= 0.4 + 1e-6))


def test_no_solver_failures_in_default_sim1(runs):
    counts = runs[("paper-sim1", False)].summary["status_counts"]
    assert set(counts) <= {"converged", "iteration_limit"}


def test_next_tick_clamp_is_a_small_correction(runs):
    """The executed jerk differs from the plan's only by the linearisation residual, rarely."""
    for key in DEFAULT_MODE:
        correction = runs[key].log["jerk_correction"]
        assert np.mean(correction > 1e-6) < 0.02  # below 1e-6 m/s^3: round-off of a ZMP on its bound
        assert correction.max() < 20.0  # [m/s^3], against planned jerks of tens to hundreds
    assert runs[("paper-sim1", True)].log["jerk_correction"].max() == 0.0


def test_create_sets_up_each_loop():
    from vhwalkgen import FlatTerrain, GeneratorConfig
    from vhwalkgen.footsteps.plan import FootstepPlan, WalkCommand
    from vhwalkgen.sim.controller import WalkingController
    from vhwalkgen.sim.mode import LoopMode

    config = GeneratorConfig(terrain=FlatTerrain(0.0))
    plan = FootstepPlan.walk(WalkCommand(steps=2), config.terrain)
    inside = WalkingController.create(config, plan, tick=0.004)
    assert inside.generator.config.zmp_sample_times == (0.004,)  # the next tick's ZMP rows
    assert inside.moving_centre and inside.clamp_next_zmp and inside._pendulum is not None
    assert config.zmp_sample_times == ()  # the caller's configuration is left alone
    paper = WalkingController.create(config, plan, mode=LoopMode.paper(), freeze_landing=0.1)
    # the paper's constraint set, full steps: the library's line search and soft rows are off
    assert config.sqp.line_search and config.sqp.soft_constraints
    assert paper.generator.config == replace(
        config, sqp=replace(config.sqp, line_search=False, soft_constraints=False)
    )
    assert not paper.moving_centre and not paper.clamp_next_zmp and paper._pendulum is None
    assert paper.freeze_landing == 0.1
    # The same loop built by hand ticks identically.
    by_hand = WalkingController(
        WalkingGenerator(replace(config, zmp_sample_times=(0.004,))),
        plan,
        moving_centre=True,
        pendulum_reference=True,
        tick=0.004,
        clamp_next_zmp=True,
    )
    state = np.zeros((3, 3))
    state[2, 0] = 0.8
    for t in (0.0, 0.004, 0.008):
        assert np.array_equal(inside.tick(t, state).jerk, by_hand.tick(t, state).jerk)
