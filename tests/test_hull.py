"""The double-support ZMP region as the convex hull of both soles (issue #14, ``Bounds.double_support``).

Geometry of the rows against SciPy's hull, their Jacobian against central differences, the IPOPT
peer with the rows written symbolically on a Talos double-support horizon, the point-mass
default unchanged, and Talos closed loops whose ZMP stays in the soles.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from cases import make_case
from vhwalkgen import WalkingGenerator
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.support import Support
from vhwalkgen.model.zmp import clamp_next_zmp_polygon, project_on_polygon
from vhwalkgen.mpc import kernels as kernels_module
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.hull import HULL_ROWS, sole_corners, support_rows
from vhwalkgen.sqp.settings import SQPSettings

STEP = np.finfo(float).eps ** (1.0 / 3.0)
TALOS_BOX = ((-0.108, 0.097), (-0.062, 0.062))  # [m] Talos's sole in its sole frame


def _hull(bounds: Bounds, region: str = "hull") -> Bounds:
    return dataclasses.replace(bounds, double_support=region)


def _corners(feet, yaw, box, support: Support) -> np.ndarray:
    """The supporting soles' corners, computed here (not by the package's sole_corners)."""
    out = []
    for side in range(2):
        if not support.contact[side]:
            continue
        c, s = np.cos(yaw[side]), np.sin(yaw[side])
        for x in box[0]:
            for y in box[1]:
                out.append(feet[side] + np.array([c * x - s * y, s * x + c * y]))
    return np.array(out)


def _row_values(rows: np.ndarray, feet: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(P, R)`` n^T (p - centre_r) - h of each row that is on at each point (-inf where off)."""
    nx, ny, wl, wr, h, on = rows
    centre = wl[:, None] * feet[0] + wr[:, None] * feet[1]  # (R, 2)
    v = nx * (points[:, None, 0] - centre[:, 0]) + ny * (points[:, None, 1] - centre[:, 1]) - h
    return np.where(on != 0.0, v, -np.inf)


# ------------------------------------------------------------------------------------ settings
def test_double_support_setting_is_checked_and_defaults_to_the_box() -> None:
    with pytest.raises(ConfigError) as error:
        Bounds(double_support="convex")
    message = str(error.value)
    assert (
        "double_support" in message and "'convex'" in message and '"hull", "hull-preview", "box"' in message
    )
    assert not Bounds().hull and not Bounds(double_support="box").hull and Bounds(double_support="hull").hull
    assert (
        Bounds(double_support="hull-preview").hull_preview and not Bounds(double_support="hull").hull_preview
    )
    assert Bounds().double_support is None  # without a robot: the box (the paper's region)


def test_a_robot_sets_the_hull_unless_the_scenario_chose() -> None:
    pytest.importorskip("pinocchio")
    pytest.importorskip("example_robot_data")
    from vhwalkgen.robot import load_robot
    from vhwalkgen.robot.scenario import with_robot
    from vhwalkgen.scenario import load_scenario

    robot = load_robot("talos").description
    base = load_scenario("paper-sim1")
    assert with_robot(base, robot).generator.bounds.double_support == "hull"
    boxed = base.replace(bounds=_hull(base.generator.bounds, "box"))
    assert with_robot(boxed, robot).generator.bounds.double_support == "box"


# ------------------------------------------------------------------------------------ geometry
@pytest.mark.parametrize("seed", range(4))
def test_rows_are_the_convex_hull_of_the_two_soles(seed) -> None:
    """For random placements and yaws the rows' feasible set is SciPy's hull of the 8 corners."""
    rng = np.random.default_rng(seed)
    for trial in range(60):
        box = TALOS_BOX if trial % 2 else ((-0.1, 0.12), (-0.05, 0.07))
        feet = rng.uniform(-0.35, 0.35, (2, 2)) + rng.uniform(-5.0, 5.0, 2)
        yaw = rng.uniform(-np.pi, np.pi, 2)
        if trial % 3 == 0:  # equal yaws: the bridging edges are parallel to the feet's offset
            yaw[1] = yaw[0]
        if trial % 5 == 0:  # side by side: two sole edges on one line
            feet[1, 0], yaw[:] = feet[0, 0], 0.0
        for support in Support:
            rows = support_rows(support, feet, yaw, box)
            corners = _corners(feet, yaw, box, support)
            hull = ConvexHull(corners)
            on = rows[5] != 0.0
            assert on.sum() == len(hull.vertices) <= HULL_ROWS  # one row per edge of the hull
            np.testing.assert_allclose(np.hypot(rows[0], rows[1])[on], 1.0, rtol=1e-12)
            np.testing.assert_allclose(rows[2] + rows[3], on.astype(float), atol=0.0)
            low, high = corners.min(axis=0) - 0.05, corners.max(axis=0) + 0.05
            points = rng.uniform(low, high, (3000, 2))
            ours = _row_values(rows, feet, points).max(axis=1)
            reference = (points @ hull.equations[:, :2].T + hull.equations[:, 2]).max(axis=1)
            clear = np.abs(reference) > 1e-9  # (points on the boundary, to rounding, left out)
            np.testing.assert_array_equal(ours[clear] <= 0.0, reference[clear] <= 0.0)
            # Every corner of the hull is on the boundary of the rows' set.
            vertices = corners[hull.vertices]
            assert np.abs(_row_values(rows, feet, vertices).max(axis=1)).max() < 1e-12


