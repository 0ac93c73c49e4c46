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
