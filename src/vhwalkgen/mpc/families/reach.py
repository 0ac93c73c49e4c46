r"""Per-leg reach (issue #14): every supporting foot stays within its leg's reach of its hip.

For preview step j (1..N) and side s whose foot is in contact in step j's phase p,

.. math::
    r_{min}^2 \le g_{js}(\chi) = |d_{js}|^2 \le r_{max}^2, \qquad
    d_{js} = c_j + R(\psi_p)\, h_s - f_{s,p},

with :math:`c_j` the COM at step j (affine in the jerks: ``pos_s``, ``pos_u``), :math:`h_s` the
hip of side s in the pelvis frame, :math:`f_{s,p}` the foot's sole frame in phase p (decision
variables) and :math:`\psi_p` the mean yaw of the two feet in phase p (``HorizonInput.foot_yaw``;
0 without it). **Approximation**: the pelvis is taken at the COM, upright, turned by that yaw; a
real pelvis sits some centimetres off the COM and leans, which the leg's limits absorb.

g is quadratic in chi, so the rows are nonlinear and linearised at each SQP iterate like the ZMP
rows, ``lower - g(chi_k) + J chi_k <= J chi <= upper - g(chi_k) + J chi_k``, with
:math:`\nabla g = 2 d^T (P_{pu}[j] \text{ per jerk axis}, -I \text{ on the foot})`. Unlike ZMP
and terrain they are evaluated and linearised by this family (the stacker calls
:meth:`Reach.evaluate` and :meth:`Reach.linearize`), each one compiled loop over the rows
(:func:`evaluate_rows`, :func:`linearize_rows`); :meth:`Reach.values` is their NumPy reading, for
finite differences and other solvers. Their violation is reported in metres, the distance beyond
``[r_min, r_max]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen._compiled import KernelSet
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc.factor import GoalFactor
from vhwalkgen.mpc.families.base import Array, EvaluatedFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["LegReach", "Reach"]


# ------------------------------------------------------------------------------------ kernels
# Plain Python, written for Numba (nopython mode), jitted by _KERNELS.load(). Shapes: N steps,
# n decision variables; rows ``2 j + s`` (step j, side s).


def tick_rows(
    A: Array,
    lower: Array,
    upper: Array,
    phase: NDArray[np.int64],
    contact: NDArray[np.bool_],
    yaw: Array,
    hips: Array,
    free_in: Array,
    foot_offset: int,
    phases: int,
    active: NDArray[np.bool_],
    hip_world: Array,
    free: Array,
    cols: NDArray[np.int64],
) -> None:
    """A tick's row data: which rows are on, the hips in the world, the foot columns.

    Clears the foot entries of the last tick's columns in ``A`` first, and switches the rows of
    swinging feet off (zero rows, infinite bounds).

    Args:
        A: ``(2 N, n)`` the rows.
        lower: ``(2 N,)`` their lower bounds.
        upper: ``(2 N,)`` their upper bounds.
        phase: ``(N,)`` each step's phase.
        contact: ``(M, 2)`` the left and right foot in contact in each phase.
        yaw: ``(M,)`` the feet's mean yaw in each phase [rad].
        hips: ``(2, 3)`` the hips in the pelvis frame [m].
        free_in: ``(3, >= N)`` the COM positions with zero jerk [m].
        foot_offset: Index of the foot block in chi.
        phases: M.
        active: ``(N, 2)`` output: rows on.
        hip_world: ``(3, N, 2)`` output: each hip's offset from the COM in the world [m].
        free: ``(3, N)`` output: ``free_in`` over the N steps [m].
        cols: ``(3, N, 2)`` input (last tick's columns) and output: the foot's index in chi.
    """
    N = phase.shape[0]
    for j in range(N):
        p = phase[j]
        c, s_ = np.cos(yaw[p]), np.sin(yaw[p])
        for e in range(3):
            free[e, j] = free_in[e, j]
        for side in range(2):
            row = 2 * j + side
            on = contact[p, side]
            active[j, side] = on
            hip_world[0, j, side] = c * hips[side, 0] - s_ * hips[side, 1]
            hip_world[1, j, side] = s_ * hips[side, 0] + c * hips[side, 1]
            hip_world[2, j, side] = hips[side, 2]
            for e in range(3):
                A[row, cols[e, j, side]] = 0.0
                cols[e, j, side] = foot_offset + e * 2 * phases + side * phases + p
            if not on:
                lower[row] = -np.inf
                upper[row] = np.inf
                A[row, :] = 0.0


def evaluate_rows(
    chi: Array,
    pos_u: Array,
    free: Array,
    hip_world: Array,
    cols: NDArray[np.int64],
    active: NDArray[np.bool_],
    low: float,
    high: float,
    forced: Array,
    feet: Array,
    d: Array,
    g: Array,
    violation: Array,
) -> None:
    """``d = c_j + R h_s - f_s`` ``(3, N, 2)``, ``g = |d|^2`` ``(N, 2)`` and the violation at ``chi``.

    Args:
        chi: ``(n,)`` the iterate.
        pos_u: ``(N, N)`` the COM positions' map from the jerks.
        free: ``(3, N)`` the COM positions with zero jerk [m].
        hip_world: ``(3, N, 2)`` each hip's offset from the COM in the world [m].
        cols: ``(3, N, 2)`` the foot's x, y, z index in chi.
        active: ``(N, 2)`` rows switched on.
        low: The reach ``r_min`` [m].
        high: The reach ``r_max`` [m].
        forced: ``(3, N)`` output: the jerks' share of the COM positions [m].
        feet: ``(3, N, 2)`` output: the feet at ``chi`` [m].
        d: ``(3, N, 2)`` output, as above [m].
        g: ``(N, 2)`` output, as above [m^2].
        violation: ``(N, 2)`` output: the distance beyond ``[low, high]`` of the rows on [m].
    """
    N = pos_u.shape[0]
    for e in range(3):
        for j in range(N):
            total = 0.0
            for k in range(N):
                total += pos_u[j, k] * chi[e * N + k]
            forced[e, j] = total
    for j in range(N):
        for side in range(2):
            squared = 0.0
            for e in range(3):
                foot = chi[cols[e, j, side]]
                feet[e, j, side] = foot
                gap = free[e, j] + forced[e, j] + hip_world[e, j, side] - foot
                d[e, j, side] = gap
                squared += gap * gap
            g[j, side] = squared
            distance = np.sqrt(squared)
            beyond = max(distance - high, low - distance, 0.0)
            violation[j, side] = beyond if active[j, side] else 0.0


def linearize_rows(
    A: Array,
    lower: Array,
    upper: Array,
    d: Array,
    forced: Array,
    feet: Array,
    g: Array,
    active: NDArray[np.bool_],
    pos_u: Array,
    cols: NDArray[np.int64],
    low2: float,
    high2: float,
) -> None:
    """The rows' Jacobian ``A`` ``(2 N, n)`` and shifted bounds ``(2 N,)`` at the evaluated iterate.

    Row ``2 j + s``: ``2 d_e pos_u[j]`` on the jerks of axis e, ``-2 d_e`` on the foot's axis e,
    bounds ``r^2 - g + J chi`` (``J chi = 2 d . (forced - foot)``); rows off: zeros, infinite bounds.
    """
    N = pos_u.shape[0]
    for j in range(N):
        for side in range(2):
            row = 2 * j + side
            on = active[j, side]
            jchi = 0.0
            for e in range(3):
                twice = 2.0 * d[e, j, side] if on else 0.0
                for k in range(N):
                    A[row, e * N + k] = twice * pos_u[j, k]
                A[row, cols[e, j, side]] = -twice
                jchi += twice * (forced[e, j] - feet[e, j, side])
            if on:
                lower[row] = low2 - g[j, side] + jchi
                upper[row] = high2 - g[j, side] + jchi
            else:
                lower[row] = -np.inf
                upper[row] = np.inf


def factored_rows(
    F: Array,
    d: Array,
    active: NDArray[np.bool_],
    pos_u_inv: Array,
    cols: NDArray[np.int64],
    foot_inverse: Array,
    foot_offset: int,
    previous: NDArray[np.int64],
) -> None:
    """The rows of ``M = A R^{-1}`` ``(2 N, n)``: ``pos_u R_e^{-1}`` on the jerks, the foot's diagonal.

    Args:
        F: ``(2 N, n)`` output, the rows in ``M``.
        d: ``(3, N, 2)`` the hip-to-foot vectors at the evaluated iterate [m].
        active: ``(N, 2)`` rows switched on.
        pos_u_inv: ``(3, N, N)`` ``pos_u R_e^{-1}`` per axis.
        foot_inverse: ``(6 M,)`` the diagonal of ``R^{-1}`` over the foot block.
        cols: ``(3, N, 2)`` the foot's x, y, z index in chi.
        foot_offset: Index of the foot block in chi.
        previous: ``(3, N, 2)`` the foot columns written last time (cleared first).
    """
    N = pos_u_inv.shape[1]
    for j in range(N):
        for side in range(2):
            row = 2 * j + side
            for e in range(3):
                F[row, previous[e, j, side]] = 0.0
    for j in range(N):
        for side in range(2):
            row = 2 * j + side
            on = active[j, side]
            for e in range(3):
                twice = 2.0 * d[e, j, side] if on else 0.0
                for k in range(N):
                    F[row, e * N + k] = twice * pos_u_inv[e, j, k]
                col = cols[e, j, side]
                F[row, col] = -twice * foot_inverse[col - foot_offset]


def _warm_up(k: SimpleNamespace) -> None:
    """Call the kernels on the hot path's types (compiles or loads them)."""
    N, n = 2, 12
    cols = np.full((3, N, 2), 6, dtype=np.int64)
    active = np.ones((N, 2), dtype=np.bool_)
    d, feet, forced, g = np.zeros((3, N, 2)), np.zeros((3, N, 2)), np.zeros((3, N)), np.zeros((N, 2))
    pos_u, hips = np.eye(N), np.zeros((2, 3))
    A, lower, upper = np.zeros((2 * N, n)), np.zeros(2 * N), np.zeros(2 * N)
    phase, contact = np.zeros(N, dtype=np.int64), np.ones((1, 2), dtype=np.bool_)
    free = np.zeros((3, N))
    k.tick_rows(A, lower, upper, phase, contact, np.zeros(1), hips, free, 6, 1, active, d, forced, cols)
    k.evaluate_rows(np.zeros(n), pos_u, free, d.copy(), cols, active, 0.1, 1.0, forced, feet, d, g, g.copy())
    k.linearize_rows(A, lower, upper, d, forced, feet, g, active, pos_u, cols, 0.01, 1.0)
    k.factored_rows(A, d, active, np.zeros((3, N, N)), cols, np.ones(6), 6, cols.copy())


_KERNELS = KernelSet(
    {
        "tick_rows": tick_rows,
        "evaluate_rows": evaluate_rows,
        "linearize_rows": linearize_rows,
        "factored_rows": factored_rows,
    },
    "the reach rows' kernels are",
    _warm_up,
)


@dataclass(frozen=True)
class LegReach:
    """The legs' reach for the reach rows.

    Attributes:
        hips: ``(2, 3)`` left and right hip in the pelvis frame [m] (the pelvis at the COM).
        r_min: Least hip-to-sole distance [m].
        r_max: Largest hip-to-sole distance [m].
    """

    hips: tuple[tuple[float, float, float], tuple[float, float, float]]
    r_min: float
    r_max: float

    def __post_init__(self) -> None:
        hips = v.array("reach.hips", np.asarray(self.hips, dtype=float).tolist(), (2, 3))
        object.__setattr__(self, "hips", tuple(tuple(float(c) for c in h) for h in hips))
        low = v.real("reach.r_min", self.r_min, minimum=0.0)
        high = v.real("reach.r_max", self.r_max, minimum=0.0, exclusive=True)
        if not low < high:
            raise ConfigError("reach.r_max", self.r_max, f"a distance > r_min = {low} [m]")
        object.__setattr__(self, "r_min", float(low))
        object.__setattr__(self, "r_max", float(high))

    @classmethod
    def of_robot(cls, robot: object) -> LegReach:
        """The reach of a :class:`~vhwalkgen.robot.description.RobotDescription`."""
        low, high = robot.leg_reach  # type: ignore[attr-defined]
        return cls(robot.hip_positions, low, high)  # type: ignore[attr-defined]


class Reach(EvaluatedFamily):
    """2 N rows (step j, side s; row ``2 j + s``): ``r_min^2 <= |c_j + R h_s - f_s|^2 <= r_max^2``.

    A row is switched off (infinite bounds, zero entries) while its foot is in the air in step
    j's phase. 0 rows without a :class:`LegReach`.

    Args:
        layout: Decision layout.
        prediction: Prediction matrices (``pos_u`` of the N grid steps).
        reach: The legs' reach, or ``None`` for no rows.
    """

    name = "reach"
    soft = True

    def __init__(
        self, layout: DecisionLayout, prediction: PredictionMatrices, reach: LegReach | None
    ) -> None:
        super().__init__(layout)
        self.reach = reach
        N = layout.steps
        self.size = 0 if reach is None else 2 * N
        self._pos_u = np.ascontiguousarray(prediction.pos_u)  # (N, N)
        self._pos_u_inv: Array | None = None  # (3, N, N) pos_u R_e^{-1}, with a factor
        self._foot_inverse: Array | None = None
        hips = np.zeros((2, 3)) if reach is None else np.array(reach.hips, dtype=float)
        self._hips = hips
        self._r2 = (0.0, 1.0) if reach is None else (reach.r_min**2, reach.r_max**2)
        self._radii = (0.0, 1.0) if reach is None else (reach.r_min, reach.r_max)
        # Per tick: active (N, 2), hip offsets in the world (3, N, 2), free COM (3, N), foot
        # columns (3, N, 2), the flat indices of the foot entries in the rows.
        self._active = np.zeros((N, 2), dtype=bool)
        self._hip_world = np.zeros((3, N, 2))
        self._free = np.zeros((3, N))
        self._cols = np.full((3, N, 2), layout.foot_offset, dtype=np.int64)
        self._contact = np.zeros((layout.phases, 2), dtype=bool)
        self._yaw = np.zeros(layout.phases)
        # Per evaluation: d (3, N, 2), g (N, 2), the forced COM (3, N), the foot values (3, N, 2).
        self.d = np.zeros((3, N, 2))
        self.g = np.zeros((N, 2))
        self._forced = np.zeros((3, N))
        self._feet = np.zeros((3, N, 2))
        self._violation = np.zeros((N, 2))
        self._cols_previous_m = np.full((3, N, 2), layout.foot_offset, dtype=np.int64)  # last in M
        self._kernels = _KERNELS.load() if reach is not None else None

    def set_factor(self, factor: GoalFactor) -> None:
        """Keep what the rows of ``M = A R^{-1}`` need: ``pos_u R_e^{-1}`` and the foot diagonal."""
        self._pos_u_inv = factor.jerk_rows(self._pos_u)
        self._foot_inverse = np.asarray(factor.foot_inverse, dtype=float)

    def write_structure(self, rows: Rows) -> None:
        rows.lower[:], rows.upper[:] = -np.inf, np.inf

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        assert self._kernels is not None
        h, L = tick.horizon, self.layout
        for p, support in enumerate(h.support):
            self._contact[p] = support.contact
        if h.foot_yaw is None:
            self._yaw[:] = 0.0
        else:
            self._yaw[:] = mean_yaw(h.foot_yaw[:, 0], h.foot_yaw[:, 1])
        self._kernels.tick_rows(
            rows.A, rows.lower, rows.upper, tick.phase_of[: L.steps], self._contact, self._yaw,
            self._hips, tick.free_position, L.foot_offset, L.phases, self._active, self._hip_world,
            self._free, self._cols,
        )  # fmt: skip

    # ------------------------------------------------------------------------------ evaluation
    def evaluate(self, chi: Array) -> None:
        """``d`` and ``g`` of every row at ``chi`` (kept for :meth:`linearize`)."""
        assert self._kernels is not None
        low, high = self._radii
        self._kernels.evaluate_rows(
            chi, self._pos_u, self._free, self._hip_world, self._cols, self._active, low, high,
            self._forced, self._feet, self.d, self.g, self._violation,
        )  # fmt: skip

    def values(self, chi: Array) -> Array:
        """``(2 N,)`` g of every row at ``chi`` (rows ``2 j + s``), leaving the evaluated iterate alone."""
        N = self.layout.steps
        com = self._free + chi[: 3 * N].reshape(3, N) @ self._pos_u.T
        d = com[:, :, None] + self._hip_world - chi[self._cols]
        return np.einsum("ejs,ejs->js", d, d).ravel()

    def value_bounds(self) -> tuple[Array, Array]:
        """``(2 N,)`` bounds on :meth:`values` (rows ``2 j + s``): ``r_min^2``, ``r_max^2``; off: infinite."""
        on = self._active.ravel()
        low, high = self._r2
        return np.where(on, low, -np.inf), np.where(on, high, np.inf)

    @property
    def hip_offsets(self) -> Array:
        """``(3, N, 2)`` each hip's offset from the COM in the world this tick [m]."""
        return self._hip_world

    @property
    def foot_columns(self) -> NDArray[np.int64]:
        """``(3, N, 2)`` the index in chi of the foot's x, y, z of each row this tick."""
        return self._cols

    def distances(self) -> Array:
        """``(N, 2)`` hip-to-foot distance [m] at the evaluated iterate."""
        return np.sqrt(self.g)

    @property
    def active(self) -> NDArray[np.bool_]:
        """``(N, 2)`` the rows switched on this tick (foot in contact)."""
        return self._active

    def violation(self) -> tuple[float, float]:
        """The worst and the summed distance [m] beyond ``[r_min, r_max]`` at the evaluated iterate."""
        v = self._violation
        return float(v.max()), float(v.sum())

    def linearize(self, rows: Rows, factored: Array | None) -> None:
        """Write the rows' Jacobian (in ``rows.A`` and ``factored``, its rows of ``M``) and bounds."""
        assert self._kernels is not None
        low, high = self._r2
        self._kernels.linearize_rows(
            rows.A, rows.lower, rows.upper, self.d, self._forced, self._feet, self.g, self._active,
            self._pos_u, self._cols, low, high,
        )  # fmt: skip
        if factored is not None:
            assert self._pos_u_inv is not None and self._foot_inverse is not None
            self._kernels.factored_rows(
                factored, self.d, self._active, self._pos_u_inv, self._cols, self._foot_inverse,
                self.layout.foot_offset, self._cols_previous_m,
            )  # fmt: skip
            self._cols_previous_m[:] = self._cols
