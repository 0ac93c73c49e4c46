"""Turning: foot yaw in plans, yaw-rate commands, turned foot-distance rows and ZMP clamp, and the
turning-on-the-spot and circle walks checked from their logs."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from cases import make_case
from vhwalkgen import WalkingGenerator
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import Footstep, FootstepPlan, wrap_angle
from vhwalkgen.footsteps.velocity import VelocityCommand, advance_pose
from vhwalkgen.model.integrator import propagate
from vhwalkgen.model.zmp import clamp_next_zmp, zmp_from_state
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate
from vhwalkgen.terrain import FlatTerrain

G = 9.81


def rk4_pose(pose, velocity, span, steps=4000):
    """The body kinematics x' = R(theta) v, theta' = w integrated numerically (independent check)."""
    vx, vy, wz = velocity

    def f(p):
        c, s = math.cos(p[2]), math.sin(p[2])
        return np.array([c * vx - s * vy, s * vx + c * vy, wz])

    p, h = np.array(pose, dtype=float), span / steps
    for _ in range(steps):
        k1 = f(p)
        k2 = f(p + h / 2 * k1)
        k3 = f(p + h / 2 * k2)
        k4 = f(p + h * k3)
        p = p + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return p


@pytest.mark.parametrize(
    "velocity", [(0.3, 0.0, 0.0), (0.2, 0.05, 0.4), (0.0, 0.0, -0.5), (0.1, -0.1, 1e-12), (-0.2, 0.1, 0.3)]
)
def test_pose_advance_is_the_exact_arc(velocity):
    start = (0.4, -0.2, 2.5)
    assert np.allclose(advance_pose(start, velocity, 2.7), rk4_pose(start, velocity, 2.7), atol=1e-10)


def test_pose_integrates_piecewise_commands():
    command = VelocityCommand(segments=((0.0, 0.2, 0.0, 0.0), (2.0, 0.1, 0.0, 0.5), (4.0, 0.0, 0.1, 0.0)))
    expected = rk4_pose(rk4_pose(rk4_pose((0, 0, 0), (0.2, 0, 0), 2.0), (0.1, 0, 0.5), 2.0), (0, 0.1, 0), 1.5)
    assert np.allclose(command.pose(5.5), expected, atol=1e-10)
    assert np.allclose(command.speed(3.0), (0.1, 0.0, 0.5))


def test_three_column_segments_mean_no_turning():
    old = VelocityCommand(segments=((0.0, 0.3, 0.0),))
    new = VelocityCommand(segments=((0.0, 0.3, 0.0, 0.0),))
    assert old == new and all(s.yaw == 0.0 for s in old.footsteps())


def test_turning_on_the_spot_places_feet_across_the_heading():
    rate = 0.3
    command = VelocityCommand(segments=((0.0, 0.0, 0.0, rate),), duration=8.0, step_width=0.2)
    for step in command.footsteps():
        t_land = 1.0 + 0.8 + round((step.yaw / rate - 0.5 - 1.8) / 1.0) * 1.0
        assert step.yaw == pytest.approx(rate * (t_land + 0.5))  # the heading half a step ahead
        sign = 1.0 if step.side == "left" else -1.0
        # Half the width to the side of the foot's own heading, around the pivot (the origin).
        assert step.x == pytest.approx(-sign * 0.1 * math.sin(step.yaw), abs=1e-12)
        assert step.y == pytest.approx(sign * 0.1 * math.cos(step.yaw), abs=1e-12)


def test_circle_footsteps_straddle_the_circle():
    vx, rate = 0.2, 0.2  # radius 1 m around (0, 1)
    command = VelocityCommand(segments=((0.0, vx, 0.0, rate),), duration=20.0)
    for step in command.footsteps():
        radius = math.hypot(step.x, step.y - vx / rate)
        # The foot is half a period ahead along the tangent (0.1 m), so slightly outside r -+ w/2.
        expected = math.hypot(1.0 + (0.1 if step.side == "right" else -0.1), vx * 0.5)
        assert radius == pytest.approx(expected, abs=5e-3)


def test_yaw_rate_that_turns_past_the_feet_limit_is_refused():
    with pytest.raises(ConfigError, match=r"velocity.segments\[1\]\[3\]"):
        VelocityCommand(segments=((0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 2.0)))


def test_plan_crossing_check_uses_the_feet_frame():
    flat = FlatTerrain(0.0)
    # Facing -x: the left foot is at negative y. Accepted, though "left y > right y" fails in world.
    backwards = [Footstep("left", -0.25, -0.1, yaw=math.pi), Footstep("right", -0.5, 0.1, yaw=math.pi)]
    plan = FootstepPlan.from_footsteps(backwards, flat, left=(0.0, -0.1), right=(0.0, 0.1), yaw=math.pi)
    assert plan.turns and np.allclose(plan.phases[-1].yaw, math.pi)
    with pytest.raises(ConfigError, match="do not cross"):
        FootstepPlan.from_footsteps([Footstep("left", 0.25, -0.2)], flat)
    with pytest.raises(ConfigError, match=r"footsteps\[0\].*turned at most"):
        FootstepPlan.from_footsteps([Footstep("left", 0.0, 0.1, yaw=2.0)], flat)


def test_zmp_yaw_is_the_stance_foot_then_the_blend():
    flat = FlatTerrain(0.0)
    steps = [Footstep("left", 0.0, 0.1, yaw=0.6), Footstep("right", 0.0, -0.1, yaw=1.2)]
    plan = FootstepPlan.from_footsteps(steps, flat)
    # 0-1 s double support (both 0), 1-1.8 right stance (yaw 0), 1.8-2.0 double (0.6, 0), ...
    assert plan.zmp_yaw(0.5) == pytest.approx(0.0)
    assert plan.zmp_yaw(1.5) == pytest.approx(0.0)
    assert plan.zmp_yaw(1.9) == pytest.approx(0.3)  # midpoint of the feet in double support
    assert plan.zmp_yaw(2.5) == pytest.approx(0.6)  # left stance while the right swings
    moving = plan.zmp_yaw(np.array([1.8 + 1e-6, 1.9, 2.0 - 1e-6]), moving=True)
    assert np.allclose(moving, [0.0, 0.3, 0.6], atol=1e-4)  # right stance to left stance


def test_zmp_yaw_blends_across_the_pi_cut():
    flat = FlatTerrain(0.0)
    steps = [Footstep("left", -0.1, -0.1, yaw=-3.1)]
    plan = FootstepPlan.from_footsteps(steps, flat, left=(0.0, -0.1), right=(0.0, 0.1), yaw=3.1)
    blend = plan.zmp_yaw(10.0)  # final double support: midpoint of 3.1 and -3.1 through pi
    assert abs(wrap_angle(blend - math.pi)) < 1e-12


def test_foot_distance_rows_are_in_the_feet_frame():
    rng = np.random.default_rng(21)
    case = make_case(3, steps=10, phases=4)
    yaw = rng.uniform(-3.0, 3.0, (4, 1)) + np.array([[0.0, 0.4]])  # feet 0.4 rad apart
    horizon = replace(case.horizon, foot_yaw=yaw)
    generator = WalkingGenerator(case.config)
    cons = generator.constraints
    chi = generator.initial_guess(horizon) + rng.normal(scale=0.1, size=generator.layout.size)
    cons.set_tick(horizon)
    rows = cons.blocks["foot_distance"]
    values = (cons.A[rows.start : rows.stop] @ chi).reshape(2, 4)  # axis, phase
    feet = generator.layout.feet_of(chi)  # (M, 2, 3)
    for k in range(4):
        mean = yaw[k, 1] - 0.2
        c, s = math.cos(mean), math.sin(mean)
        d = feet[k, 0, :2] - feet[k, 1, :2]
        assert values[:, k] == pytest.approx([c * d[0] + s * d[1], -s * d[0] + c * d[1]], abs=1e-12)
    cons.set_tick(case.horizon)  # no yaw again: the world frame
    values = (cons.A[rows.start : rows.stop] @ chi).reshape(2, 4)
    assert np.allclose(values.T, feet[:, 0, :2] - feet[:, 1, :2], atol=1e-12)


def _zmp_after(state, jerk, tau, centre):
    after = propagate(state, jerk, tau)
    return zmp_from_state(after[:, 0], after[:, 2], centre[2]) - centre[:2]


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.0, math.pi / 2])
def test_turned_clamp_puts_the_next_zmp_in_the_turned_box(yaw):
    rng = np.random.default_rng(int(10 * abs(yaw)) + 1)
    bounds = ((-0.1, 0.1), (-0.05, 0.05))
    rot = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
    for _ in range(50):
        state = np.zeros((3, 3))
        state[:, 0] = (rng.normal(0, 0.05), rng.normal(0, 0.05), 0.8)
        state[:, 1] = rng.normal(0, 0.3, 3)
        state[:, 2] = rng.normal(0, 1.0, 3)
        jerk = rng.normal(0, 200.0, 3)
        centre = np.array([0.0, 0.0, 0.0])
        out = clamp_next_zmp(state, jerk, 0.005, centre, bounds, G, yaw=yaw)
        offset = rot @ _zmp_after(state, out, 0.005, centre)
        assert bounds[0][0] - 1e-9 <= offset[0] <= bounds[0][1] + 1e-9
        assert bounds[1][0] - 1e-9 <= offset[1] <= bounds[1][1] + 1e-9
        assert out[2] == jerk[2]
        before = rot @ _zmp_after(state, jerk, 0.005, centre)
        inside = bounds[0][0] <= before[0] <= bounds[0][1] and bounds[1][0] <= before[1] <= bounds[1][1]
        if inside:
            assert np.array_equal(out, jerk)


def _check_turning_log(log, bound=0.1):
    """The physical checks of a turning walk, computed here from the log."""
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    dx = log["com_x"] - lever * log["com_ax"] - log["support_x"]
    dy = log["com_y"] - lever * log["com_ay"] - log["support_y"]
    c, s = np.cos(log["support_yaw"]), np.sin(log["support_yaw"])
    box = np.stack([c * dx + s * dy, -s * dx + c * dy])  # the ZMP offset in the box frame
    assert np.max(np.abs(box)) <= bound + 1e-6
    assert np.all((log["status"] == "converged") | (log["status"] == "iteration_limit"))
    # Feet in contact: on the ground and still (the stance foot during single support).
    for side, stance in (("left", "left"), ("right", "right")):
        held = (log["support"] == stance) | (log["support"] == "double")
        both = held[1:] & held[:-1]
        for axis in "xy":
            moved = np.abs(np.diff(log[f"{side}_{axis}"]))[both]
            assert moved.max(initial=0.0) <= 1e-9
        assert np.max(np.abs(log[f"{side}_z"][held])) <= 1e-9


def test_turning_on_the_spot_turns_and_stays_inside():
    result = simulate(load_scenario("turn-in-place"))
    assert result.summary["outcome"] == "completed"
    log = result.log
    _check_turning_log(log)
    t = log["t"]
    heading = 0.5 * (log["left_yaw"] + log["right_yaw"])
    assert heading[np.searchsorted(t, 6.8)] == pytest.approx(0.3 * 5.5, abs=0.35)  # turned ~94 deg
    assert np.max(heading) > 1.4
    assert abs(heading[-1]) < 1e-9  # and back
    # On the spot: the COM sways between the feet (0.1 m to each side) around where it started.
    assert np.max(np.hypot(log["com_x"], log["com_y"])) < 0.1
    turning = (t > 2.0) & (t < 12.0)
    assert np.hypot(np.mean(log["com_x"][turning]), np.mean(log["com_y"][turning])) < 0.02
    # The box turned with the feet (not the paper's axis-aligned box).
    assert np.max(np.abs(log["support_yaw"])) > 1.4


def test_circle_walk_follows_the_circle():
    scenario = load_scenario("circle")
    # A quarter of the circle and the stop are enough; the shipped file walks the full circle.
    segments = ((0.0, 0.0, 0.0, 0.0), (1.0, 0.2, 0.0, 0.2), (9.0, 0.0, 0.0, 0.0))
    velocity = replace(scenario.velocity, segments=segments, duration=10.0)
    log = simulate(scenario.replace(velocity=velocity, duration=12.0)).log
    _check_turning_log(log)
    t = log["t"]
    walking = (t > 3.0) & (t < 9.0)
    radius = np.hypot(log["com_x"], log["com_y"] - 1.0)[walking]
    # On the 1 m circle around (0, 1), swaying sideways between the feet (0.1 m each side).
    assert np.all(np.abs(radius - 1.0) < 0.08)
    assert np.mean(radius) == pytest.approx(1.0, abs=0.015)
    # Progress along the circle at the commanded 0.2 m/s (0.2 rad/s at 1 m), sway averaged out.
    angle = np.unwrap(np.arctan2(log["com_y"] - 1.0, log["com_x"]))
    i, j = np.searchsorted(t, [3.0, 9.0])
    assert (angle[j] - angle[i]) / (t[j] - t[i]) == pytest.approx(0.2, abs=0.02)
    # Heading at the end: 8 s at 0.2 rad/s.
    assert log["left_yaw"][-1] == pytest.approx(1.6, abs=0.11)
    assert log["right_yaw"][-1] == pytest.approx(1.6, abs=0.11)


def test_joystick_scenario_replays_its_commands_online():
    from vhwalkgen.footsteps.velocity import VelocityCommand

    scenario = load_scenario("joystick")
    assert scenario.velocity is not None and scenario.velocity.online
    result = simulate(scenario)
    assert result.summary["outcome"] == "completed"
    log = result.log
    _check_turning_log(log)
    x, y, heading = VelocityCommand(segments=scenario.velocity.segments, duration=30.0).pose(22.0)
    assert log["com_x"][-1] == pytest.approx(x, abs=0.1) and log["com_y"][-1] == pytest.approx(y, abs=0.1)
    assert 0.5 * (log["left_yaw"][-1] + log["right_yaw"][-1]) == pytest.approx(heading, abs=0.05)
