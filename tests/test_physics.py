"""The generator in closed loop with Talos in MuJoCo (issue #17), the IK controller's walks.

The model is checked against Pinocchio (inverse dynamics, COM velocity), the contact forces
against statics, and one shared short walk (2.5 s: standing, the first step landed) against the
physical checks, each recomputed here from the logged columns rather than taken from the
package's verdict: pelvis height, landing, sole slip while loaded, the measured ZMP inside the
sole, the ZMP of eq. 2 from the logged COM, the applied torques within the limits. The real-time
factor is reported, never asserted.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
pytest.importorskip("example_robot_data")
mujoco = pytest.importorskip("mujoco")

from vhwalkgen.errors import ConfigError  # noqa: E402
from vhwalkgen.model.zmp import zmp_from_state  # noqa: E402
from vhwalkgen.physics.control import WholeBodyController, support_shares  # noqa: E402
from vhwalkgen.physics.model import build_model  # noqa: E402
from vhwalkgen.physics.run import contact_wrenches, zmp_of  # noqa: E402
from vhwalkgen.physics.settings import PhysicsSettings  # noqa: E402
from vhwalkgen.robot import load_robot  # noqa: E402
from vhwalkgen.run_folder import load_run, write_run  # noqa: E402
from vhwalkgen.scenario import load_scenario, scenario_from_dict  # noqa: E402
from vhwalkgen.sim.log import TrajectoryLog  # noqa: E402
from vhwalkgen.sim.run import simulate  # noqa: E402
from vhwalkgen.terrain.flat import FlatTerrain  # noqa: E402
from vhwalkgen.terrain.sinusoid import SineTerrain  # noqa: E402
from vhwalkgen.terrain.stairs import StairsTerrain  # noqa: E402

DURATION = 2.5


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="module")
def physics(talos):
    return build_model(talos, FlatTerrain())


def _ik(scenario):
    """``scenario`` with the IK controller (these tests are its; tests/test_tsid.py the QP's)."""
    return scenario.replace(physics=dataclasses.replace(scenario.physics, controller="ik"))


@pytest.fixture(scope="module")
def walk():
    scenario = _ik(load_scenario("flat").replace(robot="talos", plant="mujoco", duration=DURATION))
    result = simulate(scenario)
    p = result.summary["physics"]
    print(
        f"\nphysics walk {DURATION} s: tick {p['tick_ms']['median']:.1f} ms median, "
        f"{p['tick_ms']['max']:.1f} ms max, real-time factor {p['real_time_factor']:.2f}"
    )
    return result


def test_mujoco_dynamics_are_pinocchios(talos, physics):
    """Same masses, gravity and inverse dynamics (armature included) at random states."""
    model, pm = physics.model, talos.model
    data = mujoco.MjData(model)
    assert sum(model.body_mass) == pytest.approx(talos.description.mass, rel=1e-9)
    rng = np.random.default_rng(3)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    try:
        for _ in range(3):
            q = pin.randomConfiguration(pm, -np.ones(pm.nq), np.ones(pm.nq))
            v = np.concatenate([np.zeros(6), rng.normal(size=pm.nv - 6)])
            a = np.concatenate([np.zeros(6), rng.normal(size=pm.nv - 6)])
            qpos, qvel = physics.to_mujoco(q, v)
            data.qpos[:], data.qvel[:] = qpos, qvel
            data.qacc[:] = 0.0
            data.qacc[physics.dof_index] = a[6:]
            mujoco.mj_inverse(model, data)
            tau = pin.rnea(pm, pm.createData(), q, v, a)
            assert np.abs(data.qfrc_inverse[physics.dof_index] - tau[6:]).max() < 1e-8 * (
                1 + np.abs(tau).max()
            )
            assert np.allclose(data.subtree_com[physics.root_body], pin.centerOfMass(pm, pm.createData(), q))
    finally:
        model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)