def test_edges_owned_by_a_foot_or_bridging_with_equal_yaws() -> None:
    """Feet apart fore and aft, equal yaw: 4 owned sole edges, 2 bridges along the feet's offset."""
    feet, yaw = np.array([[0.3, 0.1], [0.0, -0.1]]), np.array([0.2, 0.2])
    rows = support_rows(Support.DOUBLE, feet, yaw, TALOS_BOX)
    on = rows[5] != 0.0
    bridging = on & (rows[2] == 0.5)
    assert on.sum() == 6 and bridging.sum() == 2
    offset = feet[0] - feet[1]
    np.testing.assert_allclose(rows[0, bridging] * offset[0] + rows[1, bridging] * offset[1], 0.0, atol=1e-12)
    owned = on & ~bridging
    assert set(rows[2, owned]) == {0.0, 1.0} and (rows[2, owned] == 1.0).sum() == 2


def test_sole_corners_are_the_sole_turned() -> None:
    corners = sole_corners(np.array([1.0, 2.0]), np.pi / 2, TALOS_BOX)
    np.testing.assert_allclose(corners[0], [1.0 + 0.062, 2.0 - 0.108], atol=1e-15)


# ------------------------------------------------------------------------------------ Jacobian
JACOBIAN_CASES = [
    make_case(41, steps=16, phases=4, terrain="flat", zmp=0.1, start="single"),
    make_case(42, steps=12, phases=5, terrain="sine", zmp=0.1, start="double"),
]


@pytest.mark.parametrize("case", JACOBIAN_CASES, ids=[c.name for c in JACOBIAN_CASES])
@pytest.mark.parametrize("seed", (1, 2))
@pytest.mark.parametrize("region", ("hull", "hull-preview"))
def test_jacobian_rows_in_A_and_M_match_finite_differences(case, seed, region) -> None:
    config = dataclasses.replace(
        case.config, backend="daqp", bounds=_hull(case.config.bounds, region), zmp_sample_times=(0.005,)
    )
    generator = WalkingGenerator(config)
    cons = generator.constraints
    assert cons.M is not None and cons.factor is not None
    rng = np.random.default_rng(seed)
    h = dataclasses.replace(case.horizon, sample_phase=np.array([0]))
    if seed == 2:  # turned feet: the soles' hull with different yaws
        h = dataclasses.replace(h, foot_yaw=rng.uniform(-0.5, 0.5, (h.phases, 2)))
    cons.set_tick(h)
    block = cons.blocks["zmp"]
    assert block.stop - block.start == HULL_ROWS * (config.steps + 1)
    rows = cons.zmp_region
    assert rows is not None
    on = rows[5].ravel() != 0.0
    bridging = (rows[2] * rows[3]).ravel() > 0.0
    assert on.any() and not on.all()
    assert bridging.any() or (region == "hull" and h.support[0] is not Support.DOUBLE)
    phase_of = np.concatenate([h.preview_phase, h.sample_phase])
    later_double = np.array([s is Support.DOUBLE for s in h.support])[phase_of] & (phase_of > 0)
    assert later_double.any()
    # A later double support's rows: the hull on free feet (preview: 6 edges), else the moving box (4).
    count = (rows[5][:, later_double] != 0.0).sum(axis=0)
    assert np.all(count > 4) if region == "hull-preview" else np.all(count == 4)
    chi = generator.initial_guess(h) + rng.normal(0.0, 0.05, generator.layout.size)
    chi[: 3 * config.steps] = rng.normal(0.0, 2.0, 3 * config.steps)
    cons.evaluate(chi)
    cons.linearize()
    A, M, upper = cons.A[block.rows].copy(), cons.M[block.rows], cons.upper[block.rows]
    size = block.stop - block.start

    def values(x):
        return cons.nonlinear_values(x)[:size]

    fd = np.zeros_like(A)
    for i in range(len(chi)):
        step = STEP * max(1.0, abs(chi[i]))
        e = np.zeros_like(chi)
        e[i] = step
        fd[:, i] = (values(chi + e) - values(chi - e)) / (2 * step)
    scale = 1.0 + np.abs(fd).max()
    np.testing.assert_allclose(A[on], fd[on], atol=1e-7 * scale)
    assert not A[~on].any() and not M[~on].any() and np.all(np.isposinf(upper[~on]))
    dense = A @ cons.factor.dense_inverse()
    np.testing.assert_allclose(M, dense, atol=1e-10 * (1.0 + np.abs(dense).max()))
    g = values(chi)
    np.testing.assert_allclose((A @ chi - upper)[on], g[on], atol=1e-9)
    # The excursion the SQP reads is g / b per row.
    b = np.maximum(cons.acceleration[2] + config.gravity, 1e-12)
    worst = max(0.0, float((g.reshape(HULL_ROWS, -1) / b)[rows[5] != 0.0].max()))
    assert cons.violations()["zmp"] == pytest.approx(worst, rel=1e-12, abs=1e-15)
    # Re-linearised at the same iterate: the same rows (no stale foot entries).
    cons.evaluate(chi)
    cons.linearize()
    np.testing.assert_array_equal(cons.A[block.rows], A)
    kernels = kernels_module.load()
    for name in ("hull_evaluate", "hull_linearize", "hull_residuals"):
        assert len(getattr(kernels, name).signatures) == 1, name


