"""Converged SQP against an independent CasADi + IPOPT formulation of the same problem.

The reference is written from the problem data only (the horizon, the weights, bounds, gravity,
dt and the terrain's file form), following issue 2's "Meaning, exactly" paragraph and the
paper's eq. 2-3 / 25-30; nothing of vhwalkgen's matrices, layout or constraint code is reused:

* COM: exact triple integrator, jerk constant over each dt, states at steps 1..N;
* goal: sum over axes and steps of jerk/2 u_{j-1}^2 + velocity/2 v_j^2 + com/2 (p_j - ref_j)^2,
  plus foot/2 times the squared distance of every foot in every phase to its reference;
* ZMP (eq. 3, both bounds, x and y): x_min b <= (x - x_sup) b - (z - z_sup) x'' <= x_max b,
  with b = z'' + g, and b >= the contact margin;
* support centre: the supporting foot, or the mean of both feet in double support;
* a foot in contact in phase k keeps x, y in phase k + 1; both feet are committed in phase 0;
* every foot in every phase stands on the terrain (casadi ``sin`` for the sinusoid);
* left-minus-right foot distance limits in x and y in every phase.

IPOPT uses the exact Hessian of the Lagrangian (vhwalkgen's SQP uses only the goal's), and it
starts from a cold guess of its own, so agreement at 1e-6 is a real check of the optimum.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np
import pytest

from cases import Case, reference_cases, support_weights
from vhwalkgen import SolveStatus, WalkingGenerator

CONTACT = {"left": (True, False), "right": (False, True), "double": (True, True)}

IPOPT_OPTIONS = {
    "ipopt.tol": 1e-12,
    "ipopt.acceptable_tol": 1e-12,
    "ipopt.acceptable_constr_viol_tol": 1e-12,
    "ipopt.acceptable_dual_inf_tol": 1e-12,
    "ipopt.acceptable_compl_inf_tol": 1e-12,
    "ipopt.acceptable_iter": 1000,
    "ipopt.constr_viol_tol": 1e-12,
    "ipopt.dual_inf_tol": 1e-12,
    "ipopt.compl_inf_tol": 1e-12,
    "ipopt.mu_strategy": "adaptive",
    "ipopt.max_iter": 3000,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
}


def _height(terrain: dict, x: ca.SX, y: ca.SX) -> ca.SX:
    if terrain["kind"] == "flat":
        return terrain["height"] + 0 * x
    if terrain["kind"] == "sine":
        return terrain["amplitude"] * ca.sin(terrain["wavenumber"] * x) + terrain["offset"]
    raise ValueError(terrain["kind"])


def ipopt_reference(case: Case) -> dict:
    """Solve the case's QCQP with IPOPT; returns jerk (N, 3), feet (M, 2, 3), objective, status."""
    cfg, hz = case.config, case.horizon
    N, M, dt, grav = cfg.steps, cfg.phases, cfg.dt, cfg.gravity
    supports = case.supports
    pp = [int(k) for k in hz.preview_phase]
    state0 = np.asarray(hz.com_state, float)
    com_ref = np.asarray(hz.com_reference, float)
    foot_ref = np.asarray(hz.foot_reference, float)
    committed = np.asarray(hz.feet_committed, float)
    weights = cfg.weights
    bounds = cfg.bounds
    terrain = cfg.terrain.to_dict()

    z = ca.SX.sym("z", 3 * N + 6 * M)

    def jerk(axis: int, i: int) -> ca.SX:  # jerk of interval i (0-based) of axis
        return z[axis * N + i]

    def foot(k: int, side: int, axis: int) -> ca.SX:
        return z[3 * N + 6 * k + 3 * side + axis]

    # Exact triple integrator, axis by axis.
    pos, vel, acc = (
        [[None] * N for _ in range(3)],
        [[None] * N for _ in range(3)],
        [[None] * N for _ in range(3)],
    )
    for axis in range(3):
        p, v, a = (float(s) for s in state0[axis])
        for i in range(N):
            u = jerk(axis, i)
            p, v, a = p + v * dt + a * dt**2 / 2 + u * dt**3 / 6, v + a * dt + u * dt**2 / 2, a + u * dt
            pos[axis][i], vel[axis][i], acc[axis][i] = p, v, a

    objective = 0
    for axis in range(3):
        r, alpha, beta, gamma = (
            weights.jerk[axis],
            weights.velocity[axis],
            weights.com[axis],
            weights.foot[axis],
        )
        for i in range(N):
            objective += r / 2 * jerk(axis, i) ** 2 + alpha / 2 * vel[axis][i] ** 2
            objective += beta / 2 * (pos[axis][i] - com_ref[i, axis]) ** 2
        for k in range(M):
            for side in range(2):
                objective += gamma / 2 * (foot(k, side, axis) - foot_ref[k, side, axis]) ** 2

    g, lbg, ubg = [], [], []

    def add(expr: ca.SX, low: float, high: float) -> None:
        g.append(expr)
        lbg.append(low)
        ubg.append(high)

    zmp_bounds = (bounds.zmp_x, bounds.zmp_y)
    for i in range(N):
        wl, wr = support_weights(supports[pp[i]])
        centre = [wl * foot(pp[i], 0, a) + wr * foot(pp[i], 1, a) for a in range(3)]
        b = acc[2][i] + grav
        for axis in range(2):
            moment = (pos[axis][i] - centre[axis]) * b - (pos[2][i] - centre[2]) * acc[axis][i]
            low, high = zmp_bounds[axis]
            add(moment - high * b, -np.inf, 0.0)
            add(low * b - moment, -np.inf, 0.0)
        add(b, bounds.min_zdd_plus_g, np.inf)
    for side in range(2):
        for axis in range(2):
            add(foot(0, side, axis), committed[side, axis], committed[side, axis])
    for k in range(M - 1):
        for side in range(2):
            if CONTACT[supports[k]][side]:
                for axis in range(2):
                    add(foot(k + 1, side, axis) - foot(k, side, axis), 0.0, 0.0)
    for k in range(M):
        for side in range(2):
            add(foot(k, side, 2) - _height(terrain, foot(k, side, 0), foot(k, side, 1)), 0.0, 0.0)
    distance = (bounds.foot_distance_x, bounds.foot_distance_y)
    for k in range(M):
        for axis in range(2):
            add(foot(k, 0, axis) - foot(k, 1, axis), *distance[axis])

    # Cold start of its own: zero jerks, feet at their references (committed in phase 0), on the ground.
    start = np.zeros(3 * N + 6 * M)
    feet0 = foot_ref.copy()
    feet0[0, :, :2] = committed
    xs, ys = ca.SX.sym("x"), ca.SX.sym("y")
    height = ca.Function("h", [xs, ys], [_height(terrain, xs, ys)])
    for k in range(M):
        for side in range(2):
            feet0[k, side, 2] = float(height(feet0[k, side, 0], feet0[k, side, 1]))
            start[3 * N + 6 * k + 3 * side : 3 * N + 6 * k + 3 * side + 3] = feet0[k, side]

    solver = ca.nlpsol("reference", "ipopt", {"x": z, "f": objective, "g": ca.vertcat(*g)}, IPOPT_OPTIONS)
    sol = solver(x0=start, lbg=np.array(lbg), ubg=np.array(ubg))
    x = np.asarray(sol["x"]).ravel()
    rows = np.asarray(sol["g"]).ravel()
    return {
        "jerk": x[: 3 * N].reshape(3, N).T,
        "feet": x[3 * N :].reshape(M, 2, 3),
        "objective": float(sol["f"]),
        "status": solver.stats()["return_status"],
        "iterations": solver.stats()["iter_count"],
        "violation": float(np.max(np.maximum(0.0, np.maximum(np.array(lbg) - rows, rows - np.array(ubg))))),
    }


