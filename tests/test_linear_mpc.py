"""Constant height on flat ground is the linear MPC of Herdt / Wieber (Diedam et al. 2008).

With the z jerk held at zero, zero initial vertical velocity and acceleration and the feet on a
flat floor at height h_f, eq. 2 becomes the cart-table ZMP ``x - h / g x''`` with ``h = z_0 - h_f``,
and the problem is a QP in the x, y jerks and the x, y footholds. It is built here with Wieber's
closed-form prediction matrices (no recursion, nothing of vhwalkgen's) and solved directly with
quadprog; the generator's converged plan must equal that solution.
"""

from __future__ import annotations

import numpy as np
import pytest
import quadprog

from cases import Case, linear_cases, support_weights
from vhwalkgen import SolveStatus, WalkingGenerator

CONTACT = {"left": (True, False), "right": (False, True), "double": (True, True)}
CASES = linear_cases()


def wieber_matrices(N: int, dt: float, h: float, g: float) -> dict[str, np.ndarray]:
    """Closed-form P_ps, P_pu, P_vs, P_vu, P_zs, P_zu (Wieber 2006, eq. 7-8)."""
    j = np.arange(1, N + 1)[:, None].astype(float)
    i = np.arange(1, N + 1)[None, :].astype(float)
    lag = j - i
    lower = lag >= 0
    Pps = np.hstack([np.ones_like(j), j * dt, (j * dt) ** 2 / 2])
    Pvs = np.hstack([np.zeros_like(j), np.ones_like(j), j * dt])
    Pas = np.hstack([np.zeros_like(j), np.zeros_like(j), np.ones_like(j)])
    Ppu = np.where(lower, (1 + 3 * lag + 3 * lag**2) * dt**3 / 6, 0.0)
    Pvu = np.where(lower, (1 + 2 * lag) * dt**2 / 2, 0.0)
    Pau = np.where(lower, dt, 0.0)
    return {
        "ps": Pps,
        "pu": Ppu,
        "vs": Pvs,
        "vu": Pvu,
        "zs": Pps - h / g * Pas,
        "zu": Ppu - h / g * Pau,
    }


