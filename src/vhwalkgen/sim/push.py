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

**What the height could add** (:func:`vhip_push_limit`): the same stance box alone (no step), the
ZMP on its edge, but the COM height free within the scenario's band and :math:`\ddot z + g`
within ``[min_zdd_plus_g, max_zdd_plus_g]``. With the ZMP fixed, each horizontal axis follows
:math:`\ddot e = \lambda(t)\, e`, :math:`\lambda = (g + \ddot z) / (z - z_p)`, linear in the
push for a given height profile: the leg first pushes up (:math:`\ddot z = a` for :math:`t_1`),
then the rise is braked at the contact margin until the COM stops (at or below the band's top),
and from then the pendulum of that height must be capturable over the edge. The best profile on a
grid of :math:`(a, t_1)` is a lower bound on what the height can buy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from vhwalkgen.errors import ConfigError
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.plant import Force, Impulse
from vhwalkgen.sim.run import simulate
from vhwalkgen.sim.verdict import FallMonitor, Verdict, run_verdict

__all__ = [
    "RecoveryVerdict",
    "recovery_verdict",
    "max_recoverable_push",
    "RECOVERY_TIME",
    "SPEED_TOLERANCE",
    "lip_push_limit",
    "vhip_push_limit",
    "MODES",
    "mode_scenario",
    "push_map",
    "push_map_tasks",
    "push_map_task",
    "push_map_rows",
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


def lip_push_limit(
    nominal: TrajectoryLog,
    scenario: Any,
    direction_deg: float,
    push_time: float,
    *,
    timing: tuple[float, float] | None = None,
) -> float:
    """Largest push [m/s] along ``direction_deg`` a pendulum could absorb at ``push_time`` (module doc).

    From the unpushed run's logged COM state and feet at ``push_time``, the scenario's ZMP and
    foot-distance bounds, its nominal COM height and its plan's timing. ``nan`` in double support.

    With ``timing`` ``(min, max)`` single-support durations [s] (step timing adaptation), the swing
    foot lands as early as allowed (``min`` after lift-off, and not before the push), and a second
    step is also considered: after the plan's double support the stance foot steps too, ``min``
    after its lift-off, as far as the limits allow from the first landing; the larger of the two
    bounds counts (the second step is what a push towards the stance side needs).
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
    remaining = phase.end - push_time
    if timing is not None:
        remaining = max(phase.start + timing[0] - push_time, 0.0)
    shrink = float(np.exp(-omega * remaining))
    bounds = scenario.generator.bounds
    double = plan.phases[int(plan.phase_at(push_time)) + 1]
    double_time = (double.end - double.start) if math.isfinite(double.end) else 0.0
    angle = np.radians(direction_deg)
    unit = np.array([np.cos(angle), np.sin(angle)])
    limit = np.inf
    for axis in range(2):
        low, high = bounds.zmp[axis]
        near, far = bounds.foot_distance[axis]  # left minus right
        # Landing range of the swing foot relative to the stance foot, along this axis (and of the
        # stance foot's next landing relative to the swing foot's).
        reach = (-far, -near) if swing_is_right else (near, far)
        back = (near, far) if swing_is_right else (-far, -near)
        upper = foot[axis] + high + max(reach[1], 0.0) * shrink
        lower = foot[axis] + low + min(reach[0], 0.0) * shrink
        if timing is not None:
            second = float(np.exp(-omega * timing[0]))
            hold = float(np.exp(-omega * double_time))
            for landing in (reach[0], reach[1], min(max(0.0, reach[0]), reach[1])):
                g = foot[axis] + landing  # the first landing
                # Upper side: the second landing's box edge, back through its swing, the double
                # support (ZMP at most at the farther foot's edge) and the rest of this swing.
                edge = max(foot[axis], g) + high
                x2 = g + high + (back[1] + 0.0) * second
                x1 = edge + (x2 - edge) * hold
                upper = max(upper, foot[axis] + high + (x1 - foot[axis] - high) * shrink)
                edge = min(foot[axis], g) + low
                x2 = g + low + back[0] * second
                x1 = edge + (x2 - edge) * hold
                lower = min(lower, foot[axis] + low + (x1 - foot[axis] - low) * shrink)
        if unit[axis] > 1e-12:
            limit = min(limit, omega * (upper - xi[axis]) / unit[axis])
        elif unit[axis] < -1e-12:
            limit = min(limit, omega * (lower - xi[axis]) / unit[axis])
    return max(float(limit), 0.0)


def vhip_push_limit(
    nominal: TrajectoryLog,
    scenario: Any,
    direction_deg: float,
    push_time: float,
    *,
    max_zdd_plus_g: float | None = None,
    duration: float = 1.5,
    step: float = 5e-4,
) -> float:
    r"""Largest push [m/s] along ``direction_deg`` the stance box alone holds with the height free.

    Module docstring. From the unpushed run's logged COM state and stance foot at ``push_time``,
    the scenario's ZMP box, COM height band (``bounds.com_height``; none: [0.5, 1.5] times the
    nominal height) and contact margin ``min_zdd_plus_g``; ``max_zdd_plus_g`` [m/s^2] is how hard
    the leg may push (default the scenario's bound, else 2 g). ``nan`` in double support.

    Args:
        nominal: The unpushed run's log.
        scenario: The walk.
        direction_deg: 0 forward (+x), 90 left (+y).
        push_time: When [s].
        max_zdd_plus_g: Largest :math:`\ddot z + g` [m/s^2].
        duration: How long the height profile is followed before the pendulum must be at rest
            vertically [s].
        step: Integration step [s].
    """
    plan = scenario.footstep_plan()
    phase = plan.phases[int(plan.phase_at(push_time))]
    if phase.support.value == "double":
        return float("nan")
    i = int(np.argmin(np.abs(nominal["t"] - push_time)))
    gravity = float(scenario.generator.gravity)
    bounds = scenario.generator.bounds
    stance = phase.support.value
    ground = float(nominal["support_z"][i])
    z0, vz0 = float(nominal["com_z"][i]) - ground, float(nominal["com_vz"][i])
    band = bounds.com_height or (0.5 * scenario.com_height, 1.5 * scenario.com_height)
    low_acc = float(bounds.min_zdd_plus_g) - gravity
    top = max_zdd_plus_g if max_zdd_plus_g is not None else bounds.max_zdd_plus_g
    high_acc = (2.0 * gravity if top is None else float(top)) - gravity
    # The profiles: push up at a for t1, then brake the rise at the contact margin (or stop a fall
    # at the hardest push) until the COM is at rest vertically.
    a, t1 = np.meshgrid(np.linspace(0.0, max(high_acc, 0.0), 41), np.arange(0.0, 0.6 + 1e-9, 0.01))
    a, t1 = a.ravel(), t1.ravel()
    z, vz = np.full(a.shape, z0), np.full(a.shape, vz0)
    resting = np.zeros(a.shape, dtype=bool)
    feasible = np.ones(a.shape, dtype=bool)
    phi = np.zeros((2, 2) + a.shape)  # d/dt (e, e') = (e', lambda e): the transition matrix
    phi[0, 0] = phi[1, 1] = 1.0
    for k in range(int(round(duration / step))):
        first = k * step < t1 - 1e-12
        braking = np.where(vz > 0.0, low_acc, high_acc)
        acc = np.where(resting, 0.0, np.where(first, a, braking))
        phi[1] += step * ((gravity + acc) / z) * phi[0]
        phi[0] += step * phi[1]
        z = z + step * vz + 0.5 * step * step * acc
        new_vz = vz + step * acc
        stops = ~first & ~resting & (np.sign(new_vz) != np.sign(vz))
        resting |= stops | (~first & (vz == 0.0))
        vz = np.where(resting, 0.0, new_vz)
        feasible &= (z >= band[0] - 1e-9) & (z <= band[1] + 1e-9)
    feasible &= resting
    omega = np.sqrt(gravity / z)
    # the DCM at the end relative to the edge: r0 e0 + r1 v0, which must not be beyond it
    r0, r1 = phi[0, 0] + phi[1, 0] / omega, phi[0, 1] + phi[1, 1] / omega
    foot = np.array([nominal[f"{stance}_x"][i], nominal[f"{stance}_y"][i]])
    angle = np.radians(direction_deg)
    unit = np.array([np.cos(angle), np.sin(angle)])
    limit = np.full(a.shape, np.inf)
    for axis in range(2):
        if abs(unit[axis]) <= 1e-12:
            continue
        low, high = bounds.zmp[axis]
        sign = 1.0 if unit[axis] > 0.0 else -1.0
        edge = foot[axis] + (high if sign > 0.0 else low)
        e0 = sign * (float(nominal[f"com_{'xy'[axis]}"][i]) - edge)  # < 0: inside
        v0 = sign * float(nominal[f"com_v{'xy'[axis]}"][i])
        limit = np.minimum(limit, (-r0 * e0 / r1 - v0) / abs(unit[axis]))
    limit = np.where(feasible & (r1 > 0.0), limit, -np.inf)
    return max(float(limit.max()), 0.0)


def pushed_run(
    scenario: Any,
    velocity_change: tuple[float, float, float],
    push_time: float,
    *,
    duration: float = 0.0,
    mass: float = 1.0,
) -> TrajectoryLog:
    """The scenario with one push added, stopped early once it has clearly failed.

    With ``duration`` > 0 [s] the push is a constant force from ``push_time`` on, of the size that
    gives ``velocity_change`` [m/s] to a robot of ``mass`` [kg] (``F = m dv / duration``).
    """
    push: Impulse | Force = Impulse(push_time, velocity_change)
    if duration > 0.0:
        force = tuple(mass * float(c) / duration for c in velocity_change)
        push = Force(push_time, push_time + duration, (force[0], force[1], force[2]), mass)
    pushed = scenario.replace(disturbances=tuple(scenario.disturbances) + (push,))
    return simulate(pushed, stop=FallMonitor(pushed, since=push_time)).log


def max_recoverable_push(
    scenario: Any,
    direction_deg: float,
    push_time: float,
    *,
    nominal: TrajectoryLog,
    upper: float = 1.5,
    iterations: int = 6,
    duration: float = 0.0,
    mass: float = 1.0,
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
        duration: 0 for an impulse; else the push is a constant force over this long [s]
            (:func:`pushed_run`), still measured by the velocity change it gives [m/s].
        mass: Robot mass [kg] (only the force of a push with a ``duration`` depends on it).
    """
    angle = np.radians(direction_deg)
    unit = (float(np.cos(angle)), float(np.sin(angle)), 0.0)
    low, high = 0.0, upper
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        log = pushed_run(
            scenario, (mid * unit[0], mid * unit[1], 0.0), push_time, duration=duration, mass=mass
        )
        if recovery_verdict(log, nominal, push_time, scenario).recovered:
            low = mid
        else:
            high = mid
    return low


#: The push map's modes: footholds adapted with the plan's timing, with the timing adapted too
#: (:mod:`vhwalkgen.sim.timing`), and footholds held at the plan's references.
MODES = ("reactive", "adaptive", "frozen")


def mode_scenario(scenario: Any, mode: str) -> Any:
    """``scenario`` run in one of the push map's :data:`MODES`.

    ``adaptive`` switches the scenario's ``[timing]`` adaptation on (its other settings as given);
    ``reactive`` and ``frozen`` switch it off.
    """
    if mode not in MODES:
        raise ConfigError("mode", mode, f"one of {', '.join(MODES)}")
    timing = dataclasses.replace(scenario.timing, adapt=mode == "adaptive")
    return scenario.replace(reactive_stepping=mode != "frozen", timing=timing)


Task = tuple[Any, float, float, str, int, float, float, float]


def _map_point(args: Task) -> tuple[float, float, str, float]:
    scenario, direction, push_time, mode, iterations, upper, duration, mass = args
    s = mode_scenario(scenario, mode)
    nominal = simulate(s).log
    dv = max_recoverable_push(
        s,
        direction,
        push_time,
        nominal=nominal,
        upper=upper,
        iterations=iterations,
        duration=duration,
        mass=mass,
    )
    return (direction, push_time, mode, dv)


def push_map_tasks(
    scenario: Any,
    directions: list[float],
    push_times: list[float],
    *,
    modes: tuple[str, ...] = MODES,
    iterations: int = 6,
    upper: float = 1.5,
    duration: float = 0.0,
    mass: float = 1.0,
) -> list[Task]:
    """The push map's bisections, one task per (direction, time, mode) (for :func:`push_map_task`).

    ``duration`` and ``mass``: see :func:`max_recoverable_push`.
    """
    return [
        (scenario, d, t, m, iterations, upper, duration, mass)
        for d in directions
        for t in push_times
        for m in modes
    ]


def push_map_task(task: Task) -> tuple[float, float, str, float]:
    """One bisection of the push map: ``(direction, push time, mode, largest push [m/s])``."""
    return _map_point(task)


def push_map_rows(
    scenario: Any,
    results: list[tuple[float, float, str, float]],
    *,
    mass: float | None = None,
    duration: float = 0.0,
) -> list[dict[str, float]]:
    """The push map's rows from its bisections' results (columns: :func:`push_map`)."""
    table: dict[tuple[float, float], dict[str, float]] = {}
    for direction, push_time, mode, dv in results:
        row = table.setdefault((direction, push_time), {"direction_deg": direction, "push_time_s": push_time})
        row[f"max_dv_{mode}"] = dv
        if mass is not None:
            row[f"impulse_{mode}_Ns"] = dv * mass
            if duration > 0.0:
                row[f"force_{mode}_N"] = dv * mass / duration
    nominal = simulate(mode_scenario(scenario, "reactive")).log
    timing = scenario.timing
    for (direction, push_time), row in table.items():
        row["lip_limit"] = lip_push_limit(nominal, scenario, direction, push_time)
        row["lip_limit_adapted"] = lip_push_limit(
            nominal,
            scenario,
            direction,
            push_time,
            timing=(timing.min_single_support, timing.max_single_support),
        )
    return [table[key] for key in sorted(table)]


def push_map(
    scenario: Any,
    directions: list[float],
    push_times: list[float],
    *,
    iterations: int = 6,
    upper: float = 1.5,
    modes: tuple[str, ...] = MODES,
    mass: float | None = None,
    engine: str = "serial",
    address: str | None = None,
    num_cpus: int | None = None,
    progress: Any = None,
) -> list[dict[str, float]]:
    """The largest recoverable push for each direction and push time, in each of :data:`MODES`.

    The bisections run on :func:`vhwalkgen.parallel.run_tasks` (``engine``: ``"serial"``, ``"ray"``
    or ``"auto"``; ``address`` a Ray cluster's; ``num_cpus`` a local Ray's workers).

    Returns:
        One row per (direction, time): ``direction_deg``, ``push_time_s``, ``max_dv_<mode>`` for
        each mode [m/s] (with ``mass`` [kg], ``impulse_<mode>_Ns`` too [N s]), ``lip_limit``
        (:func:`lip_push_limit`, the plan's timing) and ``lip_limit_adapted`` (the same with the
        landings as early as ``[timing]`` allows, and a second step) [m/s].
    """
    from vhwalkgen.parallel import run_tasks

    tasks = push_map_tasks(scenario, directions, push_times, modes=modes, iterations=iterations, upper=upper)
    results = run_tasks(
        push_map_task,
        tasks,
        engine=engine,
        address=address,
        num_cpus=num_cpus,
        on_result=None if progress is None else (lambda _i, _r: progress(1)),
    )
    return push_map_rows(scenario, results, mass=mass)
