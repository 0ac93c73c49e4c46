"""Reactive stepping earns its name: a push that frozen footholds cannot absorb, the adaptive
footholds can, judged from the logged trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.plant import Impulse
from vhwalkgen.sim.push import recovery_verdict
from vhwalkgen.sim.run import simulate

G = 9.81
PUSH_TIME, PUSH = 3.5, (0.0, 0.42, 0.0)  # [s], [m/s]: leftwards, during the right foot's stance


def zmp_excursion_from_log(log, bound):
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    zx = log["com_x"] - lever * log["com_ax"]
    zy = log["com_y"] - lever * log["com_ay"]
    return np.maximum(np.abs(zx - log["support_x"]), np.abs(zy - log["support_y"])) - bound


@pytest.fixture(scope="module")
def runs():
    base = load_scenario("paper-sim1").replace(duration=6.0)
    out = {}
    for reactive in (True, False):
        scenario = base.replace(reactive_stepping=reactive)
        nominal = simulate(scenario).log
        pushed = simulate(scenario.replace(disturbances=(Impulse(PUSH_TIME, PUSH),))).log
        out[reactive] = (scenario, nominal, pushed)
    return out


def test_push_is_recovered_with_reactive_stepping(runs):
    scenario, nominal, pushed = runs[True]
    assert recovery_verdict(pushed, nominal, PUSH_TIME, scenario).recovered
    # Independently of the verdict: every tick planned, ZMP inside, back to the unpushed speed.
    after = pushed["t"] >= PUSH_TIME
    assert set(pushed["status"][after]) <= {"converged", "iteration_limit"}
    assert zmp_excursion_from_log(pushed, 0.1)[after].max() <= 1e-3
    late = pushed["t"] >= PUSH_TIME + 2.0
    assert np.max(np.abs(pushed["com_vy"][late] - nominal["com_vy"][late])) < 0.15
    # The footholds moved to catch the push: the next landing of the left foot is further left.
    left_y_nominal = nominal["left_y"][late].max()
    assert pushed["left_y"][late].max() > left_y_nominal + 0.02


def test_same_push_is_not_recovered_with_frozen_footholds(runs):
    scenario, nominal, pushed = runs[False]
    verdict = recovery_verdict(pushed, nominal, PUSH_TIME, scenario)
    assert not verdict.recovered
    after = pushed["t"] >= PUSH_TIME
    failed = ~np.isin(pushed["status"][after], ["converged", "iteration_limit"])
    out_of_box = zmp_excursion_from_log(pushed, 0.1)[after] > 1e-3
    drift = np.abs(pushed["com_vy"] - nominal["com_vy"])[pushed["t"] >= PUSH_TIME + 2.0]
    assert failed.any() or out_of_box.any() or drift.max() >= 0.15
    # The frozen run's stance feet are exactly the plan's references.
    plan = scenario.footstep_plan()
    ref_y = {round(float(p.feet[0, 1]), 9) for p in plan.phases}
    contact = (pushed["support"] == "left") | (pushed["support"] == "double")
    assert {round(float(y), 9) for y in pushed["left_y"][contact]} <= ref_y


def _standing_log(t, foot, com_velocity=(0.0, 0.0)):
    """A one-row log: the COM above ``foot`` (the right foot) at time ``t`` with a given velocity."""
    from vhwalkgen.sim.log import TrajectoryLog

    log = TrajectoryLog(1)
    log.numeric["t"][0] = t
    log.numeric["right_x"][0], log.numeric["right_y"][0] = foot
    log.numeric["com_x"][0], log.numeric["com_y"][0] = foot
    log.numeric["com_vx"][0], log.numeric["com_vy"][0] = com_velocity
    return log


def test_pendulum_limit_matches_the_capturability_formula():
    from vhwalkgen.sim.push import lip_push_limit

    scenario = load_scenario("flat")  # left foot swings 1.0-1.8 s; box +-0.1; feet apart x +-0.6, y 0.1-0.4
    assert scenario.footstep_plan().phases[1].support.value == "right"
    omega = np.sqrt(G / scenario.com_height)
    t, foot = 1.2, (0.0, -0.1)
    log = _standing_log(t, foot)
    shrink = np.exp(-omega * (1.8 - t))
    assert lip_push_limit(log, scenario, 0.0, t) == pytest.approx(omega * (0.1 + 0.6 * shrink))
    assert lip_push_limit(log, scenario, 180.0, t) == pytest.approx(omega * (0.1 + 0.6 * shrink))
    # Towards the stance side the swing foot cannot help (it lands left of the right foot).
    assert lip_push_limit(log, scenario, 270.0, t) == pytest.approx(omega * 0.1)
    assert lip_push_limit(log, scenario, 90.0, t) == pytest.approx(omega * (0.1 + 0.4 * shrink))
    # Diagonal: the tighter axis decides, scaled by the direction's component.
    assert lip_push_limit(log, scenario, 315.0, t) == pytest.approx(omega * 0.1 / np.sin(np.pi / 4))
    # A COM already moving towards the edge leaves less.
    moving = _standing_log(t, foot, (0.0, -0.1))
    assert lip_push_limit(moving, scenario, 270.0, t) == pytest.approx(omega * 0.1 - 0.1)
    assert np.isnan(lip_push_limit(log, scenario, 0.0, 0.5))  # double support: not defined


def test_a_push_beyond_the_pendulum_limit_is_not_recovered():
    """Just after lift-off, 30 % above the limit towards the stance side: no footholds can save it."""
    from vhwalkgen.sim.push import lip_push_limit, pushed_run

    scenario = load_scenario("paper-sim1").replace(duration=6.0)
    nominal = simulate(scenario).log
    push_time = 2.0  # the right foot lifts off; left stance
    limit = lip_push_limit(nominal, scenario, 90.0, push_time)
    assert 0.3 < limit < 0.5
    pushed = pushed_run(scenario, (0.0, 1.3 * limit, 0.0), push_time)
    assert not recovery_verdict(pushed, nominal, push_time, scenario).recovered
    below = pushed_run(scenario, (0.0, 0.5 * limit, 0.0), push_time)
    assert recovery_verdict(below, nominal, push_time, scenario).recovered


def test_push_map_rows_bisect_every_mode_and_give_the_pendulum_limits():
    from vhwalkgen.sim.push import lip_push_limit, push_map

    scenario = load_scenario("paper-sim1").replace(duration=5.5)
    rows = push_map(scenario, [90.0], [2.5], iterations=2, upper=1.2, mass=39.0)
    assert len(rows) == 1
    row = rows[0]
    modes = ("reactive", "adaptive", "frozen")
    assert set(row) == {
        "direction_deg",
        "push_time_s",
        "lip_limit",
        "lip_limit_adapted",
        *(f"max_dv_{m}" for m in modes),
        *(f"impulse_{m}_Ns" for m in modes),
    }
    for m in modes:
        assert row[f"impulse_{m}_Ns"] == pytest.approx(39.0 * row[f"max_dv_{m}"])
    assert row["lip_limit_adapted"] >= row["lip_limit"]
    # Two bisection steps on [0, 1.2]: each result is one of 0, 0.3, 0.6, 0.9.
    for key in ("max_dv_reactive", "max_dv_frozen", "max_dv_adaptive"):
        assert min(abs(row[key] - v) for v in (0.0, 0.3, 0.6, 0.9)) < 1e-12
    nominal = simulate(scenario).log
    assert row["lip_limit"] == pytest.approx(lip_push_limit(nominal, scenario, 90.0, 2.5))
    assert row["max_dv_reactive"] <= row["lip_limit"] + 0.05


def test_variable_height_bound_is_the_pendulum_limit_without_a_leg_push_and_more_with_one():
    from vhwalkgen.sim.push import lip_push_limit, vhip_push_limit

    scenario = load_scenario("flat")
    omega = np.sqrt(G / scenario.com_height)
    t, foot = 1.2, (0.0, -0.1)
    log = _standing_log(t, foot)
    log.numeric["com_z"][0] = scenario.com_height
    # z'' + g at most g: the height cannot buy anything; the stance box alone, as the LIP's
    assert vhip_push_limit(log, scenario, 270.0, t, max_zdd_plus_g=G) == pytest.approx(omega * 0.1, rel=2e-3)
    assert lip_push_limit(log, scenario, 270.0, t) == pytest.approx(omega * 0.1)
    # a leg that may push harder: a rise first, braked at the contact margin, holds more
    bounds = [vhip_push_limit(log, scenario, 270.0, t, max_zdd_plus_g=m * G) for m in (1.5, 2.0, 3.0)]
    assert omega * 0.1 * 1.1 < bounds[0] <= bounds[1] <= bounds[2] < omega * 0.1 * 1.5
    # a COM already moving towards the edge leaves less, also with the height
    moving = _standing_log(t, foot, (0.0, -0.1))
    moving.numeric["com_z"][0] = scenario.com_height
    assert vhip_push_limit(moving, scenario, 270.0, t, max_zdd_plus_g=2 * G) < bounds[1] - 0.09
    assert np.isnan(vhip_push_limit(log, scenario, 0.0, 0.5))  # double support
