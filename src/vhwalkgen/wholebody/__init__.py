"""Whole-body trajectories of a closed-loop run on a robot model (the ``robot`` extra).

:func:`whole_body` runs the inverse kinematics of :mod:`vhwalkgen.wholebody.ik` over a run's
log (after the closed loop, from the log), differentiates the joint trajectory, computes the
multibody ZMP (:mod:`vhwalkgen.wholebody.dynamics`) and measures the result against the plan:
COM by forward kinematics, the supporting soles' slide and height, the sole corners against the
terrain, joint position and velocity limits, the multibody ZMP's excursion from the real support
polygon (the convex hull of the supporting soles, :mod:`vhwalkgen.wholebody.support`).
:func:`write_joints_csv` writes ``joints.csv``. See docs/robot.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.footsteps.swing import SwingProfile
from vhwalkgen.io.atomic import write_atomic
from vhwalkgen.robot.model import RobotModel
from vhwalkgen.terrain.base import Terrain
from vhwalkgen.wholebody.dynamics import contact_wrenches, finite_differences, friction_ratio, multibody_zmp
from vhwalkgen.wholebody.ik import IKSettings, SoleTargets, joint_trajectory
from vhwalkgen.wholebody.support import polygon_excursion

__all__ = ["WholeBody", "whole_body", "write_joints_csv", "joints_header", "sole_corners"]

Array = NDArray[np.float64]

#: The friction coefficient the soles' contact forces are checked against (rubber soles on a
#: dry floor are commonly taken at 0.5-1; 0.5 is the conservative end).
FRICTION = 0.5


@dataclass
class WholeBody:
    """A run's whole-body trajectory and what was measured on it.

    Attributes:
        robot: The robot.
        t: ``(T,)`` tick times [s].
        q: ``(T, nq)`` configurations (free flyer: position, quaternion x y z w; then joints) [m, rad].
        v: ``(T, nv)`` finite-difference velocities [m/s, rad/s] (base: in its own frame).
        a: ``(T, nv)`` finite-difference accelerations.
        ik_ms: ``(T,)`` IK time per tick [ms].
        residual: ``(T,)`` the largest COM or sole error the IK left [m, rad].
        targets: The sole targets.
        zmp: ``(T, 2)`` multibody ZMP [m].
        zmp_excursion: ``(T,)`` its distance out of the support polygon [m] (0 inside): the
            convex hull of the supporting soles' corners by forward kinematics.
        box_excursion: ``(T,)`` its distance out of the plan's logged ZMP box [m] (0 inside).
        wrenches: ``(T, 2, 6)`` each sole's contact wrench in its own frame [N, N m]
            (:func:`~vhwalkgen.wholebody.dynamics.contact_wrenches`; zeros while it swings).
        torques: ``(T, nv - 6)`` the actuated joints' torques [N m], in the URDF's order.
        metrics: The summary's ``robot.wholebody`` numbers.
    """

    robot: RobotModel
    t: Array
    q: Array
    v: Array
    a: Array
    ik_ms: Array
    residual: Array
    targets: SoleTargets
    zmp: Array
    zmp_excursion: Array
    box_excursion: Array
    wrenches: Array
    torques: Array
    metrics: dict[str, Any] = field(default_factory=dict)


def sole_corners(robot: RobotModel, q: Array) -> Array:
    """``(T, 2, K, 3)`` world positions of both soles' polygon corners along ``q`` ``(T, nq)``."""
    pin, m = robot.pin, robot.model
    d = m.createData()
    corners = np.array([[x, y, 0.0] for x, y in robot.description.sole_polygon])
    out = np.zeros((len(q), 2, len(corners), 3))
    for i in range(len(q)):
        pin.framesForwardKinematics(m, d, q[i])
        for k, fid in enumerate(robot.sole_ids):
            oMf = d.oMf[fid]
            out[i, k] = corners @ oMf.rotation.T + oMf.translation
    return out