def linear_mpc(case: Case) -> dict:
    """Solve the linear MPC directly. Unknowns: v = [u_x (N), u_y (N), f_x (2M), f_y (2M)],
    foot index ``2 k + side``."""
    cfg, hz = case.config, case.horizon
    N, M, dt, grav = cfg.steps, cfg.phases, cfg.dt, cfg.gravity
    floor = cfg.terrain.to_dict()["height"]
    s0 = np.asarray(hz.com_state, float)
    assert s0[2, 1] == 0.0 and s0[2, 2] == 0.0
    h = s0[2, 0] - floor
    P = wieber_matrices(N, dt, h, grav)
    W = cfg.weights
    n = 2 * N + 4 * M
    ju = [slice(0, N), slice(N, 2 * N)]
    fo = [2 * N, 2 * N + 2 * M]

    G = np.zeros((n, n))
    a = np.zeros(n)
    const = 0.0
    for e in range(2):
        R, alpha, beta, gamma = W.jerk[e], W.velocity[e], W.com[e], W.foot[e]
        vfree = P["vs"] @ s0[e]
        pfree = P["ps"] @ s0[e] - hz.com_reference[:, e]
        G[ju[e], ju[e]] = R * np.eye(N) + alpha * P["vu"].T @ P["vu"] + beta * P["pu"].T @ P["pu"]
        a[ju[e]] = alpha * P["vu"].T @ vfree + beta * P["pu"].T @ pfree
        const += alpha / 2 * vfree @ vfree + beta / 2 * pfree @ pfree
        fref = hz.foot_reference[:, :, e].ravel()  # (k, side) -> 2k + side
        idx = np.arange(fo[e], fo[e] + 2 * M)
        G[idx, idx] = gamma
        a[idx] = -gamma * fref
        const += gamma / 2 * fref @ fref
    # The z axis is fixed: constant height z_0, feet on the floor; only constants remain.
    const += W.com[2] / 2 * np.sum((s0[2, 0] - hz.com_reference[:, 2]) ** 2)
    const += W.foot[2] / 2 * np.sum((floor - hz.foot_reference[:, :, 2]) ** 2)

    eq_rows, eq_rhs, in_rows, in_rhs, in_kind = [], [], [], [], []

    def foot(e: int, k: int, side: int) -> np.ndarray:
        r = np.zeros(n)
        r[fo[e] + 2 * k + side] = 1.0
        return r

    for side in range(2):
        for e in range(2):
            eq_rows.append(foot(e, 0, side))
            eq_rhs.append(hz.feet_committed[side, e])
    for k in range(M - 1):
        for side in range(2):
            if CONTACT[case.supports[k]][side]:
                for e in range(2):
                    eq_rows.append(foot(e, k + 1, side) - foot(e, k, side))
                    eq_rhs.append(0.0)
    for e, (low, high) in enumerate(cfg.bounds.zmp):
        for jj in range(N):
            k = int(hz.preview_phase[jj])
            wl, wr = support_weights(case.supports[k])
            row = np.zeros(n)
            row[ju[e]] = P["zu"][jj]
            row -= wl * foot(e, k, 0) + wr * foot(e, k, 1)
            free = P["zs"][jj] @ s0[e]
            in_rows += [row, -row]  # row v + free >= low ; -(row v + free) >= -high
            in_rhs += [low - free, free - high]
            in_kind += ["zmp", "zmp"]
    for e, (low, high) in enumerate(cfg.bounds.foot_distance):
        for k in range(M):
            row = foot(e, k, 0) - foot(e, k, 1)
            in_rows += [row, -row]
            in_rhs += [low, -high]
            in_kind += ["distance", "distance"]
    C = np.array(eq_rows + in_rows)
    b = np.array(eq_rhs + in_rhs)
    v, _, _, _, lagrangian, active = quadprog.solve_qp(G, -a, C.T, b, len(eq_rows))
    # KKT of the direct solve itself: stationarity, feasibility, complementarity.
    assert np.max(np.abs(G @ v + a - C.T @ lagrangian)) <= 1e-9 * max(1.0, np.max(np.abs(a)))
    slack = C @ v - b
    assert np.max(np.abs(slack[: len(eq_rows)])) <= 1e-12
    assert np.min(slack[len(eq_rows) :]) >= -1e-12
    assert np.all(lagrangian[len(eq_rows) :] >= 0)
    assert np.max(np.abs(lagrangian * slack)) <= 1e-9
    kinds = np.array(["eq"] * len(eq_rows) + in_kind)
    jerk = np.zeros((N, 3))
    jerk[:, 0], jerk[:, 1] = v[ju[0]], v[ju[1]]
    feet = np.zeros((M, 2, 3))
    feet[:, :, 0] = v[fo[0] : fo[0] + 2 * M].reshape(M, 2)
    feet[:, :, 1] = v[fo[1] : fo[1] + 2 * M].reshape(M, 2)
    feet[:, :, 2] = floor
    zmp = np.stack([P["zs"] @ s0[e] + P["zu"] @ v[ju[e]] for e in range(2)], axis=1)
    return {
        "jerk": jerk,
        "feet": feet,
        "zmp": zmp,
        "objective": 0.5 * v @ G @ v + a @ v + const,
        "active_zmp": int(np.sum((kinds == "zmp") & (lagrangian > 1e-8))),
    }


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_constant_height_equals_linear_mpc(case: Case) -> None:
    assert case.config.constant_height and case.terrain == "flat"
    plan = WalkingGenerator(case.config).solve(case.horizon)
    ref = linear_mpc(case)
    assert plan.status is SolveStatus.CONVERGED
    assert plan.max_violation <= 1e-9
    scale = np.max(np.abs(ref["jerk"]))
    assert np.max(np.abs(plan.jerk - ref["jerk"])) <= 1e-8 * scale  # z jerk included: exactly zero
    assert np.max(np.abs(plan.jerk[:, 2])) <= 1e-12
    assert np.max(np.abs(plan.feet - ref["feet"])) <= 1e-9
    assert np.max(np.abs(plan.zmp - ref["zmp"])) <= 1e-9
    assert np.max(np.abs(plan.com_position[:, 2] - case.horizon.com_state[2, 0])) <= 1e-12
    assert abs(plan.objective - ref["objective"]) <= 1e-10 * abs(ref["objective"])


def test_linear_cases_have_active_zmp_constraints() -> None:
    active = [linear_mpc(case)["active_zmp"] for case in CASES]
    assert max(active) >= 1, active
    # and the generator reaches the same box edges: its ZMP sits on them where the QP's is active
    assert sum(a > 0 for a in active) >= 3, active