def test_state_maps_round_trip_and_com_velocity(talos, physics):
    """qpos/qvel <-> q/v both ways; the COM velocity by Pinocchio is MuJoCo's own."""
    pm = talos.model
    rng = np.random.default_rng(5)
    q = pin.randomConfiguration(pm, -np.ones(pm.nq), np.ones(pm.nq))
    v = rng.normal(size=pm.nv)
    qpos, qvel = physics.to_mujoco(q, v)
    q2, v2 = physics.to_pinocchio(qpos, qvel)
    assert np.allclose(q2, q) and np.allclose(v2, v)
    data = mujoco.MjData(physics.model)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(physics.model, data)
    mujoco.mj_subtreeVel(physics.model, data)
    d = pm.createData()
    pin.centerOfMass(pm, d, q, v)
    assert np.allclose(data.subtree_linvel[physics.root_body], d.vcom[0], atol=1e-9)


def test_standing_contact_forces_carry_the_weight(talos, physics):
    """Standing still: the soles carry m g, and the ZMP of the forces is under the COM."""
    body = WholeBodyController(physics, 0.005, balance_gain=0.0)
    feet = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]])
    soles = (pin.SE3(np.eye(3), feet[0]), pin.SE3(np.eye(3), feet[1]))
    com = np.array([0.0, 0.0, talos.description.nominal_com_height])
    q0 = body.start(com, soles, 0.0)
    data = mujoco.MjData(physics.model)
    data.qpos[:], _ = physics.to_mujoco(q0)
    for _ in range(100):  # 0.5 s
        reference = body.plan_tick(
            com, np.zeros(3), np.zeros(3), soles, 0.0, support_shares("double", feet, com)
        )
        for k in range(5):
            data.ctrl[physics.position_actuators] = reference.at((k + 1) / 5)
            data.ctrl[physics.motor_actuators] = reference.tau_ff + physics.kd * reference.v[6:]
            mujoco.mj_step(physics.model, data)
    mujoco.mj_forward(physics.model, data)
    force, moment = contact_wrenches(physics, data)
    weight = talos.description.mass * 9.81
    assert force[:, 2].sum() == pytest.approx(weight, rel=0.01)
    assert force[0, 2] == pytest.approx(force[1, 2], rel=0.05)  # (a symmetric stance)
    q, v = physics.to_pinocchio(data.qpos, data.qvel)
    d = talos.model.createData()
    c = pin.centerOfMass(talos.model, d, q, v)
    assert np.abs(d.vcom[0]).max() < 5e-3  # (settled: a slow drift of about 1 mm/s is left)
    zmp = zmp_of(force, moment, 0.0)
    assert np.linalg.norm(zmp - c[:2]) < 0.003  # (static: the ZMP is the COM's projection)
    # the soles' boxes rest on the floor: their frames at z = 0 (within the contact's softness)
    for body_id in physics.sole_bodies:
        assert abs(data.xpos[body_id][2]) < 2e-3


def test_payload_adds_its_mass_on_the_torso(talos):
    loaded = build_model(talos, FlatTerrain(), payload=5.0).model
    assert sum(loaded.body_mass) == pytest.approx(talos.description.mass + 5.0, rel=1e-9)
    assert loaded.body_parentid[loaded.body("payload").id] == loaded.body(talos.description.root_frame).id


def test_stairs_become_boxes_at_the_tread_heights(talos):
    stairs = StairsTerrain()
    physics = build_model(talos, stairs, area=(-1.0, 4.0, -1.0, 1.0))
    model = physics.model
    tops = []
    for g in range(model.ngeom):
        if model.geom(g).name.startswith("tread_"):
            tops.append(float(model.geom_pos[g][2] + model.geom_size[g][2]))
            centre_x = float(model.geom_pos[g][0])
            assert tops[-1] == pytest.approx(float(stairs.height(centre_x, 0.0)), abs=1e-9)
    assert len(tops) == len(stairs.levels) + 1


