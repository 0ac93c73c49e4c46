r"""A task-space inverse-dynamics QP: joint accelerations and contact wrenches, then torques.

:class:`TaskSpaceController` (``physics.controller = "tsid"``) solves every
``physics.tsid_steps`` physics steps one quadratic program in

.. math:: x = (\dot v, F_1, \dots, F_k) \in \mathbb{R}^{n_v + 6 k},

the generalised acceleration ``(nv,)`` (Pinocchio's: the free flyer's in its own frame) and the
contact wrench ``(6,)`` of each sole in contact, in the sole frame (force [N], then moment
[N m] about the sole frame's origin). Constraints (hard):

* the free flyer's rows of the dynamics, :math:`M_{b} \dot v + h_{b} = \sum_i J_{i,b}^T F_i`
  (6 equations: no actuator there);
* no acceleration of a sole in contact: :math:`J_i \dot v + \dot J_i v = a_i` (6 each, the
  sole frame's classical acceleration, LOCAL), :math:`a_i` zero but for its angular part,
  :math:`k_p \log(R^T R_{ref}) - k_d \omega` (``contact_kp``, ``contact_kd``: a sole rolling
  onto an edge of its patch turned back flat);
* each contact wrench in the wrench cone of its rectangular sole patch (shrunk by
  ``cop_margin``; :func:`wrench_cone`: the friction pyramid inscribed in the cone of the
  scenario's friction, :math:`|f_x|, |f_y| \le \mu / \sqrt 2 \, f_z`, the centre of pressure
  inside the patch and the yaw moment that its corners can hold), and
  :math:`f_{min} \le f_z \le f_{max}` (:class:`ContactRamps`: a landing or lifting foot);
* the joint torques within the URDF's effort limits,
  :math:`|\tau| = |M_j \dot v + h_j - \sum_i J_{i,j}^T F_i| \le \tau_{max}`.
* the joints' accelerations bounded so that each would stop at its position limit (less
  ``limit_margin``) within ``limit_horizon``.

Cost (weighted least squares, :class:`TSIDGains`): the COM acceleration at the plan's plus a PD
on the plan's COM state (the force-level feedback), the centroidal angular momentum damped, a
swinging sole's pose on its reference (PD), the pelvis upright along the heading (PD), every
joint towards a posture (PD; the legs weakly: the COM, the soles and the pelvis fix them), and a
small regularisation of the accelerations and the wrenches. The torques are then
:math:`\tau = M_j \dot v + h_j - \sum_i J_{i,j}^T F_i` (``(nv - 6,)``), applied as they are.

The QP is solved by DAQP (dense, dual active set); an infeasible problem is solved
again without the torque limits (then clamped at them) and, should that fail too, the previous
torques are kept (:attr:`TSIDSolution.status`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v_
from vhwalkgen.robot.model import RobotModel

__all__ = ["TSIDGains", "TaskSpaceController", "TSIDSolution", "SoleTask", "ContactRamps", "wrench_cone"]

Array = NDArray[np.float64]

#: Rows of one contact's inequalities: its wrench cone (16) and its normal force's bounds.
CONE_ROWS = 17
#: Constraint rows per contact: no acceleration (6) and :data:`CONE_ROWS`.
ROWS = 6 + CONE_ROWS
#: The QP bounds each joint torque by its limit times ``1 - TORQUE_TOLERANCE``.
TORQUE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class TSIDGains:
    r"""Gains and weights of :class:`TaskSpaceController`.

    Attributes:
        com_kp: COM stiffness [1/s^2].
        com_kd: COM damping [1/s].
        com_weight: COM task weight.
        momentum_kd: Angular momentum damping [1/s] (the task: :math:`\dot L = -k L`).
        momentum_weight: Its weight.
        swing_kp: Swinging sole's stiffness [1/s^2] (position and orientation).
        swing_kd: Its damping [1/s].
        swing_weight: Its weight.
        pelvis_kp: Pelvis orientation stiffness [1/s^2].
        pelvis_kd: Its damping [1/s].
        pelvis_weight: Its weight.
        posture_kp: Joint posture stiffness [1/s^2].
        posture_kd: Its damping [1/s].
        posture_weight: Posture weight of the torso, arms and head.
        leg_posture_weight: Posture weight of the leg joints.
        contact_kp: Orientation stiffness of a sole in contact towards its reference (flat on
            the floor) [1/s^2]: a sole that rolls onto an edge is turned back.
        contact_kd: Angular velocity damping of a sole in contact [1/s].
        acceleration_weight: Regularisation of the accelerations.
        force_weight: Regularisation of the contact wrenches [1/N^2].
        min_force: Smallest normal force of a sole in contact [N].
        cop_margin: The CoP is kept this far inside the sole patch [m].
        limit_margin: The joints are kept this far inside their position limits [rad].
        limit_horizon: A joint's acceleration is bounded so that, at its velocity now, it
            would stop at its limit within this time [s]:
            :math:`\dot v \le 2 (q_{max} - q - v h) / h^2` (and at the lower limit alike).
    """

    com_kp: float = 100.0
    com_kd: float = 20.0
    com_weight: float = 10.0
    momentum_kd: float = 10.0
    momentum_weight: float = 0.01
    swing_kp: float = 400.0
    swing_kd: float = 40.0
    swing_weight: float = 1.0
    pelvis_kp: float = 100.0
    pelvis_kd: float = 20.0
    pelvis_weight: float = 0.3
    posture_kp: float = 100.0
    posture_kd: float = 20.0
    posture_weight: float = 0.1
    leg_posture_weight: float = 1e-3
    contact_kp: float = 300.0
    contact_kd: float = 35.0
    acceleration_weight: float = 1e-6
    force_weight: float = 1e-8
    min_force: float = 10.0
    cop_margin: float = 0.01
    limit_margin: float = 0.01
    limit_horizon: float = 0.05

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            v_.real(f"tsid.{name}", value, minimum=0.0)


@dataclass
class SoleTask:
    """What one sole does in a step of :class:`TaskSpaceController`.

    Attributes:
        contact: Whether it is in contact (its wrench a variable, its acceleration zero).
        max_force: In contact: the largest normal force allowed [N] (a landing foot's ramp).
        position: ``(3,)`` swinging: the reference position of the sole frame [m] (world).
        rotation: ``(3, 3)`` its reference orientation (world); in contact, optional: the
            orientation flat on the floor that ``contact_kp`` turns it back to.
        velocity: ``(6,)`` its reference velocity, linear [m/s] then angular [rad/s] (world).
        acceleration: ``(6,)`` its reference acceleration [m/s^2, rad/s^2].
    """

    contact: bool
    max_force: float = np.inf
    position: Array | None = None
    rotation: Array | None = None
    velocity: Array | None = None
    acceleration: Array | None = None


@dataclass
class TSIDSolution:
    """One step's solution.

    Attributes:
        acceleration: ``(nv,)`` the generalised acceleration [m/s^2, rad/s^2].
        wrench: ``(2, 6)`` each sole's contact wrench in its frame (zeros when not in contact)
            [N, N m].
        tau: ``(nv - 6,)`` the joint torques [N m].
        status: ``"solved"``, ``"no torque limits"`` (solved without them, the torques clamped)
            or ``"failed"`` (the previous torques kept).
    """

    acceleration: Array
    wrench: Array
    tau: Array
    status: str


def wrench_cone(friction: float, patch: tuple[float, float, float, float], margin: float) -> Array:
    r"""``(16, 6)`` rows ``C`` with :math:`C F \le 0`: the wrench cone of a rectangular sole.

    Caron, Pham and Nakamura, "Stability of surface contacts for humanoid robots" (ICRA
    2015): a wrench ``F = (f, m)`` (in the sole frame, the moment about its origin) that point
    contacts at the patch's four corners, each in the friction pyramid of coefficient
    :math:`\mu` (the one inscribed in the cone of ``friction``), can exert. About the patch's
    centre :math:`c`, :math:`m_c = m - c \times f`, with half sizes :math:`X, Y`:
    :math:`|f_x|, |f_y| \le \mu f_z`, the CoP in the patch (:math:`|m_{c,x}| \le Y f_z`,
    :math:`|m_{c,y}| \le X f_z`), and the yaw moment within
    :math:`\pm \mu (X + Y) f_z \mp |Y f_x \mp \mu m_{c,x}| \mp |X f_y \mp \mu m_{c,y}|`
    (8 rows: its capacity falls as the CoP nears an edge).

    Args:
        friction: The friction coefficient.
        patch: ``(x_min, x_max, y_min, y_max)`` the sole patch in the sole frame [m].
        margin: The patch is shrunk by this much on each side [m].
    """
    mu = friction / np.sqrt(2.0)
    X = (patch[1] - patch[0]) / 2 - margin
    Y = (patch[3] - patch[2]) / 2 - margin
    centre = np.array([(patch[0] + patch[1]) / 2, (patch[2] + patch[3]) / 2, 0.0])
    # rows on the wrench about the centre, (fx, fy, fz, mx, my, mz)
    rows = [
        [1, 0, -mu, 0, 0, 0],
        [-1, 0, -mu, 0, 0, 0],
        [0, 1, -mu, 0, 0, 0],
        [0, -1, -mu, 0, 0, 0],
        [0, 0, -Y, 1, 0, 0],
        [0, 0, -Y, -1, 0, 0],
        [0, 0, -X, 0, 1, 0],
        [0, 0, -X, 0, -1, 0],
    ]
    for a in (1, -1):  # mz <= mu (X + Y) fz - |Y fx + mu mx| - |X fy + mu my|
        for b in (1, -1):
            rows.append([a * Y, b * X, -mu * (X + Y), a * mu, b * mu, 1])
    for a in (1, -1):  # -mz <= mu (X + Y) fz - |Y fx - mu mx| - |X fy - mu my|
        for b in (1, -1):
            rows.append([a * Y, b * X, -mu * (X + Y), -a * mu, -b * mu, -1])
    C = np.array(rows, dtype=float)
    # the wrench about the centre from the one about the sole frame's origin: m_c = m - c x f
    shift = np.eye(6)
    cx, cy, cz = centre
    shift[3:, :3] = -np.array([[0.0, -cz, cy], [cz, 0.0, -cx], [-cy, cx, 0.0]])
    return C @ shift


class TaskSpaceController:
    """The task-space inverse-dynamics QP of the module notes, on a robot's Pinocchio model.

    Args:
        robot: The robot (its Pinocchio model is the dynamics; the MuJoCo model matches it).
        friction: The friction coefficient of the soles on the floor.
        posture: ``(nq,)`` the posture reference of the joints.
        gains: Gains and weights.
    """

    def __init__(
        self, robot: RobotModel, friction: float, posture: Array, gains: TSIDGains | None = None
    ) -> None:
        self.robot = robot
        self.pin = robot.pin
        self.model = robot.model
        self.data = robot.model.createData()
        self.gains = gains or TSIDGains()
        m = self.model
        self.nv = m.nv
        self.mass = float(sum(inertia.mass for inertia in m.inertias))
        self.posture = np.asarray(posture, dtype=float).copy()
        low, high = (
            m.lowerPositionLimit[7:] + self.gains.limit_margin,
            m.upperPositionLimit[7:] - self.gains.limit_margin,
        )
        self.posture[7:] = np.clip(self.posture[7:], low, np.maximum(low, high))
        self.effort = np.asarray(robot.description.joints.torque, dtype=float)
        # the QP's torque bound: the limit less DAQP's feasibility tolerance (a joint at its limit
        # was 1 + 7e-13 of it)
        self._torque_bound = self.effort * (1.0 - TORQUE_TOLERANCE)
        polygon = np.asarray(robot.description.sole_polygon)
        (x0, y0), (x1, y1) = polygon.min(axis=0), polygon.max(axis=0)
        self.patch = (float(x0), float(x1), float(y0), float(y1))
        self.cone = wrench_cone(friction, self.patch, self.gains.cop_margin)
        legs = {m.idx_vs[j] for chain in robot.leg_joints for j in chain}
        g = self.gains
        self._posture_w = np.array(
            [g.leg_posture_weight if i in legs else g.posture_weight for i in range(6, m.nv)]
        )
        self._tau = np.zeros(m.nv - 6)
        self._zero = np.zeros(m.nv)
        self._target = np.zeros(m.nv)
        self._force_diag = np.arange(m.nv, m.nv + 12)
        self._cache: dict[int, _Buffers] = {}
        self._q_min = m.lowerPositionLimit[7:] + g.limit_margin
        self._q_max = m.upperPositionLimit[7:] - g.limit_margin
        self._lower = np.tri(m.nv, k=-1, dtype=bool)  # (the strict lower triangle)
        self._diag = np.arange(m.nv)
        self._centroidal_w = np.r_[np.full(3, g.com_weight / self.mass**2), np.full(3, g.momentum_weight)]
        diagonal = np.full(m.nv, g.acceleration_weight)
        diagonal[3:6] += g.pelvis_weight
        diagonal[6:] += self._posture_w
        self._diagonal_w = diagonal

    def reset(self, tau: Array | None = None) -> None:
        """Forget the previous torques (the fallback of a failed solve)."""
        self._tau = np.zeros(self.nv - 6) if tau is None else np.asarray(tau, dtype=float).copy()

    def step(
        self,
        q: Array,
        v: Array,
        com: tuple[Array, Array, Array],
        com_measured: tuple[Array, Array],
        soles: tuple[SoleTask, SoleTask],
        pelvis: Array,
    ) -> TSIDSolution:
        """Solve the QP at state ``q`` ``(nq,)``, ``v`` ``(nv,)``.

        Args:
            q: Configuration (Pinocchio).
            v: Velocity (Pinocchio).
            com: The plan's COM position, velocity and acceleration now, ``(3,)`` each [m, m/s, m/s^2].
            com_measured: The COM position and velocity the feedback compares with the plan
                (the estimate), ``(3,)`` each.
            soles: Left and right sole tasks.
            pelvis: ``(3, 3)`` the pelvis's reference orientation (world).
        """
        pin, m, d, g = self.pin, self.model, self.data, self.gains
        nv = self.nv
        pin.computeCentroidalMapTimeVariation(m, d, q, v)
        drift = d.dAg @ v  # (6,): the centroidal momentum's rate at zero acceleration
        hg = d.hg.angular
        pin.crba(m, d, q)
        M = d.M
        np.copyto(M, M.T, where=self._lower)  # (crba fills the upper triangle)
        h = pin.nonLinearEffects(m, d, q, v)
        pin.forwardKinematics(m, d, q, v, self._zero)
        pin.computeJointJacobians(m, d)  # (at the placements forwardKinematics just computed)
        pin.updateFramePlacements(m, d)
        contacts = tuple(k for k, s in enumerate(soles) if s.contact)
        nc = len(contacts)
        buffers = self._buffers(nc)
        # the COM (the plan's acceleration plus a PD on the plan's state) and the angular
        # momentum (damped): rows of the centroidal momentum's rate, weighted
        c_ref, cv_ref, ca_ref = com
        c_now, cv_now = com_measured
        a_com = ca_ref + g.com_kp * (c_ref - c_now) + g.com_kd * (cv_ref - cv_now)
        b = np.concatenate([self.mass * a_com - drift[:3], -g.momentum_kd * hg - drift[3:]])
        Aw = d.Ag * self._centroidal_w[:, None]  # (weights over the mass squared for the COM)
        H, c = buffers.H, buffers.c
        H.fill(0.0)
        c.fill(0.0)
        Hq = H[:nv, :nv]
        Hq += Aw.T @ d.Ag
        cq = c[:nv]
        cq += Aw.T @ b
        # the pelvis upright along the heading (the free flyer's angular acceleration, its
        # frame), the posture and the regularisation: diagonal
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        target = self._target
        target[3:6] = g.pelvis_kp * pin.log3(R.T @ pelvis) - g.pelvis_kd * v[3:6]
        target[6:] = g.posture_kp * (self.posture[7:] - q[7:]) - g.posture_kd * v[6:]
        Hq[self._diag, self._diag] += self._diagonal_w
        cq += self._diagonal_w * target
        H[self._force_diag[: 6 * nc], self._force_diag[: 6 * nc]] += g.force_weight
        # constraints: rows [free-flyer dynamics (6), no sole acceleration (6 per contact),
        # the wrench cones and normal forces (11 per contact), the torques (nv - 6)]
        A, low, high = buffers.A, buffers.low, buffers.high
        A[:6, :nv] = M[:6]
        low[:6] = high[:6] = -h[:6]
        t0 = h[6:]
        T = A[6 + ROWS * nc :]
        T[:, :nv] = M[6:]
        low[6 + ROWS * nc :] = -self._torque_bound - t0
        high[6 + ROWS * nc :] = self._torque_bound - t0
        for i, k in enumerate(contacts):
            fid = self.robot.sole_ids[k]
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL)
            dJv = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL).vector
            cols = slice(nv + 6 * i, nv + 6 * i + 6)
            A[:6, cols] = -J[:, :6].T
            T[:, cols] = -J[:, 6:].T
            rows = slice(6 + 6 * i, 12 + 6 * i)
            A[rows, :nv] = J
            desired = np.zeros(6)  # (no linear acceleration; the rotation back to flat, damped)
            desired[3:] = -g.contact_kd * (J[3:] @ v)
            if soles[k].rotation is not None:
                desired[3:] += g.contact_kp * pin.log3(d.oMf[fid].rotation.T @ soles[k].rotation)
            low[rows] = high[rows] = desired - dJv
            f_max = float(soles[k].max_force)
            r = 6 + 6 * nc + CONE_ROWS * i + CONE_ROWS - 1  # (the normal force's row)
            high[r] = min(f_max, 1e6)
            low[r] = min(g.min_force, max(f_max, 0.0))
        # a swinging sole: its pose PD
        for k in range(2):
            s = soles[k]
            if s.contact:
                continue
            assert s.position is not None and s.rotation is not None
            fid = self.robot.sole_ids[k]
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            dJv = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
            placement = d.oMf[fid]
            error = np.concatenate(
                [s.position - placement.translation, pin.log3(s.rotation @ placement.rotation.T)]
            )
            a_des = g.swing_kp * error - g.swing_kd * (J @ v) - dJv
            if s.velocity is not None:
                a_des += g.swing_kd * s.velocity
            if s.acceleration is not None:
                a_des += s.acceleration
            Jw = g.swing_weight * J
            Hq += Jw.T @ J
            cq += Jw.T @ a_des
        # the joints' position limits, as bounds on their accelerations
        hz = g.limit_horizon
        qj, vj = q[7:], v[6:]
        upper, lower = buffers.upper[:nv], buffers.lower[:nv]  # (the bounds on the accelerations)
        upper[6:] = 2.0 * (self._q_max - qj - vj * hz) / hz**2
        lower[6:] = np.minimum(2.0 * (self._q_min - qj - vj * hz) / hz**2, upper[6:])
        status = "solved"
        np.negative(c, out=buffers.f)
        x = _solve(H, buffers.f, A, buffers.upper, buffers.lower, buffers.sense)
        if x is None:
            status = "no torque limits"
            end = nv + 6 + ROWS * nc  # (the bounds, then the rows before the torques')
            x = _solve(
                H, buffers.f, A[: end - nv], buffers.upper[:end], buffers.lower[:end], buffers.sense[:end]
            )
        if x is None:
            return TSIDSolution(np.zeros(nv), np.zeros((2, 6)), self._tau.copy(), "failed")
        tau = T @ x + t0
        if status != "solved":
            tau = np.clip(tau, -self.effort, self.effort)
        wrench = np.zeros((2, 6))
        for i, k in enumerate(contacts):
            wrench[k] = x[nv + 6 * i : nv + 6 * i + 6]
        self._tau = tau
        return TSIDSolution(x[:nv].copy(), wrench, tau, status)

    def _buffers(self, nc: int) -> _Buffers:
        """The QP's arrays for ``nc`` contacts, allocated once, the constant entries filled."""
        if nc not in self._cache:
            self._cache[nc] = _Buffers(self.nv, nc, self.cone)
        return self._cache[nc]


class _Buffers:
    """The arrays of one QP size (``nc`` contacts), reused at every step.

    ``H`` ``(n, n)``, ``c`` and ``f = -c`` ``(n,)`` with ``n = nv + 6 nc``; ``A``
    ``(6 + 23 nc + nv - 6, n)``, its constant entries (the wrench cones and the normal force's
    rows) filled; ``upper`` and ``lower`` ``(nv + rows,)``: the bounds on the accelerations,
    then the rows' (``high`` and ``low`` are views of the rows' part); ``sense`` DAQP's
    constraint types (the free flyer's dynamics and the contacts' accelerations equalities).
    """

    def __init__(self, nv: int, nc: int, cone: Array) -> None:
        n = nv + 6 * nc
        rows = 6 + ROWS * nc + nv - 6
        self.H = np.zeros((n, n))
        self.c = np.zeros(n)
        self.f = np.zeros(n)
        self.A = np.zeros((rows, n))
        self.upper = np.zeros(nv + rows)
        self.lower = np.full(nv + rows, -1e30)
        self.upper[:6] = 1e30  # (the free flyer's accelerations: unbounded)
        self.high, self.low = self.upper[nv:], self.lower[nv:]
        self.sense = np.zeros(nv + rows, dtype=np.intc)
        self.sense[nv : nv + 6 + 6 * nc] = 5
        for i in range(nc):
            r = 6 + 6 * nc + CONE_ROWS * i
            self.A[r : r + CONE_ROWS - 1, nv + 6 * i : nv + 6 * i + 6] = cone
            self.A[r + CONE_ROWS - 1, nv + 6 * i + 2] = 1.0


def _solve(H: Array, f: Array, A: Array, upper: Array, lower: Array, sense: NDArray[np.intc]) -> Array | None:
    """``argmin 1/2 x^T H x + f^T x`` by DAQP, or ``None`` when it does not solve it.

    Subject to ``lower[:k] <= x[:k] <= upper[:k]`` and ``lower[k:] <= A x <= upper[k:]``
    (``k = len(upper) - len(A)``; the rows whose ``sense`` is 5 equalities); not solved:
    infeasible, or the solver's iteration limit.
    """
    import daqp

    x, _, flag, _ = daqp.solve(H, f, A, upper, lower, sense)
    return np.asarray(x) if flag == 1 else None


class ContactRamps:
    """Which sole is in contact for the QP, and the normal force each may carry.

    A sole the plan has supporting is in contact once it is measured to carry ``touch`` (until
    then it keeps its swing task, aimed at the floor); the plan's swing ends it. Its largest
    normal force ramps from ``floor`` of ``full`` to ``full`` over ``ramp_up`` after the
    touchdown (a landing foot takes its load over a few milliseconds: no torque transient at the
    impact) and, for the foot that lifts at the end of a double support, down to 0 over the last
    ``ramp_down`` before the lift-off.

    Args:
        full: The largest normal force of a sole [N].
        touch: The measured normal force of a touchdown [N].
        ramp_up: The landing ramp's duration [s].
        ramp_down: The lift-off ramp's duration [s].
        floor: The ramp's start, a share of ``full``.
    """

    def __init__(
        self, full: float, touch: float, ramp_up: float = 0.02, ramp_down: float = 0.03, floor: float = 0.05
    ) -> None:
        self.full, self.touch, self.ramp_up, self.ramp_down, self.floor = (
            full,
            touch,
            ramp_up,
            ramp_down,
            floor,
        )
        self.contact = [False, False]
        self._since = [-np.inf, -np.inf]

    def start(self, planned: tuple[bool, bool]) -> None:
        """At the start: the planned supports are in contact, fully loaded."""
        self.contact = list(planned)
        self._since = [-np.inf, -np.inf]

    def update(self, foot: int, now: float, planned: bool, force: float) -> bool:
        """Whether ``foot`` is in contact at ``now`` [s].

        Args:
            foot: 0 left, 1 right.
            now: [s].
            planned: Whether the plan has it supporting.
            force: Its measured normal force [N].
        """
        if not planned:
            self.contact[foot] = False
        elif not self.contact[foot] and force >= self.touch:
            self.contact[foot], self._since[foot] = True, now
        return self.contact[foot]

    def max_force(self, foot: int, now: float, lift_off: float = np.inf) -> float:
        """The largest normal force [N] of ``foot`` in contact at ``now`` [s].

        ``lift_off`` [s]: its lift-off, when it is the foot that lifts at the end of this
        double support.
        """
        up = min(max((now - self._since[foot]) / self.ramp_up, self.floor), 1.0)
        down = min(max((lift_off - now) / self.ramp_down, 0.0), 1.0)
        return self.full * min(up, down)
