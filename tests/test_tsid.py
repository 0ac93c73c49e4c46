"""The task-space inverse-dynamics controller (``physics.controller = "tsid"``).

The QP's solutions at random states are checked independently of the controller: its
accelerations and wrenches through Pinocchio's RNEA (the free flyer's rows vanish, the joint
rows are the controller's torques), the wrenches against the friction pyramid and the sole
patch, the torques against their limits, the soles in contact not accelerating. Then a short
closed-loop walk with it, checked from its log as tests/test_physics.py checks the IK
controller's.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
pytest.importorskip("example_robot_data")
pytest.importorskip("mujoco")

from vhwalkgen.physics.control import WholeBodyController  # noqa: E402
from vhwalkgen.physics.model import build_model  # noqa: E402
from vhwalkgen.physics.tsid import ContactRamps, SoleTask, TaskSpaceController, TSIDGains  # noqa: E402
from vhwalkgen.robot import load_robot  # noqa: E402
from vhwalkgen.scenario import load_scenario  # noqa: E402
from vhwalkgen.sim.run import simulate  # noqa: E402
from vhwalkgen.terrain.flat import FlatTerrain  # noqa: E402

DURATION = 2.5
FRICTION = 0.7


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="module")
def standing(talos):
    """The IK's standing posture over two soles 0.2 m apart, the COM between them."""
    physics = build_model(talos, FlatTerrain())
    body = WholeBodyController(physics, 0.005)
    feet = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]])
    soles = (pin.SE3(np.eye(3), feet[0]), pin.SE3(np.eye(3), feet[1]))
    com = np.array([0.0, 0.0, talos.description.nominal_com_height])
    return body.start(com, soles, 0.0), com


def _random_problem(talos, q0, com, rng, contacts):
    """A state near the standing one, references near it, ``contacts`` (left, right) in contact."""
    m = talos.model
    q = q0.copy()
    q[7:] += rng.normal(0.0, 0.03, m.nq - 7)
    q[7:] = np.clip(q[7:], m.lowerPositionLimit[7:] + 0.02, m.upperPositionLimit[7:] - 0.02)
    v = np.concatenate([rng.normal(0.0, 0.05, 6), rng.normal(0.0, 0.3, m.nv - 6)])
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    tasks = []
    for k in range(2):
        if contacts[k]:
            tasks.append(SoleTask(True, float(rng.uniform(300.0, 2000.0))))
            continue
        here = d.oMf[talos.sole_ids[k]]
        tasks.append(
            SoleTask(
                False,
                position=here.translation + rng.normal(0.0, 0.01, 3),
                rotation=here.rotation @ pin.exp3(rng.normal(0.0, 0.02, 3)),
                velocity=rng.normal(0.0, 0.2, 6),
            )
        )
    reference = (
        com + rng.normal(0.0, 0.005, 3),
        rng.normal(0.0, 0.05, 3),
        rng.normal(0.0, 0.3, 3),
    )
    measured = (com + rng.normal(0.0, 0.005, 3), rng.normal(0.0, 0.05, 3))
    return q, v, reference, measured, (tasks[0], tasks[1])


def test_wrench_cone_is_the_corners_pyramids():
    """Wrenches of point forces at the patch's four corners, each in the friction pyramid, are
    in the cone (some on its boundary); a CoP beyond the patch or a yaw moment beyond what the
    corners can hold is not."""
    from vhwalkgen.physics.tsid import wrench_cone

    patch = (-0.108, 0.097, -0.062, 0.062)
    C = wrench_cone(1.0, patch, 0.0)
    mu = 1.0 / np.sqrt(2.0)
    corners = np.array(
        [[patch[0], patch[2], 0], [patch[1], patch[2], 0], [patch[1], patch[3], 0], [patch[0], patch[3], 0]]
    )
    rng = np.random.default_rng(2)
    worst = -np.inf
    for _ in range(2000):
        fz = rng.uniform(0.0, 100.0, 4)
        fxy = np.sign(rng.normal(size=(4, 2))) * mu * fz[:, None]  # (on the pyramid's edges)
        f = np.column_stack([fxy, fz])
        F = np.r_[f.sum(axis=0), np.cross(corners, f).sum(axis=0)]
        worst = max(worst, float((C @ F).max() / F[2]))
    assert -1e-3 < worst <= 1e-12
    fz = 100.0
    X, Y = (patch[1] - patch[0]) / 2, (patch[3] - patch[2]) / 2
    outside = [
        np.array([0.0, 0.0, fz, 0.0, 0.0, 1.01 * mu * (X + Y) * fz]),
        np.array([0.0, 0.0, fz, 1.01 * patch[3] * fz, 0.0, 0.0]),
        np.array([0.0, 0.0, fz, 0.0, -1.01 * patch[1] * fz, 0.0]),
        np.array([1.01 * mu * fz, 0.0, fz, 0.0, 0.0, 0.0]),
    ]
    for F in outside:
        assert (C @ F).max() > 0.0
    assert (C @ np.array([0.0, 0.0, fz, 0.0, -0.99 * patch[0] * fz, 0.0])).max() <= 0.0


