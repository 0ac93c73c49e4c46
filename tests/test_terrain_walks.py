"""Closed-loop walks over the terrains beyond the paper's sinusoid, checked from their logs."""

from __future__ import annotations

import numpy as np
import pytest

from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate

G = 9.81


@pytest.fixture(scope="module")
def stairs():
    return simulate(load_scenario("stairs"))


def test_stairs_walk_keeps_zmp_inside_and_lands_on_treads(stairs):
    log = stairs.log
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    zx = log["com_x"] - lever * log["com_ax"]
    zy = log["com_y"] - lever * log["com_ay"]
    excursion = np.maximum(np.abs(zx - log["support_x"]), np.abs(zy - log["support_y"])) - 0.1
    assert excursion.max() <= 1e-3
    levels = {0.0, 0.1, 0.2, 0.3}
    for side in ("left", "right"):
        contact = (log["support"] == side) | (log["support"] == "double")
        heights = log[f"{side}_z"][contact]
        # Every stance foot stands on a tread, at one of the stair levels (not on a riser).
        assert all(min(abs(h - level) for level in levels) < 1e-6 for h in np.unique(np.round(heights, 9)))
    assert log["com_z"].max() - log["com_z"].min() > 0.25  # the COM climbed with the stairs
    assert stairs.summary["steps_landed"] == 13
    assert stairs.summary["outcome"] == "completed"


def test_heightmap_walk_feet_on_the_map_and_zmp_inside():
    from importlib import resources

    from scipy.interpolate import RectBivariateSpline

    result = simulate(load_scenario("heightmap"))
    log = result.log
    grid = np.load(resources.files("vhwalkgen.scenarios").joinpath("bumps.npy"))
    xs = -0.5 + 0.05 * np.arange(grid.shape[0])
    ys = -0.5 + 0.05 * np.arange(grid.shape[1])
    spline = RectBivariateSpline(xs, ys, grid, kx=3, ky=3, s=0)
    for side in ("left", "right"):
        contact = (log["support"] == side) | (log["support"] == "double")
        ground = spline.ev(log[f"{side}_x"][contact], log[f"{side}_y"][contact])
        assert np.max(np.abs(log[f"{side}_z"][contact] - ground)) < 1e-9
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + G)
    zx = log["com_x"] - lever * log["com_ax"]
    zy = log["com_y"] - lever * log["com_ay"]
    assert np.max(np.maximum(np.abs(zx - log["support_x"]), np.abs(zy - log["support_y"])) - 0.1) <= 1e-3
    height = log["com_z"] - log["support_z"]
    assert 0.6 <= height.min() and height.max() <= 1.0
    assert result.summary["outcome"] == "completed"
