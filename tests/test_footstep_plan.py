"""FootstepPlan: phase tiling, footholds, the switch convention, preview windows, support centres
and the capture point (checked against an independent quadrature)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import FINAL_TRANSITION, Footstep, FootstepPlan, WalkCommand
from vhwalkgen.footsteps.support import Support
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain

SINE = SineTerrain(amplitude=0.3, wavenumber=1.0)
OMEGA = math.sqrt(9.81 / 0.8)
L, R = 0, 1


def sine_height(x):
    return 0.3 * np.sin(x)


@pytest.fixture(scope="module")
def paper_plan() -> FootstepPlan:
    return FootstepPlan.walk(WalkCommand(), SINE)


def explicit_steps() -> list[Footstep]:
    # uneven lengths, widths and timings, right foot first
    return [
        Footstep("right", 0.20, -0.12, single_support=0.7, double_support=0.3),
        Footstep("left", 0.45, 0.09, single_support=0.9, double_support=0.15),
        Footstep("right", 0.60, -0.14, single_support=0.6, double_support=0.25),
        Footstep("left", 0.95, 0.11, single_support=0.8, double_support=0.4),  # its double support never ends
    ]


@pytest.fixture(scope="module")
def explicit_plan() -> FootstepPlan:
    return FootstepPlan.from_footsteps(
        explicit_steps(), SINE, left=(0.05, 0.1), right=(0.0, -0.1), initial_double_support=0.6
    )


def switch_times(plan: FootstepPlan) -> np.ndarray:
    return np.array([p.start for p in plan.phases[1:]])


# --------------------------------------------------------------------------------------------
# walk / from_footsteps
# --------------------------------------------------------------------------------------------


def test_walk_tiles_time_from_zero_to_infinity(paper_plan: FootstepPlan) -> None:
    phases = paper_plan.phases
    assert len(phases) == 2 * 13 + 1
    assert phases[0].start == 0.0
    for a, b in zip(phases[:-1], phases[1:], strict=True):
        assert a.end == b.start
        assert a.end > a.start
    assert math.isinf(phases[-1].end) and phases[-1].support is Support.DOUBLE
    # durations: 1.0 s standing, then 0.8 s single / 0.2 s double support
    durations = [p.end - p.start for p in phases[:-1]]
    assert durations[0] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(durations[1::2], 0.8, atol=1e-12)
    np.testing.assert_allclose(durations[2::2], 0.2, atol=1e-12)
    assert paper_plan.duration == pytest.approx(1.0 + 13 * 0.8 + 12 * 0.2, abs=1e-12)
    # left swings first: the right foot supports the first step, then they alternate
    singles = [p.support for p in phases[1::2]]
    assert singles == [Support.RIGHT if k % 2 == 0 else Support.LEFT for k in range(13)]
    assert all(p.support is Support.DOUBLE for p in phases[0::2])


def test_walk_footholds_geometry_and_terrain(paper_plan: FootstepPlan) -> None:
    final = paper_plan.phases[-1].feet
    for p in paper_plan.phases:
        np.testing.assert_allclose(p.feet[:, 2], sine_height(p.feet[:, 0]), atol=1e-15, rtol=0)
        np.testing.assert_array_equal(p.feet[:, 1], [0.1, -0.1])
    # landing k (k = 1..13) puts the swinging foot at x = 0.25 k
    landings = [p.feet for p in paper_plan.phases[2::2]]
    for k, feet in enumerate(landings, start=1):
        swing = L if k % 2 == 1 else R
        assert feet[swing, 0] == pytest.approx(0.25 * k, abs=1e-12)
    # 13 steps: the left foot ends at 3.25 m, the right at 3.0 m
    np.testing.assert_allclose(final[:, 0], [3.25, 3.0], atol=1e-12)


@pytest.mark.parametrize("plan_name", ["paper_plan", "explicit_plan"])
def test_swinging_foot_keeps_lift_off_and_lands_in_next_phase(
    plan_name: str, request: pytest.FixtureRequest
) -> None:
    plan: FootstepPlan = request.getfixturevalue(plan_name)
    phases = plan.phases
    for k in range(1, len(phases) - 1):
        p = phases[k]
        if p.support is Support.DOUBLE:
            continue
        stance = L if p.support is Support.LEFT else R
        swing = 1 - stance
        before, after = phases[k - 1], phases[k + 1]
        np.testing.assert_array_equal(p.feet[swing], before.feet[swing])  # lift-off position
        np.testing.assert_array_equal(p.feet[stance], before.feet[stance])
        np.testing.assert_array_equal(after.feet[stance], p.feet[stance])  # the stance foot does not move
        assert after.support is Support.DOUBLE
        assert np.abs(after.feet[swing, :2] - p.feet[swing, :2]).max() > 0.1  # it landed elsewhere


def test_from_footsteps_durations_and_landings(explicit_plan: FootstepPlan) -> None:
    steps = explicit_steps()
    phases = explicit_plan.phases
    assert len(phases) == 2 * len(steps) + 1
    assert phases[0].start == 0.0 and phases[0].end == pytest.approx(0.6)
    np.testing.assert_array_equal(phases[0].feet[:, :2], [[0.05, 0.1], [0.0, -0.1]])
    t = 0.6
    for k, step in enumerate(steps):
        single, double = phases[2 * k + 1], phases[2 * k + 2]
        side = 0 if step.side == "left" else 1
        assert single.support is (Support.RIGHT if side == 0 else Support.LEFT)
        assert single.start == pytest.approx(t, abs=1e-12)
        assert single.end - single.start == pytest.approx(step.single_support, abs=1e-12)
        t += step.single_support
        assert double.start == pytest.approx(t, abs=1e-12)
        if k + 1 < len(steps):
            assert double.end - double.start == pytest.approx(step.double_support, abs=1e-12)
            t += step.double_support
        else:
            assert math.isinf(double.end)
        np.testing.assert_allclose(
            double.feet[side], [step.x, step.y, sine_height(step.x)], atol=1e-15, rtol=0
        )
    for p in phases:
        np.testing.assert_allclose(p.feet[:, 2], sine_height(p.feet[:, 0]), atol=1e-15, rtol=0)


def test_no_steps_is_one_endless_double_support() -> None:
    plan = FootstepPlan.from_footsteps([], SINE, left=(1.0, 0.3), right=(1.2, 0.1))
    assert len(plan.phases) == 1
    only = plan.phases[0]
    assert only.support is Support.DOUBLE and only.start == 0.0 and math.isinf(only.end)
    np.testing.assert_allclose(
        only.feet, [[1.0, 0.3, sine_height(1.0)], [1.2, 0.1, sine_height(1.2)]], atol=1e-15
    )
    assert plan.duration == 0.0
    plan = FootstepPlan.walk(WalkCommand(steps=0), FlatTerrain(0.2))
    assert len(plan.phases) == 1 and np.all(plan.phases[0].feet[:, 2] == 0.2)


def test_crossing_feet_are_refused_naming_the_step() -> None:
    # the second step puts the right foot left of the left foot
    steps = [Footstep("left", 0.25, 0.1), Footstep("right", 0.5, 0.15)]
    with pytest.raises(ConfigError) as caught:
        FootstepPlan.from_footsteps(steps, SINE)
    assert caught.value.field == "footsteps[1]"
    assert "cross" in str(caught.value)
    # touching (equal y) counts as crossing too
    with pytest.raises(ConfigError) as caught:
        FootstepPlan.from_footsteps([Footstep("left", 0.25, -0.1)], SINE)
    assert caught.value.field == "footsteps[0]"


def test_same_foot_twice_is_refused_naming_the_side() -> None:
    steps = [Footstep("left", 0.25, 0.1), Footstep("right", 0.5, -0.1), Footstep("right", 0.75, -0.1)]
    with pytest.raises(ConfigError) as caught:
        FootstepPlan.from_footsteps(steps, SINE)
    assert caught.value.field == "footsteps[2].side"
    assert caught.value.value == "right"


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"steps": -1}, "walk.steps"),
        ({"steps": 2.5}, "walk.steps"),
        ({"steps": True}, "walk.steps"),
        ({"step_length": float("nan")}, "walk.step_length"),
        ({"step_length": "0.25"}, "walk.step_length"),
        ({"step_width": 0.0}, "walk.step_width"),
        ({"step_width": -0.2}, "walk.step_width"),
        ({"single_support": 0.0}, "walk.single_support"),
        ({"double_support": -0.2}, "walk.double_support"),
        ({"initial_double_support": float("inf")}, "walk.initial_double_support"),
        ({"first_swing": "both"}, "walk.first_swing"),
        ({"start_x": None}, "walk.start_x"),
    ],
)
def test_bad_walk_command_names_the_field(changes: dict, field: str) -> None:
    with pytest.raises(ConfigError) as caught:
        WalkCommand(**changes)
    assert caught.value.field == field
    assert str(caught.value).startswith(f"{field}: got ")


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"side": "up", "x": 0.2, "y": 0.1}, "footstep.side"),
        ({"side": "left", "x": float("inf"), "y": 0.1}, "footstep.x"),
        ({"side": "left", "x": 0.2, "y": 0.1, "single_support": 0.0}, "footstep.single_support"),
        ({"side": "left", "x": 0.2, "y": 0.1, "double_support": -1.0}, "footstep.double_support"),
    ],
)
def test_bad_footstep_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ConfigError) as caught:
        Footstep(**kwargs)
    assert caught.value.field == field


def test_bad_plan_arguments_name_the_field() -> None:
    with pytest.raises(ConfigError) as caught:
        FootstepPlan.from_footsteps([], SINE, initial_double_support=0.0)
    assert caught.value.field == "plan.initial_double_support"
    with pytest.raises(ConfigError) as caught:
        FootstepPlan.from_footsteps([], SINE, left=(0.0,))
    assert caught.value.field == "plan.left"


# --------------------------------------------------------------------------------------------
# phase_at
# --------------------------------------------------------------------------------------------


def test_phase_at_boundary_convention(explicit_plan: FootstepPlan) -> None:
    for k, start in enumerate(switch_times(explicit_plan), start=1):
        assert explicit_plan.phase_at(start) == k
        assert explicit_plan.phase_at(start + 1e-12) == k
        assert explicit_plan.phase_at(start - 0.5e-9) == k  # within 1 ns: the new phase
        assert explicit_plan.phase_at(start - 0.99e-9) == k
        assert explicit_plan.phase_at(start - 2e-9) == k - 1  # beyond 1 ns: still the old one
        mid = 0.5 * (explicit_plan.phases[k - 1].start + start)
        assert explicit_plan.phase_at(mid) == k - 1
    assert explicit_plan.phase_at(0.0) == 0
    assert explicit_plan.phase_at(-3.0) == 0
    assert explicit_plan.phase_at(1e6) == len(explicit_plan.phases) - 1


def test_phase_at_vectorised_matches_scalar(explicit_plan: FootstepPlan) -> None:
    t = np.concatenate([np.linspace(-1.0, 8.0, 901), switch_times(explicit_plan) - 0.5e-9])
    got = explicit_plan.phase_at(t)
    assert got.shape == t.shape
    np.testing.assert_array_equal(got, [explicit_plan.phase_at(float(x)) for x in t])
    # and it agrees with the phases' own [start, end) intervals (away from the 1 ns band)
    for x, k in zip(t, got, strict=True):
        p = explicit_plan.phases[k]
        assert p.start - 1e-9 <= max(x, 0.0) < p.end - 1e-9 + 1e-15


# --------------------------------------------------------------------------------------------
# window
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("plan_name", ["paper_plan", "explicit_plan"])
def test_window_covers_the_preview_grid(plan_name: str, request: pytest.FixtureRequest) -> None:
    plan: FootstepPlan = request.getfixturevalue(plan_name)
    steps, dt, phases = 16, 0.1, 5
    last = len(plan.phases) - 1
    for t in np.arange(0.0, plan.duration + 2.0, 0.005):
        w = plan.window(float(t), steps, dt, phases)
        first = plan.phase_at(float(t))
        np.testing.assert_allclose(w.step_time, t + dt * np.arange(1, steps + 1), atol=1e-12, rtol=0)
        np.testing.assert_array_equal(w.phase_index, np.minimum(first + np.arange(phases), last))
        assert w.preview_phase.shape == (steps,)
        assert w.preview_phase.min() >= 0 and w.preview_phase.max() < phases
        assert np.all(np.diff(w.preview_phase) >= 0)
        assert np.all(np.diff(w.preview_phase) <= 1)  # no phase of the plan skipped
        np.testing.assert_array_equal(w.phase_index[w.preview_phase], plan.phase_at(w.step_time))
        assert w.support == tuple(plan.phases[i].support for i in w.phase_index)
        assert w.foot_reference.shape == (phases, 2, 3)
        for m, i in enumerate(w.phase_index):
            np.testing.assert_array_equal(w.foot_reference[m], plan.phases[i].feet)


@pytest.mark.parametrize("moving", [False, True])
@pytest.mark.parametrize("turning", [False, True])
def test_window_samples_its_extra_times_as_the_plan_does(moving: bool, turning: bool) -> None:
    steps = [replace(s, yaw=0.1 * k if turning else 0.0) for k, s in enumerate(explicit_steps())]
    plan = FootstepPlan.from_footsteps(steps, SINE, left=(0.05, 0.1), right=(0.0, -0.1))
    extra = (0.005, 0.0, 0.5, 2.0)
    for t in np.arange(0.0, plan.duration + 2.0, 0.005):
        w = plan.window(float(t), 16, 0.1, 5, extra=extra, moving=moving)
        plain = plan.window(float(t), 16, 0.1, 5)
        np.testing.assert_array_equal(w.step_time, plain.step_time)
        np.testing.assert_array_equal(w.preview_phase, plain.preview_phase)
        np.testing.assert_array_equal(w.times, np.concatenate([w.step_time, t + np.array(extra)]))
        np.testing.assert_array_equal(w.sample_time, w.times[16:])
        first = plan.phase_at(float(t))
        np.testing.assert_array_equal(w.sample_phase, np.minimum(plan.phase_at(w.sample_time) - first, 4))
        np.testing.assert_array_equal(w.centre_weights, plan.centre_weights(w.times, moving=moving))
        if turning:
            np.testing.assert_array_equal(w.zmp_yaw, plan.zmp_yaw(w.times, moving=moving))
        else:
            assert w.zmp_yaw is None
        # the arrays of the window's phases are the plan's, shared and read-only
        assert w.foot_reference is plain.foot_reference and w.phase_index is plain.phase_index
        assert not (w.foot_reference.flags.writeable or w.foot_yaw.flags.writeable)


@pytest.mark.parametrize("moving", [False, True])
def test_window_compiled_and_numpy_sampling_agree_bit_for_bit(moving: bool, monkeypatch) -> None:
    """The compiled phase search and centre weights against phase_at and centre_weights, switches included."""
    plan = FootstepPlan.from_footsteps(explicit_steps(), SINE, left=(0.05, 0.1), right=(0.0, -0.1))
    switches = np.array([phase.start for phase in plan.phases[1:]])
    times = np.concatenate(
        [np.arange(-0.2, plan.duration + 2.0, 0.0037), switches, switches - 1e-10, switches + 1e-10]
    )
    extra = (0.005, 0.0, 0.5, 2.0, 1e-9)
    compiled = [plan.window(float(t), 16, 0.1, 6, extra=extra, moving=moving) for t in times]
    centre = plan.centre(times, moving=moving)  # (all times at once: the pendulum reference's use)
    monkeypatch.setattr(FootstepPlan, "_sampled", lambda self, times, moving, first: None)  # (NumPy)
    np.testing.assert_array_equal(centre, plan.centre(times, moving=moving))
    for t, w in zip(times, compiled, strict=True):
        reference = plan.window(float(t), 16, 0.1, 6, extra=extra, moving=moving)
        for name in ("phase_index", "preview_phase", "sample_phase", "centre_weights", "times"):
            np.testing.assert_array_equal(getattr(w, name), getattr(reference, name), err_msg=f"{name} t={t}")
        assert w.support == reference.support


def test_window_grid_point_within_a_nanosecond_of_a_switch_is_in_the_new_phase(
    paper_plan: FootstepPlan,
) -> None:
    # grid point 3 falls 0.1 ns before the first switch (t = 1.0 s)
    t = 1.0 - 3 * 0.1 - 1e-10
    w = paper_plan.window(t, 16, 0.1, 5)
    assert w.step_time[2] < 1.0
    assert w.preview_phase[1] == 0 and w.preview_phase[2] == 1
    # floating-point noise either way of the switch
    for t in (0.7, 0.7000000000000001, 0.6999999999999998):
        w = paper_plan.window(t, 16, 0.1, 5)
        assert w.preview_phase[2] == 1


def test_window_with_too_few_phases_raises(paper_plan: FootstepPlan) -> None:
    # from t = 1.79 s the 1.6 s preview reaches 5 phases:
    # the end of a single support, double, single, double, single
    paper_plan.window(1.79, 16, 0.1, 5)
    with pytest.raises(ConfigError) as caught:
        paper_plan.window(1.79, 16, 0.1, 4)
    assert caught.value.field == "phases"
    assert caught.value.value == 4
    assert ">= 5 phases" in caught.value.allowed
    # M = 5 suffices at every tick of the paper gait, M = 4 does not
    failures = 0
    for t in np.arange(0.0, paper_plan.duration + 1.0, 0.005):
        paper_plan.window(float(t), 16, 0.1, 5)
        try:
            paper_plan.window(float(t), 16, 0.1, 4)
        except ConfigError:
            failures += 1
    assert failures > 0


# --------------------------------------------------------------------------------------------
# centre_weights, centre
# --------------------------------------------------------------------------------------------


def dense_times(plan: FootstepPlan) -> np.ndarray:
    return np.linspace(-0.5, plan.duration + FINAL_TRANSITION + 1.0, 200_001)


@pytest.mark.parametrize("moving", [False, True])
@pytest.mark.parametrize("plan_name", ["paper_plan", "explicit_plan"])
def test_weights_sum_to_one_and_ignore_a_swinging_foot(
    plan_name: str, moving: bool, request: pytest.FixtureRequest
) -> None:
    plan: FootstepPlan = request.getfixturevalue(plan_name)
    t = dense_times(plan)
    w = plan.centre_weights(t, moving=moving)
    assert w.shape == (t.size, 2)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-15, rtol=0)
    assert w.min() >= 0.0 and w.max() <= 1.0
    support = [plan.phases[k].support for k in plan.phase_at(t)]
    left_swings = np.array([s is Support.RIGHT for s in support])
    right_swings = np.array([s is Support.LEFT for s in support])
    assert left_swings.any() and right_swings.any()
    assert np.all(w[left_swings, L] == 0.0) and np.all(w[left_swings, R] == 1.0)
    assert np.all(w[right_swings, R] == 0.0) and np.all(w[right_swings, L] == 1.0)


def test_fixed_weights_are_stance_or_midpoint(explicit_plan: FootstepPlan) -> None:
    for p in explicit_plan.phases:
        end = p.end if math.isfinite(p.end) else p.start + 5.0
        t = np.linspace(p.start, end - 2e-9, 50)
        expected = {Support.LEFT: (1.0, 0.0), Support.RIGHT: (0.0, 1.0), Support.DOUBLE: (0.5, 0.5)}[
            p.support
        ]
        np.testing.assert_array_equal(explicit_plan.centre_weights(t), np.tile(expected, (50, 1)))
        # the centre: the stance foot, or the midpoint of the feet
        c = explicit_plan.centre(t)
        np.testing.assert_allclose(c, np.tile(np.asarray(expected) @ p.feet, (50, 1)), atol=1e-15, rtol=0)


def test_fixed_centre_jumps_at_switches(paper_plan: FootstepPlan) -> None:
    """The paper's centre is discontinuous: the continuity test below would catch it."""
    for start in switch_times(paper_plan):
        jump = np.abs(paper_plan.centre_weights(start + 1e-7) - paper_plan.centre_weights(start - 1e-7)).max()
        assert jump == pytest.approx(0.5)


