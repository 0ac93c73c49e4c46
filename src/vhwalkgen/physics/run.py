"""A scenario walked by a robot in MuJoCo, the generator in closed loop on the measured state.

Every control tick (the scenario's ``tick``, 5 ms):

1. the COM position and velocity are measured from the simulator (Pinocchio's COM of MuJoCo's
   ``qpos``/``qvel``, plus the sensor noise of ``[physics]``) and, with the estimator
   (``physics.estimator``), filtered (:class:`~vhwalkgen.physics.estimator.ComEstimator`, the
   previous tick's plan its known input); the acceleration is the one the previous tick's plan
   had for now (a simulator's COM acceleration is the contact forces' chatter);
2. the controller (:class:`~vhwalkgen.sim.controller.WalkingController`) plans from that state;
3. the whole-body controller turns the plan into joint torques (``physics.controller``): with
   ``"tsid"`` (:mod:`vhwalkgen.physics.tsid`) the task-space inverse-dynamics QP at each physics
   step (or every ``physics.tsid_steps``), from the plan's COM state along the tick, the soles'
   contacts (:class:`~vhwalkgen.physics.tsid.ContactRamps`) and the swing targets; with ``"ik"``
   (:mod:`vhwalkgen.physics.control`) the IK's joint references for the end of the tick and
   their inverse dynamics as feed-forward;
4. MuJoCo steps ``tick / timestep`` times (1 ms), with the ``"ik"`` joint impedance at the
   physics rate.

The log (:class:`~vhwalkgen.sim.log.TrajectoryLog`) keeps the usual columns, the COM being the
measured one that the generator was given, and adds :data:`PHYSICS_COLUMNS`. The summary gains a
``physics`` object (:func:`vhwalkgen.physics.verdict.physics_verdict`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.footsteps.swing import sole_rotation
from vhwalkgen.model.integrator import propagate, transition
from vhwalkgen.physics.control import WholeBodyController, support_shares
from vhwalkgen.physics.estimator import ComEstimator
from vhwalkgen.physics.model import Gains, PhysicsModel, build_model
from vhwalkgen.physics.swing import SwingReplanner, swing_normal
from vhwalkgen.physics.tsid import ContactRamps, SoleTask, TaskSpaceController
from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.loop import closed_loop
from vhwalkgen.sim.plans import PlanRecord
from vhwalkgen.sim.plant import Force, Impulse
from vhwalkgen.sim.result import SimulationResult, summarise

__all__ = ["simulate_physics", "PHYSICS_COLUMNS", "contact_wrenches", "zmp_of", "leg_torque_columns"]

Array = NDArray[np.float64]

#: With ``controller = "tsid"``: a sole the plan has supporting touches down when it carries
#: this share of the weight (measured).
TOUCH_SHARE = 0.02


def leg_torque_columns(physics: PhysicsModel) -> list[str]:
    """``tau_<joint>`` for each leg joint, Pinocchio order."""
    names = physics.robot.description.joints.names
    return [f"tau_{n}" for n, leg in zip(names, physics.legs, strict=True) if leg]


#: Measured columns a physics run adds to ``trajectory.csv`` (units): ``plan_com_{x,y,z}`` [m]
#: the COM the previous tick's plan put at this tick; ``measured_zmp_{x,y}`` [m] the ZMP of the
#: contact forces on the plane at ``support_z``; ``{left,right}_force_{x,y,z}`` [N] each sole's
#: contact force (world); ``{left,right}_cop_{x,y}`` [m] its centre of pressure (``nan``
#: unloaded); ``{left,right}_sole_{x,y,z}`` [m] the measured sole frame; ``pelvis_height`` [m]
#: the root link above the terrain; ``torque_ratio`` the largest commanded joint torque over its
#: limit (before the clamp; with ``controller = "tsid"`` the QP's torque); ``ik_error`` [m, rad]
#: and ``ik_iterations`` (0 with ``"tsid"``); ``physics_ms`` [ms] the tick's wall time (plan,
#: whole-body controller and the physics steps), ``wholebody_ms`` [ms] the IK and feed-forward's
#: part (with ``"tsid"``: the tick's QPs, their set-up included), ``mujoco_ms`` [ms] the physics
#: steps'; ``true_com_{x,y,z}`` [m] and
#: ``true_com_v{x,y,z}`` [m/s] the simulator's COM state, ``measured_com_{x,y,z}`` and
#: ``measured_com_v{x,y,z}`` what the sensor gave (noise included; the ``com_*`` columns are what
#: the generator was given: the estimate when filtered); then ``tau_<joint>`` [N m] per leg joint.
PHYSICS_COLUMNS = (
    [f"plan_com_{a}" for a in "xyz"]
    + ["measured_zmp_x", "measured_zmp_y"]
    + [f"{s}_force_{a}" for s in ("left", "right") for a in "xyz"]
    + [f"{s}_cop_{a}" for s in ("left", "right") for a in "xy"]
    + [f"{s}_sole_{a}" for s in ("left", "right") for a in "xyz"]
    + [
        "pelvis_height",
        "torque_ratio",
        "ik_error",
        "ik_iterations",
        "physics_ms",
        "wholebody_ms",
        "mujoco_ms",
    ]
    + [f"{kind}_com_{q}{a}" for kind in ("true", "measured") for q in ("", "v") for a in "xyz"]
)


def contact_wrenches(physics: PhysicsModel, data: Any) -> tuple[Array, Array]:
    """Each sole's contact force and its moment terms, from MuJoCo's contacts.

    Returns:
        ``(2, 3)`` the force on each sole [N] (world), and ``(2, 2)`` per sole
        ``(sum p_x f_z - p_z f_x, sum p_y f_z - p_z f_y)`` over its contact points ``p`` [N m]:
        the ZMP on the plane at ``h`` is ``(m + h (F_x, F_y)) / F_z`` (:func:`zmp_of`).
    """
    mujoco, model = physics.mujoco, physics.model
    force = np.zeros((2, 3))
    moment = np.zeros((2, 2))
    local = np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        for k, geom in enumerate(physics.sole_geoms):
            if geom in (contact.geom1, contact.geom2):
                mujoco.mj_contactForce(model, data, i, local)
                frame = np.asarray(contact.frame).reshape(3, 3)
                f = frame.T @ local[:3]  # (the force on geom2, in the world)
                if geom == contact.geom1:
                    f = -f
                p = np.asarray(contact.pos)
                force[k] += f
                moment[k, 0] += p[0] * f[2] - p[2] * f[0]
                moment[k, 1] += p[1] * f[2] - p[2] * f[1]
    return force, moment


def _yaw(xmat: Array) -> float:
    """The yaw [rad] of a body's orientation (MuJoCo's row-major ``xmat``, ``(9,)``)."""
    r = np.asarray(xmat).reshape(3, 3)
    return float(np.arctan2(r[1, 0], r[0, 0]))


def zmp_of(force: Array, moment: Array, height: float) -> Array:
    """``(2,)`` the ZMP [m] on the plane at ``height`` of forces ``(..., 3)`` with moment terms ``(..., 2)``.

    ``nan`` when nothing pushes (the summed vertical force is not positive).
    """
    fz = float(force[..., 2].sum())
    if fz <= 1e-6:
        return np.array([np.nan, np.nan])
    fx, fy = float(force[..., 0].sum()), float(force[..., 1].sum())
    return np.array(
        [
            (moment[..., 0].sum() + height * fx) / fz,
            (moment[..., 1].sum() + height * fy) / fz,
        ]
    )


def simulate_physics(
    scenario: Any,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[int, TrajectoryLog], bool] | None = None,
) -> SimulationResult:
    """Walk ``scenario`` (``plant = "mujoco"``, with a ``robot``) with the robot in MuJoCo.

    The arguments and the result are those of :func:`vhwalkgen.sim.run.simulate`; the run ends
    early when the pelvis falls below :data:`vhwalkgen.physics.verdict.PELVIS_MIN`.
    """
    from vhwalkgen.physics.verdict import LOADED_SHARE, PELVIS_MIN, physics_verdict
    from vhwalkgen.robot import load_robot
    from vhwalkgen.robot.scenario import swing_profile, with_robot

    robot = load_robot(scenario.robot)
    scenario = with_robot(scenario, robot.description)
    settings = scenario.physics
    sole_box = (scenario.generator.bounds.zmp_x, scenario.generator.bounds.zmp_y)
    (mx, my), ((x0, x1), (y0, y1)) = settings.zmp_margin, sole_box
    if x1 - x0 <= 2 * mx or y1 - y0 <= 2 * my:
        raise ConfigError(
            "physics.zmp_margin", list(settings.zmp_margin), f"margins inside the sole {sole_box}"
        )
    scenario = scenario.replace(
        bounds=dataclasses.replace(
            scenario.generator.bounds, zmp_x=(x0 + mx, x1 - mx), zmp_y=(y0 + my, y1 - my)
        )
    )
    terrain = scenario.generator.terrain
    profile = swing_profile(robot.description)
    controller, _ = closed_loop(scenario, profile)
    plan = controller.footsteps
    feet_xy = np.array([ph.feet[:, :2] for ph in plan.phases]).reshape(-1, 2)
    margin = 1.5
    area = (
        float(feet_xy[:, 0].min() - margin),
        float(feet_xy[:, 0].max() + margin),
        float(feet_xy[:, 1].min() - margin),
        float(feet_xy[:, 1].max() + margin),
    )
    physics = build_model(
        robot,
        terrain,
        area=area,
        timestep=settings.timestep,
        friction=settings.friction,
        payload=settings.payload,
        meshes=settings.meshes,
        # (the QP's torques alone: no joint impedance around them)
        gains=Gains(0.0, 0.0, 0.0, 0.0) if settings.controller == "tsid" else None,
    )
    mujoco, model = physics.mujoco, physics.model
    data = mujoco.MjData(model)
    pin, pm = robot.pin, robot.model
    pd = pm.createData()
    body = WholeBodyController(physics, scenario.tick, settings.balance_gain)
    substeps = int(round(scenario.tick / settings.timestep))
    mass = robot.description.mass + settings.payload
    weight = mass * scenario.generator.gravity

    # the start: the plan's first COM above the feet, the IK's posture, at rest
    first = plan.phases[0].feet
    com0 = first.mean(axis=0) + np.array([0.0, 0.0, scenario.com_height])
    yaw0 = np.asarray(plan.phases[0].yaw, dtype=float)

    def soles_at(feet: Array, yaw: Array) -> tuple[Any, Any]:
        return tuple(
            pin.SE3(sole_rotation(profile.normal(terrain, feet[k, 0], feet[k, 1]), float(yaw[k])), feet[k])
            for k in range(2)
        )

    q0 = body.start(com0, soles_at(first, yaw0), float(mean_yaw(*yaw0)))
    tsid: TaskSpaceController | None = None
    ramps = ContactRamps(2.0 * weight, TOUCH_SHARE * weight)
    if settings.controller == "tsid":  # (the IK's start is the posture it holds)
        tsid = TaskSpaceController(robot, settings.friction, q0)
        ramps.start(tuple(bool(c) for c in plan.phases[0].support.contact))  # type: ignore[arg-type]
    qpos, qvel = physics.to_mujoco(q0)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)

    rng = np.random.default_rng(settings.seed)
    estimator = (
        ComEstimator(
            scenario.tick, settings.noise_position, settings.noise_velocity, settings.estimator_acceleration
        )
        if settings.filtered
        else None
    )
    pushes = []
    for d in scenario.disturbances:
        if isinstance(d, Impulse):
            f = mass * np.array(d.velocity_change) / settings.push_duration
            pushes.append((d.time, d.time + settings.push_duration, f))
        elif isinstance(d, Force):
            pushes.append((d.start, d.end, np.array(d.force)))

    replanner = (
        SwingReplanner(scenario.tick, profile.lift, profile.lower) if settings.swing == "replan" else None
    )
    leg_columns = leg_torque_columns(physics)
    log = TrajectoryLog(scenario.ticks, PHYSICS_COLUMNS + leg_columns)
    config = controller.generator.config
    plans = PlanRecord.empty(scenario.ticks, config.steps, config.phases, config.dt)
    n = log.numeric
    bounds = scenario.generator.bounds
    g = scenario.generator.gravity
    legs = np.flatnonzero(physics.legs)
    acceleration = np.zeros(3)
    planned_com = com0.copy()
    previous_feet: Array | None = None
    previous_yaw: Array | None = None
    # per foot in swing: (lift-off time, landing time, lift-off offset from the plan [m], yaw offset
    # [rad], the terrain's normal at the lift-off)
    lift: list[tuple[float, float, Array, float, Array] | None] = [None, None]
    # per supporting foot with support_target "latched": where it is held (x [m], y [m], yaw [rad])
    latch: list[tuple[float, float, float] | None] = [None, None]
    force = np.zeros((2, 3))  # the soles' contact forces at the end of the previous tick [N]
    swing_from = list(soles_at(first, yaw0))  # with "tsid": each sole's target at the tick's start
    # the triple integrator over each physics step's offset in the tick (the plan's COM there)
    transitions = [transition(k * settings.timestep) for k in range(substeps)]
    t_start = time.perf_counter()
    for i in range(scenario.ticks):
        tick_start = time.perf_counter()
        t = i * scenario.tick
        q, v = physics.to_pinocchio(data.qpos, data.qvel)
        pin.centerOfMass(pm, pd, q, v)
        true_com, true_vcom = pd.com[0].copy(), pd.vcom[0].copy()
        com, vcom = true_com, true_vcom
        if settings.noise_position > 0.0:
            com = com + rng.normal(0.0, settings.noise_position, 3)
        if settings.noise_velocity > 0.0:
            vcom = vcom + rng.normal(0.0, settings.noise_velocity, 3)
        measured_com, measured_vcom = com, vcom
        if estimator is not None:
            if i == 0:
                estimator.reset(com, vcom)
            else:
                com, vcom = estimator.update(com, vcom)
        state = np.column_stack([com, vcom, acceleration])
        outcome = controller.tick(t, state)
        p = outcome.plan
        feet = np.asarray(outcome.feet, dtype=float)
        yaw = np.zeros(2) if outcome.feet_yaw is None else np.asarray(outcome.feet_yaw, dtype=float)
        # the feet at the end of the tick: extrapolated by their last change
        ahead = feet if previous_feet is None else feet + (feet - previous_feet)
        yaw_ahead = yaw if previous_yaw is None else yaw + (yaw - previous_yaw)
        for k, side in enumerate(("left", "right")):
            if outcome.support.value in (side, "double"):
                ahead[k] = feet[k]
                yaw_ahead[k] = yaw[k]
        previous_feet, previous_yaw = feet, yaw
        nxt = np.stack([propagate(state[a], outcome.jerk[a], scenario.tick) for a in range(3)])
        shares = support_shares(outcome.support.value, feet, np.asarray(outcome.support_centre))
        targets = list(soles_at(ahead, yaw_ahead))
        for k, side in enumerate(("left", "right")):
            measured_sole = data.xpos[physics.sole_bodies[k]]
            measured_yaw = _yaw(data.xmat[physics.sole_bodies[k]])
            if outcome.support.value in (side, "double"):
                lift[k] = None
                if replanner is not None:
                    replanner.stop(k)
                mode = settings.support_target
                loaded = force[k, 2] > LOADED_SHARE * weight
                held = mode == "measured" or (mode == "loaded" and loaded)
                if mode == "latched" and i > 0:  # where it was when it touched down or last carried load
                    held_at = latch[k]
                    if held_at is None or loaded:
                        held_at = (float(measured_sole[0]), float(measured_sole[1]), measured_yaw)
                        latch[k] = held_at
                    x, y, latched_yaw = held_at
                    normal = profile.normal(terrain, x, y)
                    targets[k] = pin.SE3(sole_rotation(normal, latched_yaw), np.array([x, y, feet[k, 2]]))
                elif i > 0 and held:  # a supporting sole: where it is
                    x, y = float(measured_sole[0]), float(measured_sole[1])
                    normal = profile.normal(terrain, x, y)
                    targets[k] = pin.SE3(sole_rotation(normal, measured_yaw), np.array([x, y, feet[k, 2]]))
                continue
            latch[k] = None
            if lift[k] is None:  # lift-off: the swing starts from where the sole is
                offset = np.array([measured_sole[0] - feet[k, 0], measured_sole[1] - feet[k, 1], 0.0])
                lifted_from = profile.normal(terrain, float(measured_sole[0]), float(measured_sole[1]))
                lift[k] = (t, float(outcome.phase_end), offset, measured_yaw - yaw[k], lifted_from)
            swing = lift[k]
            assert swing is not None
            start, end, offset, turn, lift_normal = swing
            fade = 1.0 - min(max((t + scenario.tick - start) / max(end - start, 1e-9), 0.0), 1.0)
            position = ahead[k] + fade * offset
            landing = ahead[k]
            if replanner is not None:  # the horizontal reference re-planned to the landing now
                if not replanner.swinging(k):
                    replanner.start(k, measured_sole[:2])
                landing = p.feet[1, k] if config.phases > 1 else ahead[k]
                xy, _ = replanner.step(k, t, start, float(outcome.phase_end), landing)
                position = np.array([xy[0], xy[1], ahead[k, 2]])
            if tsid is not None:  # the sole turned from the terrain's normal at the lift-off to the landing's
                normal = swing_normal(lift_normal, profile.normal(terrain, landing[0], landing[1]), fade)
            else:  # (the IK: the normal under the foot; blended, its sine floor and stairs fell earlier)
                normal = profile.normal(terrain, position[0], position[1])
            targets[k] = pin.SE3(sole_rotation(normal, yaw_ahead[k] + fade * turn), position)
        ik_start = time.perf_counter()
        heading = float(mean_yaw(*yaw_ahead))
        reference = None
        if tsid is None:
            reference = body.plan_tick(
                nxt[:, 0], nxt[:, 2], planned_com - com, (targets[0], targets[1]), heading, shares, base=q[:7]
            )
        n["wholebody_ms"][i] = 1e3 * (time.perf_counter() - ik_start)
        # log what the tick measured and decided
        log.record(i, t, state, outcome, bounds, g, feet=feet, feet_yaw=yaw)
        for k, a in enumerate("xyz"):
            n[f"plan_com_{a}"][i] = planned_com[k]
        for k, a in enumerate("xyz"):
            n[f"true_com_{a}"][i], n[f"true_com_v{a}"][i] = true_com[k], true_vcom[k]
            n[f"measured_com_{a}"][i], n[f"measured_com_v{a}"][i] = measured_com[k], measured_vcom[k]
        n["ik_error"][i] = reference.ik_error if reference is not None else 0.0
        n["ik_iterations"][i] = reference.ik_iterations if reference is not None else 0
        plans.t[i], plans.com[i], plans.feet[i] = t, p.com_position, p.feet
        # the physics steps
        ratio = 0.0
        physics_start = time.perf_counter()
        if tsid is not None:
            lift_off = [np.inf, np.inf]  # the lift-off of the foot that lifts after this double support
            if outcome.support.value == "double" and np.isfinite(outcome.phase_end):
                following = plan.phases[plan.phase_at(float(outcome.phase_end) + 1e-6)].support.value
                if following in ("left", "right"):
                    lift_off[1 if following == "left" else 0] = float(outcome.phase_end)
            supported = [outcome.support.value in (side, "double") for side in ("left", "right")]
            for k in range(2):  # a landing foot not yet touching: aimed just below the floor
                if supported[k] and not ramps.contact[k]:
                    below = targets[k].translation - 3e-3 * targets[k].rotation[:, 2]
                    targets[k] = pin.SE3(targets[k].rotation, below)
            estimation_error = (com - true_com, vcom - true_vcom)  # (the tick's, held over it)
            pelvis = sole_rotation(np.array([0.0, 0.0, 1.0]), heading)
            targets_rotation = [targets[f].rotation for f in range(2)]
            swing_parts: list[tuple[Array, Array, Array, Array, Array] | None] = [None, None]
        wholebody_ms = 0.0
        largest_tau = np.zeros(len(physics.effort))  # ("tsid": each joint's largest |torque| in the tick)
        for k in range(substeps):
            now = t + k * settings.timestep
            data.xfrc_applied[physics.root_body, :3] = 0.0
            for start, end, f in pushes:
                if start <= now < end:
                    data.xfrc_applied[physics.root_body, :3] += f
            if tsid is not None and k % settings.tsid_steps:  # (the torques held between solves)
                mujoco.mj_step(model, data)
                continue
            if tsid is not None:
                qp_start = time.perf_counter()
                qk, vk = physics.to_pinocchio(data.qpos, data.qvel)
                pin.centerOfMass(pm, pd, qk, vk)
                A_k, B_k = transitions[k]  # (propagate's, per axis)
                reference_com = np.stack([state[a] @ A_k.T + outcome.jerk[a] * B_k for a in range(3)])
                measured = None
                if any(supported[f] and not ramps.contact[f] for f in range(2)):
                    measured = contact_wrenches(physics, data)[0]
                tasks = []
                for f in range(2):
                    fz = 0.0 if measured is None else float(measured[f, 2])
                    if ramps.update(f, now, supported[f], fz):
                        flat = targets_rotation[f]  # (the terrain's normal, the latched yaw)
                        tasks.append(SoleTask(True, ramps.max_force(f, now, lift_off[f]), rotation=flat))
                        continue
                    s = (k + 1) / substeps
                    swing_f = swing_parts[f]
                    if swing_f is None:  # (the tick's swing from swing_from to the target, once a tick)
                        begin_rotation = swing_from[f].rotation
                        begin_at, goal_at = swing_from[f].translation, targets[f].translation
                        spin = pin.log3(begin_rotation.T @ targets_rotation[f])
                        speed = np.r_[
                            (goal_at - begin_at) / scenario.tick, begin_rotation @ spin / scenario.tick
                        ]
                        swing_f = swing_parts[f] = (begin_rotation, begin_at, goal_at, spin, speed)
                    begin_rotation, begin_at, goal_at, spin, speed = swing_f
                    tasks.append(
                        SoleTask(
                            False,
                            position=(1.0 - s) * begin_at + s * goal_at,
                            rotation=begin_rotation @ pin.exp3(s * spin),
                            velocity=speed,
                        )
                    )
                solution = tsid.step(
                    qk,
                    vk,
                    (reference_com[:, 0], reference_com[:, 1], reference_com[:, 2]),
                    (pd.com[0] + estimation_error[0], pd.vcom[0] + estimation_error[1]),
                    (tasks[0], tasks[1]),
                    pelvis,
                )
                data.ctrl[physics.motor_actuators] = solution.tau
                np.maximum(largest_tau, np.abs(solution.tau), out=largest_tau)
                wholebody_ms += 1e3 * (time.perf_counter() - qp_start)
                mujoco.mj_step(model, data)
                continue
            assert reference is not None
            qj = data.qpos[physics.qpos_index]
            vj = data.qvel[physics.dof_index]
            q_ref = reference.at((k + 1) / substeps)
            data.ctrl[physics.position_actuators] = q_ref
            data.ctrl[physics.motor_actuators] = reference.tau_ff + physics.kd * reference.v[6:]
            demanded = reference.tau_ff + physics.kp * (q_ref - qj) + physics.kd * (reference.v[6:] - vj)
            ratio = max(ratio, float(np.max(np.abs(demanded) / physics.effort)))
            mujoco.mj_step(model, data)
        if tsid is not None:
            ratio = float(np.max(largest_tau / physics.effort))
        n["mujoco_ms"][i] = 1e3 * (time.perf_counter() - physics_start) - wholebody_ms
        n["wholebody_ms"][i] += wholebody_ms
        if estimator is not None:
            estimator.predict(state[:, 2], outcome.jerk)
        acceleration = nxt[:, 2]
        planned_com = nxt[:, 0]
        # measurements at the end of the tick's last step (before the next tick reads the state)
        mujoco.mj_forward(model, data)
        force, moment = contact_wrenches(physics, data)
        zmp = zmp_of(force, moment, float(outcome.support_centre[2]))
        n["measured_zmp_x"][i], n["measured_zmp_y"][i] = zmp
        for k, side in enumerate(("left", "right")):
            n[f"{side}_force_x"][i], n[f"{side}_force_y"][i], n[f"{side}_force_z"][i] = force[k]
            cop = zmp_of(force[k], moment[k], float(feet[k, 2]))
            n[f"{side}_cop_x"][i], n[f"{side}_cop_y"][i] = cop
            sole = data.xpos[physics.sole_bodies[k]]
            n[f"{side}_sole_x"][i], n[f"{side}_sole_y"][i], n[f"{side}_sole_z"][i] = sole
        root = data.xpos[physics.root_body]
        n["pelvis_height"][i] = float(root[2] - terrain.height(root[0], root[1]))
        n["torque_ratio"][i] = ratio
        applied = data.qfrc_actuator[physics.dof_index]
        for name, j in zip(leg_columns, legs, strict=True):
            n[name][i] = applied[j]
        if tsid is not None:  # where the next tick's swing targets start from
            for f in range(2):
                body_id = physics.sole_bodies[f]
                swing_from[f] = (
                    targets[f]
                    if not ramps.contact[f]
                    else pin.SE3(
                        np.asarray(data.xmat[body_id]).reshape(3, 3).copy(),
                        np.asarray(data.xpos[body_id]).copy(),
                    )
                )
        n["physics_ms"][i] = 1e3 * (time.perf_counter() - tick_start)
        if progress is not None and (i + 1) % 100 == 0:
            progress(i + 1)
        fallen = n["pelvis_height"][i] < PELVIS_MIN
        if fallen or (stop is not None and stop(i, log)):
            log.truncate(i + 1)
            plans.truncate(i + 1)
            break
    wall = time.perf_counter() - t_start
    summary = summarise(scenario, controller, log, wall)
    summary["physics"] = physics_verdict(log, scenario, physics, weight, sole_box)
    if summary["physics"]["fell"]:
        summary["outcome"] = "fell"
        summary["fall"] = summary["physics"]["fall"]
    return SimulationResult(scenario, log, summary, None, plans)