@pytest.mark.parametrize("case", JACOBIAN_CASES, ids=[c.name for c in JACOBIAN_CASES])
def test_with_the_hull_later_double_supports_are_the_moving_box(case) -> None:
    """``"hull"``: the preview's later double supports keep the box around the moving centre (the
    same row values as the box generator's there); the current phase's samples are the hull's."""
    h = case.horizon
    chi = None
    values = {}
    for region in ("hull", "box"):
        generator = WalkingGenerator(
            dataclasses.replace(case.config, bounds=_hull(case.config.bounds, region))
        )
        cons = generator.constraints
        cons.set_tick(h)
        if chi is None:
            rng = np.random.default_rng(5)
            chi = generator.initial_guess(h) + rng.normal(0.0, 0.02, generator.layout.size)
        size = cons.blocks["zmp"].stop - cons.blocks["zmp"].start
        values[region] = cons.nonlinear_values(chi)[:size]
    S = h.steps
    hull = values["hull"].reshape(HULL_ROWS, S)
    box = values["box"].reshape(2, 2, S).reshape(4, S)  # x upper, x lower, y upper, y lower
    later = np.array([s is Support.DOUBLE for s in h.support])[h.preview_phase] & (h.preview_phase > 0)
    assert later.any()
    np.testing.assert_allclose(hull[:4, later], box[:, later], rtol=1e-12, atol=1e-12)
    assert not hull[4:, later].any()


def test_without_the_hull_the_rows_are_the_box_rows() -> None:
    """``double_support`` unset and ``"box"`` are the same generator: 4 rows per sample."""
    case = JACOBIAN_CASES[0]
    plans = [
        WalkingGenerator(dataclasses.replace(case.config, bounds=_hull(case.config.bounds, region))).solve(
            case.horizon
        )
        for region in (None, "box")
    ]
    np.testing.assert_array_equal(plans[0].decision, plans[1].decision)
    cons = WalkingGenerator(case.config).constraints
    assert cons.zmp_region is None and cons.blocks["zmp"].stop - cons.blocks["zmp"].start == 4 * 16