@pytest.mark.parametrize("plan_name", ["paper_plan", "explicit_plan"])
def test_moving_weights_are_continuous_across_every_switch(
    plan_name: str, request: pytest.FixtureRequest
) -> None:
    plan: FootstepPlan = request.getfixturevalue(plan_name)
    durations = [p.end - p.start for p in plan.phases[:-1]] + [FINAL_TRANSITION]
    rate = 1.0 / min(durations)  # largest speed of a weight [1/s]
    kinks = np.concatenate([switch_times(plan), [plan.duration + FINAL_TRANSITION]])
    for start in kinks:
        jumps = []
        for eps in (1e-3, 1e-5, 1e-7, 3e-9, 1e-9, 0.3e-9, 1e-12):
            a = plan.centre_weights(start - eps, moving=True)
            b = plan.centre_weights(start + eps, moving=True)
            jump = np.abs(b - a).max()
            assert jump <= 2 * eps * rate * (1 + 1e-6) + 1e-15, (start, eps, jump)
            jumps.append(jump)
        assert jumps[-1] < 1e-11  # -> 0
        # the support centre (positions) is continuous too
        a = plan.centre(start - 1e-9, moving=True)
        b = plan.centre(start + 1e-9, moving=True)
        assert np.abs(b - a).max() < 1e-8
    # densely over the whole plan: no jump anywhere (Lipschitz with the largest speed)
    t = dense_times(plan)
    step = t[1] - t[0]
    w = plan.centre_weights(t, moving=True)
    assert np.abs(np.diff(w, axis=0)).max() <= step * rate * (1 + 1e-6)
    c = plan.centre(t, moving=True)
    feet = np.stack([p.feet for p in plan.phases])
    spread = np.linalg.norm(feet[:, L] - feet[:, R], axis=-1).max()
    assert np.abs(np.diff(c, axis=0)).max() <= step * rate * spread * (1 + 1e-6)


