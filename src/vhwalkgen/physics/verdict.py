"""What a physics run must show, measured on its log: the ``physics`` object of ``summary.json``.

Each check has a measured value and a limit (:data:`LIMITS`); the run **holds** when every check
does. ``fell`` is the pelvis check alone (the run stops there).

``pelvis_min_m``
    The root link's lowest height above the terrain, >= :data:`PELVIS_MIN` = 0.5 m.
``landing_error_max_m``
    Each landed step: the measured sole frame at the end of the double support after the landing,
    horizontally from the foothold the plan had for it at the landing, <= 0.02 m.
``slip_max_m``
    Each support of each foot, from the first tick the foot carries :data:`LOADED_SHARE` of the
    weight to the last: the sole frame's horizontal travel from where it was at that first tick,
    <= 0.005 m.
``torque_ratio_max``
    The largest joint torque the controller commanded (feed-forward plus impedance, before the
    clamp at the limit) over the joint's torque limit, <= 1.
``measured_zmp_excursion_max_m``
    The ZMP of the measured contact forces, by how much it leaves the support polygon of the
    whole sole (the sole's box around the logged support centre, swept between the feet in
    double support; :func:`vhwalkgen.sim.verdict.outside_support`), <= 0.005 m: a measured ZMP
    on the polygon's edge means a foot tipped over it (the generator's box is the sole shrunk
    by ``physics.zmp_margin``).

Reported besides (no limit): the ZMP of the measured forces against the point mass's of eq. 2,
the plan's COM against the measured one, the RMS error of the COM state the generator was given
and of the sensor's against the simulator's (``com_state_error``), the cost of a tick and the
real-time factor.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vhwalkgen.sim.verdict import outside_support

__all__ = ["physics_verdict", "PELVIS_MIN", "LIMITS", "LOADED_SHARE"]

#: The pelvis lowest height above the terrain of a walk that did not fall [m].
PELVIS_MIN = 0.5
#: A foot carrying less than this share of the weight is not loaded.
LOADED_SHARE = 0.1
#: The limit of each check: ``(value, "max" | "min")``.
LIMITS: dict[str, tuple[float, str]] = {
    "pelvis_min_m": (PELVIS_MIN, "min"),
    "landing_error_max_m": (0.02, "max"),
    "slip_max_m": (0.005, "max"),
    "torque_ratio_max": (1.0, "max"),
    "measured_zmp_excursion_max_m": (0.005, "max"),
}


def _landings(log: Any) -> list[dict[str, Any]]:
    """Each landed step: side, time, the plan's foothold, the measured sole after the landing."""
    support = np.asarray(log["support"]).astype(str)
    n = log.size
    out = []
    for i in range(1, n):
        if support[i] == "double" and support[i - 1] in ("left", "right"):
            side = "right" if support[i - 1] == "left" else "left"
            j = i
            while j + 1 < n and support[j + 1] == "double":
                j += 1
            planned = np.array([log[f"{side}_x"][i], log[f"{side}_y"][i]])
            measured = np.array([log[f"{side}_sole_x"][j], log[f"{side}_sole_y"][j]])
            out.append(
                {
                    "side": side,
                    "time_s": float(log["t"][i]),
                    "error_m": float(np.linalg.norm(measured - planned)),
                    "height_error_m": float(log[f"{side}_sole_z"][j] - log[f"{side}_z"][i]),
                }
            )
    return out


def _slip(log: Any, weight: float) -> tuple[float, float]:
    """The largest horizontal travel of a loaded supporting sole [m], and when."""
    support = np.asarray(log["support"]).astype(str)
    worst, when = 0.0, float("nan")
    for side in ("left", "right"):
        planned = (support == side) | (support == "double")
        loaded = planned & (np.asarray(log[f"{side}_force_z"]) > LOADED_SHARE * weight)
        xy = np.column_stack([log[f"{side}_sole_x"], log[f"{side}_sole_y"]])
        start: int | None = None
        for i in range(log.size):
            if not planned[i]:
                start = None
                continue
            if start is None and loaded[i]:
                start = i
            if start is not None and loaded[i]:
                travel = float(np.linalg.norm(xy[i] - xy[start]))
                if travel > worst:
                    worst, when = travel, float(log["t"][i])
    return worst, when


class _SoleBox:
    """A log whose ZMP box columns are the whole sole's (the generator's box has a margin)."""

    def __init__(self, log: Any, box: tuple[tuple[float, float], tuple[float, float]]) -> None:
        self._log = log
        n = log.size
        (x0, x1), (y0, y1) = box
        self._bounds = {
            "zmp_x_min": np.full(n, x0),
            "zmp_x_max": np.full(n, x1),
            "zmp_y_min": np.full(n, y0),
            "zmp_y_max": np.full(n, y1),
        }

    def __getitem__(self, name: str) -> Any:
        return self._bounds[name] if name in self._bounds else self._log[name]


