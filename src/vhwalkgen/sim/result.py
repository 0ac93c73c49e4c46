"""The result of a closed-loop run and its summary (``summary.json``)."""

from __future__ import annotations

import platform
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from vhwalkgen.sim.controller import WalkingController
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.plans import PlanRecord
from vhwalkgen.sim.verdict import excursion_stats, run_verdict, tolerances_for, worst_values, zmp_excursion

__all__ = ["SimulationResult", "summarise", "timing_stats", "versions"]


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


def timing_stats(values: np.ndarray) -> dict[str, float]:
    """Mean, median, 99th percentile, least and largest of per-tick times [ms]."""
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
            "tick": timing_stats(total),
            "build": timing_stats(n["build_ms"]),
            "solve": timing_stats(n["solve_ms"]),
            "qp": timing_stats(n["qp_ms"]),
        },
        "zmp_excursion": excursion_stats(
            zmp_excursion(log, hull=scenario.generator.bounds.hull), scenario.tick
        ),
        "status_counts": dict(Counter(log.text["status"])),
        "sqp_iterations": {"mean": float(n["iterations"].mean()), "max": int(n["iterations"].max())},
        "fall_checks": {
            "tolerances": tolerances_for(scenario).to_dict(),
            "worst": worst_values(log, scenario),
        },
    }
    return summary