def test_sine_floor_heightfield_is_the_terrain(talos):
    """Rays cast down onto the MuJoCo heightfield meet the sine floor's analytic height."""
    sine = SineTerrain()
    physics = build_model(talos, sine, area=(-1.0, 4.0, -1.0, 1.0))
    data = mujoco.MjData(physics.model)
    mujoco.mj_forward(physics.model, data)
    hit = np.zeros(1, dtype=np.int32)
    rng = np.random.default_rng(7)
    for x, y in rng.uniform((-0.9, -0.9), (3.9, 0.9), (20, 2)):
        distance = mujoco.mj_ray(
            physics.model, data, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, hit
        )
        # (linear between 1 cm samples: the sine's curvature 0.3 m^-1 leaves < 4 micrometres)
        assert 2.0 - distance == pytest.approx(float(sine.height(x, y)), abs=1e-5)


def test_walk_completes_upright(walk):
    log = walk.log
    assert walk.summary["outcome"] == "completed"
    assert log.size == round(DURATION / 0.005)
    assert np.min(log["pelvis_height"]) > 0.9  # (Talos's pelvis stands ~0.99 m high)
    # the plan is made from the measured state: the logged COM is the simulator's, near the
    # robot's walking height (the scenario as run carries it)
    assert walk.scenario.com_height == pytest.approx(0.831, abs=0.03)
    assert np.abs(np.asarray(log["com_z"]) - walk.scenario.com_height).max() < 0.04


def test_every_landing_where_the_plan_put_it(walk):
    """Each landed foot, at the end of its double support, within 2 cm of the plan's foothold.

    (Measured: 13.4 mm; with the supporting sole held where it is measured rather than latched,
    the landing foot slid about 1.2 cm back before it took its load, 2.1-2.2 cm; docs/physics.md.)
    """
    log = walk.log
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
            assert abs(log[f"{side}_sole_z"][j] - log[f"{side}_z"][i]) < 0.002  # on the floor
            landed += 1
    assert landed >= 1
    summary = walk.summary["physics"]
    assert summary["checks"]["landing_error_max_m"]["value"] == pytest.approx(
        max(x["error_m"] for x in summary["landings"])
    )


def test_loaded_soles_do_not_slip(walk):
    """A supporting sole moves less than 5 mm from where it first carried a tenth of the weight."""
    log = walk.log
    weight = 90.27 * 9.81
    support = np.asarray(log["support"]).astype(str)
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
    assert walk.summary["physics"]["checks"]["slip_max_m"]["value"] == pytest.approx(worst, abs=1e-12)


def test_measured_zmp_inside_the_sole(walk):
    """The ZMP of the contact forces stays in the support polygon of the whole sole.

    In single support it is the stance sole's CoP; recomputed from the per-foot columns.
    """
    log = walk.log
    support = np.asarray(log["support"]).astype(str)
    box = walk.scenario.generator.bounds  # the generator's box: the sole minus the margin
    mx, my = walk.scenario.physics.zmp_margin
    (x0, x1), (y0, y1) = (box.zmp_x[0] - mx, box.zmp_x[1] + mx), (box.zmp_y[0] - my, box.zmp_y[1] + my)
    single = 0
    for i in range(log.size):
        if support[i] not in ("left", "right") or log[f"{support[i]}_force_z"][i] < 100.0:
            continue
        side = support[i]
        other = "right" if side == "left" else "left"
        if log[f"{other}_force_z"][i] > 0.0:  # (the swing foot touching down early: not single)
            continue
        dx = log["measured_zmp_x"][i] - log[f"{side}_sole_x"][i]
        dy = log["measured_zmp_y"][i] - log[f"{side}_sole_y"][i]
        assert x0 - 1e-3 <= dx <= x1 + 1e-3 and y0 - 1e-3 <= dy <= y1 + 1e-3
        assert log["measured_zmp_x"][i] == pytest.approx(log[f"{side}_cop_x"][i], abs=1e-9)
        single += 1
    assert single > 100
    assert walk.summary["physics"]["checks"]["measured_zmp_excursion_max_m"]["holds"]


def test_logged_zmp_is_eq2_of_the_logged_com(walk):
    log = walk.log
    position = np.column_stack([log[f"com_{a}"] for a in "xyz"])  # (T, 3)
    acceleration = np.column_stack([log[f"com_a{a}"] for a in "xyz"])
    zmp = zmp_from_state(position, acceleration, np.asarray(log["support_z"]), 9.81)  # (T, 2)
    assert np.allclose(zmp[:, 0], log["zmp_x"]) and np.allclose(zmp[:, 1], log["zmp_y"])