@pytest.mark.parametrize("contacts", [(True, True), (True, False), (False, True)])
def test_qp_solution_satisfies_the_dynamics_and_the_contact_limits(talos, standing, contacts):
    """At random states: RNEA of the solution's accelerations minus the contact wrenches' J^T F
    is zero on the free flyer and the controller's torques on the joints; each wrench in the
    friction pyramid with its CoP inside the sole, its normal force within its bounds; the
    torques within their limits; a sole in contact not accelerating."""
    q0, com = standing
    m = talos.model
    d = m.createData()
    gains = TSIDGains()
    controller = TaskSpaceController(talos, FRICTION, q0, gains)
    polygon = np.asarray(talos.description.sole_polygon)
    (x0, y0), (x1, y1) = polygon.min(axis=0) + gains.cop_margin, polygon.max(axis=0) - gains.cop_margin
    effort = np.asarray(talos.description.joints.torque)
    rng = np.random.default_rng(11)
    solved = 0
    for _ in range(5):
        q, v, reference, measured, tasks = _random_problem(talos, q0, com, rng, contacts)
        solution = controller.step(q, v, reference, measured, tasks, np.eye(3))
        assert solution.status == "solved"
        solved += 1
        a, tau = solution.acceleration, solution.tau
        generalised = pin.rnea(m, d, q, v, a)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        for k in range(2):
            J = pin.getFrameJacobian(m, d, talos.sole_ids[k], pin.LOCAL)
            generalised = generalised - J.T @ solution.wrench[k]
        scale = 1.0 + np.abs(tau).max()
        assert np.abs(generalised[:6]).max() < 1e-6 * scale  # (no actuator on the free flyer)
        assert np.abs(generalised[6:] - tau).max() < 1e-6 * scale
        assert np.all(np.abs(tau) <= effort * (1 + 1e-6))
        pin.forwardKinematics(m, d, q, v, a)
        pin.updateFramePlacements(m, d)
        for k in range(2):
            f = solution.wrench[k]
            if not contacts[k]:
                assert np.all(f == 0.0)
                continue
            fx, fy, fz, mx, my, mz = f
            mu = FRICTION / np.sqrt(2.0)
            tol = 1e-6 * (1.0 + fz)
            assert gains.min_force - tol <= fz <= tasks[k].max_force + tol
            assert abs(fx) <= mu * fz + tol and abs(fy) <= mu * fz + tol
            cop = np.array([-my / fz, mx / fz])
            assert x0 - 1e-6 <= cop[0] <= x1 + 1e-6 and y0 - 1e-6 <= cop[1] <= y1 + 1e-6
            # the sole frame's classical acceleration: no linear one, its rotation damped
            acceleration = pin.getFrameClassicalAcceleration(m, d, talos.sole_ids[k], pin.LOCAL).vector
            omega = pin.getFrameVelocity(m, d, talos.sole_ids[k], pin.LOCAL).angular
            assert np.abs(acceleration[:3]).max() < 1e-6
            assert np.abs(acceleration[3:] + gains.contact_kd * omega).max() < 1e-6
    assert solved == 5


