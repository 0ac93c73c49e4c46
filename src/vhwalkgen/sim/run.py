"""Run a scenario in closed loop: the point-mass walk, or the robot in MuJoCo with ``plant = "mujoco"``."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from vhwalkgen.sim.controller import WalkingController
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.loop import closed_loop
from vhwalkgen.sim.plans import PlanRecord
from vhwalkgen.sim.result import SimulationResult, summarise, timing_stats

__all__ = ["simulate"]


def simulate(
    scenario: Any,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[int, TrajectoryLog], bool] | None = None,
) -> SimulationResult:
    """Walk ``scenario`` (a :class:`vhwalkgen.scenario.Scenario`) in closed loop.

    Args:
        scenario: What to run.
        progress: Called with the number of ticks done, every 100 ticks.
        stop: Called after each tick with its index and the log; ``True`` ends the run there
            (the log is cut to the ticks done).

    Returns:
        The log and its summary. Solver failures are logged per tick, never raised; the
        summary's ``outcome`` (``"completed"`` or ``"fell"``, with a ``fall`` object when fell)
        is the fall criterion of :mod:`vhwalkgen.sim.verdict` applied to the log. With
        ``scenario.robot``, the scenario runs with the robot's sole, COM height and mass
        (:func:`vhwalkgen.robot.scenario.with_robot`), and the whole-body trajectory is computed
        from the log after the loop (``result.wholebody``, ``summary["robot"]``; docs/robot.md).
        With ``scenario.plant == "mujoco"``, the robot walks in MuJoCo instead
        (:func:`vhwalkgen.physics.run.simulate_physics`; docs/physics.md).
    """
    if getattr(scenario, "plant", "point_mass") == "mujoco":
        from vhwalkgen.physics.run import simulate_physics

        result: SimulationResult = simulate_physics(scenario, progress, stop)
        return result
    robot = swing = None
    if getattr(scenario, "robot", None) is not None:
        from vhwalkgen.robot import load_robot
        from vhwalkgen.robot.scenario import swing_profile, with_robot

        robot = load_robot(scenario.robot)
        scenario = with_robot(scenario, robot.description)
        swing = swing_profile(robot.description)
    controller, plant = closed_loop(scenario, swing)
    joystick = _joystick(scenario, controller)
    bounds = scenario.generator.bounds
    g = scenario.generator.gravity
    log = TrajectoryLog(scenario.ticks)
    config = controller.generator.config
    plans = PlanRecord.empty(scenario.ticks, config.steps, config.phases, config.dt)
    t_start = time.perf_counter()
    for i in range(scenario.ticks):
        t = i * scenario.tick
        x = plant.state
        if joystick:
            joystick(t)
        outcome = controller.tick(t, x)
        p = outcome.plan
        log.record(i, t, x, outcome, bounds, g)
        plans.t[i], plans.com[i], plans.feet[i] = t, p.com_position, p.feet
        plant.advance(outcome.jerk)
        if progress is not None and (i + 1) % 100 == 0:
            progress(i + 1)
        if stop is not None and stop(i, log):
            log.truncate(i + 1)
            plans.truncate(i + 1)
            break
    wall = time.perf_counter() - t_start
    summary = summarise(scenario, controller, log, wall)
    body = None
    if robot is not None:
        from vhwalkgen.wholebody import whole_body

        body = whole_body(robot, log, scenario.generator.terrain, controller.swing, scenario.tick)
        description = robot.description
        summary["robot"] = {
            "name": description.name,
            "model": description.model,
            "description": description.to_dict(),
            "wholebody": body.metrics,
        }
        summary["timing"]["ik"] = timing_stats(body.ik_ms)  # the whole-body IK per tick, beside the tick
    return SimulationResult(scenario, log, summary, body, plans)


def _joystick(scenario: Any, controller: WalkingController) -> Callable[[float], None] | None:
    """For an online velocity scenario, a function that gives the planner each segment when due."""
    planner = controller.planner
    if planner is None or scenario.velocity is None:
        return None
    pending = list(scenario.velocity.segments)

    def feed(t: float) -> None:
        while pending and pending[0][0] <= t + 1e-9:
            start, forward, lateral, yaw_rate = pending.pop(0)
            planner.command(max(start, 0.0), forward, lateral, yaw_rate)

    return feed
