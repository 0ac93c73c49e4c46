"""The whole-body controller between the generator's plan and the simulated robot's joints.

Every control tick (5 ms) :meth:`WholeBodyController.plan_tick` turns the plan into joint
references for the end of the tick:

* the whole-body IK (:class:`~vhwalkgen.wholebody.ik.WholeBodyIK`, from the measured pose of the
  free flyer and the previous tick's joints) puts the COM where the plan has it at the end of
  the tick, a supporting sole where it is (measured), a swinging one on its swing to the plan's
  landing, the pelvis upright;
* the reference velocity is the change of that solution over the tick; the reference
  acceleration is the plan's COM acceleration for the free flyer, and for the joints the change
  of their reference velocity, low-pass filtered (successive IK solutions, each from a plan that
  starts at a newly measured state, are too rough to differentiate twice unfiltered);
* the feed-forward torque is the inverse dynamics (RNEA) of the reference motion with the
  contact wrench it needs shared between the soles: the wrench on the free flyer is split into
  one wrench per sole by a weighted least-norm solution of
  ``J_L[:, :6]^T F_L + J_R[:, :6]^T F_R = tau_base`` (weights: the share of each sole in the
  plan's support, 0 for a swinging foot, in double support by where the support centre lies
  between the feet), and ``tau_joints = tau[6:] - J_L[:, 6:]^T F_L - J_R[:, 6:]^T F_R``.

Between ticks, at the physics rate, the joint references are interpolated linearly and the
model's actuators (:mod:`vhwalkgen.physics.model`) apply
``tau_ff + kp (q_ref - q) + kd (v_ref - v)``, clamped at the torque limits.

A balance term shifts the IK's COM target by ``balance_gain`` times the gap between the plan's
and the measured COM at the tick (the joint impedance lags the reference a little under load;
this closes that gap at the COM, the generator having already replanned from the measured
state).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.physics.model import PhysicsModel
from vhwalkgen.wholebody.ik import IKSettings, WholeBodyIK

__all__ = ["WholeBodyController", "JointReference", "support_shares"]

Array = NDArray[np.float64]


@dataclass
class JointReference:
    """The joint references over one control tick.

    Attributes:
        q_start: ``(nq,)`` configuration at the tick's start [m, rad].
        q_end: ``(nq,)`` at its end.
        v: ``(nv,)`` velocity over the tick [m/s, rad/s] (base: its own frame).
        a: ``(nv,)`` acceleration.
        tau_ff: ``(nv - 6,)`` feed-forward joint torques [N m].
        sole_wrench: ``(2, 6)`` the contact wrench planned on each sole (force [N], moment
            [N m], in the sole frame).
        ik_error: The largest COM or sole error the IK left [m, rad].
        ik_iterations: The Gauss-Newton iterations the IK took.
    """

    q_start: Array
    q_end: Array
    v: Array
    a: Array
    tau_ff: Array
    sole_wrench: Array
    ik_error: float
    ik_iterations: int = 0

    def at(self, s: float) -> Array:
        """``(nq - 7,)`` the joints' reference at the fraction ``s`` in [0, 1] of the tick."""
        return (1.0 - s) * self.q_start[7:] + s * self.q_end[7:]


def support_shares(support: str, feet: Array, centre: Array) -> Array:
    """``(2,)`` the share of the load on the left and right sole.

    Args:
        support: ``"left"``, ``"right"`` or ``"double"``.
        feet: ``(2, 3)`` left and right foot [m].
        centre: ``(3,)`` the support centre [m] (in double support, on the segment between them).
    """
    if support == "left":
        return np.array([1.0, 0.0])
    if support == "right":
        return np.array([0.0, 1.0])
    segment = feet[1, :2] - feet[0, :2]
    length = float(segment @ segment)
    s = 0.5 if length < 1e-12 else float(np.clip((centre[:2] - feet[0, :2]) @ segment / length, 0.0, 1.0))
    return np.array([1.0 - s, s])


