r"""Push recovery: when a walk counts as recovered, and the largest push it recovers from.

**Recovery criterion** (computed from the logged trajectory only, against an unpushed run of the
same scenario):

1. from the push on, the robot does not fall: the fall criterion of
   :mod:`vhwalkgen.sim.verdict` (no exhausted fallback, no stretch of failed solves over 0.25 s,
   ZMP by eq. 2 within its box + 30 mm, COM height above the support within [0.5, 1.1] m, the
   divergent component of motion within 0.3 m of the support polygon, feet within their
   distance limits + 1 mm in double support), the same one that ``vhwalkgen simulate`` reports;
2. the run reaches the unpushed run's end (:func:`pushed_run` stops a run once it has fallen);
3. from ``RECOVERY_TIME`` (2 s) after the push to the end of the run, the horizontal COM velocity
   is within ``SPEED_TOLERANCE`` (0.15 m/s) of the unpushed run's at the same time: the walk is back
   to its nominal speed.

**What a pendulum could do at best** (:func:`lip_push_limit`): for a linear inverted pendulum of
the nominal height with the step timing fixed, the divergent component of motion
:math:`\xi = x + \dot x/\omega` runs away from the ZMP as :math:`e^{\omega t}`. Holding the ZMP
on the stance box's edge for the rest of the swing (time T) and landing the swing foot as far as
the foot-distance limits allow, the walk is capturable at landing only if
:math:`\xi_0 \le f + b + (g - f) e^{-\omega T}` per axis (f: stance foot, b: box edge, g:
farthest landing), which bounds the push. Just after lift-off T is a whole swing and
:math:`e^{-\omega T} \approx 0.06`: the landing barely helps, the stance box alone must hold the
push. Variable height and later steps add a little; it is an estimate, not a proof.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.plant import Impulse
from vhwalkgen.sim.run import simulate
from vhwalkgen.sim.verdict import FallMonitor, Verdict, run_verdict

__all__ = [
    "RecoveryVerdict",
    "recovery_verdict",
    "max_recoverable_push",
    "RECOVERY_TIME",
    "SPEED_TOLERANCE",
    "lip_push_limit",
]

RECOVERY_TIME = 2.0  # [s]
SPEED_TOLERANCE = 0.15  # [m/s]


@dataclass(frozen=True)
class RecoveryVerdict:
    """Whether a pushed run recovered, and the first criterion that failed (``""`` when none).

    Attributes:
        recovered: Criteria 1-3 of the module docstring hold.
        reason: One line; ``""`` when recovered.
        fall: The fall verdict from the push on (criterion 1).
    """

    recovered: bool
    reason: str = ""
    fall: Verdict | None = None


def recovery_verdict(
    pushed: TrajectoryLog, nominal: TrajectoryLog, push_time: float, scenario: Any
) -> RecoveryVerdict:
    """Apply the recovery criterion (module docstring) to a pushed run's log."""
    after = pushed["t"] >= push_time - 1e-12
    if not after.any():
        return RecoveryVerdict(False, "run ended before the push")
    fall = run_verdict(pushed, scenario, since=push_time)
    if fall.fell:
        return RecoveryVerdict(False, fall.line(), fall)
    if pushed.size < nominal.size:
        return RecoveryVerdict(False, "run stopped early", fall)
    late = pushed["t"] >= push_time + RECOVERY_TIME
    if not late.any():
        return RecoveryVerdict(False, "run too short to see the recovery", fall)
    speed = np.hypot(
        pushed["com_vx"][late] - nominal["com_vx"][late], pushed["com_vy"][late] - nominal["com_vy"][late]
    )
    if speed.max() > SPEED_TOLERANCE:
        return RecoveryVerdict(False, "not back to nominal speed", fall)
    return RecoveryVerdict(True, "", fall)