# ------------------------------------------------------------------------------------ clamp
def test_projection_on_the_hull_is_the_closest_point() -> None:
    rng = np.random.default_rng(3)
    for _ in range(40):
        feet, yaw = rng.uniform(-0.3, 0.3, (2, 2)), rng.uniform(-0.6, 0.6, 2)
        nx, ny, wl, wr, h, on = support_rows(Support.DOUBLE, feet, yaw, TALOS_BOX)
        on = on != 0.0
        normals = np.column_stack([nx, ny])[on]
        offsets = h[on] + normals[:, 0] * (wl[on] * feet[0, 0] + wr[on] * feet[1, 0])
        offsets += normals[:, 1] * (wl[on] * feet[0, 1] + wr[on] * feet[1, 1])
        hull = ConvexHull(_corners(feet, yaw, TALOS_BOX, Support.DOUBLE))
        inside = hull.points[hull.vertices]
        point = rng.uniform(-0.8, 0.8, 2)
        target = project_on_polygon(point, normals, offsets)
        assert np.all(normals @ target - offsets <= 1e-12)
        # No point of the hull (dense convex combinations of its corners) is closer.
        weights = rng.dirichlet(np.ones(len(inside)), 20000)
        samples = np.vstack([weights @ inside, inside])
        assert np.hypot(*(target - point)) <= np.hypot(*(samples - point).T).min() + 1e-12


def test_polygon_clamp_puts_the_next_zmp_in_the_hull() -> None:
    feet, yaw = np.array([[0.25, 0.1], [0.0, -0.1]]), np.zeros(2)
    nx, ny, wl, wr, h, on = support_rows(Support.DOUBLE, feet, yaw, TALOS_BOX)
    on = on != 0.0
    normals = np.column_stack([nx, ny])[on]
    centres = wl[on, None] * feet[0] + wr[on, None] * feet[1]
    offsets = h[on] + np.einsum("ij,ij->i", normals, centres)
    state = np.array([[0.1, 0.3, 2.0], [0.0, -0.4, 1.5], [0.9, 0.0, 0.0]])
    tau, g = 0.005, 9.81
    for jerk in (np.array([400.0, -300.0, 0.0]), np.array([-500.0, 800.0, 10.0]), np.zeros(3)):
        out = clamp_next_zmp_polygon(state, jerk, tau, 0.0, normals, offsets, g)
        assert out[2] == jerk[2]
        s = state.copy()
        pos = s[:, 0] + s[:, 1] * tau + s[:, 2] * tau**2 / 2 + out * tau**3 / 6
        acc = s[:, 2] + out * tau
        zmp = pos[:2] - pos[2] / (acc[2] + g) * acc[:2]
        assert np.all(normals @ zmp - offsets <= 1e-9)


# ------------------------------------------------------------------------------------ Talos
def _talos():
    pytest.importorskip("pinocchio")
    pytest.importorskip("example_robot_data")
    from vhwalkgen.robot import load_robot
    from vhwalkgen.robot.scenario import swing_profile, with_robot
    from vhwalkgen.scenario import load_scenario

    robot = load_robot("talos").description
    return robot, with_robot, swing_profile, load_scenario


@pytest.mark.parametrize("region", ("hull", "hull-preview"))
def test_ipopt_with_the_hull_rows_finds_our_converged_solution_on_a_talos_double_support(region) -> None:
    """CasADi + IPOPT, given the hull rows symbolically (exact Hessian), lands on our optimum.

    The horizon is the Talos walk's (paper-sim1) at 0.05 s, standing in double support, where the
    sliding box makes the problem far costlier than the hull: the hull rows shape the optimum.
    """
    pytest.importorskip("casadi")
    from vhwalkgen.benchmark.closed_loop import time_closed_loop
    from vhwalkgen.benchmark.peers import IpoptPeer
    from vhwalkgen.sim.loop import closed_loop

    robot, with_robot, swing_profile, load_scenario = _talos()
    scenario = with_robot(load_scenario("paper-sim1").replace(duration=0.2, robot="talos"), robot)
    recorded = time_closed_loop(scenario, record=True, ticks=11, swing=swing_profile(robot)).ticks[10]
    horizon = recorded.horizon
    assert horizon.support[0] is Support.DOUBLE
    config = closed_loop(scenario, swing_profile(robot))[0].generator.config
    converging = SQPSettings(
        max_iterations=300,
        step_tolerance=1e-10,
        violation_tolerance=1e-10,
        line_search=True,
        soft_constraints=False,
        max_backtracks=20,
    )
    assert config.bounds.double_support == "hull"
    config = dataclasses.replace(config, sqp=converging, bounds=_hull(config.bounds, region))
    generator = WalkingGenerator(config)
    ours = generator.solve(horizon, start=recorded.start)
    assert ours.status.ok and ours.max_violation <= 1e-9
    # The hull's room matters here: the box's optimum is costlier, and ours leaves the box.
    boxed = WalkingGenerator(dataclasses.replace(config, bounds=_hull(config.bounds, "box")))
    box_plan = boxed.solve(horizon, start=recorded.start)
    assert box_plan.objective > 1.5 * ours.objective
    boxed.constraints.set_tick(horizon)
    boxed.constraints.evaluate(ours.decision)
    assert boxed.constraints.violations()["zmp"] > 5e-3  # [m]
    peer = IpoptPeer(WalkingGenerator(config), tolerance=1e-10)
    result = peer.solve(horizon, generator.initial_guess(horizon))
    assert result.success, result.message
    assert result.max_violation < 1e-7
    assert abs(result.objective - ours.objective) <= 1e-6 * abs(ours.objective)
    assert np.max(np.abs(result.chi - ours.decision)[3 * horizon.steps :]) < 1e-4  # the same footholds


