"""Plans a real humanoid can walk (issue #14): Talos from example-robot-data.

Every whole-body property is computed here from ``joints.csv`` with Pinocchio (forward
kinematics, finite differences, inverse dynamics), not from the plan or the package's own
metrics. Short runs (3 s: standing, the first step and most of the second) of paper-sim1, flat
and stairs; paper-sim2 with a robot is paper-sim1 (the robot's sole replaces both ZMP boxes),
which a test checks instead of walking it again.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from scipy.spatial import ConvexHull

pin = pytest.importorskip("pinocchio")
pytest.importorskip("example_robot_data")

from vhwalkgen.errors import ConfigError  # noqa: E402
from vhwalkgen.robot import load_robot  # noqa: E402
from vhwalkgen.robot.scenario import with_robot  # noqa: E402
from vhwalkgen.run_folder import write_run  # noqa: E402
from vhwalkgen.scenario import load_scenario, scenario_from_dict  # noqa: E402
from vhwalkgen.sim.log import TrajectoryLog  # noqa: E402
from vhwalkgen.sim.run import simulate  # noqa: E402

SCENARIOS = ("paper-sim1", "flat", "stairs")
DURATION = 3.0
TICK = 0.005
#: The issue's bound on the multibody ZMP's distance out of the support polygon [m].
ZMP_EXCURSION = 0.005
#: The friction coefficient the soles' forces are checked against (docs/robot.md).
MU = 0.5


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="module")
def runs(tmp_path_factory, talos):
    out = {}
    for name in SCENARIOS:
        scenario = load_scenario(name).replace(duration=DURATION, robot="talos")
        result = simulate(scenario)
        folder = tmp_path_factory.mktemp(name)
        write_run(result, folder, plot=False)
        with open(folder / "joints.csv", newline="") as handle:
            rows = list(csv.reader(handle))
        log = TrajectoryLog.read_csv(folder / "trajectory.csv")
        summary = json.loads((folder / "summary.json").read_text())
        q = np.array(rows[1:], dtype=float)
        out[name] = {
            "header": rows[0],
            "t": q[:, 0],
            "q": q[:, 1:],
            "log": log,
            "summary": summary,
            "result": result,
        }
    return out


def kinematics(talos, q):
    """COM ``(T, 3)`` and sole poses ``(T, 2, 4, 4)`` by forward kinematics."""
    m = talos.model
    d = m.createData()
    com = np.zeros((len(q), 3))
    soles = np.zeros((len(q), 2, 4, 4))
    for i, qi in enumerate(q):
        com[i] = pin.centerOfMass(m, d, qi)
        pin.framesForwardKinematics(m, d, qi)
        for k, frame in enumerate(("left_sole_link", "right_sole_link")):
            soles[i, k] = d.oMf[m.getFrameId(frame)].homogeneous
    return com, soles


@pytest.fixture(scope="module")
def fk(runs, talos):
    return {name: kinematics(talos, run["q"]) for name, run in runs.items()}


def contact(log):
    support = np.asarray(log["support"]).astype(str)
    return np.column_stack([(support == s) | (support == "double") for s in ("left", "right")])


def test_description_matches_robot_notes(talos):
    d = talos.description
    assert d.mass == pytest.approx(90.3, abs=0.05)
    length, width = d.sole_size
    assert length == pytest.approx(0.204, abs=1e-3) and width == pytest.approx(0.124, abs=1e-3)
    assert d.sole_centre[0] == pytest.approx(-0.006, abs=1e-3)  # about 6 mm behind the frame
    assert d.sole_frames == ("left_sole_link", "right_sole_link")
    assert d.root_frame == "base_link"
    assert d.standing_com_height == pytest.approx(0.931, abs=1e-3)
    assert d.nominal_com_height == pytest.approx(0.931 - d.knee_bend, abs=1e-3)
    assert d.model == "example-robot-data 5.0.0"
    assert d.leg_reach[1] == pytest.approx(0.812, abs=2e-3)
    assert d.hip_positions[0][1] == pytest.approx(0.085) and d.hip_positions[1][1] == pytest.approx(-0.085)
    assert d.joints.names[0] == "leg_left_1_joint" and len(d.joints.names) == talos.model.nv - 6


def test_g1_preset_loads():
    g1 = load_robot("g1").description
    assert g1.root_frame == "pelvis" and 30 < g1.mass < 40
    length, width = g1.sole_size
    assert 0.1 < length < 0.25 and 0.03 < width < 0.12
    assert 0.55 < g1.nominal_com_height < 0.75


def test_g1_walks_flat_with_its_own_step_width():
    """The G1's 0.06 m sole cannot carry the ZMP across the scenarios' 0.2 m step width; its own
    0.13 m replaces it, and the point-mass plan keeps the ZMP in the sole at every tick."""
    g1 = load_robot("g1").description
    scenario = load_scenario("flat").replace(duration=3.0)
    applied = with_robot(scenario, g1)
    assert scenario.walk.step_width == 0.2 and g1.step_width == 0.13
    assert applied.walk.step_width == 0.13  # (and Talos keeps the scenario's)
    assert with_robot(scenario, load_robot("talos").description).walk.step_width == 0.2
    result = simulate(scenario.replace(robot="g1"))
    log = result.log
    assert result.summary["outcome"] == "completed"
    assert result.summary["scenario"]["walk"]["step_width"] == 0.13  # the scenario as run
    assert set(np.asarray(log["status"]).astype(str)) <= {"converged", "iteration_limit"}
    # The ZMP of the logged COM state (eq. 2) inside the sole box around the support centre in
    # single support; in double support inside the soles' hull (the summary's excursion).
    g = 9.81
    single = np.asarray(log["support"]).astype(str) != "double"
    for axis in "xy":
        zmp = log[f"com_{axis}"] - (log["com_z"] - log["support_z"]) * log[f"com_a{axis}"] / (
            log["com_az"] + g
        )
        offset = (zmp - log[f"support_{axis}"])[single]
        low, high = g1.sole_box["xy".index(axis)]  # (flat and straight: the box's frame is the world's)
        assert offset.min() >= low - 1e-3 and offset.max() <= high + 1e-3
    assert result.summary["zmp_excursion"]["worst_m"] <= 1e-3
    lateral = np.abs(log["left_y"] - log["right_y"])
    assert np.median(lateral) == pytest.approx(0.13, abs=1e-3)
    # The whole body follows: from a start with bent knees the IK does not pitch the pelvis over
    # straight legs (the G1's reference has them straight), checked here by forward kinematics.
    body = result.wholebody
    model, data = body.robot.model, body.robot.model.createData()
    worst_com, worst_pitch = 0.0, 0.0
    for i in range(0, len(body.t), 10):
        q = body.q[i]
        com = pin.centerOfMass(model, data, q)
        worst_com = max(
            worst_com, float(np.abs(com - [log["com_x"][i], log["com_y"][i], log["com_z"][i]]).max())
        )
        rotation = pin.XYZQUATToSE3(q[:7]).rotation
        worst_pitch = max(worst_pitch, float(np.arccos(np.clip(rotation[2, 2], -1.0, 1.0))))
    assert worst_com < 5e-3
    assert worst_pitch < 0.1  # the pelvis upright (was 0.77 rad)


def test_unknown_robot_and_bad_robot_file(tmp_path):
    with pytest.raises(ConfigError):
        load_robot("asimo")
    bad = tmp_path / "bot.toml"
    bad.write_text('urdf = "bot.urdf"\n')
    with pytest.raises(ConfigError):
        load_robot(str(bad))


def test_user_robot_file_gives_the_preset_numbers(tmp_path, talos):
    """A user's TOML naming the preset's own URDF (from the wheel) reads the same numbers."""
    from pathlib import Path

    import example_robot_data

    urdf = Path(
        example_robot_data.load("talos").urdf
    )  # share/example-robot-data/robots/talos_data/robots/x.urdf
    robot_file = tmp_path / "mytalos.toml"
    robot_file.write_text(
        f'urdf = "{urdf}"\nsole_frames = ["left_sole_link", "right_sole_link"]\n'
        'knee_joints = ["leg_left_4_joint", "leg_right_4_joint"]\nknee_bend = 0.08\n'
        f'package_dirs = ["{urdf.parents[4]}"]\n'
    )
    mine = load_robot(str(robot_file)).description
    assert mine.mass == pytest.approx(talos.description.mass)
    assert mine.sole_size == pytest.approx(talos.description.sole_size, abs=1e-6)
    assert mine.standing_com_height == pytest.approx(0.931, abs=0.01)  # (its own reference: zeros)


def test_robot_scenario_uses_the_sole_height_and_mass(talos):
    plain = load_scenario("flat")
    assert plain.robot is None and plain.to_dict()["robot"] is None
    robot = scenario_from_dict({**plain.to_dict(), "robot": "talos"})
    assert robot.robot == "talos"
    applied = with_robot(robot, talos.description)
    (x0, x1), (y0, y1) = talos.description.sole_box
    assert applied.generator.bounds.zmp_x == (x0, x1) and applied.generator.bounds.zmp_y == (y0, y1)
    assert applied.com_height == talos.description.nominal_com_height
    assert plain.generator.bounds.zmp_x == (-0.1, 0.1)  # the point mass keeps its box


@pytest.mark.parametrize("name", SCENARIOS)
def test_joints_csv_and_summary(runs, talos, name):
    run = runs[name]
    names = [talos.model.names[j] for j in range(2, talos.model.njoints)]
    assert run["header"] == [
        "t",
        "base_x",
        "base_y",
        "base_z",
        "base_qx",
        "base_qy",
        "base_qz",
        "base_qw",
        *names,
    ]
    assert len(run["t"]) == run["log"].size == int(DURATION / 0.005)
    np.testing.assert_allclose(np.linalg.norm(run["q"][:, 3:7], axis=1), 1.0, atol=1e-9)
    robot = run["summary"]["robot"]
    assert robot["name"] == "talos" and robot["model"] == "example-robot-data 5.0.0"
    assert robot["wholebody"]["ik_time_ms"]["mean"] > 0
    assert run["summary"]["outcome"] == "completed"


@pytest.mark.parametrize("name", SCENARIOS)
def test_com_by_forward_kinematics_is_the_plan(runs, fk, name):
    log = runs[name]["log"]
    planned = np.column_stack([log["com_x"], log["com_y"], log["com_z"]])
    error = np.linalg.norm(fk[name][0] - planned, axis=1).max()
    assert error < 0.005, error


@pytest.mark.parametrize("name", SCENARIOS)
def test_supporting_soles_stay_and_sit_on_the_terrain(runs, fk, name):
    log, soles = runs[name]["log"], fk[name][1]
    terrain = runs[name]["result"].scenario.generator.terrain
    on = contact(log)
    for k in range(2):
        p = soles[:, k, :3, 3]
        gap = p[on[:, k], 2] - terrain.height(p[on[:, k], 0], p[on[:, k], 1])
        assert np.abs(gap).max() < 0.002
        start = 0
        for i in range(len(p)):
            if on[i, k] and (i == 0 or not on[i - 1, k]):
                start = i
            if on[i, k]:
                assert np.linalg.norm(p[i] - p[start]) < 0.001, (name, k, i)


@pytest.mark.parametrize("name", SCENARIOS)
def test_no_sole_corner_below_the_terrain(runs, fk, talos, name):
    terrain = runs[name]["result"].scenario.generator.terrain
    corners = np.array([[x, y, 0.0, 1.0] for x, y in talos.description.sole_polygon])  # (4, 4)
    world = np.einsum("tkab,cb->tkca", fk[name][1], corners)[..., :3]
    depth = terrain.height(world[..., 0], world[..., 1]) - world[..., 2]
    assert depth.max() < 0.002, depth.max()


@pytest.mark.parametrize("name", SCENARIOS)
def test_joint_positions_and_velocities_within_limits(runs, talos, name):
    m, q = talos.model, runs[name]["q"]
    assert np.all(q[:, 7:] >= m.lowerPositionLimit[7:]) and np.all(q[:, 7:] <= m.upperPositionLimit[7:])
    v = np.array([pin.difference(m, a, b) for a, b in zip(q[:-1], q[1:], strict=True)]) / 0.005
    ratio = (np.abs(v[:, 6:]) / m.velocityLimit[6:]).max(axis=1)  # (T - 1,) tick to tick
    assert ratio.max() <= 1.0, ratio.max()


@pytest.mark.parametrize("name", SCENARIOS)
def test_swing_sole_starts_and_stops_at_rest(runs, fk, name):
    log, soles = runs[name]["log"], fk[name][1]
    on, dt = contact(log), 0.005
    swings = 0
    for k in range(2):
        p = soles[:, k, :3, 3]
        v = np.diff(p, axis=0) / dt
        a = np.diff(p, 2, axis=0) / dt**2
        peak = np.abs(v).max()
        for i in range(1, len(p) - 2):
            lift = on[i - 1, k] and not on[i, k]
            touch = not on[i - 1, k] and on[i, k]
            if lift or touch:
                swings += 1
                # the last tick in contact and the first in the air (or vice versa)
                assert np.abs(v[i - 1]).max() < 0.01 * max(peak, 1.0), (name, k, i, v[i - 1])
                assert np.abs(a[i - 1]).max() < 0.5, (name, k, i, a[i - 1])
    assert swings >= 3  # two lift-offs and a touchdown at least


def test_paper_sim2_with_a_robot_is_paper_sim1(talos):
    """With a robot both ZMP boxes become the sole: the two scenarios plan the same walk."""
    one, two = (with_robot(load_scenario(n), talos.description) for n in ("paper-sim1", "paper-sim2"))
    assert one.generator == two.generator and one.com_height == two.com_height
    same = {"name": "", "description": ""}
    assert one.to_dict() | same == two.to_dict() | same


@pytest.fixture(scope="module")
def dynamics(runs, talos):
    """Per scenario: the free-flyer RNEA of ``joints.csv`` by central differences (ticks 1..T-2)."""
    m = talos.model
    d = m.createData()
    out = {}
    for name, run in runs.items():
        q = run["q"]
        step = np.array([pin.difference(m, a, b) for a, b in zip(q[:-1], q[1:], strict=True)]) / TICK
        v = 0.5 * (step[:-1] + step[1:])
        a = (step[1:] - step[:-1]) / TICK
        rows = np.arange(1, len(q) - 1)
        tau = np.array([pin.rnea(m, d, q[i], v[k], a[k]) for k, i in enumerate(rows)])  # (T-2, nv)
        out[name] = {"rows": rows, "v": v, "a": a, "tau": tau}
    return out


def outside(point, vertices):
    """Euclidean distance of ``point`` (2,) out of the convex hull of ``vertices`` (P, 2)."""
    hull = ConvexHull(vertices)
    if np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= 0.0):
        return 0.0
    best = np.inf
    for i, j in hull.simplices:
        a, b = vertices[i], vertices[j]
        s = np.clip((point - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(point - a - s * (b - a))))
    return best


@pytest.mark.parametrize("name", SCENARIOS)
def test_multibody_zmp_inside_the_support_polygon(runs, fk, dynamics, talos, name):
    """The ZMP of the RNEA's base wrench (the total contact wrench) stays on the real support."""
    run, dyn = runs[name], dynamics[name]
    log, soles = run["log"], fk[name][1]
    on = contact(log)
    height = np.asarray(log["support_z"])
    corners = np.array([[x, y, 0.0, 1.0] for x, y in talos.description.sole_polygon])  # (4, 4)
    worst = 0.0
    for k, i in enumerate(dyn["rows"]):
        base = pin.XYZQUATToSE3(run["q"][i, :7])
        f = base.rotation @ dyn["tau"][k, :3]
        n = base.rotation @ dyn["tau"][k, 3:6] + np.cross(base.translation, f)
        assert f[2] > 0.5 * talos.description.mass * 9.81, (name, i, f)  # pushes, never pulls
        zmp = np.array([height[i] * f[0] - n[1], n[0] + height[i] * f[1]]) / f[2]
        feet = [soles[i, s] @ corners.T for s in range(2) if on[i, s]]  # (4, 4) each
        worst = max(worst, outside(zmp, np.hstack(feet)[:2].T))
    assert worst < ZMP_EXCURSION, (name, worst)
    summary = run["summary"]["robot"]["wholebody"]["multibody_zmp_excursion"]
    assert summary["worst_m"] == pytest.approx(worst, abs=1e-4)