def test_torque_limits_bind(talos, standing):
    """A COM reference accelerating far beyond what the legs can give: the QP's torques stay
    within their limits (some at them), and the dynamics still hold."""
    q0, com = standing
    m = talos.model
    controller = TaskSpaceController(talos, 1.0, q0)
    tasks = (SoleTask(True), SoleTask(True))
    solution = controller.step(
        q0,
        np.zeros(m.nv),
        (com, np.zeros(3), np.array([0.0, 0.0, 40.0])),
        (com, np.zeros(3)),
        tasks,
        np.eye(3),
    )
    effort = np.asarray(talos.description.joints.torque)
    ratio = np.abs(solution.tau) / effort
    assert solution.status == "solved"
    assert ratio.max() == pytest.approx(1.0, abs=1e-5)
    assert ratio.max() <= 1.0  # (the check's limit itself: the QP bounds them inside by its tolerance)
    d = m.createData()
    generalised = pin.rnea(m, d, q0, np.zeros(m.nv), solution.acceleration)
    pin.computeJointJacobians(m, d, q0)
    for k in range(2):
        J = pin.getFrameJacobian(m, d, talos.sole_ids[k], pin.LOCAL)
        generalised = generalised - J.T @ solution.wrench[k]
    assert np.abs(generalised[:6]).max() < 1e-6 * (1 + np.abs(solution.tau).max())


def test_repeated_steps_are_identical_whatever_came_between(talos, standing):
    """The QP's arrays are reused per contact count: a step repeated after steps of the other
    sizes (single and no support) gives the same solution, to the bit."""
    q0, com = standing
    rng = np.random.default_rng(7)
    controller = TaskSpaceController(talos, FRICTION, q0)
    double = _random_problem(talos, q0, com, rng, (True, True))
    others = [_random_problem(talos, q0, com, rng, c) for c in ((True, False), (False, True), (False, False))]
    first = controller.step(*double, np.eye(3))
    for problem in others:
        controller.step(*problem, np.eye(3))
    again = controller.step(*double, np.eye(3))
    assert first.status == again.status == "solved"
    for name in ("acceleration", "wrench", "tau"):
        assert np.array_equal(getattr(first, name), getattr(again, name))


def test_swing_normal_blends_lift_off_to_landing():
    """A swinging sole's normal: the lift-off's at the start, the landing's at the end, unit in
    between, and on flat ground exactly vertical (the flat runs unchanged)."""
    from vhwalkgen.physics.swing import swing_normal

    up = np.array([0.0, 0.0, 1.0])
    slope = np.array([np.sin(0.2), 0.0, np.cos(0.2)])
    assert np.array_equal(swing_normal(up, slope, 1.0), up)
    assert np.allclose(swing_normal(up, slope, 0.0), slope)
    for fade in np.linspace(0.0, 1.0, 11):
        assert np.linalg.norm(swing_normal(up, slope, fade)) == pytest.approx(1.0)
        assert np.array_equal(swing_normal(up, up, fade), up)
    middle = swing_normal(up, slope, 0.5)
    assert 0.0 < middle[0] < slope[0]


def test_contact_ramps():
    """A landing sole is in contact once it carries ``touch``; its bound ramps up from the floor
    share to full over ramp_up, and the lifting sole's down to 0 at its lift-off."""
    ramps = ContactRamps(1000.0, 20.0, ramp_up=0.02, ramp_down=0.03, floor=0.05)
    ramps.start((True, False))
    assert ramps.max_force(0, 1.0) == pytest.approx(1000.0)
    assert not ramps.update(1, 1.0, True, 5.0)  # (planned, not touching yet)
    assert ramps.update(1, 1.001, True, 25.0)
    assert ramps.max_force(1, 1.001) == pytest.approx(50.0)
    assert ramps.max_force(1, 1.011) == pytest.approx(500.0)
    assert ramps.max_force(1, 1.05) == pytest.approx(1000.0)
    assert ramps.max_force(0, 1.185, lift_off=1.2) == pytest.approx(500.0)
    assert ramps.max_force(0, 1.2, lift_off=1.2) == 0.0
    assert not ramps.update(0, 1.2, False, 300.0)  # (the plan's swing ends the contact)


@pytest.fixture(scope="module")
def walk():
    scenario = load_scenario("flat").replace(robot="talos", plant="mujoco", duration=DURATION)
    scenario = scenario.replace(physics=dataclasses.replace(scenario.physics, controller="tsid"))
    result = simulate(scenario)
    p = result.summary["physics"]
    print(
        f"\ntsid walk {DURATION} s: tick {p['tick_ms']['median']:.1f} ms median, "
        f"real-time factor {p['real_time_factor']:.2f}"
    )
    return result


