"""Solve recorded horizons again, in order, with another backend, settings or linearisation.

Each horizon is solved from the start the walk gave it, so the first backend replays the walk
itself and the others solve exactly the same sequence of problems (each with its own warm start).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.benchmark.closed_loop import RecordedTick
from vhwalkgen.generator import GeneratorConfig, Plan, WalkingGenerator
from vhwalkgen.sqp.settings import SQPSettings

__all__ = ["ReplayTiming", "replay"]

Array = NDArray[np.float64]


@dataclass
class ReplayTiming:
    """Per-horizon measurements of a replay [ms, except where noted].

    Attributes:
        call: Wall time of ``WalkingGenerator.solve`` (build, SQP, plan).
        call_cpu: Thread CPU time of the same.
        build, linearize, qp: As in the plan.
        iterations: SQP iterations.
        objective: Goal value reached.
        max_violation: Worst violation of the plan.
        ok: Whether the QPs succeeded.
        decisions: ``(ticks, n)`` decision vectors, when kept.
    """

    call: Array
    call_cpu: Array
    build: Array
    linearize: Array
    qp: Array
    iterations: Array
    objective: Array
    max_violation: Array
    ok: NDArray[np.bool_]
    decisions: Array | None = None


def replay(
    config: GeneratorConfig,
    ticks: Sequence[RecordedTick],
    *,
    settings: SQPSettings | None = None,
    prepare: Callable[[WalkingGenerator], None] | None = None,
    keep_decisions: bool = False,
    generator: WalkingGenerator | None = None,
) -> ReplayTiming:
    """Solve ``ticks`` in order with a fresh generator of ``config``.

    Args:
        config: Generator configuration (backend included).
        ticks: Recorded horizons and starts.
        settings: SQP settings for every call (default: the configuration's).
        prepare: Called once with the new generator before the first solve (to swap parts).
        keep_decisions: Keep each plan's decision vector.
        generator: Use this generator instead of a fresh one.
    """
    gen = generator if generator is not None else WalkingGenerator(config)
    if prepare is not None:
        prepare(gen)
    k = len(ticks)
    call, cpu = np.zeros(k), np.zeros(k)
    build, lin, qp, its, obj, viol = (np.zeros(k) for _ in range(6))
    ok = np.zeros(k, dtype=bool)
    decisions = np.zeros((k, gen.layout.size)) if keep_decisions else None
    clock, thread = time.perf_counter, time.thread_time
    for i, tick in enumerate(ticks):
        c0, t0 = thread(), clock()
        plan: Plan = gen.solve(tick.horizon, start=tick.start, settings=settings)
        t1, c1 = clock(), thread()
        call[i], cpu[i] = 1e3 * (t1 - t0), 1e3 * (c1 - c0)
        build[i], lin[i], qp[i] = plan.build_ms, plan.linearize_ms, plan.qp_ms
        its[i], obj[i], viol[i], ok[i] = plan.iterations, plan.objective, plan.max_violation, plan.status.ok
        if decisions is not None:
            decisions[i] = plan.decision
    return ReplayTiming(call, cpu, build, lin, qp, its, obj, viol, ok, decisions)
