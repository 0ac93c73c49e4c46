"""Analytic derivatives against central finite differences, with independently computed values.

The reference constraint and goal values are computed here from eq. 2-3 and the problem's
definition with a COM recursion of this file's own (exact triple integrator), so the tests check
the module's values as well as its derivatives. ``chi`` is unpacked with the documented layout
``[jerk_x(N), jerk_y(N), jerk_z(N), Lx(2M), Ly(2M), Lz(2M)]``, ``L_e = [left 0..M-1, right 0..M-1]``.

Central differences use the step ``eps^(1/3) * max(1, |chi_i|)``; every function differenced
here is quadratic or a sinusoid, so the differences are exact up to rounding (~1e-10 relative).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cases import Case, make_case, support_weights
from vhwalkgen import FlatTerrain, SineTerrain, WalkingGenerator, Weights

EPS = np.finfo(float).eps
STEP = EPS ** (1.0 / 3.0)  # ~6e-6, central differences
SEEDS = (101, 202, 303)

GRADIENT_CASES = [
    make_case(31, steps=16, phases=4, terrain="flat", zmp=0.1, start="single"),
    make_case(32, steps=16, phases=5, terrain="sine", zmp=0.05, start="double"),
    make_case(33, steps=8, phases=3, terrain="sine", zmp=0.1, start="single"),
    make_case(34, steps=12, phases=4, terrain="flat", zmp=0.05, start="double", flat_height=0.2),
]
IDS = [c.name for c in GRADIENT_CASES]


# ---------------------------------------------------------------------------- own reference model
def unpack(chi: np.ndarray, N: int, M: int) -> tuple[np.ndarray, np.ndarray]:
    """``(N, 3)`` jerks and ``(M, 2, 3)`` feet of ``chi`` by the documented layout."""
    jerks = np.stack([chi[a * N : (a + 1) * N] for a in range(3)], axis=1)
    feet = np.empty((M, 2, 3))
    for a in range(3):
        for s in range(2):
            for k in range(M):
                feet[k, s, a] = chi[3 * N + a * 2 * M + s * M + k]
    return jerks, feet


def com_states(state0: np.ndarray, jerks: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration ``(N, 3)`` at steps 1..N: exact integration of constant jerk."""
    N = len(jerks)
    pos, vel, acc = np.empty((N, 3)), np.empty((N, 3)), np.empty((N, 3))
    p, v, a = (np.array(state0[:, i], float) for i in range(3))
    for i in range(N):
        u = jerks[i]
        p, v, a = p + v * dt + a * dt**2 / 2 + u * dt**3 / 6, v + a * dt + u * dt**2 / 2, a + u * dt
        pos[i], vel[i], acc[i] = p, v, a
    return pos, vel, acc


def support_centre(case: Case, feet: np.ndarray) -> np.ndarray:
    """``(N, 3)`` support centre at steps 1..N: the supporting foot, or the mean of both."""
    pp = case.horizon.preview_phase
    out = np.empty((len(pp), 3))
    for i, k in enumerate(pp):
        wl, wr = support_weights(case.supports[k])
        out[i] = wl * feet[k, 0] + wr * feet[k, 1]
    return out


