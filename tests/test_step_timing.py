"""Step timing adaptation (vhwalkgen.sim.timing): a pushed step lands earlier, within its bounds,
and recovers a push that the plan's timing does not; with adaptation off the loop is unchanged;
the retimed walks keep the physics, checked from the logs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import FootstepPlan, WalkCommand
from vhwalkgen.footsteps.support import Support
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.loop import closed_loop
from vhwalkgen.sim.push import lip_push_limit, pushed_run, recovery_verdict
from vhwalkgen.sim.run import simulate
from vhwalkgen.sim.timing import StepTiming, TimingSettings
from vhwalkgen.terrain.flat import FlatTerrain

G = 9.81
#: A cell of the push map (docs/push-recovery.md): rightwards (270 deg), at the right foot's
#: lift-off (t = 2.0 s, left stance), 0.4 m/s. The plan's timing: 0.258 m/s is the largest
#: recovered; adapted timing: 0.352 m/s with time_weight 1, and this push with the default 0.1.
PUSH_TIME, PUSH = 2.0, (0.0, -0.4, 0.0)
LIFT_OFF, NOMINAL_LANDING = 2.0, 2.8


def test_retimed_plan_keeps_the_schedule_or_shifts_it():
    plan = FootstepPlan.walk(WalkCommand(steps=4), FlatTerrain())
    index = int(plan.phase_at(2.1))  # the single support 2.0-2.8
    early = plan.retimed(index, 2.5)
    assert early.phases[index].end == 2.5 and early.phases[index + 1].start == 2.5
    assert early.phases[index + 1].end == plan.phases[index + 1].end  # double support absorbs
    assert [p.start for p in early.phases[index + 2 :]] == [p.start for p in plan.phases[index + 2 :]]
    shifted = plan.retimed(index, 2.5, keep_schedule=False)
    assert [p.start for p in shifted.phases[index + 2 :]] == pytest.approx(
        [p.start - 0.3 for p in plan.phases[index + 2 :]]
    )
    assert math.isinf(shifted.phases[-1].end)
    late = plan.retimed(index, 2.95, min_next=0.1)  # the double support would be 0.05 s: shifted
    assert late.phases[index + 1].end == pytest.approx(3.05)
    assert late.phases[index + 2].start == pytest.approx(3.05)
    for p, q in zip(plan.phases, early.phases, strict=True):  # feet unchanged
        assert np.array_equal(p.feet, q.feet) and p.support is q.support
    with pytest.raises(ConfigError):
        plan.retimed(index, 1.9)  # before the phase's start
    with pytest.raises(ConfigError):
        plan.retimed(len(plan.phases) - 1, 100.0)


def test_followed_plan_moves_the_later_steps_only():
    plan = FootstepPlan.walk(WalkCommand(steps=4), FlatTerrain())
    index = int(plan.phase_at(2.9))  # the double support after the right foot's landing at 2.8
    moved = plan.followed(index, 1, (0.05, -0.1), FlatTerrain())
    for k, (p, q) in enumerate(zip(plan.phases, moved.phases, strict=True)):
        if k < index:
            assert np.array_equal(p.feet, q.feet)
        else:
            assert np.allclose(q.feet[1, :2] - p.feet[1, :2], (0.05, -0.1))
    # the left foot moves from its next landing on (the phase after its swing)
    swing = next(k for k in range(index, len(plan.phases)) if plan.phases[k].support is Support.RIGHT)
    assert np.array_equal(moved.phases[swing].feet[0], plan.phases[swing].feet[0])
    assert np.allclose(moved.phases[swing + 1].feet[0, :2] - plan.phases[swing + 1].feet[0, :2], (0.05, -0.1))


def test_settings_are_checked():
    with pytest.raises(ConfigError):
        TimingSettings(min_single_support=0.6, max_single_support=0.5)
    with pytest.raises(ConfigError):
        TimingSettings(adapt="yes")  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def joystick():
    """An online joystick walk, pushed leftwards (towards the swing side) in the right stance
    from 3.0 s, the command changing at 3.2 s while the pushed step is in the air."""
    base = load_scenario("joystick").replace(duration=5.5)
    velocity = dataclasses.replace(base.velocity, segments=((0.0, 0.3, 0.0, 0.0), (3.2, 0.2, 0.0, 0.2)))
    base = base.replace(velocity=velocity)
    adapted = base.replace(timing=TimingSettings(adapt=True))
    return {
        "scenario": adapted,
        "nominal": simulate(adapted).log,
        "pushed": pushed_run(adapted, (0.0, 0.4, 0.0), 3.0),
        "fixed_scenario": base,
        "fixed": pushed_run(base, (0.0, 0.4, 0.0), 3.0),
    }


def test_online_planner_with_adapted_timing_lands_early_and_recovers(joystick):
    scenario, log = joystick["scenario"], joystick["pushed"]
    controller, _ = closed_loop(scenario)
    assert controller.planner is not None and controller.timing is not None
    assert recovery_verdict(log, joystick["nominal"], 3.0, scenario).recovered
    fixed = joystick["fixed"]  # the plan's timing: falls (the verdict needs no unpushed run then)
    assert not recovery_verdict(fixed, fixed, 3.0, joystick["fixed_scenario"]).recovered
    t, support, end = log["t"], log["support"], log["phase_end"]
    landing = next(i for i in range(1, log.size) if t[i] > 3.0 and support[i] == "double")
    assert support[landing - 1] == "right"
    assert 3.4 - 1e-9 <= t[landing] <= 3.6  # at least 0.2 s before the gait's 3.8 s
    assert t[landing] == pytest.approx(end[landing - 1], abs=1e-9)
    # the new command at 3.2 s kept the retimed landing: the time planned just before and after
    before, after = (int(np.searchsorted(t, x)) for x in (3.19, 3.21))
    assert end[before] < 3.8 - 0.2 and abs(end[after] - end[before]) <= 0.05
    # the next lift-off keeps the gait's schedule (4.0 s)
    lift = next(i for i in range(landing, log.size) if support[i] == "left")
    assert t[lift] == pytest.approx(4.0)
    # the physics, from the log
    assert _zmp_outside(log, 0.1).max() <= 1e-9
    for side in ("left", "right"):
        contact = np.array([sup in (side, "double") for sup in log["support"]])
        xyz = np.column_stack([log[f"{side}_{a}"] for a in "xyz"])
        still = contact[1:] & contact[:-1]
        assert np.max(np.abs(np.diff(xyz, axis=0)[still]), initial=0.0) <= 1e-12, side
        assert np.max(np.abs(xyz[contact, 2])) <= 1e-9, side  # flat floor at 0


def test_online_and_planned_in_advance_adapt_alike():
    """A constant command: the online planner and the same command planned in advance give the
    same retimed walk (the start from standing is off the plan's DCM, so the first steps move)."""
    base = load_scenario("joystick").replace(duration=2.6, timing=TimingSettings(adapt=True))
    velocity = dataclasses.replace(base.velocity, segments=((0.0, 0.3, 0.0, 0.0),))
    logs = [
        simulate(base.replace(velocity=dataclasses.replace(velocity, online=o))).log for o in (True, False)
    ]
    assert np.array_equal(logs[0]["support"], logs[1]["support"])
    assert np.max(np.abs(logs[0]["phase_end"] - logs[1]["phase_end"])) <= 1e-9
    assert np.min(logs[0]["phase_end"][logs[0]["t"] >= 2.0]) < 2.8 - 0.1  # a retimed step
    for name in ("com_x", "com_y", "com_z"):
        assert np.max(np.abs(logs[0][name] - logs[1][name])) <= 1e-6, name


def test_adaptation_off_is_the_plans_timing_tick_for_tick():
    """Off (the default, or adapt = false with other settings) runs exactly the fixed-timing loop."""
    base = load_scenario("paper-sim1").replace(duration=2.5)
    runs = [
        simulate(base).log,
        simulate(
            base.replace(timing=TimingSettings(adapt=False, min_single_support=0.3, time_weight=5.0))
        ).log,
    ]
    controller, _ = closed_loop(base)
    assert controller.timing is None
    for name in runs[0].numeric:
        if name.endswith("_ms"):
            continue  # measured times
        assert np.array_equal(runs[0][name], runs[1][name]), name
    # and the phase ends logged are the plan's own
    plan = base.footstep_plan()
    ends = {round(p.end, 9) for p in plan.phases}
    assert {round(float(e), 9) for e in runs[0]["phase_end"]} <= ends


@pytest.fixture(scope="module")
def pushed():
    base = load_scenario("paper-sim1").replace(duration=5.0)
    out = {}
    for adapt in (False, True):
        scenario = base.replace(timing=TimingSettings(adapt=adapt))
        nominal = simulate(scenario).log
        out[adapt] = (scenario, nominal, pushed_run(scenario, PUSH, PUSH_TIME))
    return out


def test_an_unpushed_walk_keeps_its_timing_with_adaptation_on(pushed):
    _, nominal, _ = pushed[True]
    _, fixed, _ = pushed[False]
    assert np.array_equal(nominal["phase_end"], fixed["phase_end"])
    assert np.max(np.abs(nominal["com_y"] - fixed["com_y"])) == 0.0


def test_the_pushed_step_lands_earlier_and_the_push_is_recovered(pushed):
    scenario, nominal, log = pushed[True]
    assert recovery_verdict(log, nominal, PUSH_TIME, scenario).recovered
    fixed_scenario, fixed_nominal, fixed_log = pushed[False]
    assert not recovery_verdict(fixed_log, fixed_nominal, PUSH_TIME, fixed_scenario).recovered
    # The landing time, from the log: the end of the single support under way at the last tick
    # before the right foot lands, and the tick at which the double support starts.
    t, support, end = log["t"], log["support"], log["phase_end"]
    landing = next(i for i in range(1, log.size) if t[i] > PUSH_TIME and support[i] == "double")
    assert support[landing - 1] == "left"
    timing = scenario.timing
    assert LIFT_OFF + timing.min_single_support - 1e-9 <= t[landing] <= LIFT_OFF + timing.max_single_support
    assert t[landing] == pytest.approx(end[landing - 1], abs=1e-9)
    assert t[landing] <= NOMINAL_LANDING - 0.2  # at least 0.2 s early
    # the fixed-timing run lands on the plan's time (if it lands at all before falling)
    fixed_lands = [i for i in range(1, fixed_log.size) if fixed_log["support"][i] == "double"]
    late = [fixed_log["t"][i] for i in fixed_lands if fixed_log["t"][i] > PUSH_TIME]
    assert not late or late[0] == pytest.approx(NOMINAL_LANDING)


def _zmp_outside(log, box):
    """How far the ZMP of eq. 2 is outside the support box [m], in the box's (turned) frame."""
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    dx = log["com_x"] - lever * log["com_ax"] - log["support_x"]
    dy = log["com_y"] - lever * log["com_ay"] - log["support_y"]
    c, s = np.cos(log["support_yaw"]), np.sin(log["support_yaw"])
    return np.maximum(np.abs(c * dx + s * dy), np.abs(-s * dx + c * dy)) - box


def test_retimed_walk_keeps_the_physics(pushed):
    scenario, _, log = pushed[True]
    # ZMP by eq. 2 from the logged state inside the box (default mode) at every tick
    assert _zmp_outside(log, 0.1).max() <= 1e-9
    assert np.all(log["com_az"] + G > 0.0)
    terrain = scenario.generator.terrain
    for side in ("left", "right"):
        contact = np.array([sup in (side, "double") for sup in log["support"]])
        xyz = np.column_stack([log[f"{side}_{a}"] for a in "xyz"])
        # a loaded foot stands still: unchanged between consecutive ticks in contact
        still = contact[1:] & contact[:-1]
        assert np.max(np.abs(np.diff(xyz, axis=0)[still]), initial=0.0) <= 1e-12, side
        # and stands on the terrain
        height = terrain.height(xyz[contact, 0], xyz[contact, 1])
        assert np.max(np.abs(xyz[contact, 2] - height)) <= 1e-9, side
    # every tick planned
    assert set(log["status"]) <= {"converged", "iteration_limit"}


def test_pendulum_limit_with_adapted_timing_is_at_least_the_fixed_one():
    scenario = load_scenario("paper-sim1").replace(duration=4.0)
    nominal = simulate(scenario).log
    timing = (0.4, 1.0)
    for direction in range(0, 360, 45):
        for when in (2.0, 2.25, 2.5, 3.0):
            fixed = lip_push_limit(nominal, scenario, direction, when)
            adapted = lip_push_limit(nominal, scenario, direction, when, timing=timing)
            assert adapted >= fixed - 1e-12
    # towards the swing side at lift-off, an early landing is what the pendulum needs
    assert lip_push_limit(nominal, scenario, 270.0, 2.0, timing=timing) > 1.5 * lip_push_limit(
        nominal, scenario, 270.0, 2.0
    )


def test_a_deviation_towards_the_stance_foot_lands_late_or_not_at_all():
    """Sideways towards the stance foot no early landing helps (the feet may not cross): without
    hold_stance only the deviation the swing foot can step under, and along x, moves the time;
    with it (the default) such a deviation lands the swing foot as late as the schedule allows,
    unless the rest of the deviation wants an earlier landing than the plan's."""
    plan = FootstepPlan.walk(WalkCommand(steps=4), FlatTerrain())
    omega = math.sqrt(G / 0.8)
    t, index = 2.1, int(plan.phase_at(2.1))  # left stance 2.0-2.8, the right foot swings
    assert plan.phases[index].support is Support.LEFT
    stance = plan.phases[index].feet[0, :2]

    def landing(deviation, keep_schedule=True, hold_stance=True):
        settings = TimingSettings(adapt=True, keep_schedule=keep_schedule, hold_stance=hold_stance)
        timing = StepTiming(settings, plan, omega, 0.005, ((-0.6, 0.6), (0.1, 0.4)))
        nominal_end, step, offset = timing._targets(plan, index, 0, 1)
        state = np.zeros((3, 3))
        state[:2, 0] = stance + (step + offset) * math.exp(omega * (t - nominal_end)) + deviation
        state[2, 0] = 0.8
        return timing.landing(t, state, plan, index, stance)

    assert landing((0.0, 0.0)) is None  # on the plan's DCM
    assert landing((0.0, 0.1), hold_stance=False) is None  # left, towards the left stance foot
    assert landing((0.0, 0.5), hold_stance=False) is None  # however far
    # hold_stance: as late as the schedule allows (the double support before the left foot's
    # lift-off at 3.0 s kept at min_double_support, 0.1 s), however far
    assert landing((0.0, 0.1)) == pytest.approx(2.9)
    assert landing((0.0, 0.5)) == pytest.approx(2.9)
    assert landing((0.0, 0.02)) is None  # within the dead band
    early = landing((0.0, -0.1))  # right, where the right foot can step
    assert early is not None and early < 2.8 - 0.1
    along_x = landing((0.15, 0.0))
    assert along_x is not None and along_x < 2.8  # ahead of the plan: early
    assert landing((0.15, 0.1)) == along_x  # an early landing wanted along x wins
    assert landing((0.15, 0.1), hold_stance=False) == along_x
    behind = landing((-0.03, 0.1), hold_stance=False)  # a little behind: near the plan's time
    assert landing((-0.03, 0.1)) == pytest.approx(2.9) and (behind is None or behind < 2.9)
    # without keep_schedule an early landing brings the stance foot's step earlier: it counts
    quick = landing((0.0, 0.1), keep_schedule=False)
    assert quick is not None and quick < 2.8 - 0.1


def test_without_keep_schedule_a_later_step_keeps_the_shift():
    """A retime that shifts the later steps (keep_schedule = false): the next step's nominal
    landing is the gait's single support from its own lift-off, so on the shifted plan's DCM its
    time is kept; with keep_schedule the nominal is the schedule's, and the step aims back at it."""
    plan = FootstepPlan.walk(WalkCommand(steps=6), FlatTerrain())
    omega = math.sqrt(G / 0.8)
    limits = ((-0.6, 0.6), (0.1, 0.4))
    index = int(plan.phase_at(2.1))  # left stance 2.0-2.8
    shifted = plan.retimed(index, 2.5, keep_schedule=False)
    nxt = index + 2  # right stance, 2.7-3.5 instead of 3.0-3.8
    phase = shifted.phases[nxt]
    assert phase.support is Support.RIGHT and (phase.start, phase.end) == pytest.approx((2.7, 3.5))
    f = phase.feet[1, :2]
    t = 2.8

    def timing(keep_schedule):
        settings = TimingSettings(adapt=True, keep_schedule=keep_schedule)
        return StepTiming(settings, plan, omega, 0.005, limits)

    moved = timing(False)
    nominal_end, step, offset = moved._targets(shifted, nxt, 1, 0)
    assert nominal_end == pytest.approx(3.5)
    assert np.allclose(step, (0.25, 0.2))
    state = np.zeros((3, 3))
    state[:2, 0] = f + (step + offset) * math.exp(omega * (t - nominal_end))
    state[2, 0] = 0.8
    assert moved.landing(t, state, shifted, nxt, f) is None  # on the shifted plan's DCM: kept
    kept = timing(True)
    assert kept._targets(shifted, nxt, 1, 0)[0] == pytest.approx(3.8)  # the schedule's landing
    back = kept.landing(t, state, shifted, nxt, f)
    assert back is not None and back > 3.5 + 0.1  # lands late, towards the old schedule


def test_online_nominal_step_is_found_after_a_retime_that_shifts_the_later_steps():
    """With the online planner, a retime that moves the later lift-offs (keep_schedule = false;
    or a late landing's shortest double support) leaves the gait-timed plan's later steps at other
    times: the next step is matched by index, its nominal landing its lift-off plus the gait's
    single support (keep_schedule = false) or the schedule's (with it)."""
    from vhwalkgen.footsteps.online import OnlineFootstepPlanner

    omega = math.sqrt(G / 0.8)
    limits = ((-0.6, 0.6), (0.1, 0.4))
    for keep, landing, lift_off, nominal in ((False, 1.6, 1.8, 2.6), (True, 1.95, 2.05, 2.8)):
        planner = OnlineFootstepPlanner(FlatTerrain())
        planner.command(0.0, 0.3)
        planner.plan(1.2)  # the left foot swings 1.0-1.8
        planner.retime(1.2, landing, keep_schedule=keep, min_double_support=0.1)
        plan = planner.plan(2.3)
        k = int(plan.phase_at(2.3))
        assert plan.phases[k].support is Support.LEFT
        assert plan.phases[k].start == pytest.approx(lift_off)  # the right foot's lift-off moved
        settings = TimingSettings(adapt=True, keep_schedule=keep)
        timing = StepTiming(settings, planner.nominal_plan, omega, 0.005, limits)
        targets = timing._targets(plan, k, 0, 1)
        assert targets is not None, keep
        assert targets[0] == pytest.approx(nominal)
        gait_timed = planner.nominal_plan().phases[k + 1].feet[1, :2]
        assert np.allclose(targets[1], gait_timed - plan.phases[k].feet[0, :2])


#: 90 deg (leftwards, towards the left stance foot) at the right foot's lift-off: the push of the
#: map's bisection (docs/push-recovery.md) that hold_stance recovers and the earlier rule did not.
STANCE_PUSH = (0.0, 0.3046875, 0.0)


@pytest.fixture(scope="module")
def stance_side():
    base = load_scenario("paper-sim1").replace(duration=5.0)
    out = {}
    for hold in (True, False):
        scenario = base.replace(timing=TimingSettings(adapt=True, hold_stance=hold))
        out[hold] = (scenario, simulate(scenario).log, pushed_run(scenario, STANCE_PUSH, PUSH_TIME))
    return out


def test_a_push_towards_the_stance_foot_lands_late_and_is_recovered(stance_side):
    scenario, nominal, log = stance_side[True]
    assert recovery_verdict(log, nominal, PUSH_TIME, scenario).recovered
    before = stance_side[False]
    verdict = recovery_verdict(before[2], before[1], PUSH_TIME, before[0])
    assert not verdict.recovered and not verdict.fall.fell  # absorbed, but not back to speed
    # the right foot lands 0.1 s late (the double support before the left foot's lift-off at
    # 3.0 s kept at its 0.1 s minimum), and the left foot's step keeps the plan's times
    t, support = log["t"], log["support"]
    switches = [
        (round(float(t[i]), 6), support[i]) for i in range(1, log.size) if support[i] != support[i - 1]
    ]
    after = [s for s in switches if s[0] > PUSH_TIME]
    assert after[:3] == [(2.9, "double"), (3.0, "right"), (3.8, "double")]
    assert log["phase_end"][int(round(2.5 / 0.005))] == pytest.approx(2.9)


def test_the_late_landing_keeps_the_physics(stance_side):
    scenario, _, log = stance_side[True]
    assert _zmp_outside(log, 0.1).max() <= 1e-9  # eq. 2 from the logged COM, in its box
    assert np.all(log["com_az"] + G > 0.0)
    height = log["com_z"] - log["support_z"]
    low, high = scenario.generator.bounds.com_height
    assert low - 0.01 <= height.min() and height.max() <= high + 0.01  # the band, within 1 cm
    terrain = scenario.generator.terrain
    for side in ("left", "right"):
        contact = np.array([sup in (side, "double") for sup in log["support"]])
        xyz = np.column_stack([log[f"{side}_{a}"] for a in "xyz"])
        still = contact[1:] & contact[:-1]
        assert np.max(np.abs(np.diff(xyz, axis=0)[still]), initial=0.0) <= 1e-12, side
        assert np.max(np.abs(xyz[contact, 2] - terrain.height(xyz[contact, 0], xyz[contact, 1]))) <= 1e-9
    left_minus_right = log["left_y"] - log["right_y"]
    double = np.asarray(log["support"] == "double")
    assert left_minus_right[double].min() >= 0.1 - 1e-6  # the feet did not cross
