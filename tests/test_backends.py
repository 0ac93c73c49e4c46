"""QP backends: plain QPs with known solutions (KKT residuals), agreement on converged plans,
and bit-identical repeat solves with the default backend."""

from __future__ import annotations

import numpy as np
import pytest

from cases import Case, backend_cases
from vhwalkgen import SolveStatus, SQPSettings, WalkingGenerator, available_backends
from vhwalkgen.qp import DEFAULT_BACKEND, QPStatus, make_backend

BACKENDS = ["daqp", "quadprog", "proxsuite"]
#: Accuracy expected of each backend on a well-conditioned QP: (x, multipliers, KKT residuals).
QP_TOL = {"daqp": (1e-9, 1e-8, 1e-9), "quadprog": (1e-9, 1e-8, 1e-9), "proxsuite": (1e-7, 1e-6, 1e-7)}
#: Agreement with daqp on a converged plan: (feet [m], jerk relative to its largest, objective rel.).
PLAN_TOL = {"quadprog": (1e-9, 1e-8, 1e-11), "proxsuite": (1e-7, 1e-6, 1e-8)}  # (see _plan on proxsuite)
CASES = backend_cases()


def test_all_backends_installed() -> None:
    assert set(available_backends()) == set(BACKENDS)
    assert DEFAULT_BACKEND in BACKENDS


# ------------------------------------------------------------------------------ plain QPs
def known_qp(seed: int, n: int = 12):
    """A strictly convex QP with every kind of row and a known unique primal-dual solution.

    Rows: 3 equalities, 3 upper bounds active (multiplier > 0), 3 lower bounds active
    (multiplier < 0; one of them one-sided), 3 inactive two-sided rows, 2 inactive one-sided
    rows and 1 free row. g is chosen so that ``H x* + g + A^T lam* = 0``.
    """
    rng = np.random.default_rng(seed)
    Q = rng.normal(size=(n, n))
    H = Q @ Q.T / n + np.eye(n)
    x = rng.normal(size=n)
    kinds = ["eq"] * 3 + ["up"] * 3 + ["lo"] * 3 + ["in2"] * 3 + ["in1"] * 2 + ["free"]
    A = rng.normal(size=(len(kinds), n))
    ax = A @ x
    lam = np.zeros(len(kinds))
    lower, upper = np.empty(len(kinds)), np.empty(len(kinds))
    for r, kind in enumerate(kinds):
        if kind == "eq":
            lower[r] = upper[r] = ax[r]
            lam[r] = rng.uniform(-2, 2)
        elif kind == "up":
            lower[r], upper[r] = (ax[r] - 1.0 if r % 2 else -np.inf), ax[r]
            lam[r] = rng.uniform(0.5, 2)
        elif kind == "lo":
            lower[r], upper[r] = ax[r], (ax[r] + 1.0 if r % 2 else np.inf)
            lam[r] = -rng.uniform(0.5, 2)
        elif kind == "in2":
            lower[r], upper[r] = ax[r] - 0.7, ax[r] + 0.4
        elif kind == "in1":
            lower[r], upper[r] = -np.inf, ax[r] + 0.5
        else:
            lower[r], upper[r] = -np.inf, np.inf
    g = -H @ x - A.T @ lam
    return H, g, A, lower, upper, lower == upper, x, lam


def kkt_residuals(H, g, A, lower, upper, x, lam) -> dict[str, float]:
    """Stationarity, primal feasibility, dual sign and complementarity of ``(x, lam)``."""
    r = A @ x
    fin_u, fin_l = np.isfinite(upper), np.isfinite(lower)
    eq = lower == upper
    gap_u = np.where(fin_u, upper - r, 0.0)  # only finite bounds have a gap
    gap_l = np.where(fin_l, r - lower, 0.0)
    lam_up, lam_lo = np.maximum(lam, 0), np.maximum(-lam, 0)
    return {
        "stationarity": float(np.max(np.abs(H @ x + g + A.T @ lam))),
        "primal": float(max(0.0, np.max(-gap_u), np.max(-gap_l))),  # no row outside its bounds
        # a positive multiplier needs a finite upper bound, a negative one a finite lower bound
        "dual_sign": float(max(np.max(np.where(fin_u, 0.0, lam_up)), np.max(np.where(fin_l, 0.0, lam_lo)))),
        "complementarity": float(np.max(np.where(eq, 0.0, lam_up * np.abs(gap_u) + lam_lo * np.abs(gap_l)))),
    }


@pytest.mark.parametrize("name", BACKENDS)
def test_backend_solves_known_qp(name: str) -> None:
    tol_x, tol_lam, tol_kkt = QP_TOL[name]
    backend = make_backend(name)
    for seed in (1, 2, 3):
        H, g, A, lower, upper, eq, x_star, lam_star = known_qp(seed)
        backend.setup(H)
        # twice with the same workspace: the second solve goes through the warm-start path
        for g_now, x_now, lam_now in ((g, x_star, lam_star), (g, x_star, lam_star)):
            result = backend.solve(g_now, A, lower, upper, eq)
            assert result.status is QPStatus.SOLVED
            assert np.max(np.abs(result.x - x_now)) <= tol_x
            assert result.multipliers is not None
            assert np.max(np.abs(result.multipliers - lam_now)) <= tol_lam
            res = kkt_residuals(H, g_now, A, lower, upper, result.x, result.multipliers)
            assert max(res.values()) <= tol_kkt, res