def _in_region(log, box) -> tuple[np.ndarray, np.ndarray]:
    """Per tick: the point-mass ZMP's distance [m] out of the supporting soles' hull, and beyond the
    logged (sliding) box, both computed here from the logged COM, feet and yaws (SciPy's hull)."""
    g = 9.81
    lever = (log["com_z"] - log["support_z"]) / (log["com_az"] + g)
    zmp = np.column_stack([log["com_x"] - lever * log["com_ax"], log["com_y"] - lever * log["com_ay"]])
    support = np.asarray(log["support"]).astype(str)
    out, beyond_box = np.zeros(log.size), np.zeros(log.size)
    for i in range(log.size):
        feet = np.array([[log[f"{s}_x"][i], log[f"{s}_y"][i]] for s in ("left", "right")])
        yaw = np.nan_to_num([log["left_yaw"][i], log["right_yaw"][i]])
        hull = ConvexHull(_corners(feet, yaw, box, Support(support[i])))
        out[i] = max(0.0, float((hull.equations[:, :2] @ zmp[i] + hull.equations[:, 2]).max()))
        c, s = np.cos(log["support_yaw"][i]), np.sin(log["support_yaw"][i])
        d = zmp[i] - np.array([log["support_x"][i], log["support_y"][i]])
        u = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        beyond_box[i] = max(0.0, u[0] - box[0][1], box[0][0] - u[0], u[1] - box[1][1], box[1][0] - u[1])
    return out, beyond_box


@pytest.fixture(scope="module", params=("paper-sim1", "flat"))
def talos_walk(request):
    robot, _, _, load_scenario = _talos()
    from vhwalkgen.sim.run import simulate

    scenario = load_scenario(request.param).replace(duration=3.0, robot="talos")
    return request.param, robot, simulate(scenario)


def test_talos_closed_loop_zmp_in_the_soles_and_using_the_hull(talos_walk) -> None:
    """The point-mass ZMP (eq. 2 from the logged COM) is inside the sole in single support and
    inside the soles' hull in double support, and in double support it uses room beyond the
    sliding box the hull replaced."""
    name, robot, result = talos_walk
    log = result.log
    assert result.scenario.generator.bounds.double_support == "hull"
    out, beyond_box = _in_region(log, robot.sole_box)
    double = np.asarray(log["support"]).astype(str) == "double"
    print(
        f"{name}: out of the soles' hull (DS) {1e3 * out[double].max():.3f} mm, out of the sole (SS) "
        f"{1e3 * out[~double].max():.3f} mm; DS beyond the sliding box: largest "
        f"{1e3 * beyond_box[double].max():.1f} mm, {int((beyond_box[double] > 1e-3).sum())} of "
        f"{int(double.sum())} DS ticks beyond 1 mm"
    )
    assert out.max() <= 1e-6  # [m]
    assert beyond_box[double].max() > 5e-3  # [m]: the hull's extra room is used
    assert result.summary["outcome"] == "completed"
    assert result.summary["zmp_excursion"]["worst_m"] <= 1e-6  # measured against the hull in DS
    metrics = result.summary["robot"]["wholebody"]["multibody_zmp_excursion"]
    print(f"{name}: multibody ZMP out of the support polygon {1e3 * metrics['worst_m']:.2f} mm")
    assert metrics["worst_m"] <= 1e-3


def test_the_setting_goes_through_a_problem_file() -> None:
    from vhwalkgen.io.problem_file import problem_from_dict, problem_to_dict

    case = JACOBIAN_CASES[0]
    config = dataclasses.replace(case.config, bounds=_hull(case.config.bounds))
    data = problem_to_dict(config, case.horizon)
    assert data["double_support"] == "hull"
    assert problem_from_dict(data).config.bounds.double_support == "hull"
    assert "double_support" not in problem_to_dict(case.config, case.horizon)  # (unset: not written)
