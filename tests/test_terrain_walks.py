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
