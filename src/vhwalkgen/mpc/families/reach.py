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
and terrain they are evaluated and linearised here, in NumPy vectorised over the steps (the
stacker calls :meth:`Reach.evaluate` and :meth:`Reach.linearize`); their violation is reported in
metres, the distance beyond ``[r_min, r_max]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc.factor import GoalFactor
from vhwalkgen.mpc.families.base import Array, EvaluatedFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["LegReach", "Reach"]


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
        self._cols = np.zeros((3, N, 2), dtype=np.int64)
        self._flat = np.zeros(0, dtype=np.int64)
        self._rows_n = 0
        # Per evaluation: d (3, N, 2), g (N, 2), the forced COM (3, N), the foot values (3, N, 2).
        self.d = np.zeros((3, N, 2))
        self.g = np.zeros((N, 2))
        self._forced = np.zeros((3, N))
        self._feet = np.zeros((3, N, 2))
        self._violation = np.zeros((N, 2))
        self._sides = np.arange(2)
        self._flat_previous_m = np.zeros(0, dtype=np.int64)  # the foot entries last written in M

    def set_factor(self, factor: GoalFactor) -> None:
        """Keep what the rows of ``M = A R^{-1}`` need: ``pos_u R_e^{-1}`` and the foot diagonal."""
        self._pos_u_inv = factor.jerk_rows(self._pos_u)
        self._foot_inverse = np.asarray(factor.foot_inverse, dtype=float)

    def write_structure(self, rows: Rows) -> None:
        rows.lower[:], rows.upper[:] = -np.inf, np.inf
        self._rows_n = rows.A.shape[1]

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        L, N = self.layout, self.layout.steps
        h = tick.horizon
        phase = tick.phase_of[:N]
        contact = np.array([s.contact for s in h.support], dtype=bool)  # (M, 2)
        self._active[:] = contact[phase]
        yaw = np.zeros(L.phases) if h.foot_yaw is None else mean_yaw(h.foot_yaw[:, 0], h.foot_yaw[:, 1])
        psi = yaw[phase]  # (N,)
        cos, sin = np.cos(psi)[:, None], np.sin(psi)[:, None]
        hx, hy, hz = self._hips[:, 0][None, :], self._hips[:, 1][None, :], self._hips[:, 2][None, :]
        self._hip_world[0] = cos * hx - sin * hy
        self._hip_world[1] = sin * hx + cos * hy
        self._hip_world[2] = hz
        self._free[:] = tick.free_position[:, :N]
        # Foot entries: clear last tick's, then the columns of this tick's phases.
        np.put(rows.A, self._flat, 0.0)
        for axis in range(3):
            self._cols[axis] = L.foot(axis, self._sides[None, :], phase[:, None])
        local = np.arange(2 * N).reshape(N, 2)
        self._flat = (local[None] * self._rows_n + self._cols).ravel()
        off = ~self._active.ravel()
        rows.lower[off], rows.upper[off] = -np.inf, np.inf
        rows.A[off] = 0.0

    # ------------------------------------------------------------------------------ evaluation
    def evaluate(self, chi: Array) -> None:
        """``d`` and ``g`` of every row at ``chi`` (kept for :meth:`linearize`)."""
        N = self.layout.steps
        np.matmul(chi[: 3 * N].reshape(3, N), self._pos_u.T, out=self._forced)
        np.take(chi, self._cols, out=self._feet)
        np.add((self._free + self._forced)[:, :, None], self._hip_world, out=self.d)
        self.d -= self._feet
        np.einsum("ejs,ejs->js", self.d, self.d, out=self.g)
        dist = np.sqrt(self.g)
        low, high = self._radii
        v = np.maximum(np.maximum(dist - high, low - dist), 0.0)
        v[~self._active] = 0.0
        self._violation = v

    def values(self, chi: Array) -> Array:
        """``(2 N,)`` g of every row at ``chi`` (rows ``2 j + s``), leaving the evaluated iterate alone."""
        N = self.layout.steps
        com = self._free + chi[: 3 * N].reshape(3, N) @ self._pos_u.T
        d = com[:, :, None] + self._hip_world - chi[self._cols]
        return np.einsum("ejs,ejs->js", d, d).ravel()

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
        N, n = self.layout.steps, self._rows_n
        active = self._active
        twice = 2.0 * np.where(active[None], self.d, 0.0)  # (3, N, 2): 2 d, zero for rows off
        A = rows.A.reshape(N, 2, n)
        for e in range(3):
            A[:, :, e * N : (e + 1) * N] = twice[e][:, :, None] * self._pos_u[:, None, :]
        np.put(rows.A, self._flat, -twice)
        # J chi_k = 2 d . (forced COM - foot): the shifted bounds.
        jchi = np.einsum("ejs,ejs->js", twice, self._forced[:, :, None] - self._feet).ravel()
        g = self.g.ravel()
        on = active.ravel()
        low, high = self._r2
        rows.lower[:] = np.where(on, low - g + jchi, -np.inf)
        rows.upper[:] = np.where(on, high - g + jchi, np.inf)
        if factored is not None:
            assert self._pos_u_inv is not None and self._foot_inverse is not None
            F = factored.reshape(N, 2, n)
            for e in range(3):
                F[:, :, e * N : (e + 1) * N] = twice[e][:, :, None] * self._pos_u_inv[e][:, None, :]
            offset = self.layout.foot_offset
            np.put(factored, self._flat_previous_m, 0.0)
            np.put(factored, self._flat, -twice * self._foot_inverse[self._cols - offset])
            self._flat_previous_m = self._flat