def test_applied_torques_within_limits(walk, talos):
    log = walk.log
    limits = dict(zip(talos.description.joints.names, talos.description.joints.torque, strict=True))
    names = [n for n in log.numeric if n.startswith("tau_")]
    assert len(names) == 12
    for name in names:
        assert np.abs(log[name]).max() <= limits[name[4:]] * (1 + 1e-9)
    knees = max(
        np.abs(log[f"tau_leg_{s}_4_joint"]).max() / limits[f"leg_{s}_4_joint"] for s in ("left", "right")
    )
    assert 0.4 < knees < 0.9  # (the crouched gait: the knees carry most of the weight)


def test_run_folder_keeps_the_measured_columns(walk, tmp_path):
    write_run(walk, tmp_path / "run", plot=False)
    log, summary = load_run(tmp_path / "run")
    assert "physics" in summary and summary["outcome"] == "completed"
    for name in ("measured_zmp_x", "left_force_z", "plan_com_z", "tau_leg_left_4_joint"):
        assert np.allclose(log[name], walk.log[name], equal_nan=True)


def test_log_extra_columns_round_trip(tmp_path):
    log = TrajectoryLog(3, ["extra_a"])
    log.numeric["extra_a"][:] = [1.0, np.nan, 3.0]
    log.text["support"][:] = "double"
    log.text["status"][:] = "solved"
    log.text["solve_status"][:] = "solved"
    log.write_csv(tmp_path / "t.csv")
    back = TrajectoryLog.read_csv(tmp_path / "t.csv")
    assert back.columns[-1] == "extra_a"
    assert np.allclose(back["extra_a"], [1.0, np.nan, 3.0], equal_nan=True)


def test_plant_and_physics_settings_in_a_scenario_file():
    data = {"robot": "talos", "plant": "mujoco", "physics": {"payload": 5.0, "friction": 0.5}}
    scenario = scenario_from_dict(data)
    assert scenario.plant == "mujoco"
    assert scenario.physics.payload == 5.0 and scenario.physics.friction == 0.5
    again = scenario_from_dict(scenario.to_dict())
    assert again.physics == scenario.physics and again.plant == "mujoco"


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"plant": "mujoco"}, "plant"),
        ({"robot": "talos", "plant": "mujoco", "physics": {"swing": "jump"}}, "physics.swing"),
        ({"robot": "talos", "plant": "mujoco", "physics": {"controller": "pd"}}, "physics.controller"),
        ({"robot": "talos", "plant": "mujoco", "physics": {"estimator": "ekf"}}, "physics.estimator"),
        (
            {"robot": "talos", "plant": "mujoco", "physics": {"estimator_acceleration": 0.0}},
            "physics.estimator_acceleration",
        ),
        ({"plant": "bullet", "robot": "talos"}, "plant"),
        ({"robot": "talos", "plant": "mujoco", "physics": {"friction": 0.0}}, "physics.friction"),
        (
            {"robot": "talos", "plant": "mujoco", "physics": {"zmp_margin": [-0.01, 0.0]}},
            "physics.zmp_margin",
        ),
        ({"robot": "talos", "plant": "mujoco", "physics": {"timestep": -0.001}}, "physics.timestep"),
        (
            {"robot": "talos", "plant": "mujoco", "physics": {"support_target": "air"}},
            "physics.support_target",
        ),
    ],
)
def test_bad_physics_input_names_the_field(data, field):
    with pytest.raises(ConfigError) as error:
        scenario_from_dict(data)
    assert error.value.field == field