def lip_push_limit(nominal: TrajectoryLog, scenario: Any, direction_deg: float, push_time: float) -> float:
    """Largest push [m/s] along ``direction_deg`` a pendulum could absorb at ``push_time`` (module doc).

    From the unpushed run's logged COM state and feet at ``push_time``, the scenario's ZMP and
    foot-distance bounds, its nominal COM height and its plan's timing. ``nan`` in double support.
    """
    plan = scenario.footstep_plan()
    phase = plan.phases[int(plan.phase_at(push_time))]
    if phase.support.value == "double":
        return float("nan")
    i = int(np.argmin(np.abs(nominal["t"] - push_time)))
    omega = float(np.sqrt(scenario.generator.gravity / scenario.com_height))
    stance = phase.support.value
    swing_is_right = stance == "left"
    foot = np.array([nominal[f"{stance}_x"][i], nominal[f"{stance}_y"][i]])
    xi = np.array([nominal[f"com_{a}"][i] + nominal[f"com_v{a}"][i] / omega for a in "xy"])
    shrink = float(np.exp(-omega * (phase.end - push_time)))
    bounds = scenario.generator.bounds
    angle = np.radians(direction_deg)
    unit = np.array([np.cos(angle), np.sin(angle)])
    limit = np.inf
    for axis in range(2):
        low, high = bounds.zmp[axis]
        near, far = bounds.foot_distance[axis]  # left minus right
        # Landing range of the swing foot relative to the stance foot, along this axis.
        reach = (-far, -near) if swing_is_right else (near, far)
        upper = foot[axis] + high + max(reach[1], 0.0) * shrink
        lower = foot[axis] + low + min(reach[0], 0.0) * shrink
        if unit[axis] > 1e-12:
            limit = min(limit, omega * (upper - xi[axis]) / unit[axis])
        elif unit[axis] < -1e-12:
            limit = min(limit, omega * (lower - xi[axis]) / unit[axis])
    return max(float(limit), 0.0)


def pushed_run(scenario: Any, velocity_change: tuple[float, float, float], push_time: float) -> TrajectoryLog:
    """The scenario with one push added, stopped early once it has clearly failed."""
    pushed = scenario.replace(
        disturbances=tuple(scenario.disturbances) + (Impulse(push_time, velocity_change),)
    )
    return simulate(pushed, stop=FallMonitor(pushed, since=push_time)).log


def max_recoverable_push(
    scenario: Any,
    direction_deg: float,
    push_time: float,
    *,
    nominal: TrajectoryLog,
    upper: float = 1.5,
    iterations: int = 6,
) -> float:
    """Largest horizontal velocity change [m/s] along ``direction_deg`` that the walk recovers from.

    Bisection on ``[0, upper]``, to a resolution of ``upper / 2**iterations``.

    Args:
        scenario: The walk (its ``reactive_stepping`` decides the mode).
        direction_deg: 0 forward (+x), 90 left (+y).
        push_time: When [s].
        nominal: The unpushed run's log.
        upper: Largest push tried [m/s].
        iterations: Bisection steps.
    """
    angle = np.radians(direction_deg)
    unit = (float(np.cos(angle)), float(np.sin(angle)), 0.0)
    low, high = 0.0, upper
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        log = pushed_run(scenario, (mid * unit[0], mid * unit[1], 0.0), push_time)
        if recovery_verdict(log, nominal, push_time, scenario).recovered:
            low = mid
        else:
            high = mid
    return low


def _map_point(args: tuple[Any, float, float, bool, int, float]) -> tuple[float, float, bool, float]:
    scenario, direction, push_time, reactive, iterations, upper = args
    s = scenario.replace(reactive_stepping=reactive)
    nominal = simulate(s).log
    return (
        direction,
        push_time,
        reactive,
        max_recoverable_push(s, direction, push_time, nominal=nominal, upper=upper, iterations=iterations),
    )


def push_map(
    scenario: Any,
    directions: list[float],
    push_times: list[float],
    *,
    iterations: int = 6,
    upper: float = 1.5,
    jobs: int = 1,
    progress: Any = None,
) -> list[dict[str, float]]:
    """The largest recoverable push for each direction and push time, with and without reactive stepping.

    Returns:
        One row per (direction, time): ``direction_deg``, ``push_time_s``, ``max_dv_reactive``,
        ``max_dv_frozen`` and ``lip_limit`` (:func:`lip_push_limit`) [m/s].
    """
    tasks = [
        (scenario, d, t, r, iterations, upper) for d in directions for t in push_times for r in (True, False)
    ]
    results: list[tuple[float, float, bool, float]] = []
    if jobs > 1:
        import multiprocessing

        with multiprocessing.get_context("spawn").Pool(jobs) as pool:
            for item in pool.imap_unordered(_map_point, tasks):
                results.append(item)
                if progress is not None:
                    progress(1)
    else:
        for task in tasks:
            results.append(_map_point(task))
            if progress is not None:
                progress(1)
    table: dict[tuple[float, float], dict[str, float]] = {}
    for direction, push_time, reactive, dv in results:
        row = table.setdefault((direction, push_time), {"direction_deg": direction, "push_time_s": push_time})
        row["max_dv_reactive" if reactive else "max_dv_frozen"] = dv
    nominal = simulate(scenario.replace(reactive_stepping=True)).log
    for (direction, push_time), row in table.items():
        row["lip_limit"] = lip_push_limit(nominal, scenario, direction, push_time)
    return [table[key] for key in sorted(table)]