@pytest.mark.parametrize("name", SCENARIOS)
def test_torques_and_friction_in_single_support(runs, dynamics, talos, name):
    """One sole supports: its wrench is what the base rows need; torques within the URDF's limits."""
    m = talos.model
    d = m.createData()
    run, dyn = runs[name], dynamics[name]
    on = contact(run["log"])
    body = run["result"].wholebody
    effort = m.effortLimit[6:]
    checked = 0
    worst_friction = worst_torque = 0.0
    for k, i in enumerate(dyn["rows"]):
        if on[i].sum() != 1:
            continue
        side = int(np.flatnonzero(on[i])[0])
        frame = m.getFrameId(talos.description.sole_frames[side])
        J = pin.computeFrameJacobian(m, d, run["q"][i], frame, pin.LOCAL)  # (6, nv)
        wrench = np.linalg.solve(J[:, :6].T, dyn["tau"][k, :6])  # in the sole frame
        tau = dyn["tau"][k, 6:] - J[:, 6:].T @ wrench
        # the same wrench, as an external force on the sole's joint, cancels the base wrench
        fext = [pin.Force.Zero() for _ in range(m.njoints)]
        fext[m.frames[frame].parentJoint] = m.frames[frame].placement.act(pin.Force(wrench))
        full = pin.rnea(m, d, run["q"][i], dyn["v"][k], dyn["a"][k], fext)
        np.testing.assert_allclose(full[:6], 0.0, atol=1e-6 * talos.description.mass * 9.81)
        np.testing.assert_allclose(full[6:], tau, atol=1e-6 * effort.max())
        np.testing.assert_allclose(body.torques[i], tau, rtol=1e-6, atol=1e-6)
        assert wrench[2] > 0.0
        worst_friction = max(worst_friction, float(np.linalg.norm(wrench[:2]) / wrench[2]))
        worst_torque = max(worst_torque, float((np.abs(tau) / effort).max()))
        checked += 1
    assert checked > 100
    assert worst_torque < 1.0, (name, worst_torque)
    assert worst_friction < MU, (name, worst_friction)
    wholebody = run["summary"]["robot"]["wholebody"]
    assert wholebody["friction"]["mu"] == MU and wholebody["friction"]["ratio_max"] < MU
    assert wholebody["joint_torque_ratio_max"] < 1.0
    assert wholebody["ik_time_ms"]["median"] > 0.0