def test_tsid_walk_completes_and_holds_the_checks(walk, talos):
    """2.5 s of the flat walk (standing, the first step landed), from the log: upright, the
    landing within 2 cm of the plan, no loaded sole slipping 5 mm, the measured ZMP inside the
    stance sole in single support, the commanded and applied torques within their limits."""
    log = walk.log
    assert walk.summary["outcome"] == "completed"
    assert log.size == round(DURATION / 0.005)
    assert np.min(log["pelvis_height"]) > 0.9
    support = np.asarray(log["support"]).astype(str)
    landed = 0
    for i in range(1, log.size):
        if support[i] == "double" and support[i - 1] in ("left", "right"):
            side = "right" if support[i - 1] == "left" else "left"
            j = i
            while j + 1 < log.size and support[j + 1] == "double":
                j += 1
            error = np.hypot(
                log[f"{side}_sole_x"][j] - log[f"{side}_x"][i], log[f"{side}_sole_y"][j] - log[f"{side}_y"][i]
            )
            assert error < 0.02
            landed += 1
    assert landed >= 1
    weight = talos.description.mass * 9.81
    worst = 0.0
    for side in ("left", "right"):
        planned = (support == side) | (support == "double")
        loaded = np.asarray(log[f"{side}_force_z"]) > 0.1 * weight
        xy = np.column_stack([log[f"{side}_sole_x"], log[f"{side}_sole_y"]])
        start = None
        for i in range(log.size):
            if not planned[i]:
                start = None
            elif loaded[i]:
                start = i if start is None else start
                worst = max(worst, float(np.linalg.norm(xy[i] - xy[start])))
    assert worst < 0.005
    polygon = np.asarray(talos.description.sole_polygon)
    (x0, y0), (x1, y1) = polygon.min(axis=0), polygon.max(axis=0)
    single = 0
    for i in range(log.size):
        side = support[i]
        if side not in ("left", "right") or log[f"{side}_force_z"][i] < 100.0:
            continue
        other = "right" if side == "left" else "left"
        if log[f"{other}_force_z"][i] > 0.0:
            continue
        dx = log["measured_zmp_x"][i] - log[f"{side}_sole_x"][i]
        dy = log["measured_zmp_y"][i] - log[f"{side}_sole_y"][i]
        assert x0 - 1e-3 <= dx <= x1 + 1e-3 and y0 - 1e-3 <= dy <= y1 + 1e-3
        single += 1
    assert single > 100
    assert np.max(log["torque_ratio"]) <= 1.0 + 1e-9
    limits = dict(zip(talos.description.joints.names, talos.description.joints.torque, strict=True))
    for name in (n for n in log.numeric if n.startswith("tau_")):
        assert np.abs(log[name]).max() <= limits[name[4:]] * (1 + 1e-9)
    assert walk.summary["physics"]["holds"]


def test_tsid_climbs_the_first_stair():
    """5 s of the stairs (its first tread 5 cm up at 0.6 m): a sole lands on the tread and rests
    on it (its measured height the terrain's within 2 mm while loaded), and every physics check
    holds. (With the sole turned to the normal under the swinging foot, the smoothed riser
    tilted it by up to 74 deg mid-air; the IK controller fell at 4.59 s on this scenario.)"""
    scenario = load_scenario("stairs").replace(robot="talos", plant="mujoco", duration=5.0)
    result = simulate(scenario)
    assert result.summary["outcome"] == "completed"
    checks = result.summary["physics"]["checks"]
    assert all(check["holds"] for check in checks.values()), checks
    log, terrain = result.log, scenario.generator.terrain
    weight = 90.0 * 9.81  # Talos's mass, rounded down: a tenth of it marks a loaded sole
    on_tread = 0
    for side in ("left", "right"):
        x, y, z = (np.asarray(log[f"{side}_sole_{a}"]) for a in "xyz")
        loaded = np.asarray(log[f"{side}_force_z"]) > 0.1 * weight
        ground = terrain.height(x[loaded], y[loaded])
        assert np.max(np.abs(z[loaded] - ground)) < 0.002
        on_tread += int(np.count_nonzero(ground > 0.045))
    assert on_tread > 0  # a loaded sole on the first tread