def whole_body(
    robot: RobotModel,
    log: Any,
    terrain: Terrain,
    profile: SwingProfile,
    tick: float,
    settings: IKSettings | None = None,
) -> WholeBody:
    """The whole-body trajectory of ``log`` (a :class:`~vhwalkgen.sim.log.TrajectoryLog`) and its metrics."""
    from vhwalkgen.sim.verdict import zmp_excursion

    pin, m = robot.pin, robot.model
    q, ik_ms, residual, targets = joint_trajectory(robot, log, terrain, profile, settings)
    v, a = finite_differences(robot, q, tick)
    zmp, _ = multibody_zmp(robot, q, v, a, np.asarray(log["support_z"]))
    box = zmp_excursion(_with_zmp(log, zmp))
    corners = sole_corners(robot, q)
    excursion = polygon_excursion(zmp, corners, targets.contact)
    wrenches, torques = contact_wrenches(robot, q, v, a, targets.contact)
    body = WholeBody(
        robot, np.asarray(log["t"]), q, v, a, ik_ms, residual, targets, zmp, excursion, box, wrenches, torques
    )
    # measurements by forward kinematics on the joint trajectory
    d = m.createData()
    n = len(q)
    com = np.zeros((n, 3))
    soles = np.zeros((n, 2, 3))
    turned = np.zeros((n, 2))  # each sole's angle from its target orientation [rad]
    for i in range(n):
        com[i] = pin.centerOfMass(m, d, q[i])
        pin.framesForwardKinematics(m, d, q[i])
        for k, fid in enumerate(robot.sole_ids):
            soles[i, k] = d.oMf[fid].translation
            turned[i, k] = np.linalg.norm(pin.log3(targets.rotation[i, k].T @ d.oMf[fid].rotation))
    planned = np.column_stack([log["com_x"], log["com_y"], log["com_z"]])
    slide, height = 0.0, 0.0
    for k in range(2):
        on = targets.contact[:, k]
        height = max(
            height,
            float(
                np.abs(soles[on, k, 2] - terrain.height(soles[on, k, 0], soles[on, k, 1])).max(initial=0.0)
            ),
        )
        start = 0
        for i in range(n):
            if on[i] and (i == 0 or not on[i - 1]):
                start = i
            if on[i]:
                slide = max(slide, float(np.linalg.norm(soles[i, k] - soles[start, k])))
    below = terrain.height(corners[..., 0], corners[..., 1]) - corners[..., 2]
    limits = robot.description.joints
    lower, upper = np.array(limits.lower), np.array(limits.upper)
    joints = q[:, 7:]
    margin = np.minimum(joints - lower, upper - joints)  # (T, J)
    moving = np.ptp(joints, axis=0) > 1e-6  # joints the walk moves (the others hold their posture)
    speed = np.abs(v[:, 6:]) / np.array(limits.velocity)
    worst_margin = int(np.argmin(np.where(moving, margin.min(axis=0), np.inf)))
    worst_speed = int(np.argmax(speed.max(axis=0)))
    knees = np.degrees(q[:, list(robot.knee_q)])
    effort = np.abs(torques) / np.array(limits.torque)  # (T, J)
    worst_torque = int(np.argmax(effort.max(axis=0)))
    friction = friction_ratio(wrenches)[targets.contact]  # (supporting sole-ticks,)
    finite = friction[np.isfinite(friction)]  # (a sole pulled or unloaded needs infinite friction)
    normal = wrenches[..., 2][targets.contact]
    out = excursion > 1e-3
    body.metrics = {
        "com_error_max_m": float(np.linalg.norm(com - planned, axis=1).max()),
        "stance_slide_max_m": slide,
        "stance_height_error_max_m": height,
        "sole_corner_penetration_max_m": float(max(below.max(), 0.0)),
        "joint_position_margin_min_rad": float(margin[:, worst_margin].min()),
        "joint_position_margin_joint": limits.names[worst_margin],
        "joint_velocity_ratio_max": float(speed[:, worst_speed].max()),
        "joint_velocity_joint": limits.names[worst_speed],
        "knee_deg": {"min": float(knees.min()), "max": float(knees.max())},
        "joint_torque_ratio_max": float(effort[:, worst_torque].max()),
        "joint_torque_joint": limits.names[worst_torque],
        "sole_normal_force_min_n": float(normal.min(initial=np.inf)),
        "friction": {
            "mu": FRICTION,
            "ratio_max": float(finite.max(initial=0.0)),
            "ratio_p99": float(np.percentile(finite, 99)) if finite.size else 0.0,
            "fraction_outside_cone": float(np.mean(friction > FRICTION)) if friction.size else 0.0,
            "ticks_without_normal_force": int(np.sum(~np.isfinite(friction))),
        },
        "ik_residual_max": float(residual.max()),
        "swing_sole_orientation_error_max_rad": float(turned[~targets.contact].max(initial=0.0)),
        "ik_ticks_unconverged": int(np.sum(residual > 1e-4)),
        "ik_time_ms": {
            "mean": float(ik_ms.mean()),
            "median": float(np.median(ik_ms)),
            "max": float(ik_ms.max()),
        },
        "multibody_zmp_excursion": {
            "worst_m": float(excursion.max(initial=0.0)),
            "p95_m": float(np.percentile(excursion, 95)) if n else 0.0,
            "fraction_out": float(out.mean()) if n else 0.0,
            "tolerance_m": 1e-3,
            "region": "support polygon (convex hull of the supporting soles)",
            "plan_box_worst_m": float(box.max(initial=0.0)),
        },
        "multibody_zmp_minus_point_mass_max_m": float(
            np.linalg.norm(zmp - np.column_stack([log["zmp_x"], log["zmp_y"]]), axis=1).max()
        ),
    }
    return body


class _Shifted:
    """A log whose ZMP columns are replaced (for :func:`vhwalkgen.sim.verdict.zmp_excursion`)."""

    def __init__(self, log: Any, zmp: Array) -> None:
        self._log, self._zmp = log, zmp

    def __getitem__(self, name: str) -> Any:
        if name == "zmp_x":
            return self._zmp[:, 0]
        if name == "zmp_y":
            return self._zmp[:, 1]
        return self._log[name]


def _with_zmp(log: Any, zmp: Array) -> Any:
    return _Shifted(log, zmp)


def joints_header(robot: RobotModel) -> list[str]:
    """The columns of ``joints.csv``: ``t``, the base pose, then every actuated joint by its URDF name."""
    base = ["base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"]
    return ["t", *base, *robot.description.joints.names]


def write_joints_csv(path: Path, body: WholeBody) -> None:
    """Write ``joints.csv`` atomically: one row per tick, metres and radians."""
    header = ",".join(joints_header(body.robot))
    rows = np.column_stack([body.t, body.q])

    def write(handle: Any) -> None:
        handle.write(header + "\n")
        for row in rows:
            handle.write(",".join(repr(float(x)) for x in row) + "\n")

    write_atomic(path, write)
