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