@pytest.mark.parametrize("given", [None, "hull"])
def test_physics_double_support_region_is_the_box_unless_set(given):
    """In MuJoCo the generator keeps the shrunk sole box around the support centre in double
    support (the hull's extra room slid the sideways push's stance sole, docs/physics.md); a
    scenario that sets the region keeps it. The box is the sole shrunk by the margin."""
    scenario = load_scenario("flat").replace(robot="talos", plant="mujoco", duration=0.02)
    bounds = dataclasses.replace(scenario.generator.bounds, double_support=given)
    result = simulate(scenario.replace(bounds=bounds))
    ran = result.scenario.generator.bounds
    assert ran.double_support == ("box" if given is None else given)
    assert result.summary["scenario"]["bounds"]["double_support"] == ran.double_support
    margin = PhysicsSettings().zmp_margin[0]
    sole = load_robot("talos").description.sole_box
    assert ran.zmp_x == pytest.approx((sole[0][0] + margin, sole[0][1] - margin))


def test_a_margin_wider_than_the_sole_is_refused():
    scenario = load_scenario("flat").replace(robot="talos", plant="mujoco", duration=0.1)
    scenario = scenario.replace(physics=dataclasses.replace(PhysicsSettings(), zmp_margin=(0.2, 0.0)))
    with pytest.raises(ConfigError) as error:
        simulate(scenario)
    assert error.value.field == "physics.zmp_margin"


def _synthetic_estimate(sigma_p, sigma_v, sigma_a, ticks=1200, seed=1):
    """Filter a noisy synthetic COM walk; RMS errors (estimate, raw) of position [m] and velocity [m/s].

    The truth follows a known jerk plus an unknown acceleration of standard deviation 1 m/s^2
    constant over each tick (what the filter's process noise models; the walk in MuJoCo has
    about 0.6 m/s^2).
    """
    from vhwalkgen.model.integrator import propagate
    from vhwalkgen.physics.estimator import ComEstimator

    rng = np.random.default_rng(seed)
    tick = 0.005
    estimator = ComEstimator(tick, sigma_p, sigma_v, sigma_a)
    x = np.zeros((3, 3))  # (axis, position / velocity / acceleration)
    x[2, 0] = 0.83
    est, raw = [], []
    for i in range(ticks):
        jerk = np.array([np.sin(2 * np.pi * i * tick), 3 * np.cos(np.pi * i * tick), 0.0])
        yp, yv = x[:, 0] + rng.normal(0, sigma_p, 3), x[:, 1] + rng.normal(0, sigma_v, 3)
        if i == 0:
            estimator.reset(yp, yv)
            p, v = yp, yv
        else:
            p, v = estimator.update(yp, yv)
        est.append(np.r_[p - x[:, 0], v - x[:, 1]])
        raw.append(np.r_[yp - x[:, 0], yv - x[:, 1]])
        estimator.predict(x[:, 2], jerk)
        w = rng.normal(0.0, 1.0, 3)
        x = propagate(x, jerk, tick)
        x[:, 0] += w * tick * tick / 2
        x[:, 1] += w * tick
    e, r = np.array(est)[100:], np.array(raw)[100:]  # (after the first half second)

    def rms(a):
        return float(np.sqrt((a**2).mean()))

    return (rms(e[:, :3]), rms(e[:, 3:])), (rms(r[:, :3]), rms(r[:, 3:]))


def test_estimator_is_below_the_raw_noise():
    """1 mm / 1 cm/s of noise: the estimate's position error a quarter of it, velocity two thirds."""
    (ep, ev), (rp, rv) = _synthetic_estimate(0.001, 0.01, 1.0)
    assert rp == pytest.approx(0.001, rel=0.1) and rv == pytest.approx(0.01, rel=0.1)
    assert ep < 0.3 * rp  # (measured: 0.22 mm)
    assert ev < 0.75 * rv  # (measured: 6.2 mm/s: the unknown acceleration moves it 5 mm/s a tick)


def test_estimator_without_noise_is_the_measurement():
    from vhwalkgen.physics.estimator import ComEstimator

    estimator = ComEstimator(0.005, 0.0, 0.0, 1.0)
    estimator.reset(np.zeros(3), np.zeros(3))
    estimator.predict(np.ones(3), np.ones(3))
    p, v = estimator.update(np.array([0.1, 0.2, 0.3]), np.array([-1.0, 0.0, 1.0]))
    assert np.array_equal(p, [0.1, 0.2, 0.3]) and np.array_equal(v, [-1.0, 0.0, 1.0])


