"""Drive the robot with a joystick: velocity commands that arrive during the walk.

The footsteps come from an :class:`OnlineFootstepPlanner`, which replans the steps that have not
landed whenever the command changes; the controller asks it for its plan every tick. Here the
"joystick" is a script (forward, then a left turn while walking, then turning on the spot, then
sideways); replace ``joystick`` with your input device. Run:
``python examples/joystick.py [--seconds 20]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from vhwalkgen import Bounds, FlatTerrain, GeneratorConfig, SQPSettings
from vhwalkgen.footsteps.online import OnlineFootstepPlanner
from vhwalkgen.model.integrator import propagate
from vhwalkgen.sim.controller import WalkingController

TICK = 0.005  # [s]


def joystick(t: float) -> tuple[float, float, float]:
    """Forward [m/s], lateral [m/s] and yaw rate [rad/s] the operator asks for at ``t`` [s]."""
    if t < 1.5:
        return 0.0, 0.0, 0.0
    if t < 6.0:
        return 0.3, 0.0, 0.0
    if t < 11.0:
        return 0.2, 0.0, 0.25  # a left curve of 0.8 m radius
    if t < 15.0:
        return 0.0, 0.0, -0.3  # turn on the spot, to the right
    return 0.0, 0.1, 0.0  # side-step left


def main(seconds: float = 20.0) -> dict[str, float]:
    """Walk ``seconds`` [s] under the scripted joystick; report where the robot went."""
    terrain = FlatTerrain(0.0)
    config = GeneratorConfig(
        steps=16,
        dt=0.1,
        phases=5,
        terrain=terrain,
        bounds=Bounds.symmetric(0.1, com_height=(0.6, 1.0)),
        sqp=SQPSettings(max_iterations=2, line_search=True, soft_constraints=True),
    )
    planner = OnlineFootstepPlanner(terrain)
    controller = WalkingController.create(config, planner, com_height=0.8, tick=TICK)
    state = np.zeros((3, 3))  # rows x, y, z; columns position [m], velocity [m/s], acceleration [m/s^2]
    state[2, 0] = 0.8
    statuses: set[str] = set()
    heading = 0.0
    for i in range(int(round(seconds / TICK))):
        t = TICK * i
        planner.command(t, *joystick(t))  # unchanged commands cost nothing
        outcome = controller.tick(t, state)
        statuses.add(outcome.plan.status.value)
        state = np.stack([propagate(state[a], outcome.jerk[a], TICK) for a in range(3)])
        assert outcome.feet_yaw is not None
        heading = float(np.mean(outcome.feet_yaw))
    print(
        f"after {seconds:g} s: COM at ({state[0, 0]:.2f}, {state[1, 0]:.2f}) m, heading "
        f"{np.degrees(heading):.0f} deg, {planner.replans} plans, statuses {sorted(statuses)}"
    )
    return {"x": float(state[0, 0]), "y": float(state[1, 0]), "heading": heading, "replans": planner.replans}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=20.0)
    main(parser.parse_args().seconds)
