"""The examples run, and do what they say."""

from __future__ import annotations

import importlib.util
from pathlib import Path

EXAMPLES = Path(__file__).parent.parent / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_one_horizon_example():
    out = load("one_horizon").main()
    assert abs(out["gap"]) < 1e-3  # two iterations land close to the converged objective
    assert out["violation"] < 5e-3


def test_own_control_loop_example():
    out = load("own_control_loop").main(seconds=3.0)
    assert out["x"] > 0.1  # it walked
    assert out["worst_zmp_offset"] <= 0.1 + 2e-3  # 1 % actuation error: the box holds to ~mm


def test_joystick_example_goes_where_the_commands_say():
    from vhwalkgen.footsteps.velocity import VelocityCommand

    out = load("joystick").main(seconds=20.0)
    # The body pose the same commands integrate to (the robot follows the commanded body).
    script = ((0, 0, 0, 0), (1.5, 0.3, 0, 0), (6, 0.2, 0, 0.25), (11, 0, 0, -0.3), (15, 0, 0.1, 0))
    x, y, heading = VelocityCommand(segments=script, duration=30.0).pose(20.0)
    assert abs(out["x"] - x) < 0.1 and abs(out["y"] - y) < 0.1
    assert abs(out["heading"] - heading) < 0.05
    assert out["replans"] >= 5  # one per command change at least, and extensions as it walks


def test_live_view_example_runs_headless_and_the_update_is_cheap():
    import pytest

    pytest.importorskip("viser")
    out = load("live_view").main(seconds=1.0, port=0)
    assert out["calls"] == 200 and out["redraws"] >= 1
    assert out["median_us"] < 100  # the viewer's work is in its own process
