"""Per-tick cost of a closed-loop walk, and the horizons it solved (for replaying them).

The walk is the simulation's own (:func:`vhwalkgen.sim.loop.closed_loop`), without the logging:
each tick is ``WalkingController.tick`` and the plant's step. Recording wraps the generator's
``solve`` of that one controller, so the horizons and hot starts are exactly those of the walk.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.sim.loop import closed_loop

__all__ = ["RecordedTick", "LoopTiming", "time_closed_loop"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class RecordedTick:
    """One call of the generator in a walk: its horizon and the start it was given."""

    horizon: HorizonInput
    start: Array | None


@dataclass
class LoopTiming:
    """Per-tick measurements of one closed-loop walk [ms].

    Attributes:
        tick: Wall time of the whole tick (controller bookkeeping, problem build, SQP, plan).
        tick_cpu: CPU time of the thread over the same span.
        build: Problem building (the controller's horizon and the generator's tick data).
        linearize: Evaluating and linearising the constraints, line search and checks.
        qp: Time inside the QP backend.
        iterations: SQP iterations per tick.
        status: Status per tick (``fallback`` when the previous plan was reused).
        objective: Goal value of each tick's plan.
        max_violation: Worst constraint violation of each tick's plan.
        ticks: The recorded generator calls (empty unless recording).
    """

    tick: Array
    tick_cpu: Array
    build: Array
    linearize: Array
    qp: Array
    iterations: Array
    status: list[str]
    objective: Array
    max_violation: Array
    ticks: list[RecordedTick] = field(default_factory=list)

    @property
    def outside_qp(self) -> Array:
        """Everything but the QP solver [ms]."""
        return self.tick - self.qp


def time_closed_loop(
    scenario: Any,
    *,
    record: bool = False,
    ticks: int | None = None,
    progress: Callable[[int], None] | None = None,
    prepare: Callable[[Any], None] | None = None,
    swing: Any = None,
) -> LoopTiming:
    """Walk ``scenario`` in closed loop and time every tick.

    Args:
        scenario: A :class:`vhwalkgen.scenario.Scenario`.
        record: Keep every generator call's horizon and start.
        ticks: Stop after this many ticks (default: the scenario's duration).
        progress: Called with the number of ticks done, every 100 ticks.
        prepare: Called with the walk's :class:`~vhwalkgen.generator.WalkingGenerator` before the
            first tick (to switch parts of it off).
        swing: The swing foot's profile (:func:`vhwalkgen.sim.loop.closed_loop`; with a robot,
            its sole's).
    """
    controller, plant = closed_loop(scenario, swing)
    generator = controller.generator
    if prepare is not None:
        prepare(generator)
    recorded: list[RecordedTick] = []
    if record:
        solve = generator.solve

        def recording_solve(horizon: HorizonInput, **kwargs: Any) -> Any:
            start = kwargs.get("start")
            recorded.append(RecordedTick(horizon, None if start is None else np.array(start, dtype=float)))
            return solve(horizon, **kwargs)

        generator.solve = recording_solve  # type: ignore[method-assign]
    count = scenario.ticks if ticks is None else min(ticks, scenario.ticks)
    wall, cpu = np.zeros(count), np.zeros(count)
    build, lin, qp, its = np.zeros(count), np.zeros(count), np.zeros(count), np.zeros(count)
    objective, violation = np.zeros(count), np.zeros(count)
    status: list[str] = []
    clock, thread = time.perf_counter, time.thread_time
    for i in range(count):
        c0, t0 = thread(), clock()
        outcome = controller.tick(i * scenario.tick, plant.state)
        t1, c1 = clock(), thread()
        plant.advance(outcome.jerk)
        plan = outcome.plan
        wall[i], cpu[i] = 1e3 * (t1 - t0), 1e3 * (c1 - c0)
        build[i], lin[i], qp[i] = outcome.build_ms, plan.linearize_ms, plan.qp_ms
        its[i], objective[i], violation[i] = plan.iterations, plan.objective, plan.max_violation
        status.append("fallback" if outcome.fallback else plan.status.value)
        if progress is not None and (i + 1) % 100 == 0:
            progress(i + 1)
    return LoopTiming(wall, cpu, build, lin, qp, its, status, objective, violation, recorded)
