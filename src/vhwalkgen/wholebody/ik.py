"""Whole-body inverse kinematics on a robot model, tick by tick from a closed-loop log.

Targets at each control tick (from ``trajectory.csv``'s columns, i.e. the plan as executed):

* the COM at the logged (planned) COM;
* each sole frame at the logged foot, with the logged yaw; its normal is the terrain's normal at
  the foothold when the soles are tilted (``SwingProfile.tilt``, the default: a flat sole on the
  sine floor's 17 deg slopes would put its toe or heel 3 cm into the ground), blended from the
  lift-off's to the landing's normal by the swing's horizontal progress during a swing;
* the pelvis (the free-flyer root) upright, heading along the feet's mean yaw;
* every other joint at the robot's reference posture (arms and torso nominal), the legs weakly so.

A strict hierarchy, each task in the null space of those before it, by Gauss-Newton steps:
the supporting soles (6 equations each: a supporting sole never slides to help another task)
and a swinging sole's position (3), then the COM (3); during a swing, the pelvis orientation,
then the swinging sole's orientation least-squared with a barrier that keeps the swinging leg's
joints off their limits (``IKSettings.limit_zone``, ``limit_gain``: the orientation gives way
gradually near a limit, instead of a joint stopping at it within one tick); last the pelvis
orientation and the posture. Where the soles and the COM cannot all be met (a leg at a joint
limit), the COM is what gives, and the error left is reported.
Joint limits are enforced: a step that would cross a limit stops the joint there and locks it
for the rest of the tick's iterations (``WholeBodyIK.solve`` can bound the velocities the same
way, but the log's IK does not: velocities are measured, and on the tested walks the barrier
keeps them within their limits). The soles and the COM are reached with the free flyer and the
legs; the upper body (torso, arms, head) only holds its reference posture.
Each tick starts from the previous tick's solution (warm
start), so a tick usually needs one or two iterations.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.footsteps.swing import SwingProfile, sole_rotation
from vhwalkgen.robot.model import RobotModel
from vhwalkgen.terrain.base import Terrain

__all__ = ["IKSettings", "WholeBodyIK", "SoleTargets", "sole_targets", "joint_trajectory"]

Array = NDArray[np.float64]

#: Largest change of any coordinate in one Gauss-Newton step [m, rad] (a safeguard near limits).
MAX_STEP = 0.1


@dataclass(frozen=True)
class IKSettings:
    """Settings of :class:`WholeBodyIK`.

    Attributes:
        max_iterations: Gauss-Newton iterations per tick, at most.
        first_iterations: At most, for the first tick (from the reference posture).
        tolerance: Stop when the COM and sole errors are below this [m, rad].
        damping: Damping of the last (pelvis and posture) task's least squares.
        posture_weight: Weight of the non-leg joints' posture task (relative to the pelvis's).
        leg_posture_weight: Weight of the leg joints' posture task.
        limit_margin: Joints are kept this far inside their limits [rad].
        limit_zone: A swinging leg's joint closer than this to a position limit meets a barrier
            that trades the swinging sole's orientation for distance to the limit [rad].
        limit_gain: The barrier's strength: its residual is ``limit_gain (zone - d)^2 / zone``
            at distance ``d`` from the limit, against the sole's orientation error [rad].
    """

    max_iterations: int = 10
    first_iterations: int = 300
    tolerance: float = 1e-6
    damping: float = 1e-6
    posture_weight: float = 0.3
    leg_posture_weight: float = 1e-3
    limit_margin: float = 1e-4
    limit_zone: float = 0.3
    limit_gain: float = 1.0

    def __post_init__(self) -> None:
        v.integer("ik.max_iterations", self.max_iterations, minimum=1)
        v.integer("ik.first_iterations", self.first_iterations, minimum=1)
        for name in (
            "tolerance",
            "damping",
            "posture_weight",
            "leg_posture_weight",
            "limit_margin",
            "limit_gain",
        ):
            v.real(f"ik.{name}", getattr(self, name), minimum=0.0)
        v.real("ik.limit_zone", self.limit_zone, minimum=0.0, exclusive=True)


@dataclass(frozen=True)
class SoleTargets:
    """Where the soles should be at every tick.

    Attributes:
        position: ``(T, 2, 3)`` left and right sole frame origin [m].
        rotation: ``(T, 2, 3, 3)`` their orientation in the world.
        contact: ``(T, 2)`` whether each sole supports.
    """

    position: Array
    rotation: Array
    contact: NDArray[np.bool_]


def sole_targets(log: Any, terrain: Terrain, profile: SwingProfile) -> SoleTargets:
    """The soles' poses at every tick of ``log`` (a :class:`~vhwalkgen.sim.log.TrajectoryLog`)."""
    n = log.size
    support = np.asarray(log["support"]).astype(str)
    position = np.zeros((n, 2, 3))
    rotation = np.zeros((n, 2, 3, 3))
    contact = np.zeros((n, 2), dtype=bool)
    for k, side in enumerate(("left", "right")):
        p = np.column_stack([log[f"{side}_{a}"] for a in "xyz"])
        yaw = np.asarray(log[f"{side}_yaw"], dtype=float)
        on = (support == side) | (support == "double")
        contact[:, k] = on
        position[:, k] = p
        normals = np.array([profile.normal(terrain, x, y) for x, y in p[:, :2]])
        # a swing: blend the footholds' normals by the horizontal progress
        i = 0
        while i < n:
            if on[i]:
                i += 1
                continue
            j = i
            while j < n and not on[j]:
                j += 1
            start, end = p[i], p[min(j, n - 1)]
            n0, n1 = profile.normal(terrain, start[0], start[1]), profile.normal(terrain, end[0], end[1])
            step = end[:2] - start[:2]
            length = float(step @ step)
            for m in range(i, j):
                h = (
                    0.0
                    if length < 1e-12
                    else float(np.clip((p[m, :2] - start[:2]) @ step / length, 0.0, 1.0))
                )
                normals[m] = (1.0 - h) * n0 + h * n1
            i = j
        for m in range(n):
            rotation[m, k] = sole_rotation(normals[m], float(yaw[m]))
    return SoleTargets(position, rotation, contact)


