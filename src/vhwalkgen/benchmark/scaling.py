"""How the tick grows with the preview length N and with the number of previewed steps.

* **Preview length**: N = 8, 16, 32, 64, 128 steps of the scenario's dt (0.8 s to 12.8 s), with
  as many phases M as the longest window of the walk needs.
* **Previewed steps**: N = 16 (1.6 s) fixed and k = 2..8 steps inside it: the gait's step period
  becomes 1.6 / k s (80 % single, 20 % double support) and the step length shrinks with it, so
  the walking speed stays that of the scenario; M grows as 2 k + 1.

Both walk the scenario in closed loop (default mode) after a short standing start (0.2 s instead
of 1 s, so that every measured tick is walking), skip ``warmup`` ticks and time the next ones.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vhwalkgen.benchmark.closed_loop import time_closed_loop
from vhwalkgen.benchmark.stats import Growth, fit_growth, summarise
from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.sim.loop import run_config

__all__ = ["ScalingPoint", "preview_scaling", "step_scaling", "phases_needed", "growth_of"]


@dataclass(frozen=True)
class ScalingPoint:
    """One size of a scaling run.

    Attributes:
        label: What varies (``N`` or ``steps``) and its value.
        steps: N.
        phases: M.
        variables: n = 3 N + 6 M.
        rows: Constraint rows m.
        tick_ms: Median whole tick [ms].
        tick_p99_ms: 99th percentile [ms].
        qp_ms: Median QP time per tick [ms].
        outside_ms: Median time outside the QP solver per tick [ms].
        ticks: Ticks timed.
        statuses: Count of each tick status.
    """

    label: str
    value: int
    steps: int
    phases: int
    variables: int
    rows: int
    tick_ms: float
    tick_p99_ms: float
    qp_ms: float
    outside_ms: float
    ticks: int
    statuses: dict[str, int]


def phases_needed(scenario: Any) -> int:
    """Phases M that cover every preview window of ``scenario``'s walk."""
    plan = scenario.footstep_plan()
    t = np.arange(scenario.ticks) * scenario.tick
    ahead = t + scenario.generator.steps * scenario.generator.dt
    return int(np.max(plan.phase_at(ahead) - plan.phase_at(t))) + 1


def _measure(
    label: str,
    value: int,
    scenario: Any,
    ticks: int,
    warmup: int,
    prepare: Callable[[WalkingGenerator], None] | None = None,
) -> ScalingPoint:
    scenario = scenario.replace(phases=phases_needed(scenario))
    timing = time_closed_loop(scenario, ticks=warmup + ticks, prepare=prepare)
    rows = WalkingGenerator(run_config(scenario)).constraints.A.shape[0]
    g = scenario.generator
    tick = summarise(timing.tick[warmup:])
    return ScalingPoint(
        label,
        value,
        g.steps,
        g.phases,
        3 * g.steps + 6 * g.phases,
        rows,
        tick.median,
        tick.p99,
        summarise(timing.qp[warmup:]).median,
        summarise(timing.outside_qp[warmup:]).median,
        tick.size,
        dict(Counter(timing.status[warmup:])),
    )


def _walking(scenario: Any, **walk: Any) -> Any:
    return scenario.replace(walk=dataclasses.replace(scenario.walk, initial_double_support=0.2, **walk))


def preview_scaling(
    scenario: Any,
    sizes: Sequence[int],
    ticks: Callable[[int], int],
    warmup: Callable[[int], int],
    progress: Callable[[str], None] | None = None,
    prepare: Callable[[WalkingGenerator], None] | None = None,
) -> list[ScalingPoint]:
    """Tick cost for each preview length in ``sizes`` (``ticks(N)`` timed after ``warmup(N)``).

    ``prepare`` is called with each walk's generator before its first tick (to switch parts off).
    """
    out = []
    for N in sizes:
        if progress is not None:
            progress(f"N = {N}")
        out.append(_measure("N", N, _walking(scenario).replace(steps=N), ticks(N), warmup(N), prepare))
    return out


def step_scaling(
    scenario: Any,
    counts: Sequence[int],
    ticks: int,
    warmup: int,
    progress: Callable[[str], None] | None = None,
) -> list[ScalingPoint]:
    """Tick cost with ``k`` steps in the scenario's preview, for each ``k`` in ``counts``."""
    horizon = scenario.generator.steps * scenario.generator.dt
    period = scenario.walk.single_support + scenario.walk.double_support
    speed = scenario.walk.step_length / period
    out = []
    for k in counts:
        if progress is not None:
            progress(f"{k} steps")
        T = horizon / k
        duration = 0.2 + (warmup + ticks) * scenario.tick + horizon
        walk = {
            "single_support": 0.8 * T,
            "double_support": 0.2 * T,
            "step_length": speed * T,
            "steps": int(np.ceil(duration / T)) + 1,
        }
        out.append(_measure("steps", k, _walking(scenario, **walk).replace(duration=duration), ticks, warmup))
    return out


def growth_of(points: Sequence[ScalingPoint], size: str = "value", cost: str = "tick_ms") -> Growth:
    """Power law of ``cost`` against ``size`` (``value``, ``variables`` or ``rows``) over ``points``."""
    return fit_growth([getattr(p, size) for p in points], [getattr(p, cost) for p in points])