def test_moving_centre_path(paper_plan: FootstepPlan) -> None:
    plan = paper_plan
    w = lambda t: plan.centre_weights(t, moving=True)  # noqa: E731
    # standing: from the midpoint to the first stance foot (the right one), at constant speed
    np.testing.assert_allclose(w(0.0), [0.5, 0.5], atol=1e-15)
    np.testing.assert_allclose(w(0.5), [0.25, 0.75], atol=1e-12)
    np.testing.assert_allclose(w(1.0 - 1e-6), [0.0, 1.0], atol=1e-5)
    # first double support (1.8 - 2.0 s): from the right (old stance) to the left foot (just landed)
    for s in (0.0, 0.3, 0.5, 0.9):
        np.testing.assert_allclose(w(1.8 + 0.2 * s), [s, 1 - s], atol=1e-12)
    # linear in time inside every double support: zero second difference
    for p in plan.phases[2:-1:2]:
        t = np.linspace(p.start + 1e-6, p.end - 1e-6, 41)
        assert np.abs(np.diff(w(t), 2, axis=0)).max() < 1e-12
    # after the walk (the left foot lands last, the right one supported it): from the right foot
    # back to the midpoint of the final feet within FINAL_TRANSITION, then it stays there
    end = plan.duration
    np.testing.assert_allclose(w(end), [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(w(end + FINAL_TRANSITION / 2), [0.25, 0.75], atol=1e-12)
    final_mid = plan.phases[-1].feet.mean(axis=0)
    for t in (end + FINAL_TRANSITION, end + 5.0, 1e4):
        np.testing.assert_allclose(w(t), [0.5, 0.5], atol=1e-15)
        np.testing.assert_allclose(plan.centre(t, moving=True), final_mid, atol=1e-15)


def test_centre_is_weights_times_feet(explicit_plan: FootstepPlan) -> None:
    t = dense_times(explicit_plan)[::97]
    for moving in (False, True):
        w = explicit_plan.centre_weights(t, moving=moving)
        feet = np.stack([explicit_plan.phases[k].feet for k in explicit_plan.phase_at(t)])
        expected = w[:, 0, None] * feet[:, 0] + w[:, 1, None] * feet[:, 1]
        np.testing.assert_allclose(explicit_plan.centre(t, moving=moving), expected, atol=1e-15, rtol=0)
        assert explicit_plan.centre(float(t[5]), moving=moving).shape == (3,)


# --------------------------------------------------------------------------------------------
# capture_point
# --------------------------------------------------------------------------------------------


def independent_capture_point(plan: FootstepPlan, t: float, omega: float, moving: bool) -> np.ndarray:
    """omega * int_0^inf exp(-omega s) c(t + s) ds by adaptive quadrature, split at the kinks."""
    horizon = 60.0  # exp(-omega * 60) ~ 1e-92: the rest is nothing
    kinks = np.concatenate([switch_times(plan), [plan.duration + FINAL_TRANSITION]]) - t
    edges = [0.0] + sorted(k for k in kinks if 0.0 < k < horizon) + [horizon]
    out = np.zeros(2)
    for axis in range(2):
        f = lambda s, axis=axis: omega * math.exp(-omega * s) * plan.centre(t + s, moving=moving)[axis]  # noqa: E731
        out[axis] = sum(
            quad(f, a, b, epsabs=1e-13, epsrel=1e-13, limit=200)[0]
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        )
    return out


def test_capture_point_of_a_plan_standing_forever_is_its_centre() -> None:
    plan = FootstepPlan.from_footsteps([], SINE, left=(3.0, 0.35), right=(3.1, 0.05))
    centre = plan.phases[0].feet.mean(axis=0)[:2]
    for t in (0.0, 0.37, 12.0):
        for moving in (True, False):
            for kwargs in ({}, {"resolution": 0.05}, {"span": 1.0}):
                xi = plan.capture_point(t, OMEGA, moving=moving, **kwargs)
                assert xi.shape == (2,)
                np.testing.assert_allclose(xi, centre, atol=1e-12, rtol=0)
    np.testing.assert_allclose(independent_capture_point(plan, 0.0, OMEGA, True), centre, atol=1e-12)


def test_capture_point_after_the_walk_is_the_final_midpoint(paper_plan: FootstepPlan) -> None:
    final = paper_plan.phases[-1].feet.mean(axis=0)[:2]
    t = paper_plan.duration + FINAL_TRANSITION
    np.testing.assert_allclose(paper_plan.capture_point(t, OMEGA), final, atol=1e-12, rtol=0)
    np.testing.assert_allclose(
        paper_plan.capture_point(t + 7.0, OMEGA, moving=False), final, atol=1e-12, rtol=0
    )


def test_capture_point_matches_an_independent_integral(paper_plan: FootstepPlan) -> None:
    """Tolerances: the trapezoid rule (normalised) errs by about (h^2 / 12) * omega^2 * |c(t+s) - c(t)|
    weighted by the kernel, i.e. ~1e-4 * 0.3 m = 3e-5 m at the default h = 0.01 s (a switch's kink
    adds less); the 3 s span drops exp(-3 omega) ~ 3e-5 of weight on a centre that moves
    ~0.25 m/s, ~2e-6 m. At h = 1e-3 s and a 8 s span both shrink a hundredfold."""
    worst_default = worst_fine = 0.0
    for t in np.linspace(0.0, paper_plan.duration + 1.5, 23) + 0.0123:
        exact = independent_capture_point(paper_plan, float(t), OMEGA, True)
        worst_default = max(worst_default, np.abs(paper_plan.capture_point(float(t), OMEGA) - exact).max())
        fine = paper_plan.capture_point(float(t), OMEGA, resolution=1e-3, span=8.0)
        worst_fine = max(worst_fine, np.abs(fine - exact).max())
    assert worst_default < 1.5e-4
    assert worst_fine < 2e-6
    # the DCM leads the centre: while walking forward it is ahead of the current centre in x
    for t in (1.4, 6.1, 11.5):
        assert paper_plan.capture_point(t, OMEGA)[0] > paper_plan.centre(t, moving=True)[0] + 0.01


def test_capture_point_of_the_paper_centre(paper_plan: FootstepPlan) -> None:
    """The fixed centre jumps, so the trapezoid rule is first order there: |error| <= omega h |jump|."""
    feet = np.stack([p.feet for p in paper_plan.phases])
    jump = 0.5 * np.linalg.norm(feet[:, L, :2] - feet[:, R, :2], axis=-1).max()  # midpoint -> stance foot
    h = 1e-3
    for t in (0.4123, 3.3456, 9.9):
        exact = independent_capture_point(paper_plan, t, OMEGA, False)
        got = paper_plan.capture_point(t, OMEGA, moving=False, resolution=h, span=8.0)
        np.testing.assert_allclose(got, exact, atol=OMEGA * h * jump, rtol=0)