def _state_errors(log: Any) -> dict[str, float]:
    """RMS errors of the COM state the generator was given and of the sensor's, from the true one.

    Keys ``{given,sensor}_{position_m,velocity_mps}``: the root mean square over the ticks of the
    3-D error's norm [m, m/s] (the given state is the estimate when filtered, else the sensor's).
    """
    out = {}
    for kind, prefix in (("given", "com"), ("sensor", "measured_com")):
        for quantity, q, unit in (("position", "", "m"), ("velocity", "v", "mps")):
            e = np.column_stack(
                [np.asarray(log[f"{prefix}_{q}{a}"]) - np.asarray(log[f"true_com_{q}{a}"]) for a in "xyz"]
            )
            out[f"{kind}_{quantity}_{unit}"] = float(np.sqrt((e**2).sum(axis=1).mean())) if len(e) else 0.0
    return out


def physics_verdict(
    log: Any,
    scenario: Any,
    physics: Any,
    weight: float,
    sole_box: tuple[tuple[float, float], tuple[float, float]] | None = None,
) -> dict[str, Any]:
    """The checks of the module's notes on ``log``, with their values, limits and the verdict.

    Args:
        log: The physics run's log.
        scenario: The scenario as run.
        physics: The :class:`~vhwalkgen.physics.model.PhysicsModel` (for the record).
        weight: The robot's weight, payload included [N].
        sole_box: ``((x_min, x_max), (y_min, y_max))`` [m] the whole sole, in the sole frame,
            that the measured ZMP is checked against (default: the logged ZMP box).
    """
    t = np.asarray(log["t"])
    landings = _landings(log)
    slip, slip_time = _slip(log, weight)
    mz = np.column_stack([log["measured_zmp_x"], log["measured_zmp_y"]])
    loaded = np.isfinite(mz).all(axis=1)
    excursion = (
        np.where(loaded, outside_support(log if sole_box is None else _SoleBox(log, sole_box), mz.T), 0.0)
        if log.size
        else np.zeros(0)
    )
    pelvis = np.asarray(log["pelvis_height"])
    ms = np.asarray(log["physics_ms"])
    duration = float(log.size * scenario.tick)
    values = {
        "pelvis_min_m": float(pelvis.min(initial=np.inf)),
        "landing_error_max_m": max((x["error_m"] for x in landings), default=0.0),
        "slip_max_m": slip,
        "torque_ratio_max": float(np.max(log["torque_ratio"], initial=0.0)),
        "measured_zmp_excursion_max_m": float(excursion.max(initial=0.0)),
    }
    checks = {}
    for name, value in values.items():
        limit, kind = LIMITS[name]
        checks[name] = {
            "value": value,
            "limit": limit,
            "kind": kind,
            "holds": bool(value >= limit if kind == "min" else value <= limit),
        }
    fell = not checks["pelvis_min_m"]["holds"]
    planned = np.column_stack([log[f"plan_com_{a}"] for a in "xyz"])
    truth = "true_com" if "true_com_x" in log.numeric else "com"  # (older logs: no true COM)
    measured = np.column_stack([log[f"{truth}_{a}"] for a in "xyz"])
    point_mass = np.column_stack([log["zmp_x"], log["zmp_y"]])
    gap = np.linalg.norm(mz[loaded] - point_mass[loaded], axis=1)
    names = [n for n in log.numeric if n.startswith("tau_")]
    limits = {
        n: float(x) for n, x in zip(physics.robot.description.joints.names, physics.effort, strict=True)
    }
    torques = {
        n[4:]: float(np.abs(log[n]).max(initial=0.0) / limits[n[4:]]) for n in names if n[4:] in limits
    }
    out: dict[str, Any] = {
        "holds": all(c["holds"] for c in checks.values()),
        "fell": fell,
        "checks": checks,
        "failing": [name for name, c in checks.items() if not c["holds"]],
        "landings": landings,
        "slip_time_s": None if np.isnan(slip_time) else slip_time,
        "torque_limits": limits,
        "com_plan_minus_measured_max_m": float(np.linalg.norm(planned - measured, axis=1).max(initial=0.0)),
        "measured_zmp_minus_point_mass_max_m": float(gap.max(initial=0.0)),
        "com_state_error": _state_errors(log) if truth == "true_com" else {},
        "leg_torque_ratio_max": torques,
        "tick_ms": {
            "median": float(np.median(ms)) if ms.size else 0.0,
            "p99": float(np.percentile(ms, 99)) if ms.size else 0.0,
            "max": float(ms.max(initial=0.0)),
        },
        "tick_parts_median_ms": {
            "generator": float(np.median(np.asarray(log["build_ms"]) + np.asarray(log["solve_ms"])))
            if ms.size
            else 0.0,
            "wholebody": float(np.median(log["wholebody_ms"])) if ms.size else 0.0,
            "mujoco": float(np.median(log["mujoco_ms"])) if ms.size else 0.0,
        },
        "ik_iterations": {
            "median": float(np.median(log["ik_iterations"])) if ms.size else 0.0,
            "max": int(np.max(log["ik_iterations"], initial=0)),
        },
        "real_time_factor": float(duration / (ms.sum() / 1e3)) if ms.sum() > 0 else float("inf"),
        "settings": scenario.physics.to_dict(),
        "timestep_s": float(physics.model.opt.timestep),
    }
    if fell:
        first = int(np.argmax(pelvis < PELVIS_MIN))
        out["fall"] = {
            "time": float(t[first]),
            "criterion": "pelvis",
            "reason": f"pelvis {pelvis[first]:.3f} m above the terrain (< {PELVIS_MIN} m)",
        }
    return out
