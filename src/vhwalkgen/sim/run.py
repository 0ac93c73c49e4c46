"""Run a scenario in closed loop and summarise it."""

from __future__ import annotations

import platform
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from vhwalkgen.footsteps.online import Gait, OnlineFootstepPlanner
from vhwalkgen.footsteps.plan import FootstepPlan
from vhwalkgen.model.zmp import zmp_from_state
from vhwalkgen.sim.controller import WalkingController
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.plans import PlanRecord
from vhwalkgen.sim.plant import PendulumCart
from vhwalkgen.sim.verdict import excursion_stats, run_verdict, tolerances_for, worst_values, zmp_excursion

__all__ = ["simulate", "summarise", "closed_loop", "SimulationResult"]


@dataclass
class SimulationResult:
    """A closed-loop run.

    Attributes:
        scenario: The scenario as run (with a robot: its sole, COM height and mass applied).
        log: One row per tick.
        summary: Statistics (the content of ``summary.json``).
        wholebody: With a robot, the whole-body trajectory
            (:class:`vhwalkgen.wholebody.WholeBody`; ``joints.csv``), else ``None``.
        plans: Each tick's plan (the content of ``plans.npz``), or ``None``.
    """

    scenario: Any
    log: TrajectoryLog
    summary: dict[str, Any]
    wholebody: Any = None
    plans: PlanRecord | None = None


def _timing(values: np.ndarray) -> dict[str, float]:
    return {
        "mean_ms": float(values.mean()),
        "median_ms": float(np.median(values)),
        "p99_ms": float(np.percentile(values, 99)),
        "min_ms": float(values.min()),
        "max_ms": float(values.max()),
    }


def versions() -> dict[str, str]:
    """Versions of Python and the numerical stack."""
    import scipy

    import vhwalkgen

    out = {
        "vhwalkgen": vhwalkgen.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "processor": platform.processor(),
    }
    for name in ("daqp", "quadprog", "proxsuite"):
        try:
            module = __import__(name)
            out[name] = str(getattr(module, "__version__", "installed"))
        except ImportError:
            pass
    return out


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
    n, t_start = log.numeric, time.perf_counter()
    for i in range(scenario.ticks):
        t = i * scenario.tick
        x = plant.state
        if joystick:
            joystick(t)
        outcome = controller.tick(t, x)
        p = outcome.plan
        n["t"][i] = t
        for k, a in enumerate("xyz"):
            n[f"com_{a}"][i], n[f"com_v{a}"][i], n[f"com_a{a}"][i] = x[k]
        assert outcome.com_reference is not None
        n["com_ref_x"][i], n["com_ref_y"][i], n["com_ref_z"][i] = outcome.com_reference
        zmp = zmp_from_state(x[:, 0], x[:, 2], outcome.support_centre[2], g)
        n["zmp_x"][i], n["zmp_y"][i] = zmp
        n["support_x"][i], n["support_y"][i], n["support_z"][i] = outcome.support_centre
        n["zmp_x_min"][i], n["zmp_x_max"][i] = bounds.zmp_x
        n["zmp_y_min"][i], n["zmp_y_max"][i] = bounds.zmp_y
        n["support_yaw"][i] = outcome.support_yaw
        for s, side in enumerate(("left", "right")):
            n[f"{side}_x"][i], n[f"{side}_y"][i], n[f"{side}_z"][i] = outcome.feet[s]
            if outcome.feet_yaw is not None:
                n[f"{side}_yaw"][i] = outcome.feet_yaw[s]
        log.text["support"][i] = outcome.support.value
        if outcome.fallback:
            log.text["status"][i] = "fallback_exhausted" if outcome.fallback_exhausted else "fallback"
        else:
            log.text["status"][i] = p.status.value
        log.text["solve_status"][i] = outcome.solve_status.value if outcome.solve_status else ""
        n["iterations"][i] = p.iterations
        n["max_violation"][i] = p.max_violation
        n["objective"][i] = p.objective
        n["fallback"][i] = float(outcome.fallback)
        n["jerk_correction"][i] = outcome.jerk_correction
        n["build_ms"][i] = outcome.build_ms
        n["solve_ms"][i] = p.solve_ms
        n["qp_ms"][i] = p.qp_ms
        plans.t[i], plans.com[i], plans.feet[i] = t, p.com_position, p.feet
        n["phase_end"][i] = outcome.phase_end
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
        summary["timing"]["ik"] = _timing(body.ik_ms)  # the whole-body IK per tick, beside the tick
    return SimulationResult(scenario, log, summary, body, plans)


def summarise(
    scenario: Any, controller: WalkingController, log: TrajectoryLog, wall: float
) -> dict[str, Any]:
    """The summary of a run (``summary.json``) from its log: verdict, steps, timing, ZMP excursion.

    Args:
        scenario: The scenario as run.
        controller: Its controller after the run (the steps planned and landed).
        log: The log (perhaps cut short).
        wall: The loop's wall time [s].
    """
    n = log.numeric  # (cut short by ``stop``, perhaps)
    total = n["build_ms"] + n["solve_ms"]
    if controller.planner is None:
        plan = controller.footsteps
        landed = sum(
            1 for ph in plan.phases[1:] if ph.support.value == "double" and ph.start <= scenario.duration
        )
        planned = sum(1 for ph in plan.phases[1:] if ph.support.value == "double")
    else:  # online: the steps seen landing, and those the last plan has ahead
        support = log.text["support"]
        landed = int(np.sum((support[1:] == "double") & (support[:-1] != "double")))
        end = log.size * scenario.tick
        ahead = controller.footsteps.phases
        planned = landed + sum(1 for ph in ahead if ph.support.value == "double" and ph.start > end)
    verdict = run_verdict(log, scenario)
    summary: dict[str, Any] = {
        "outcome": verdict.outcome,
        **({"fall": verdict.to_dict()} if verdict.fell else {}),
        "scenario": scenario.to_dict(),
        "versions": versions(),
        "ticks": log.size,
        "wall_time_s": wall,
        "steps_planned": planned,
        "steps_landed": landed,
        "timing": {
            "tick": _timing(total),
            "build": _timing(n["build_ms"]),
            "solve": _timing(n["solve_ms"]),
            "qp": _timing(n["qp_ms"]),
        },
        "zmp_excursion": excursion_stats(zmp_excursion(log), scenario.tick),
        "status_counts": dict(Counter(log.text["status"])),
        "sqp_iterations": {"mean": float(n["iterations"].mean()), "max": int(n["iterations"].max())},
        "fall_checks": {
            "tolerances": tolerances_for(scenario).to_dict(),
            "worst": worst_values(log, scenario),
        },
    }
    return summary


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