def own_check(case: Case, jerk: np.ndarray, feet: np.ndarray) -> dict:
    """COM states by the exact recursion, ZMP by eq. 2; worst ZMP box excursion [m], contact
    margin shortfall [m/s^2], terrain error [m]."""
    cfg, hz = case.config, case.horizon
    N = cfg.steps
    p, v, a = (np.array(hz.com_state[:, i], float) for i in range(3))
    position, acceleration = np.empty((N, 3)), np.empty((N, 3))
    for i in range(N):
        u, dt = jerk[i], cfg.dt
        p, v, a = p + v * dt + a * dt**2 / 2 + u * dt**3 / 6, v + a * dt + u * dt**2 / 2, a + u * dt
        position[i], acceleration[i] = p, a
    excursion = 0.0
    for i in range(N):
        k = int(hz.preview_phase[i])
        wl, wr = support_weights(case.supports[k])
        centre = wl * feet[k, 0] + wr * feet[k, 1]
        b = acceleration[i, 2] + cfg.gravity
        for e, (low, high) in enumerate((cfg.bounds.zmp_x, cfg.bounds.zmp_y)):
            offset = position[i, e] - (position[i, 2] - centre[2]) / b * acceleration[i, e] - centre[e]
            excursion = max(excursion, offset - high, low - offset)
    t = cfg.terrain.to_dict()
    if t["kind"] == "flat":
        ground = np.full(feet.shape[:2], t["height"])
    else:
        ground = t["amplitude"] * np.sin(t["wavenumber"] * feet[:, :, 0]) + t["offset"]
    return {
        "position": position,
        "zmp_excursion": excursion,
        "contact": float(max(0.0, np.max(cfg.bounds.min_zdd_plus_g - acceleration[:, 2] - cfg.gravity))),
        "terrain": float(np.max(np.abs(feet[:, :, 2] - ground))),
    }