class WholeBodyController:
    """Joint references and feed-forward torques for a :class:`PhysicsModel` (module notes).

    Args:
        physics: The robot's MuJoCo model.
        tick: Control period [s].
        balance_gain: The COM balance term's gain (0: off).
        acceleration_filter: Time constant [s] of the first-order filter on the joints'
            reference accelerations (differences of successive reference velocities).
        ik: IK settings.
    """

    def __init__(
        self,
        physics: PhysicsModel,
        tick: float,
        balance_gain: float = 1.0,
        acceleration_filter: float = 0.02,
        ik: IKSettings | None = None,
    ) -> None:
        self.physics = physics
        self.robot = physics.robot
        self.pin = self.robot.pin
        self.tick = tick
        self.balance_gain = balance_gain
        self.ik = WholeBodyIK(self.robot, ik)
        self.data = self.robot.model.createData()
        self._q: Array | None = None
        self._v = np.zeros(self.robot.model.nv)
        self._a = np.zeros(self.robot.model.nv - 6)
        self._smoothing = tick / (tick + acceleration_filter)

    def start(self, com: Array, soles: tuple[Any, Any], heading: float) -> Array:
        """The initial configuration ``(nq,)``: the IK solution for ``com`` and ``soles``."""
        pin, m = self.pin, self.robot.model
        q = self.robot.reference.copy()
        pin.centerOfMass(m, self.data, q)
        q[:3] += np.asarray(com) - self.data.com[0]
        q, _, _ = self.ik.solve(q, np.asarray(com), soles, heading, self.ik.settings.first_iterations)
        self._q = q
        self._v = np.zeros(m.nv)
        self._a = np.zeros(m.nv - 6)
        return q

    def plan_tick(
        self,
        com_target: Array,
        com_acceleration: Array,
        com_gap: Array,
        soles: tuple[Any, Any],
        heading: float,
        shares: Array,
        base: Array | None = None,
    ) -> JointReference:
        """The references over the coming tick.

        Args:
            com_target: ``(3,)`` the plan's COM at the end of the tick [m].
            com_acceleration: ``(3,)`` the plan's COM acceleration there [m/s^2].
            com_gap: ``(3,)`` the plan's COM minus the measured COM now [m] (the balance term's input).
            soles: Left and right sole targets at the end of the tick (``pinocchio.SE3``).
            heading: Pelvis yaw [rad].
            shares: ``(2,)`` the load share of each sole (:func:`support_shares`).
            base: ``(7,)`` the measured free-flyer pose (position, quaternion x y z w): the IK
                starts from it (with the previous tick's joints), so that its soles and COM
                are where the robot is rather than where the previous solution had it.
        """
        assert self._q is not None, "call start() first"
        pin, m, d = self.pin, self.robot.model, self.data
        target = np.asarray(com_target) + self.balance_gain * np.asarray(com_gap)
        q_start = self._q
        guess = q_start.copy()
        if base is not None:
            guess[:7] = base
        q_end, iterations, error = self.ik.solve(guess, target, soles, heading)
        v = pin.difference(m, q_start, q_end) / self.tick
        a = np.zeros(m.nv)
        raw = (v[6:] - self._v[6:]) / self.tick
        self._a = self._a + self._smoothing * (raw - self._a)
        a[6:] = self._a
        rotation = pin.Quaternion(q_end[6], q_end[3], q_end[4], q_end[5]).toRotationMatrix()
        a[:3] = rotation.T @ np.asarray(com_acceleration)  # (in the base frame)
        tau = pin.rnea(m, d, q_end, v, a)
        pin.computeJointJacobians(m, d, q_end)
        pin.updateFramePlacements(m, d)
        jacobians = [pin.getFrameJacobian(m, d, fid, pin.LOCAL) for fid in self.robot.sole_ids]
        A = np.hstack([J[:, :6].T for J in jacobians])  # (6, 12)
        W = np.repeat(np.maximum(shares, 0.0), 6)
        wrench = np.zeros((2, 6))
        if W.sum() > 0.0:
            AW = A * W
            F = AW.T @ np.linalg.solve(AW @ A.T, tau[:6])
            wrench = F.reshape(2, 6)
        tau_ff = tau[6:] - sum(J[:, 6:].T @ f for J, f in zip(jacobians, wrench, strict=True))
        self._q, self._v = q_end, v
        return JointReference(q_start, q_end, v, a, tau_ff, wrench, float(error), int(iterations))