def test_ik_settings_name_the_bad_field():
    from vhwalkgen.wholebody.ik import IKSettings

    with pytest.raises(ConfigError, match="ik.limit_zone"):
        IKSettings(limit_zone=0.0)
    with pytest.raises(ConfigError, match="ik.limit_gain"):
        IKSettings(limit_gain=-1.0)


@pytest.mark.parametrize("name", SCENARIOS)
def test_ik_time_beside_the_tick(runs, name):
    timing = runs[name]["summary"]["timing"]
    assert timing["ik"]["median_ms"] > 0 and timing["ik"]["max_ms"] >= timing["ik"]["median_ms"]
    assert set(timing["ik"]) == set(timing["tick"])


@pytest.mark.parametrize("name", SCENARIOS)
def test_supporting_soles_lie_on_the_terrain(runs, fk, name):
    """A supporting sole's normal is the terrain's (by central differences of its height)."""
    log, soles = runs[name]["log"], fk[name][1]
    terrain = runs[name]["result"].scenario.generator.terrain
    on = contact(log)
    h = 1e-4
    worst = 0.0
    for k in range(2):
        p = soles[on[:, k], k, :3, 3]
        dx = (terrain.height(p[:, 0] + h, p[:, 1]) - terrain.height(p[:, 0] - h, p[:, 1])) / (2 * h)
        dy = (terrain.height(p[:, 0], p[:, 1] + h) - terrain.height(p[:, 0], p[:, 1] - h)) / (2 * h)
        normal = np.column_stack([-dx, -dy, np.ones_like(dx)])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        z = soles[on[:, k], k, :3, 2]  # the sole frames' z axes
        worst = max(worst, float(np.arccos(np.clip(np.einsum("ij,ij->i", z, normal), -1, 1)).max()))
    assert worst < 1e-3, (name, worst)
    # a swinging sole may turn from its target orientation mid-swing (docs/robot.md), within bounds
    assert runs[name]["summary"]["robot"]["wholebody"]["swing_sole_orientation_error_max_rad"] < 0.3