class WholeBodyIK:
    """Inverse kinematics of a :class:`~vhwalkgen.robot.model.RobotModel` (see the module notes).

    Args:
        robot: The robot.
        settings: Iterations, tolerance, weights.
    """

    def __init__(self, robot: RobotModel, settings: IKSettings | None = None) -> None:
        self.robot = robot
        self.settings = settings or IKSettings()
        self.pin = robot.pin
        m = robot.model
        if m.nq != m.nv + 1:
            raise ValueError("the whole-body IK needs one position per actuated joint (no continuous joints)")
        self.model, self.data = m, m.createData()
        self.lower = m.lowerPositionLimit.copy()
        self.upper = m.upperPositionLimit.copy()
        legs = {robot.model.idx_vs[j] for chain in robot.leg_joints for j in chain}
        weights = np.array(
            [
                self.settings.leg_posture_weight if i in legs else self.settings.posture_weight
                for i in range(6, m.nv)
            ]
        )
        self._posture_w = weights  # (nv - 6,)
        # The soles and the COM move the free flyer and the legs only: the upper body (torso,
        # arms, head) holds its reference posture, so it never flails to rescue the COM.
        self._upper = np.ones(m.nv, dtype=bool)
        self._upper[:6] = False
        self._upper[sorted(legs)] = False
        #: the left and right leg's joints, as indices among the actuated joints
        self._leg_joints = tuple(sorted(m.idx_vs[j] - 6 for j in chain) for chain in robot.leg_joints)
        self.velocity = m.velocityLimit.copy()
        margin = self.settings.limit_margin
        self.reference = robot.reference.copy()
        self.reference[7:] = np.clip(self.reference[7:], self.lower[7:] + margin, self.upper[7:] - margin)

    @staticmethod
    def _hierarchy(
        tasks: list[tuple[Array, Array]],
        locked: NDArray[np.bool_],
        upper: NDArray[np.bool_],
        eye: Array,
        damping: float,
    ) -> Array:
        """The step of a strict task hierarchy (each task in the null space of the ones before)."""
        dq = np.zeros(len(eye))
        N = eye.copy()
        for index, (J, e) in enumerate(tasks):
            J = J.copy()
            J[:, locked] = 0.0
            if index < len(tasks) - 1:
                J[:, upper] = 0.0
            JN = J @ N
            if index == len(tasks) - 1:  # the last task: damped least squares
                step = np.linalg.solve(JN.T @ JN + damping * eye, JN.T @ (e - J @ dq))
                dq = dq + N @ step
                break
            P = np.linalg.pinv(JN, rcond=1e-3)  # (directions the locked joints removed: dropped)
            dq = dq + P @ (e - J @ dq)
            N = N - P @ JN
        dq[locked] = 0.0
        size = float(np.abs(dq).max())
        return dq if size <= MAX_STEP else dq * (MAX_STEP / size)

    def _limit_barrier(self, q: Array, contact: tuple[bool, bool]) -> tuple[Array, Array]:
        """Barrier rows keeping a swinging leg's joints off their limits: ``(R, nv)``, ``(R,)``.

        A joint at distance ``d < zone`` from a limit has the residual
        ``r = gain (zone - d)^2 / zone`` (its Jacobian ``2 gain (zone - d) / zone``, pointing away
        from the limit), least-squared with the swinging sole's orientation: the orientation a
        joint cannot follow is given up gradually as the joint nears its limit, a smooth
        function of the targets, instead of the joint stopping at the limit within one tick.
        """
        s, nv = self.settings, self.model.nv
        zone, gain = s.limit_zone, s.limit_gain
        rows, errors = [], []
        for k in range(2):
            if contact[k]:
                continue
            for j in self._leg_joints[k]:
                i = 7 + j
                for distance, away in ((q[i] - self.lower[i], 1.0), (self.upper[i] - q[i], -1.0)):
                    if distance >= zone:
                        continue
                    depth = zone - max(distance, 0.0)
                    row = np.zeros(nv)
                    row[6 + j] = away * 2.0 * gain * depth / zone  # d r / d q_j, r = -gain depth^2 / zone
                    rows.append(row)
                    errors.append(gain * depth**2 / zone)  # (the step drives r to 0)
        if not rows:
            return np.zeros((0, nv)), np.zeros(0)
        return np.array(rows), np.array(errors)

    def solve(
        self,
        q: Array,
        com: Array,
        soles: tuple[Any, Any],
        heading: float,
        iterations: int | None = None,
        tick: float | None = None,
        contact: tuple[bool, bool] = (True, True),
    ) -> tuple[Array, int, float]:
        """One tick: ``q`` ``(nq,)`` moved to the targets.

        Args:
            q: Start configuration (the previous tick's).
            com: ``(3,)`` COM target [m].
            soles: Left and right sole targets (``pinocchio.SE3``).
            heading: Pelvis yaw target [rad].
            iterations: Iteration cap (default ``settings.max_iterations``).
            tick: The control period [s]: each joint then moves at most its velocity limit times
                ``tick`` from ``q`` (velocity limits enforced like position limits); ``None``: no bound.
            contact: Whether the left and right soles support. A swinging sole's orientation is
                a task below the COM and the pelvis's (its position stays in the first task):
                where its ankle meets a limit, the sole turns a little instead of the hips and
                the pelvis jumping to keep it.

        Returns:
            The configuration, the iterations used, and the largest COM, supporting sole or
            swinging sole position error left [m, rad] (a swinging sole's orientation error is
            not counted).
        """
        pin, m, d, s = self.pin, self.model, self.data, self.settings
        cap = s.max_iterations if iterations is None else iterations
        c, si = np.cos(heading), np.sin(heading)
        pelvis = np.array([[c, -si, 0.0], [si, c, 0.0], [0.0, 0.0, 1.0]])
        locked = np.zeros(m.nv, dtype=bool)
        lower, upper = self.lower[7:] + s.limit_margin, self.upper[7:] - s.limit_margin
        if tick is not None:
            reach = 0.98 * self.velocity[6:] * tick
            lower, upper = np.maximum(lower, q[7:] - reach), np.minimum(upper, q[7:] + reach)
        q = q.copy()
        error = np.inf
        nv = m.nv
        eye = np.eye(nv)
        for it in range(cap + 1):
            J_com = pin.jacobianCenterOfMass(m, d, q, False)
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            e1 = np.empty(15)
            J1 = np.empty((15, nv))
            e1[:3] = com - d.com[0]
            J1[:3] = J_com
            for k, fid in enumerate(self.robot.sole_ids):
                e1[3 + 6 * k : 9 + 6 * k] = pin.log6(d.oMf[fid].actInv(soles[k])).vector
                J1[3 + 6 * k : 9 + 6 * k] = pin.getFrameJacobian(m, d, fid, pin.LOCAL)
            hard = np.ones(15, dtype=bool)  # the first task's rows (not a swinging sole's orientation)
            for k in range(2):
                if not contact[k]:
                    hard[6 + 6 * k : 9 + 6 * k] = False
            error = float(np.abs(e1[hard]).max())
            if error <= s.tolerance or it == cap:
                return q, it, error
            base = d.oMi[1]
            e2 = np.concatenate(
                [pin.log3(base.rotation.T @ pelvis), self._posture_w * (self.reference[7:] - q[7:])]
            )
            J2 = np.zeros((3 + nv - 6, nv))
            J2[:3] = pin.getJointJacobian(m, d, 1, pin.LOCAL)[3:6]
            J2[3:, 6:] = np.diag(self._posture_w)
            for _ in range(3):  # re-solve while new joints meet their limits
                rows, swing = hard[3:], ~hard
                tasks = [(J1[3:][rows], e1[3:][rows]), (J1[:3], e1[:3])]
                if swing.any():  # the pelvis upright, then the swinging sole's orientation
                    J3, e3 = self._limit_barrier(q, contact)
                    tasks += [(J2[:3], e2[:3]), (np.vstack([J1[swing], J3]), np.concatenate([e1[swing], e3]))]
                tasks.append((J2, e2))
                dq = self._hierarchy(tasks, locked, self._upper, eye, s.damping)
                q_new = pin.integrate(m, q, dq)
                over = (q_new[7:] < lower) | (q_new[7:] > upper)
                fresh = over & ~locked[6:]
                if not fresh.any():
                    break
                locked[6:] |= fresh
            q_new[7:] = np.clip(q_new[7:], lower, upper)
            q = q_new
        return q, cap, error