@pytest.mark.parametrize("name", BACKENDS)
def test_backend_sequence_of_qps_with_one_hessian(name: str) -> None:
    """One factorisation, several QPs that differ in g, rows and bounds (the SQP's use)."""
    tol_x, _, tol_kkt = QP_TOL[name]
    H, *_ = known_qp(10)
    backend = make_backend(name)
    backend.setup(H)
    rng = np.random.default_rng(11)
    n = len(H)
    for _ in range(4):
        # Same H; new rows, bounds, duals and solution (rows and duals drawn by known_qp).
        _, _, A, _, _, eq, _, lam_star = known_qp(int(rng.integers(1000)))
        x_star = rng.normal(size=n)
        lower, upper = _bounds_around(A @ x_star, lam_star, eq)
        g = -H @ x_star - A.T @ lam_star
        result = backend.solve(g, A, lower, upper, lower == upper)
        assert result.status is QPStatus.SOLVED
        assert np.max(np.abs(result.x - x_star)) <= tol_x
        res = kkt_residuals(H, g, A, lower, upper, result.x, result.multipliers)
        assert max(res.values()) <= tol_kkt, res


def _bounds_around(ax: np.ndarray, lam: np.ndarray, eq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lower, upper = ax - 0.6, ax + 0.3
    upper[lam > 0] = ax[lam > 0]
    lower[lam < 0] = ax[lam < 0]
    lower[eq], upper[eq] = ax[eq], ax[eq]
    return lower, upper


@pytest.mark.parametrize("name", BACKENDS)
def test_backend_reports_infeasible_qp(name: str) -> None:
    n = 4
    backend = make_backend(name)
    backend.setup(np.eye(n))
    A = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    lower = np.array([1.0, -np.inf, 0.0])
    upper = np.array([np.inf, 0.0, 0.0])  # x0 >= 1 and x0 <= 0
    result = backend.solve(np.zeros(n), A, lower, upper, lower == upper)
    assert result.status is not QPStatus.SOLVED
    # and the backend recovers for the next, feasible QP
    H, g, A, lower, upper, eq, x_star, _ = known_qp(4, n=n + 8)
    backend.setup(H)
    result = backend.solve(g, A, lower, upper, eq)
    assert result.status is QPStatus.SOLVED
    assert np.max(np.abs(result.x - x_star)) <= QP_TOL[name][0]


# ---------------------------------------------------------------------- converged plans
def _plan(case: Case, backend: str):
    plan = WalkingGenerator(case.with_config(backend=backend).config).solve(case.horizon)
    # proxsuite's warm-started solves stop once their residuals are within eps_abs, which on these
    # QPs (cond(H) ~ 6e7) leaves chi off by up to ~1e-6: its SQP may then take steps of that size
    # for ever, short of the step tolerance (which of the cases does so changes with rounding in q).
    # Its plan is held to the agreement tolerances of PLAN_TOL instead.
    stalled = backend == "proxsuite" and plan.status is SolveStatus.ITERATION_LIMIT
    assert plan.status is SolveStatus.CONVERGED or stalled, (backend, plan.status, plan.iterations)
    assert plan.max_violation <= 1e-9
    return plan


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_backends_agree_on_converged_plan(case: Case) -> None:
    reference = _plan(case, "daqp")
    scale = np.max(np.abs(reference.jerk))
    for name, (tol_feet, tol_jerk, tol_obj) in PLAN_TOL.items():
        plan = _plan(case, name)
        assert np.max(np.abs(plan.feet - reference.feet)) <= tol_feet, name
        assert np.max(np.abs(plan.jerk - reference.jerk)) <= tol_jerk * scale, name
        assert abs(plan.objective - reference.objective) <= tol_obj * abs(reference.objective), name


# ---------------------------------------------------------------------------- determinism
@pytest.mark.parametrize("case", CASES[:3], ids=[c.name for c in CASES[:3]])
def test_default_backend_repeat_solves_are_bit_identical(case: Case) -> None:
    assert case.config.backend == DEFAULT_BACKEND
    other = CASES[-1] if case is not CASES[-1] else CASES[0]
    for settings in (SQPSettings.converged(), SQPSettings()):  # to convergence, and the paper's 2 iterations
        config = case.with_config(sqp=settings).config
        gen = WalkingGenerator(config)
        first = gen.solve(case.horizon)
        gen.reset()
        again = gen.solve(case.horizon)
        fresh = WalkingGenerator(config).solve(case.horizon)
        # after a different horizon and a reset, the workspace must not leak into the result
        if other.config.steps == case.config.steps and other.config.phases == case.config.phases:
            gen.reset()
            gen.solve(other.horizon)
        gen.reset()
        after = gen.solve(case.horizon)
        for plan in (again, fresh, after):
            assert plan.status is first.status and plan.iterations == first.iterations
            assert np.array_equal(plan.decision, first.decision)
            assert plan.objective == first.objective
            assert [s.objective for s in plan.stats] == [s.objective for s in first.stats]
        # hot start without reset: also deterministic (two generators fed the same sequence)
        gen_a, gen_b = WalkingGenerator(config), WalkingGenerator(config)
        for _ in range(3):
            a, b = gen_a.solve(case.horizon), gen_b.solve(case.horizon)
            assert np.array_equal(a.decision, b.decision)