CASES = reference_cases()


def test_enough_varied_cases() -> None:
    assert len(CASES) >= 10
    assert {c.terrain for c in CASES} == {"flat", "sine"}
    assert {c.first for c in CASES} >= {"double", "left", "right"}
    assert {c.zmp for c in CASES} == {0.05, 0.1}
    assert len({c.config.steps for c in CASES}) >= 2 and len({c.config.phases for c in CASES}) >= 3


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_sqp_matches_ipopt(case: Case) -> None:
    t0 = time.perf_counter()
    plan = WalkingGenerator(case.config).solve(case.horizon)
    t1 = time.perf_counter()
    ref = ipopt_reference(case)
    t2 = time.perf_counter()
    assert plan.status is SolveStatus.CONVERGED, (plan.status, plan.iterations, plan.max_violation)
    assert ref["status"] == "Solve_Succeeded", ref["status"]
    assert ref["violation"] <= 1e-9
    assert plan.max_violation <= 1e-9
    feet_error = float(np.max(np.abs(plan.feet - ref["feet"])))
    jerk_scale = float(np.max(np.abs(ref["jerk"])))
    jerk_error = float(np.max(np.abs(plan.jerk - ref["jerk"])))
    objective_error = abs(plan.objective - ref["objective"]) / abs(ref["objective"])
    print(
        f"{case.name}: sqp {plan.iterations} it {1e3 * (t1 - t0):.0f} ms, ipopt {ref['iterations']} it "
        f"{1e3 * (t2 - t1):.0f} ms; feet {feet_error:.1e} m, jerk {jerk_error / jerk_scale:.1e} rel, "
        f"objective {objective_error:.1e} rel"
    )
    # The plan is feasible by this file's own reading too: states by the recursion, ZMP by eq. 2.
    own = own_check(case, plan.jerk, plan.feet)
    assert own["zmp_excursion"] <= 1e-9 and own["contact"] <= 1e-9 and own["terrain"] <= 1e-9
    assert np.max(np.abs(own["position"] - plan.com_position)) <= 1e-9
    assert feet_error <= 1e-6
    assert jerk_error <= 1e-6 * jerk_scale
    assert objective_error <= 1e-8
