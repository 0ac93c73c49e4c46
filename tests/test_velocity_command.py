"""Footsteps from a velocity command, and a walk that starts, stops and reverses."""

from __future__ import annotations

import numpy as np
import pytest

from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.velocity import VelocityCommand
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate

G = 9.81


def test_constant_speed_gives_equal_strides():
    command = VelocityCommand(segments=((0.0, 0.3, 0.0),), duration=12.0)
    steps = command.footsteps()
    left = [s.x for s in steps if s.side == "left"]
    stride = np.diff(left)  # the same foot moves v times two step periods
    assert np.allclose(stride, 0.3 * 2 * 1.0)
    assert all(s.y == pytest.approx(0.1) for s in steps if s.side == "left")
    assert all(s.y == pytest.approx(-0.1) for s in steps if s.side == "right")


def test_zero_command_steps_in_place_and_body_integrates_the_command():
    command = VelocityCommand(segments=((0.0, 0.0, 0.0), (3.0, 0.2, 0.1), (5.0, 0.0, 0.0)), duration=10.0)
    assert np.allclose(command.body(4.0), [0.2, 0.1])
    assert np.allclose(command.body(9.0), [0.4, 0.2])
    late = command.footsteps()[-4:]  # landing after the command returned to zero
    assert all(abs(s.x - 0.4) < 1e-12 for s in late)  # stopped: stepping in place at the body


def test_bad_segments_name_the_field():
    with pytest.raises(ConfigError, match="velocity.segments"):
        VelocityCommand(segments=((1.0, 0.2, 0.0),))
    with pytest.raises(ConfigError, match="velocity.segments"):
        VelocityCommand(segments=((0.0, 0.2, 0.0), (0.0, 0.1, 0.0)))


def test_start_stop_reverse_walk_follows_the_command():
    result = simulate(load_scenario("start-stop"))
    assert result.summary["outcome"] == "completed"
    log = result.log
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    zx = log["com_x"] - lever * log["com_ax"]
    zy = log["com_y"] - lever * log["com_ay"]
    assert np.max(np.maximum(np.abs(zx - log["support_x"]), np.abs(zy - log["support_y"])) - 0.1) <= 1e-3
    t = log["t"]

    def mean_vx(a, b):
        return float(np.mean(log["com_vx"][(t >= a) & (t < b)]))

    assert mean_vx(3.0, 6.0) == pytest.approx(0.3, abs=0.06)  # walking forward
    assert abs(mean_vx(7.0, 8.0)) < 0.08  # stopped
    assert mean_vx(9.5, 12.0) == pytest.approx(-0.2, abs=0.06)  # walking backwards
    assert abs(log["com_vx"][-1]) < 0.02 and abs(log["com_vy"][-1]) < 0.02  # standing at the end
    assert log["com_y"][-1] > 0.15  # the lateral command moved the robot left
