"""The controller and plant of a closed-loop run, built from a scenario."""

from __future__ import annotations

from typing import Any

import numpy as np

from vhwalkgen.footsteps.online import Gait, OnlineFootstepPlanner
from vhwalkgen.footsteps.plan import FootstepPlan
from vhwalkgen.sim.controller import WalkingController
from vhwalkgen.sim.plant import PendulumCart

__all__ = ["closed_loop", "run_config"]


def run_config(scenario: Any) -> Any:
    """The generator configuration a scenario runs with: its own, as its loop mode runs it.

    See :class:`~vhwalkgen.sim.mode.LoopMode` (the paper-faithful mode drops the scenario's COM
    height band, vertical push limit, line search, soft constraints and capturability rows; the
    default mode adds ZMP rows at the next control tick).
    """
    return scenario.mode.generator_config(scenario.generator, scenario.tick)


def closed_loop(scenario: Any, swing: Any = None) -> tuple[WalkingController, PendulumCart]:
    """The controller and the plant of a closed-loop run of ``scenario``, at their initial state.

    The COM starts at rest above the midpoint of the feet, ``com_height`` above it. ``swing``: the
    logged swing foot's :class:`~vhwalkgen.footsteps.swing.SwingProfile` (default: the default sole).
    """
    plan = scenario.footstep_plan()
    velocity = scenario.velocity
    source: FootstepPlan | OnlineFootstepPlanner = plan
    if velocity is not None and velocity.online:
        gait = Gait.of(velocity)
        source = OnlineFootstepPlanner(scenario.generator.terrain, gait, start=(scenario.walk.start_x, 0.0))
    controller = WalkingController.create(
        scenario.generator,
        source,
        mode=scenario.mode,
        com_height=scenario.com_height,
        tick=scenario.tick,
        freeze_landing=scenario.freeze_landing,
        frozen_footholds=not scenario.reactive_stepping,
        swing=swing,
        timing=scenario.timing if scenario.timing.adapt else None,
    )
    first = plan.phases[0].feet
    state = np.zeros((3, 3))
    state[:, 0] = first.mean(axis=0)
    state[2, 0] += scenario.com_height
    return controller, PendulumCart(state, scenario.tick, scenario.disturbances)