def test_friction_ratio_of_unloaded_and_pulled_soles():
    from vhwalkgen.wholebody.dynamics import friction_ratio

    wrenches = np.zeros((1, 2, 6))
    wrenches[0, 0, :3] = [30.0, 40.0, 100.0]  # 50 N sideways on 100 N
    np.testing.assert_allclose(friction_ratio(wrenches), [[0.5, 0.0]])  # the other sole: no load
    wrenches[0, 1, :3] = [1.0, 0.0, -5.0]  # pulled
    assert friction_ratio(wrenches)[0, 1] == np.inf


def test_limit_barrier_rows_are_its_derivative(talos):
    """The barrier's row is minus the derivative of its residual (central differences)."""
    from vhwalkgen.wholebody.ik import WholeBodyIK

    ik = WholeBodyIK(talos)
    zone, gain = ik.settings.limit_zone, ik.settings.limit_gain
    m = talos.model
    q = talos.reference.copy()
    right = sorted(m.idx_qs[j] for j in talos.leg_joints[1])
    knee, ankle = right[3], right[4]
    q[knee] = m.lowerPositionLimit[knee] + 0.1  # 0.1 rad from its lower limit
    q[ankle] = m.upperPositionLimit[ankle] - 0.25  # 0.25 rad from its upper limit

    def residuals(x):
        out = []
        for i in (knee, ankle):
            d = min(x[i] - m.lowerPositionLimit[i], m.upperPositionLimit[i] - x[i])
            if d < zone:
                out.append(gain * (zone - d) ** 2 / zone)
        return np.array(out)

    rows, errors = ik._limit_barrier(q, (True, False))
    assert rows.shape == (2, m.nv)
    np.testing.assert_allclose(errors, residuals(q), rtol=1e-12)
    h = 1e-6
    for i in (knee, ankle):
        plus, minus = q.copy(), q.copy()
        plus[i] += h
        minus[i] -= h
        derivative = (residuals(plus) - residuals(minus)) / (2 * h)
        np.testing.assert_allclose(-rows[:, i - 1], derivative, atol=1e-6)  # (v index = q index - 1)
    assert ik._limit_barrier(q, (True, True))[0].shape == (0, m.nv)  # no swing, no rows