def test_estimator_setting_auto_filters_only_with_noise():
    assert not PhysicsSettings().filtered
    assert PhysicsSettings(noise_velocity=0.01).filtered
    assert not PhysicsSettings(noise_velocity=0.01, estimator="off").filtered
    assert PhysicsSettings(estimator="kalman").filtered


@pytest.mark.parametrize("estimator", ["auto", "off"])
def test_noisy_walk_needs_the_estimator(estimator):
    """1 mm / 1 cm/s of noise on the measured COM: filtered, the first step stays on its sole.

    Unfiltered, the noise goes into each tick's plan and the IK's COM target: the stance foot
    tips over its edge (the measured ZMP leaves the sole) and the robot falls in the first step.
    """
    scenario = _ik(load_scenario("flat").replace(robot="talos", plant="mujoco", duration=2.0))
    settings = dataclasses.replace(
        scenario.physics, noise_position=0.001, noise_velocity=0.01, estimator=estimator
    )
    result = simulate(scenario.replace(physics=settings))
    p = result.summary["physics"]
    if estimator == "off":
        assert not p["checks"]["measured_zmp_excursion_max_m"]["holds"]
        return
    assert result.summary["outcome"] == "completed"
    assert p["checks"]["measured_zmp_excursion_max_m"]["holds"]
    assert p["checks"]["pelvis_min_m"]["value"] > 0.9
    errors = p["com_state_error"]
    assert errors["sensor_position_m"] == pytest.approx(0.001 * np.sqrt(3), rel=0.15)
    assert errors["given_position_m"] < 0.5 * errors["sensor_position_m"]
    assert errors["given_velocity_mps"] < 0.8 * errors["sensor_velocity_mps"]


def test_swing_replanner_is_the_profile_when_the_landing_stays():
    """A landing that does not move: the re-planned quintic is the profile's minimum-jerk move."""
    from vhwalkgen.footsteps.swing import SwingProfile
    from vhwalkgen.physics.swing import SwingReplanner

    profile = SwingProfile()
    replanner = SwingReplanner(0.005, profile.lift, profile.lower)
    p0, p1 = np.array([0.0, -0.1]), np.array([0.5, -0.1])
    replanner.start(1, p0)
    worst = 0.0
    for i in range(160):
        t = 2.0 + 0.005 * i
        xy, _ = replanner.step(1, t, 2.0, 2.8, p1)
        s = (t + 0.005 - 2.0) / 0.8
        expected = profile.position(np.r_[p0, 0.0], np.r_[p1, 0.0], 0.05, s)[:2]
        worst = max(worst, float(np.abs(xy - expected).max()))
    assert worst < 1e-9


def test_swing_replanner_follows_a_late_landing_with_a_bounded_acceleration():
    """The landing moves 6 cm sideways at 70 % of the swing (2.56 s), 0.08 s before the end of
    the horizontal move: the profile's target jumps by 5.5 cm in one tick. The re-planned
    reference moves at most a centimetre a tick with accelerations within the limit up to the
    end of the move, is put on the landing there (the rest: 3.1 cm) and stays at rest."""
    from vhwalkgen.footsteps.swing import SwingProfile
    from vhwalkgen.physics.swing import SwingReplanner, quintic

    profile = SwingProfile()
    tick, limit = 0.005, 20.0
    replanner = SwingReplanner(tick, profile.lift, profile.lower, max_acceleration=limit)
    p0, p1, moved = np.array([0.0, -0.1]), np.array([0.5, -0.1]), np.array([0.5, -0.04])
    arrival = 2.0 + (1.0 - profile.lower) * 0.8
    replanner.start(1, p0)
    previous, velocity = p0, np.zeros(2)
    jumps = []
    for i in range(160):
        t = 2.0 + tick * i
        landing = p1 if t < 2.0 + 0.7 * 0.8 else moved
        xy, v = replanner.step(1, t, 2.0, 2.8, landing)
        step, acceleration = float(np.linalg.norm(xy - previous)), float(np.linalg.norm(v - velocity)) / tick
        if t + tick < arrival - 1e-9:
            assert step < 0.01 and acceleration < limit * 1.05
        else:
            jumps.append(step)
        previous, velocity = xy, v
    assert np.allclose(previous, moved, atol=1e-12) and np.allclose(velocity, 0.0, atol=1e-12)
    assert 0.02 < jumps[0] < 0.035 and max(jumps[1:]) < 1e-12
    s0, s1 = 0.7 - tick / 0.8, 0.7
    blend = [profile.position(np.r_[p0, 0.0], np.r_[q, 0.0], 0.05, s)[:2] for q, s in ((p1, s0), (moved, s1))]
    assert np.linalg.norm(blend[1] - blend[0]) > 0.05  # (what the profile's target does there)
    p, v, a = quintic(np.zeros(1), np.array([0.3]), np.array([-2.0]), np.array([0.1]), 0.4, 0.4)
    assert p[0] == pytest.approx(0.1) and abs(v[0]) < 1e-12 and abs(a[0]) < 1e-9