#: The knee flexion [rad] of the first tick's start where the reference posture has straight knees.
START_KNEE_BEND = 0.3


def start_posture(robot: RobotModel) -> Array:
    """``(nq,)`` the first tick's start: the reference posture, its knees bent if they are straight.

    Straight knees are singular: from them the IK lowers the COM by pitching the pelvis forward
    over locked legs (the G1's reference, measured: 44 deg) instead of bending the knees. A knee
    within 0.05 rad of straight is bent by :data:`START_KNEE_BEND` towards its flexion limit (the
    larger in magnitude); Talos's half-sitting reference is kept as it is.
    """
    q = robot.reference.copy()
    for qk in robot.knee_q:
        if abs(q[qk]) < 0.05:
            q[qk] = math.copysign(START_KNEE_BEND, robot.knee_flexion_limit(qk))
    return q


def joint_trajectory(
    robot: RobotModel,
    log: Any,
    terrain: Terrain,
    profile: SwingProfile,
    settings: IKSettings | None = None,
) -> tuple[Array, Array, Array, SoleTargets]:
    """The joint trajectory of a whole log: one IK solve per tick, warm-started.

    Returns:
        ``(T, nq)`` configurations, ``(T,)`` time per tick [ms], ``(T,)`` the largest COM or
        sole error left per tick [m, rad], and the sole targets.
    """
    pin = robot.pin
    ik = WholeBodyIK(robot, settings)
    targets = sole_targets(log, terrain, profile)
    com = np.column_stack([log["com_x"], log["com_y"], log["com_z"]])
    heading = mean_yaw(np.asarray(log["left_yaw"]), np.asarray(log["right_yaw"]))
    n = log.size
    out = np.zeros((n, robot.model.nq))
    ms = np.zeros(n)
    residual = np.zeros(n)
    q = start_posture(robot)
    d = robot.model.createData()
    pin.centerOfMass(robot.model, d, q)
    q[:3] += com[0] - d.com[0]
    for i in range(n):
        soles = tuple(pin.SE3(targets.rotation[i, k], targets.position[i, k]) for k in range(2))
        t0 = time.perf_counter()
        cap = ik.settings.first_iterations if i == 0 else None
        on = (bool(targets.contact[i, 0]), bool(targets.contact[i, 1]))
        q, _, residual[i] = ik.solve(q, com[i], soles, float(heading[i]), cap, contact=on)
        ms[i] = 1e3 * (time.perf_counter() - t0)
        out[i] = q
    return out, ms, residual, targets
