"""The same horizons solved by the tools a user would reach for instead of vhwalkgen.

* **CasADi + IPOPT**: the nonlinear problem written in CasADi's symbolic form, exact Hessian of
  the Lagrangian by automatic differentiation, IPOPT's interior point with MUMPS. The problem is
  built once per generator configuration with the tick's data as parameters (so CasADi's build
  time is excluded); each horizon is then one call.
* **SciPy SLSQP** with finite differences: the goal and the constraint functions in NumPy, no
  derivatives given (SciPy differences them), as a first attempt would look.

Both are given the tick's own rows: the generator's linear rows and bounds, its ZMP (box, or the
soles' hull from the tick's normals, centre weights and bounds), terrain and leg-reach functions,
and the start the walk gave our SQP. Their solutions are scored with the generator's goal and
violation measures, so every solver's objective and violation mean the same thing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.mpc.constraints import HorizonConstraints
from vhwalkgen.mpc.families.reach import Reach
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain

__all__ = ["PeerResult", "IpoptPeer", "SlsqpPeer", "prepare_tick", "score"]

Array = NDArray[np.float64]

#: Linear blocks whose rows in A are the same at every tick (the rest depend on the support).
_CONSTANT_BLOCKS = ("committed", "no_slide", "pinned", "constant_height", "contact", "foot_distance")


@dataclass(frozen=True)
class PeerResult:
    """One horizon solved by a peer.

    Attributes:
        chi: Solution (decision vector in vhwalkgen's layout).
        wall_ms: Time of the solver call [ms].
        objective: vhwalkgen's goal at ``chi``.
        max_violation: vhwalkgen's worst violation at ``chi``.
        success: What the solver reported.
        iterations: The solver's iterations.
        message: The solver's status text.
    """

    chi: Array
    wall_ms: float
    objective: float
    max_violation: float
    success: bool
    iterations: int
    message: str


def prepare_tick(generator: WalkingGenerator, horizon: HorizonInput) -> None:
    """Load ``horizon`` into the generator's goal and constraints, as ``solve`` does, without solving."""
    generator.check(horizon)
    generator.goal.set_tick(horizon.com_state, horizon.com_reference, horizon.foot_reference)
    generator.constraints.set_tick(horizon)


def score(generator: WalkingGenerator, chi: Array) -> tuple[float, float]:
    """Goal value and worst violation of ``chi`` for the tick loaded in ``generator``."""
    if not np.all(np.isfinite(chi)):
        return float("nan"), float("inf")
    generator.constraints.evaluate(chi)
    return generator.goal.value(chi), max(generator.constraints.violations().values())


def _linear_rows(cons: HorizonConstraints, names: tuple[str, ...]) -> np.ndarray:
    return np.concatenate([np.arange(*cons.blocks[name]) for name in names])


class IpoptPeer:
    """CasADi + IPOPT on the generator's nonlinear problem (built once; parameters per tick).

    Args:
        generator: The generator whose problem to pose (its configuration fixes N, M, rows).
        tolerance: IPOPT's ``tol`` (its scaled KKT error).
        max_iter: IPOPT's iteration cap.

    Raises:
        NotImplementedError: A terrain without a CasADi form (flat and sine have one).
    """

    def __init__(self, generator: WalkingGenerator, tolerance: float = 1e-6, max_iter: int = 3000) -> None:
        import casadi as ca

        terrain = generator.config.terrain
        if not isinstance(terrain, (FlatTerrain, SineTerrain)):
            raise NotImplementedError(f"no CasADi form of the {terrain.kind} terrain")
        self.generator = generator
        cons, goal, L = generator.constraints, generator.goal, generator.layout
        N, M, n = L.steps, L.phases, L.size
        S = N + cons.extra_samples
        Z = cons._zp
        x = ca.SX.sym("chi", n)
        q = ca.SX.sym("q", n)
        state = ca.SX.sym("state", 3, 3)
        W = ca.SX.sym("W", S, 2 * M)
        capture = ca.SX.sym("capture", cons.blocks["capture"].stop - cons.blocks["capture"].start, n)
        pos, acc, feet = [], [], []
        for e in range(3):
            u = x[L.jerk(e)]
            pos.append(ca.mtimes(ca.DM(Z["pos_s"]), state[e, :].T) + ca.mtimes(ca.DM(Z["pos_u"]), u))
            acc.append(ca.mtimes(ca.DM(Z["acc_s"]), state[e, :].T) + ca.mtimes(ca.DM(Z["acc_u"]), u))
            first = L.foot_offset + e * 2 * M
            feet.append(x[first : first + 2 * M])
        centre = [ca.mtimes(W, feet[e]) for e in range(3)]
        b = acc[2] + generator.config.gravity
        zmp_rows = []
        region = cons.zmp_region
        hull_params: list[Any] = []
        if region is None:
            for e, (low, high) in enumerate(generator.config.bounds.zmp):
                w = (pos[e] - centre[e]) * b - (pos[2] - centre[2]) * acc[e]
                zmp_rows += [w - high * b, low * b - w]
        else:
            # The soles' hull: rows r S + s, n^T ((p - c_r) b - (z - c_rz) p'') - h b with each row's
            # normal n, centre c_r (its own weights of the feet) and bound h, parameters per tick.
            R = region.shape[1]
            Wr = ca.SX.sym("Wr", R * S, 2 * M)
            normal = [ca.SX.sym("nx", R * S), ca.SX.sym("ny", R * S)]
            bound = ca.SX.sym("h", R * S)
            rep = [ca.repmat(v, R, 1) for v in (*pos, *acc)]  # (R S,): sample s at r S + s
            lever = rep[2] - ca.mtimes(Wr, feet[2])
            b_rows = rep[5] + generator.config.gravity
            w_rows: Any = 0
            for e in range(2):
                w_e = (rep[e] - ca.mtimes(Wr, feet[e])) * b_rows - lever * rep[3 + e]
                w_rows = w_rows + normal[e] * w_e
            zmp_rows.append(w_rows - bound * b_rows)
            hull_params = [ca.vec(Wr), normal[0], normal[1], bound]
        fx, fy, fz = feet
        if isinstance(terrain, SineTerrain):
            height = terrain.amplitude * ca.sin(terrain.wavenumber * fx) + terrain.offset
        else:
            height = terrain.height_m + 0 * fx
        constant = _linear_rows(cons, _CONSTANT_BLOCKS)
        self._constant_rows = constant
        g = [ca.mtimes(ca.DM(ca.sparsify(ca.DM(cons.A[constant]))), x)]
        self._com_height_rows = np.arange(*cons.blocks["com_height"])
        if self._com_height_rows.size:
            grid = W[:N, :]
            g.append(ca.mtimes(ca.DM(generator.prediction.pos_u), x[L.jerk(2)]) - ca.mtimes(grid, feet[2]))
        self._capture_rows = np.arange(*cons.blocks["capture"])
        if self._capture_rows.size:
            g.append(ca.mtimes(capture, x))
        g += zmp_rows
        g.append(fz - height)
        # Leg reach (|c_j + R h_s - f_s|^2 within [r_min^2, r_max^2]), rows 2 j + s: the tick's hip
        # offsets and which phase's foot each step stands on are parameters.
        self._reach = next((f for f, _ in cons.evaluated_families if isinstance(f, Reach)), None)
        hips = ca.SX.sym("hips", N, 6)  # column 2 e + s: axis e of side s's hip offset [m]
        picks = [ca.SX.sym(f"pick{side}", N, M) for side in range(2)]  # one-hot phase of each step
        reach_params: list[Any] = []
        if self._reach is not None:
            P = generator.prediction
            com = [
                ca.mtimes(ca.DM(P.pos_s), state[e, :].T) + ca.mtimes(ca.DM(P.pos_u), x[L.jerk(e)])
                for e in range(3)
            ]
            sides: list[Any] = []
            for side in range(2):
                squared: Any = 0
                for e in range(3):
                    first = L.foot_offset + e * 2 * M + side * M
                    gap = com[e] + hips[:, 2 * e + side] - ca.mtimes(picks[side], x[first : first + M])
                    squared = squared + gap * gap
                sides.append(squared)
            g.append(ca.vec(ca.horzcat(*sides).T))  # (2 N,): rows 2 j + s
            reach_params = [ca.vec(hips), ca.vec(picks[0]), ca.vec(picks[1])]
        H = ca.DM(ca.sparsify(ca.DM(goal.hessian)))
        f = 0.5 * ca.mtimes([x.T, H, x]) + ca.dot(q, x)
        p = ca.vertcat(q, ca.vec(state), ca.vec(W), ca.vec(capture), *reach_params, *hull_params)
        options: dict[str, Any] = {
            "ipopt.tol": tolerance,
            "ipopt.max_iter": max_iter,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": False,
        }
        t0 = time.perf_counter()
        self.solver = ca.nlpsol("ipopt_walk", "ipopt", {"x": x, "p": p, "f": f, "g": ca.vertcat(*g)}, options)
        self.build_ms = 1e3 * (time.perf_counter() - t0)
        self._S, self._M = S, M

    def solve(self, horizon: HorizonInput, start: Array) -> PeerResult:
        """Solve ``horizon`` from ``start``; the generator then holds this tick (for :func:`score`)."""
        gen = self.generator
        prepare_tick(gen, horizon)
        cons = gen.constraints
        low = [
            cons.lower[self._constant_rows],
            cons.lower[self._com_height_rows],
            cons.lower[self._capture_rows],
        ]
        high = [
            cons.upper[self._constant_rows],
            cons.upper[self._com_height_rows],
            cons.upper[self._capture_rows],
        ]
        zmp = cons.blocks["zmp"].stop - cons.blocks["zmp"].start
        terrain = cons.blocks["terrain"].stop - cons.blocks["terrain"].start
        low += [np.full(zmp, -np.inf), np.zeros(terrain)]
        region = cons.zmp_region
        hull: list[Array] = []
        if region is None:
            high += [np.zeros(zmp), np.zeros(terrain)]
        else:  # rows that are off: no bound (and h = 0 in them)
            nx, ny, _, _, h, on = (v.ravel() for v in region)
            high += [np.where(on != 0.0, 0.0, np.inf), np.zeros(terrain)]
            hull = [cons.region_centre_map().ravel(order="F"), nx, ny, np.where(on != 0.0, h, 0.0)]
        reach: list[Array] = []
        if self._reach is not None:
            r_low, r_high = self._reach.value_bounds()
            low.append(r_low)
            high.append(r_high)
            L = gen.layout
            N, M = L.steps, L.phases
            hips = self._reach.hip_offsets.transpose(1, 0, 2).reshape(N, 6)  # (N, 2 e + s)
            phase = (self._reach.foot_columns[0] - L.foot_offset) % M  # (N, 2) the x column's phase
            picks = [np.eye(M)[phase[:, side]] for side in range(2)]
            reach = [hips.ravel(order="F"), picks[0].ravel(order="F"), picks[1].ravel(order="F")]
        lbg, ubg = np.concatenate(low), np.concatenate(high)
        capture = cons.A[self._capture_rows] if self._capture_rows.size else np.zeros((0, gen.layout.size))
        p = np.concatenate(
            [
                gen.goal.linear,
                np.asarray(horizon.com_state).ravel(order="F"),
                cons.support_centre_map().ravel(order="F"),
                capture.ravel(order="F"),
                *reach,
                *hull,
            ]
        )
        t0 = time.perf_counter()
        out = self.solver(x0=start, p=p, lbg=lbg, ubg=ubg)
        wall = 1e3 * (time.perf_counter() - t0)
        stats = self.solver.stats()
        chi = np.asarray(out["x"], dtype=float).ravel()
        objective, violation = score(gen, chi)
        return PeerResult(
            chi,
            wall,
            objective,
            violation,
            bool(stats.get("success", False)),
            int(stats.get("iter_count", -1)),
            str(stats.get("return_status", "")),
        )


class SlsqpPeer:
    """SciPy's SLSQP on the same rows, derivatives by SciPy's finite differences.

    Args:
        generator: The generator whose problem to pose.
        tolerance: SLSQP's ``ftol``.
        max_iter: SLSQP's iteration cap.
    """

    def __init__(self, generator: WalkingGenerator, tolerance: float = 1e-10, max_iter: int = 1000) -> None:
        self.generator = generator
        self.tolerance, self.max_iter = tolerance, max_iter

    def solve(self, horizon: HorizonInput, start: Array) -> PeerResult:
        """Solve ``horizon`` from ``start``; the generator then holds this tick (for :func:`score`)."""
        from scipy.optimize import minimize

        gen = self.generator
        prepare_tick(gen, horizon)
        cons, goal = gen.constraints, gen.goal
        evaluated = {family.name for family, _ in cons.evaluated_families}
        nonlinear = ("zmp", "terrain", *evaluated)
        linear = _linear_rows(cons, tuple(n for n in cons.blocks if n not in nonlinear))
        A, low, high = cons.A[linear], cons.lower[linear], cons.upper[linear]
        eq = low == high
        lower_rows = ~eq & np.isfinite(low)
        upper_rows = ~eq & np.isfinite(high)
        A_eq, b_eq = A[eq], low[eq]
        A_lo, b_lo, A_up, b_up = A[lower_rows], low[lower_rows], A[upper_rows], high[upper_rows]
        zmp = cons.blocks["zmp"].stop - cons.blocks["zmp"].start
        terrain = zmp + cons.blocks["terrain"].stop - cons.blocks["terrain"].start
        bounds = [family.value_bounds() for family, _ in cons.evaluated_families]
        g_low = np.concatenate([b[0] for b in bounds]) if bounds else np.zeros(0)
        g_high = np.concatenate([b[1] for b in bounds]) if bounds else np.zeros(0)
        has_low, has_high = np.isfinite(g_low), np.isfinite(g_high)

        def equalities(chi: Array) -> Array:
            return np.concatenate([A_eq @ chi - b_eq, cons.nonlinear_values(chi)[zmp:terrain]])

        def inequalities(chi: Array) -> Array:  # >= 0
            g = cons.nonlinear_values(chi)
            rest = g[terrain:]
            return np.concatenate(
                [
                    A_lo @ chi - b_lo,
                    b_up - A_up @ chi,
                    -g[:zmp],
                    rest[has_low] - g_low[has_low],
                    g_high[has_high] - rest[has_high],
                ]
            )

        t0 = time.perf_counter()
        out: Any = minimize(
            goal.value,
            np.array(start, dtype=float),
            method="SLSQP",
            constraints=[{"type": "eq", "fun": equalities}, {"type": "ineq", "fun": inequalities}],
            options={"ftol": self.tolerance, "maxiter": self.max_iter},
        )
        wall = 1e3 * (time.perf_counter() - t0)
        chi = np.asarray(out.x, dtype=float)
        objective, violation = score(gen, chi)
        return PeerResult(chi, wall, objective, violation, bool(out.success), int(out.nit), str(out.message))