@pytest.mark.parametrize("swing", ["replan", "profile"])
def test_forward_push_at_mid_swing(swing):
    """0.2 m/s forward on the pelvis at mid-swing (2.4 s): the generator moves the landing
    forward; the re-planned swing follows it and the stance sole stays flat (measured: no ZMP
    excursion, slip 7.4 mm, landing 13.4 mm); the profile's swing jumps to it and the stance
    foot tips (the measured ZMP 268 mm out of the sole, slip 43 mm)."""
    from vhwalkgen.sim.plant import Impulse

    scenario = load_scenario("flat").replace(
        robot="talos", plant="mujoco", duration=3.2, disturbances=(Impulse(2.4, (0.2, 0.0, 0.0)),)
    )
    scenario = _ik(scenario.replace(physics=dataclasses.replace(scenario.physics, swing=swing)))
    result = simulate(scenario)
    checks = result.summary["physics"]["checks"]
    assert result.summary["outcome"] == "completed"
    if swing == "profile":
        assert checks["measured_zmp_excursion_max_m"]["value"] > 0.05
        return
    assert checks["measured_zmp_excursion_max_m"]["holds"]
    assert checks["slip_max_m"]["value"] < 0.01
    assert checks["landing_error_max_m"]["value"] < 0.02


def test_unmodelled_payload_keeps_the_stance_foot_flat():
    """+5 kg on the torso that the controller does not know about, the first two steps.

    Measured: the landings within 12.3 mm of the plan, slip 5.0 mm, the measured ZMP inside the
    sole. (With the profile's swing, over the 6 s the stance foot tipped by 174 mm.)
    """
    scenario = load_scenario("flat").replace(robot="talos", plant="mujoco", duration=3.2)
    scenario = _ik(scenario.replace(physics=dataclasses.replace(scenario.physics, payload=5.0)))
    result = simulate(scenario)
    checks = result.summary["physics"]["checks"]
    assert result.summary["outcome"] == "completed"
    assert checks["measured_zmp_excursion_max_m"]["holds"]
    assert checks["landing_error_max_m"]["value"] < 0.02
    assert checks["slip_max_m"]["value"] < 0.008
    assert checks["pelvis_min_m"]["value"] > 0.9


def test_latched_support_keeps_a_landing_foot_where_it_touched_down(walk):
    """Held where it is measured, a landed foot that carries no load yet follows its own drift
    (it slid back 1.2 cm: the landing 20.7 mm off); latched where it touched down (the default),
    it stays (13.4 mm, most of it the touchdown's own offset)."""
    latched = walk.summary["physics"]["checks"]["landing_error_max_m"]["value"]
    settings = dataclasses.replace(walk.scenario.physics, support_target="measured")
    scenario = walk.scenario.replace(physics=settings)
    measured = simulate(scenario).summary["physics"]["checks"]["landing_error_max_m"]["value"]
    assert walk.scenario.physics.support_target == "latched"
    assert walk.scenario.physics.controller == "ik"
    assert latched < 0.016 and measured > 0.019
