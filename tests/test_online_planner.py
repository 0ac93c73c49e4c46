"""Online replanning from a velocity command that changes during the walk (a joystick)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.online import Gait, OnlineFootstepPlanner
from vhwalkgen.footsteps.plan import FootstepPlan
from vhwalkgen.footsteps.velocity import VelocityCommand
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.controller import WalkingController
from vhwalkgen.sim.loop import closed_loop
from vhwalkgen.sim.run import simulate
from vhwalkgen.terrain import FlatTerrain, SineTerrain

G = 9.81


def same_phase(a, b):
    return (
        a.support == b.support
        and a.start == b.start
        and a.end == b.end
        and np.array_equal(a.feet, b.feet)
        and np.array_equal(a.yaw, b.yaw)
    )


def phases_between(plan, start, stop):
    return [p for p in plan.phases if start <= p.start < stop]


def test_constant_command_online_equals_the_offline_plan():
    terrain = SineTerrain(0.3, 1.0)
    command = VelocityCommand(segments=((0.0, 0.2, 0.05, 0.15),), duration=12.0)
    offline = FootstepPlan.from_footsteps(command.footsteps(), terrain)
    planner = OnlineFootstepPlanner(terrain, lookahead=20.0, history=100.0)
    planner.command(0.0, 0.2, 0.05, 0.15)
    online = planner.plan(0.0)
    both = phases_between(offline, 0.0, 12.0)
    assert len(both) > 20
    for a in both:
        b = online.phases[int(online.phase_at(a.start))]
        assert a.support == b.support and a.start == pytest.approx(b.start, abs=1e-12)
        assert np.allclose(a.feet, b.feet, atol=1e-12) and np.allclose(a.yaw, b.yaw, atol=1e-12)


def test_a_new_command_moves_only_what_has_not_landed():
    planner = OnlineFootstepPlanner(FlatTerrain(0.0), lookahead=6.0, history=100.0)
    planner.command(0.0, 0.3)
    before = planner.plan(4.3)
    planner.command(4.3, 0.0, 0.1, 0.4)
    after = planner.plan(4.3)
    assert after is not before
    kept = phases_between(before, 0.0, 4.3 + 1e-9)
    assert kept and all(same_phase(p, after.phases[int(after.phase_at(p.start))]) for p in kept)
    # The first phase after the command differs (the swinging foot's reference landing moved).
    later = [p for p in after.phases if p.start > 4.3]
    old_later = [p for p in before.phases if p.start > 4.3]
    assert not np.array_equal(later[0].feet, old_later[0].feet)
    assert later[-1].yaw.max() > 0.4  # turning now
    # Nothing new to plan: the same object comes back.
    assert planner.plan(4.35) is after


def test_long_walks_keep_plans_small_and_consistent():
    reference = OnlineFootstepPlanner(FlatTerrain(0.0), lookahead=4.0, history=1e9)
    trimmed = OnlineFootstepPlanner(FlatTerrain(0.0), lookahead=4.0, history=3.0)
    for planner in (reference, trimmed):
        planner.command(0.0, 0.25, 0.0, 0.1)
    sizes = []
    for t in np.arange(0.0, 200.0, 0.5):
        if abs(t - 100.0) < 1e-9:
            for planner in (reference, trimmed):
                planner.command(t, -0.1, 0.05, -0.2)
        full, short = reference.plan(t), trimmed.plan(t)
        sizes.append(len(short.phases))
        # Around now (3 s back to the lookahead), the trimmed plan is the full one.
        for p in phases_between(short, t - 2.5, t + 4.0):
            q = full.phases[int(full.phase_at(p.start))]
            assert p.support == q.support and p.start == pytest.approx(q.start, abs=1e-9)
            assert np.allclose(p.feet, q.feet, atol=1e-9) and np.allclose(p.yaw, q.yaw, atol=1e-12)
    assert max(sizes) <= 20 and len(reference.plan(199.5).phases) > 350


def test_bad_commands_name_the_field():
    planner = OnlineFootstepPlanner(FlatTerrain(0.0))
    planner.command(2.0, 0.1)
    with pytest.raises(ConfigError, match="command.t"):
        planner.command(1.0, 0.2)
    with pytest.raises(ConfigError, match="command.yaw_rate"):
        planner.command(3.0, 0.0, 0.0, 5.0)
    with pytest.raises(ConfigError, match="command.forward"):
        planner.command(3.0, float("nan"))
    with pytest.raises(ConfigError, match="gait.step_width"):
        Gait(step_width=-0.1)


def test_set_plan_refuses_a_plan_that_changes_the_step_under_way():
    scenario = load_scenario("flat")
    controller, plant = closed_loop(scenario.replace(duration=2.0))
    for i in range(300):  # into the first single support (1.0-1.8 s)
        plant.advance(controller.tick(i * scenario.tick, plant.state).jerk)
    other = FootstepPlan.from_footsteps([], scenario.generator.terrain, initial_double_support=0.5)
    with pytest.raises(ConfigError, match="phase under way"):
        controller.set_plan(other, 1.5)


def _run(controller, plant, scenario, ticks, replace_at=None, replacement=None):
    outcomes = []
    for i in range(ticks):
        t = i * scenario.tick
        if i == replace_at:
            controller.set_plan(replacement, t)
        outcome = controller.tick(t, plant.state)
        plant.advance(outcome.jerk)
        outcomes.append(outcome)
    return outcomes


@pytest.mark.parametrize("moving", [False, True])
def test_a_replaced_plan_with_other_phase_indices_ticks_on_unchanged(moving):
    # The same walk without its first phase: every phase index differs by one, so whatever the
    # controller keeps per phase index (window phases, the previous window's first phase) must
    # follow the plan, not the index. (No pendulum reference: its filter would see the missing
    # first phase.)
    scenario = load_scenario("flat").replace(duration=3.0)
    ticks, at = 500, 300  # replaced at 1.5 s, in the first single support; two switches follow

    def loop():
        controller, plant = closed_loop(scenario.replace(paper_faithful=not moving))
        controller = WalkingController(
            controller.generator, controller.footsteps, moving_centre=moving, clamp_next_zmp=moving
        )
        return controller, plant

    controller, plant = loop()
    same = _run(controller, plant, scenario, ticks)
    controller, plant = loop()
    shorter = FootstepPlan(controller.footsteps.phases[1:])
    replaced = _run(controller, plant, scenario, ticks, at, shorter)
    assert controller.footsteps is shorter
    for a, b in zip(same, replaced, strict=True):
        assert np.array_equal(a.jerk, b.jerk) and np.array_equal(a.feet, b.feet)
        assert np.array_equal(a.com_reference, b.com_reference)


def test_a_replaced_plan_gives_its_own_footholds_from_the_next_tick():
    scenario = load_scenario("flat").replace(duration=3.0)
    controller, plant = closed_loop(scenario)
    horizons = []
    solve = controller.generator.solve

    def recording(horizon, **kwargs):
        horizons.append(horizon)
        return solve(horizon, **kwargs)

    controller.generator.solve = recording
    plan = controller.footsteps
    k = int(plan.phase_at(1.5))
    moved = [replace(p, feet=p.feet + [0.05, 0.0, 0.0]) if i > k else p for i, p in enumerate(plan.phases)]
    other = FootstepPlan(tuple(moved))
    _run(controller, plant, scenario, 302, 300, other)
    before, after = horizons[299], horizons[300]
    window = [min(k + m, len(plan.phases) - 1) for m in range(controller.generator.config.phases)]
    np.testing.assert_array_equal(before.foot_reference, [plan.phases[i].feet for i in window])
    np.testing.assert_array_equal(after.foot_reference, [other.phases[i].feet for i in window])
    assert not np.array_equal(before.foot_reference, after.foot_reference)


def test_joystick_walk_follows_each_command_when_it_arrives():
    scenario = load_scenario("start-stop")
    online = scenario.replace(velocity=replace(scenario.velocity, online=True))
    result = simulate(online)
    log = result.log
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    zx = log["com_x"] - lever * log["com_ax"] - log["support_x"]
    zy = log["com_y"] - lever * log["com_ay"] - log["support_y"]
    assert np.max(np.maximum(np.abs(zx), np.abs(zy))) <= 0.1 + 1e-6
    assert np.all((log["status"] == "converged") | (log["status"] == "iteration_limit"))
    t = log["t"]

    def mean_vx(a, b):
        return float(np.mean(log["com_vx"][(t >= a) & (t < b)]))

    # It learns of each change only when it comes, and still follows within about a second.
    assert mean_vx(3.0, 6.0) == pytest.approx(0.3, abs=0.03)
    assert abs(mean_vx(7.0, 8.0)) < 0.05
    assert mean_vx(9.0, 12.0) == pytest.approx(-0.2, abs=0.03)
    assert abs(log["com_vx"][-1]) < 0.05
    # The walk goes on stepping in place after the last command (online plans do not end).
    assert result.summary["steps_planned"] > result.summary["steps_landed"] >= 14


def test_replanning_keeps_the_phase_under_way_for_any_gait_timing():
    """Odd durations: times summed in different orders must still match (within 1 ns)."""
    gait = Gait(single_support=0.7, double_support=0.15, initial_double_support=0.35)
    planner = OnlineFootstepPlanner(FlatTerrain(0.0), gait, lookahead=3.0, history=1.7)
    previous = planner.plan(0.0)
    rng = np.random.default_rng(3)
    for i in range(1, 12000):
        t = 0.005 * i
        if i % 450 == 0:
            planner.command(t, rng.uniform(-0.2, 0.3), rng.uniform(-0.1, 0.1), rng.uniform(-0.4, 0.4))
        plan = planner.plan(t)
        if plan is not previous:
            a = previous.phases[int(previous.phase_at(t))]
            b = plan.phases[int(plan.phase_at(t))]
            assert a.support is b.support and abs(a.start - b.start) <= 1e-9
            assert abs(a.end - b.end) <= 1e-9 or a.end == b.end
            previous = plan
    assert planner.replans > 20


def _pushed_joystick_walk(follow: bool):
    from vhwalkgen.sim.plant import Impulse

    scenario = load_scenario("flat").replace(
        velocity=VelocityCommand(segments=((0.0, 0.2, 0.0, 0.0),), online=True),
        disturbances=(Impulse(4.3, (0.0, 0.35, 0.0)),),  # sideways, early in a right stance
        duration=10.0,
    )
    controller, plant = closed_loop(scenario)
    assert controller.planner is not None
    controller.planner.follow_landings = follow
    controller.planner.command(0.0, 0.2)
    ys, statuses = [], set()
    for i in range(scenario.ticks):
        outcome = controller.tick(i * scenario.tick, plant.state)
        statuses.add(outcome.plan.status.value)
        plant.advance(outcome.jerk)
        ys.append(plant.state[1, 0])
    return np.array(ys), statuses


def test_a_pushed_joystick_walk_carries_on_from_where_it_is():
    """Velocity commands say how to move, not where to be: after a sideways push the walk goes on
    along a shifted line; with follow_landings off it walks back to the old path."""
    follow, statuses = _pushed_joystick_walk(True)
    back, _ = _pushed_joystick_walk(False)
    assert statuses <= {"converged", "iteration_limit"}
    late_follow, late_back = follow[-400:].mean(), back[-400:].mean()  # the last 2 s
    assert abs(late_back) < 0.03  # returned to y = 0
    assert late_follow > 0.2  # stayed where the push took it (about 0.3 m)
    # And it kept walking straight there: no lateral drift in the last 2 s.
    assert abs(follow[-1] - follow[-400]) < 0.03


def test_sideways_commands_never_cross_the_feet():
    """Walking right, the left foot steps in beside the right one (half the width away)."""
    command = VelocityCommand(segments=((0.0, 0.0, -0.3, 0.0),), duration=6.0)
    steps = command.footsteps()
    plan = FootstepPlan.from_footsteps(steps, FlatTerrain(0.0))  # would raise on crossed feet
    assert steps[0].side == "left" and steps[0].y == pytest.approx(-0.1 + 0.1)
    for phase in plan.phases:
        assert phase.feet[0, 1] - phase.feet[1, 1] >= 0.1 - 1e-12
    assert plan.phases[-1].feet[:, 1].mean() < -1.0  # and it does walk right


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(0.0, 3.0),
            st.floats(-0.6, 0.6),
            st.floats(-0.6, 0.6),
            st.floats(-0.78, 0.78),  # within MAX_TURN_PER_STEP per 1 s step
        ),
        min_size=1,
        max_size=6,
    )
)
def test_any_command_sequence_gives_valid_plans(commands):
    """Random joystick input: every plan builds (no crossed or over-turned feet), times go on."""
    planner = OnlineFootstepPlanner(FlatTerrain(0.0))
    t = 0.0
    for gap, forward, lateral, yaw_rate in commands:
        t += gap
        planner.command(t, forward, lateral, yaw_rate)
        plan = planner.plan(t)
        for phase in plan.phases:
            difference = (phase.yaw[0] - phase.yaw[1] + np.pi) % (2 * np.pi) - np.pi
            mean = phase.yaw[1] + difference / 2
            offset = phase.feet[0, :2] - phase.feet[1, :2]
            assert -np.sin(mean) * offset[0] + np.cos(mean) * offset[1] > 0.0


def test_a_turn_commanded_while_standing_is_taken_at_most_45_degrees_a_step():
    from vhwalkgen.footsteps.velocity import MAX_TURN_PER_STEP

    planner = OnlineFootstepPlanner(FlatTerrain(0.0), lookahead=20.0)
    planner.command(0.0, 0.0, 0.0, 0.7)  # the heading runs 1.26 rad ahead before the first landing
    plan = planner.plan(0.0)
    yaws = [p.yaw.copy() for p in plan.phases if p.support.value == "double"]
    apart = [abs(y[0] - y[1]) for y in yaws]  # each landing against the standing foot
    assert max(apart) <= MAX_TURN_PER_STEP + 1e-12
    assert yaws[1].max() == pytest.approx(MAX_TURN_PER_STEP)  # the first step is held to the limit
    # The feet gain 0.085 rad a step on the heading (0.7 rad/s, half a step ahead) and catch up.
    last = plan.phases[-1]
    assert last.yaw.max() == pytest.approx(0.7 * (last.start + 0.5), abs=1e-9)
    lag = [0.7 * (p.start + 0.5) - p.yaw.max() for p in plan.phases[2::2]]
    assert all(b <= a + 1e-12 for a, b in zip(lag, lag[1:], strict=False))


def test_halt_lands_the_foot_in_the_air_beside_the_other_and_stands():
    planner = OnlineFootstepPlanner(FlatTerrain(0.0))
    planner.command(0.0, 0.3)
    planner.plan(0.0)
    planner.halt(2.4)  # the right foot is in the air (lift-off 2.0 s, landing 2.8 s)
    plan = planner.plan(2.4)
    assert planner.halted and math.isinf(plan.phases[-1].end)
    final = plan.phases[-1]
    assert final.start == pytest.approx(2.8)  # it lands on time, and that is the last step
    left, right = final.feet[0, :2], final.feet[1, :2]
    assert right == pytest.approx(left - np.array([0.0, 0.2]))  # beside the left foot, step width apart
    assert planner.plan(50.0) is plan  # nothing more is planned while halted


def test_a_halted_walk_resumes_at_the_next_command():
    planner = OnlineFootstepPlanner(FlatTerrain(0.0))
    planner.command(0.0, 0.3)
    planner.plan(0.0)
    planner.halt(3.9)  # in the double support 3.8-4.0 s: nothing in the air
    stopped = planner.plan(3.9)
    assert math.isinf(stopped.phases[-1].end) and stopped.phases[-1].start == pytest.approx(3.8)
    planner.command(7.25, 0.2)
    walking = planner.plan(7.25)
    index = int(walking.phase_at(7.0))
    standing = walking.phases[index]
    assert standing.start == pytest.approx(3.8) and standing.end == pytest.approx(7.45)  # +0.2 s to shift
    nxt = walking.phases[index + 1]
    assert nxt.support.value != "double" and nxt.end - nxt.start == pytest.approx(0.8)
    assert walking.phases[-1].start >= 7.25 + planner.lookahead - 1e-9  # stepping on, as far ahead as usual


def test_joystick_walk_halts_and_resumes_in_closed_loop():
    scenario = load_scenario("flat").replace(
        velocity=VelocityCommand(segments=((0.0, 0.25, 0.0, 0.0),), online=True), duration=12.0
    )
    controller, plant = closed_loop(scenario)
    planner = controller.planner
    assert planner is not None
    planner.command(0.0, 0.25)
    xs, statuses = [], set()
    for i in range(scenario.ticks):
        t = i * scenario.tick
        if abs(t - 4.5) < 1e-9:
            planner.halt(t)
        if abs(t - 8.0) < 1e-9:
            planner.command(t, 0.25)
        outcome = controller.tick(t, plant.state)
        statuses.add(outcome.plan.status.value)
        plant.advance(outcome.jerk)
        xs.append((t, plant.state[0, 0], plant.state[0, 1]))
    log = np.array(xs)
    assert statuses <= {"converged", "iteration_limit"}
    standing = (log[:, 0] > 6.8) & (log[:, 0] < 8.0)
    assert np.ptp(log[standing, 1]) < 0.01 and np.max(np.abs(log[standing, 2])) < 0.3  # it stood
    moving = log[:, 0] > 10.0
    assert np.mean(np.diff(log[moving, 1])) / scenario.tick == pytest.approx(0.25, abs=0.08)  # walks on


def test_gait_of_a_velocity_command_takes_its_five_fields() -> None:
    command = VelocityCommand(
        step_width=0.25,
        single_support=0.7,
        double_support=0.3,
        initial_double_support=0.5,
        first_swing="right",
    )
    assert Gait.of(command) == Gait(0.25, 0.7, 0.3, 0.5, "right")
    assert Gait.of(Gait()) == Gait()


def test_retime_moves_the_landing_of_the_step_in_the_air_and_keeps_it_through_commands():
    planner = OnlineFootstepPlanner(FlatTerrain())
    planner.command(0.0, 0.3)
    before = planner.plan(1.2)  # the left foot swings 1.0-1.8
    k = int(before.phase_at(1.2))
    landing = before.phases[k + 1].feet[0].copy()
    planner.retime(1.2, 1.5)
    after = planner.plan(1.2)
    j = int(after.phase_at(1.2))
    assert (after.phases[j].start, after.phases[j].end) == (1.0, 1.5)
    assert after.phases[j + 1].start == 1.5 and after.phases[j + 1].end == pytest.approx(2.0)
    assert np.array_equal(after.phases[j + 1].feet[0], landing)  # the position is kept
    later = [(p.support, round(p.start, 9), round(p.end, 9)) for p in after.phases[j + 2 :]]
    assert later == [(p.support, round(p.start, 9), round(p.end, 9)) for p in before.phases[k + 2 :]]
    # the plan with the gait's timing is the one before the retime
    nominal = planner.nominal_plan()
    assert all(same_phase(a, b) for a, b in zip(nominal.phases, before.phases, strict=True))
    # a command while the retimed foot is in the air keeps its landing time, replans the rest
    planner.command(1.3, 0.1, 0.0, 0.2)
    turned = planner.plan(1.3)
    j = int(turned.phase_at(1.3))
    assert turned.phases[j].end == pytest.approx(1.5) and turned.phases[j + 1].end == pytest.approx(2.0)
    assert not np.allclose(turned.phases[j + 1].feet[0], landing)
    # the landing is found where it happened (follow_landings) and the walk goes on
    planner.landed(1.5, 0, turned.phases[j + 1].feet[0, :2] + (0.02, 0.0))
    assert planner.plan(1.6).phases[int(planner.plan(1.6).phase_at(1.6))].feet[0, 0] == pytest.approx(
        turned.phases[j + 1].feet[0, 0] + 0.02
    )
    with pytest.raises(ConfigError, match="retime.t"):
        planner.retime(1.9, 2.0)  # both feet down
    with pytest.raises(ConfigError, match="retime.landing"):
        planner.retime(2.1, 1.95)  # before the right foot's lift-off at 2.0


def test_retime_without_the_schedule_shifts_the_later_steps():
    planner = OnlineFootstepPlanner(FlatTerrain())
    planner.command(0.0, 0.3)
    before = planner.plan(1.2)
    planner.retime(1.2, 1.6, keep_schedule=False)
    after = planner.plan(1.2)
    k = int(before.phase_at(1.2))
    assert [p.start for p in after.phases[k + 1 : k + 6]] == pytest.approx(
        [p.start - 0.2 for p in before.phases[k + 1 : k + 6]]
    )
    # keep_schedule with a late landing: the double support keeps its minimum, the rest shifts
    late = OnlineFootstepPlanner(FlatTerrain())
    late.command(0.0, 0.3)
    late.plan(1.2)
    late.retime(1.2, 1.95, min_double_support=0.1)
    moved = late.plan(1.2)
    assert moved.phases[k + 1].end == pytest.approx(2.05) and moved.phases[k + 2].start == pytest.approx(2.05)