def zmp_terms(case: Case, chi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3's ``w_j`` (rows x, y; ``(2, N)``) and ``b_j = z''_j + g`` (``(N,)``), from scratch."""
    cfg = case.config
    jerks, feet = unpack(chi, cfg.steps, cfg.phases)
    pos, _, acc = com_states(np.asarray(case.horizon.com_state), jerks, cfg.dt)
    centre = support_centre(case, feet)
    b = acc[:, 2] + cfg.gravity
    w = np.stack([(pos[:, e] - centre[:, e]) * b - (pos[:, 2] - centre[:, 2]) * acc[:, e] for e in range(2)])
    return w, b


def zmp_constraints(case: Case, chi: np.ndarray) -> np.ndarray:
    """All ZMP constraint functions (``<= 0`` when satisfied), in the module's row order:
    x upper, x lower, y upper, y lower, each over j = 1..N."""
    w, b = zmp_terms(case, chi)
    rows = []
    for e, (low, high) in enumerate(case.config.bounds.zmp):
        rows.append(w[e] - high * b)
        rows.append(low * b - w[e])
    return np.concatenate(rows)


def own_height(terrain: dict, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Terrain height from the terrain's file form, written here (eq. 29 for the sinusoid)."""
    if terrain["kind"] == "flat":
        return np.full_like(np.asarray(x, float), terrain["height"])
    return terrain["amplitude"] * np.sin(terrain["wavenumber"] * np.asarray(x, float)) + terrain["offset"]


def terrain_constraints(case: Case, chi: np.ndarray) -> np.ndarray:
    """Foot z minus terrain height, left foot phases 0..M-1 then right foot (the module's order)."""
    _, feet = unpack(chi, case.config.steps, case.config.phases)
    t = case.config.terrain.to_dict()
    return np.concatenate([feet[:, s, 2] - own_height(t, feet[:, s, 0], feet[:, s, 1]) for s in range(2)])


def goal_value(case: Case, chi: np.ndarray, weights: Weights) -> float:
    """The goal of issue 2's "Meaning, exactly" paragraph, constants included."""
    cfg, hz = case.config, case.horizon
    jerks, feet = unpack(chi, cfg.steps, cfg.phases)
    pos, vel, _ = com_states(np.asarray(hz.com_state), jerks, cfg.dt)
    total = 0.0
    for a in range(3):
        total += weights.jerk[a] / 2 * np.sum(jerks[:, a] ** 2)
        total += weights.velocity[a] / 2 * np.sum(vel[:, a] ** 2)
        total += weights.com[a] / 2 * np.sum((pos[:, a] - hz.com_reference[:, a]) ** 2)
        total += weights.foot[a] / 2 * np.sum((feet[:, :, a] - hz.foot_reference[:, :, a]) ** 2)
    return float(total)


def central_jacobian(fun, x: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian ``(m, n)`` of ``fun: R^n -> R^m`` (scalars give ``(n,)``)."""
    columns = []
    for i in range(len(x)):
        h = STEP * max(1.0, abs(x[i]))
        up, down = x.copy(), x.copy()
        up[i] += h
        down[i] -= h
        columns.append((np.asarray(fun(up)) - np.asarray(fun(down))) / (up[i] - down[i]))
    return np.stack(columns, axis=-1)


# ---------------------------------------------------------------------------------- fixtures
def setup(case: Case, seed: int, weights: Weights | None = None):
    """Generator with the tick set, and a seeded random point ``chi`` near the cold start."""
    cfg = case.config if weights is None else case.with_config(weights=weights).config
    gen = WalkingGenerator(cfg)
    gen.goal.set_tick(case.horizon.com_state, case.horizon.com_reference, case.horizon.foot_reference)
    gen.constraints.set_tick(case.horizon)
    rng = np.random.default_rng(seed)
    chi = gen.initial_guess(case.horizon)
    N = cfg.steps
    chi[: 3 * N] += rng.normal(0.0, 3.0, 3 * N)  # jerks [m/s^3]
    chi[3 * N :] += rng.normal(0.0, 0.05, 6 * cfg.phases)  # feet [m], off the terrain too
    return gen, chi


def assert_close(actual: np.ndarray, expected: np.ndarray, rtol: float, what: str) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(np.asarray(actual) - np.asarray(expected))))
    assert error <= rtol * scale, f"{what}: max error {error:.3e} > {rtol:.0e} * {scale:.3e}"


# ------------------------------------------------------------------------------------- ZMP rows
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_zmp_values_match_eq3(case: Case, seed: int) -> None:
    gen, chi = setup(case, seed)
    cons = gen.constraints
    cons.evaluate(chi)
    w, b = zmp_terms(case, chi)
    assert_close(cons.moment, w, 1e-12, "w_j = (x - x_sup)(z'' + g) - (z - z_sup) x''")
    # Divided by b, w is the ZMP offset of eq. 2; the module's excursion must agree.
    offset = w / b
    expected = np.stack(
        [
            np.maximum(np.maximum(offset[e] - hi, lo - offset[e]), 0.0)
            for e, (lo, hi) in enumerate(case.config.bounds.zmp)
        ]
    )
    if np.all(b > 0):
        assert_close(cons.zmp_excursion(), expected, 1e-12, "ZMP excursion")


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_zmp_rows_match_finite_differences(case: Case, seed: int) -> None:
    gen, chi = setup(case, seed)
    cons = gen.constraints
    cons.evaluate(chi)
    cons.linearize()
    rows = cons.blocks["zmp"].rows
    jac_fd = central_jacobian(lambda x: zmp_constraints(case, x), chi)
    assert jac_fd.shape == cons.A[rows].shape
    assert_close(cons.A[rows], jac_fd, 1e-8, "ZMP Jacobian (x/y, upper/lower)")
    # Linearised bound: J chi_k - g(chi_k), with g computed here; rows are one-sided (<=).
    g = zmp_constraints(case, chi)
    assert_close(cons.upper[rows], jac_fd @ chi - g, 1e-8, "ZMP linearised bound")
    assert np.all(cons.lower[rows] == -np.inf)
    # The QP row evaluated at chi_k reproduces the constraint value there.
    assert_close(cons.A[rows] @ chi - cons.upper[rows], g, 1e-10, "ZMP row at chi_k")


@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_zmp_rows_are_exact_tangents(case: Case) -> None:
    """g is quadratic: g(chi + d) - [g(chi) + J d] equals the (independently computed) curvature."""
    gen, chi = setup(case, 7)
    cons = gen.constraints
    cons.evaluate(chi)
    cons.linearize()
    rows = cons.blocks["zmp"].rows
    rng = np.random.default_rng(8)
    d = rng.normal(0.0, 1e-3, len(chi))
    g0, gp, gm = (zmp_constraints(case, x) for x in (chi, chi + d, chi - d))
    linear = cons.A[rows] @ d
    # For a quadratic, g(chi + d) - g(chi - d) = 2 J d, and the remainder of the tangent is the
    # curvature term, the same for +d and -d.
    assert_close(linear, (gp - gm) / 2, 1e-9, "J d vs symmetric difference")
    curvature = (gp + gm - 2 * g0) / 2
    assert_close(gp - g0 - linear, curvature, 1e-9, "tangent remainder")
    assert np.max(np.abs(curvature)) > 1e-8  # the rows are genuinely quadratic


@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_contact_rows(case: Case) -> None:
    gen, chi = setup(case, 11)
    cons = gen.constraints
    cons.evaluate(chi)
    cons.linearize()
    rows = cons.blocks["contact"].rows
    _, b = zmp_terms(case, chi)
    margin = case.config.bounds.min_zdd_plus_g
    assert_close(cons.A[rows] @ chi - cons.lower[rows], b - margin, 1e-10, "z'' + g - margin")
    assert np.all(cons.upper[rows] == np.inf)


# ------------------------------------------------------------------------------- dense eq. 22-24
def prediction_rows(case: Case) -> dict[str, np.ndarray]:
    """Own P_s (N, 3) and P_u (N, N) for position and acceleration, by simulating unit inputs."""
    cfg = case.config
    N, dt = cfg.steps, cfg.dt
    out = {}
    for name, col in (("p", 0), ("a", 2)):
        # com_states takes rows = axes; use axis 0 with initial state e_i and zero jerk.
        s = np.empty((N, 3))
        for i in range(3):
            st = np.zeros((3, 3))
            st[0, i] = 1.0
            s[:, i] = com_states(st, np.zeros((N, 3)), dt)[col][:, 0]
        u = np.empty((N, N))
        for i in range(N):
            jerk = np.zeros((N, 3))
            jerk[i, 0] = 1.0
            u[:, i] = com_states(np.zeros((3, 3)), jerk, dt)[col][:, 0]
        out[name + "s"], out[name + "u"] = s, u
    return out


def dense_quadratic(
    case: Case, j: int, axis: int, bound: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """psi_j, P_j, p_j, gamma_j of eq. 22-24 (corrected) for step j (1-based), ``e`` = x or y, such
    that ``chi' P_j chi + p_j' chi + gamma_j`` is eq. 3's left side with ``bound`` for x_max."""
    cfg, hz = case.config, case.horizon
    N, M, g = cfg.steps, cfg.phases, cfg.gravity
    n = 3 * N + 6 * M
    P = prediction_rows(case)
    e0 = np.asarray(hz.com_state[axis])  # this axis' initial state
    z0 = np.asarray(hz.com_state[2])

    def jerk_row(mat: np.ndarray, ax: int) -> np.ndarray:  # P_{*e ju}: row j of mat in axis ax's jerks
        r = np.zeros(n)
        r[ax * N : (ax + 1) * N] = mat[j - 1]
        return r

    Ppx, Pax = jerk_row(P["pu"], axis), jerk_row(P["au"], axis)
    Ppz, Paz = jerk_row(P["pu"], 2), jerk_row(P["au"], 2)
    k = int(hz.preview_phase[j - 1])
    wl, wr = support_weights(case.supports[k])

    def centre_row(ax: int) -> np.ndarray:  # U_sup,j S_ax: support centre of step j along ax
        r = np.zeros(n)
        r[3 * N + ax * 2 * M + 0 * M + k] += wl
        r[3 * N + ax * 2 * M + 1 * M + k] += wr
        return r

    USx, USz = centre_row(axis), centre_row(2)
    xs0, xa0 = P["ps"][j - 1] @ e0, P["as"][j - 1] @ e0  # free position / acceleration of e
    zs0, za0 = P["ps"][j - 1] @ z0, P["as"][j - 1] @ z0
    psi = np.outer(Ppx, Paz) - np.outer(Ppz, Pax) + np.outer(Pax, USz) - np.outer(Paz, USx)
    p = (
        -bound * Paz
        + g * Ppx
        + xs0 * Paz
        + za0 * Ppx
        - zs0 * Pax
        - xa0 * Ppz
        + xa0 * USz
        - za0 * USx
        - g * USx
    )
    gamma = -bound * za0 - g * bound + g * xs0 + xs0 * za0 - zs0 * xa0
    return psi, 0.5 * (psi + psi.T), p, float(gamma)


@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_dense_quadratic_form_equals_bilinear(case: Case) -> None:
    gen, chi = setup(case, 5)
    cons = gen.constraints
    cons.evaluate(chi)
    cons.linearize()
    N = case.config.steps
    w, b = zmp_terms(case, chi)
    zmp_rows = np.arange(*cons.blocks["zmp"]).reshape(2, 2, N)
    for j in sorted({1, 2, N // 2, N}):
        for axis, (low, high) in enumerate(case.config.bounds.zmp):
            psi, Pj, pj, gj = dense_quadratic(case, j, axis, high)
            assert not np.allclose(psi, psi.T)  # the paper's point: psi_j is not symmetric ...
            assert np.isclose(chi @ psi @ chi, chi @ Pj @ chi, rtol=1e-12, atol=1e-12)  # ... same form
            upper = chi @ Pj @ chi + pj @ chi + gj
            assert np.isclose(upper, w[axis, j - 1] - high * b[j - 1], rtol=1e-11, atol=1e-11)
            assert np.isclose(upper, cons.moment[axis, j - 1] - high * cons._b[j - 1], rtol=1e-11, atol=1e-11)
            assert_close(cons.A[zmp_rows[axis, 0, j - 1]], 2 * Pj @ chi + pj, 1e-11, "eq. 5 gradient, upper")
            # Lower bound: multiply by -1 with x_min in place of x_max.
            _, Pl, pl, gl = dense_quadratic(case, j, axis, low)
            lower = -(chi @ Pl @ chi + pl @ chi + gl)
            assert np.isclose(lower, low * b[j - 1] - w[axis, j - 1], rtol=1e-11, atol=1e-11)
            assert_close(
                cons.A[zmp_rows[axis, 1, j - 1]], -(2 * Pl @ chi + pl), 1e-11, "eq. 5 gradient, lower"
            )


# ---------------------------------------------------------------------------------- terrain
TERRAINS = [
    FlatTerrain(0.0),
    FlatTerrain(0.37),
    SineTerrain(),
    SineTerrain(amplitude=0.1, wavenumber=2.5, offset=-0.2),
]


@pytest.mark.parametrize("terrain", TERRAINS, ids=lambda t: str(t.to_dict()))
def test_terrain_gradient(terrain) -> None:
    rng = np.random.default_rng(17)
    x, y = rng.uniform(-4.0, 4.0, (2, 5, 7))
    hx, hy = terrain.gradient(x, y)
    assert hx.shape == hy.shape == x.shape
    assert_close(terrain.height(x, y), own_height(terrain.to_dict(), x, y), 1e-15, "height")
    h = STEP * np.maximum(1.0, np.abs(x))
    fd_x = (terrain.height(x + h, y) - terrain.height(x - h, y)) / (2 * h)
    h = STEP * np.maximum(1.0, np.abs(y))
    fd_y = (terrain.height(x, y + h) - terrain.height(x, y - h)) / (2 * h)
    assert_close(hx, fd_x, 1e-9, "dz/dx")
    assert_close(hy, fd_y, 1e-9, "dz/dy")
    # scalars work too
    sx, sy = terrain.gradient(0.3, -0.2)
    assert np.isclose(float(sx), float(terrain.gradient(np.array([0.3]), np.array([-0.2]))[0][0]))
    assert np.isclose(float(sy), 0.0)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_terrain_rows_match_finite_differences(case: Case, seed: int) -> None:
    gen, chi = setup(case, seed)
    cons = gen.constraints
    cons.evaluate(chi)
    cons.linearize()
    rows = cons.blocks["terrain"].rows
    H = terrain_constraints(case, chi)
    jac_fd = central_jacobian(lambda x: terrain_constraints(case, x), chi)
    assert_close(cons.A[rows], jac_fd, 1e-9, "terrain Jacobian")
    assert_close(cons.lower[rows], jac_fd @ chi - H, 1e-9, "terrain linearised bound")
    assert np.array_equal(cons.lower[rows], cons.upper[rows])
    assert np.all(cons.equality[rows])
    assert np.isclose(cons.violations()["terrain"], np.max(np.abs(H)), rtol=1e-12, atol=1e-15)


# ------------------------------------------------------------------------------------- goal
GOAL_WEIGHTS = [
    Weights(),
    Weights(
        jerk=(1e-6, 3e-5, 2e-6), velocity=(5.0, 2.0, 7.0), com=(1e3, 400.0, 2e3), foot=(100.0, 30.0, 250.0)
    ),
]


@pytest.mark.parametrize("weights", GOAL_WEIGHTS, ids=["table1", "per-axis"])
@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_goal_value_gradient_hessian(case: Case, weights: Weights) -> None:
    gen, chi = setup(case, 23, weights)
    goal = gen.goal
    value = goal_value(case, chi, weights)
    assert np.isclose(goal.value(chi), value, rtol=1e-12, atol=0.0), (goal.value(chi), value)
    grad_fd = central_jacobian(lambda x: goal_value(case, x, weights), chi)
    # Rounding in differencing a value of size |f| with step ~6e-6: ~|f| eps / step.
    tol = 1e-9 * max(1.0, value)
    assert np.max(np.abs(goal.gradient(chi) - grad_fd)) <= tol
    hess_fd = central_jacobian(goal.gradient, chi)
    assert_close(goal.hessian, hess_fd, 1e-9, "goal Hessian")
    assert_close(goal.hessian, goal.hessian.T, 1e-14, "Hessian symmetry")  # BLAS rounding only
    assert np.all(np.linalg.eigvalsh(goal.hessian) > 0)
    # At the minimiser of the unconstrained goal, the gradient vanishes and the value is minimal.
    chi_star = np.linalg.solve(goal.hessian, -goal.linear)
    assert np.isclose(
        goal_value(case, chi_star, weights) + 0.5 * (chi - chi_star) @ goal.hessian @ (chi - chi_star),
        value,
        rtol=1e-9,
    )


# ------------------------------------------ extra ZMP samples, moving centre, capturability rows
SAMPLE_TIMES = (0.005, 0.37, 1.234)  # off the grid; the first is the next 5 ms control tick


def extended_case(case: Case, seed: int) -> tuple[Case, np.ndarray]:
    """The case with ZMP sample times, random valid centre weights and a capturability constraint.

    Returns the case and its ``(N + K, 2)`` centre weights."""
    cfg, hz = case.config, case.horizon
    times = tuple(t for t in SAMPLE_TIMES if t <= cfg.steps * cfg.dt)
    sample_phase = case.phase_at(np.array(times))
    phase_of = np.concatenate([hz.preview_phase, sample_phase])
    rng = np.random.default_rng(seed)
    weights = np.array([support_weights(case.supports[k]) for k in phase_of])
    double = np.array([case.supports[k] == "double" for k in phase_of])
    share = rng.uniform(0.0, 1.0, len(phase_of))
    weights[double] = np.stack([share, 1 - share], axis=1)[double]
    horizon = dataclasses.replace(hz, sample_phase=sample_phase, centre_weights=weights)
    config = dataclasses.replace(cfg, zmp_sample_times=times, capture_height=0.8)
    return dataclasses.replace(case, config=config, horizon=horizon), weights


def state_at(case: Case, jerks: np.ndarray, t: float) -> np.ndarray:
    """``(3, 3)`` COM state at time ``t`` in ``(0, N dt]``: grid steps, then the rest of the interval."""
    dt = case.config.dt
    i = min(max(int(np.ceil(t / dt - 1e-9)) - 1, 0), case.config.steps - 1)  # interval holding t
    p, v, a = (np.array(case.horizon.com_state[:, c], float) for c in range(3))
    for step in range(i + 1):
        tau = dt if step < i else t - i * dt
        u = jerks[step]
        p, v, a = p + v * tau + a * tau**2 / 2 + u * tau**3 / 6, v + a * tau + u * tau**2 / 2, a + u * tau
    return np.stack([p, v, a], axis=1)


def extended_zmp_constraints(case: Case, weights: np.ndarray, chi: np.ndarray) -> np.ndarray:
    """ZMP constraint functions at the N grid steps then the K sample times, module row order."""
    cfg, hz = case.config, case.horizon
    jerks, feet = unpack(chi, cfg.steps, cfg.phases)
    times = list(cfg.dt * np.arange(1, cfg.steps + 1)) + list(cfg.zmp_sample_times)
    phase_of = np.concatenate([hz.preview_phase, hz.sample_phase])
    w, b = np.empty((2, len(times))), np.empty(len(times))
    for s, (t, k) in enumerate(zip(times, phase_of, strict=True)):
        st = state_at(case, jerks, t)
        centre = weights[s, 0] * feet[k, 0] + weights[s, 1] * feet[k, 1]
        b[s] = st[2, 2] + cfg.gravity
        for e in range(2):
            w[e, s] = (st[e, 0] - centre[e]) * b[s] - (st[2, 0] - centre[2]) * st[e, 2]
    rows = []
    for e, (low, high) in enumerate(cfg.bounds.zmp):
        rows += [w[e] - high * b, low * b - w[e]]
    return np.concatenate(rows)


@pytest.mark.parametrize("case", GRADIENT_CASES, ids=IDS)
def test_sample_rows_centre_weights_and_capture_rows(case: Case) -> None:
    ext, weights = extended_case(case, 41)
    gen, chi = setup(ext, 42)
    cons = gen.constraints
    cons.evaluate(chi)
    cons.linearize()
    N, K = ext.config.steps, len(ext.config.zmp_sample_times)
    assert K >= 2 and cons.extra_samples == K
    rows = cons.blocks["zmp"].rows
    assert rows.stop - rows.start == 4 * (N + K)
    g = extended_zmp_constraints(ext, weights, chi)
    jac_fd = central_jacobian(lambda x: extended_zmp_constraints(ext, weights, x), chi)
    assert_close(cons.A[rows] @ chi - cons.upper[rows], g, 1e-10, "ZMP rows at chi_k (grid + samples)")
    assert_close(cons.A[rows], jac_fd, 1e-8, "ZMP Jacobian (grid + samples)")
    assert_close(cons.upper[rows], jac_fd @ chi - g, 1e-8, "ZMP linearised bound (grid + samples)")
    # Capturability: min <= xi_N - centre_N <= max with xi = p + v / omega, omega = sqrt(g / 0.8).
    jerks, feet = unpack(chi, N, ext.config.phases)
    end = state_at(ext, jerks, N * ext.config.dt)
    omega = np.sqrt(ext.config.gravity / 0.8)
    k = int(ext.horizon.preview_phase[-1])
    centre = weights[N - 1, 0] * feet[k, 0] + weights[N - 1, 1] * feet[k, 1]
    cap = cons.blocks["capture"].rows
    value = cons.A[cap] @ chi
    for e, (low, high) in enumerate(ext.config.bounds.zmp):
        offset = end[e, 0] + end[e, 1] / omega - centre[e]
        assert np.isclose(value[e] - cons.lower[cap][e], offset - low, rtol=1e-12, atol=1e-12)
        assert np.isclose(cons.upper[cap][e] - value[e], high - offset, rtol=1e-12, atol=1e-12)
