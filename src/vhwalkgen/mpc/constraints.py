r"""All constraint rows of one horizon, kept in preallocated arrays and linearised in place.

Every row reads ``lower <= A chi <= upper``. Linear rows are written once (structure) or once
per tick (bounds); the nonlinear rows (ZMP, terrain) are re-linearised at each SQP iterate
:math:`\chi_k` as ``g(chi_k) + J (chi - chi_k) <= 0``, i.e. ``J chi <= J chi_k - g(chi_k)``, so
that the QP's unknown is the next iterate itself and its linear cost term stays that of the goal.

Row blocks, in order (N preview steps, M phases):

===================  ===========  =====================================================
block                rows         meaning
===================  ===========  =====================================================
``committed``        4            x, y of both feet in phase 0 equal the committed feet (eq. 28)
``no_slide``         4 (M - 1)    a foot in contact in phase k keeps x, y in phase k+1 (eq. 25-27)
``terrain``          2 M          foot z = terrain height at the foot's x, y (eq. 29, an equality)
``pinned``           4 M          x, y of chosen feet in chosen phases fixed (``feet_pinned``; others off)
``constant_height``  N or 0       z jerk = 0 (only with ``constant_height``)
``zmp``              4 (N + K)    ZMP box at N grid steps and K extra sample times, x upper,
                                 x lower, y upper, y lower (eq. 3-4, 19-24)
``contact``          N            margin :math:`\le \ddot z_j + g \le` optional maximum (unilateral contact)
``com_height``       N or 0       COM height above the support centre within limits (leg length)
``foot_distance``    2 M          left minus right in x and y within limits (eq. 30)
``capture``          2 or 0       DCM at step N within the ZMP box around its target
===================  ===========  =====================================================

The ``capture`` rows (only with ``capture_omega``) bound the divergent component of motion
:math:`\xi_N = p_N + v_N / \omega` of the last preview step: ``min <= xi_N - target <= max``
with the ZMP bounds, where the target is the support centre at step N or a given point (the DCM
of the plan's tail). They make the horizon's end recoverable, which the paper's formulation
lacks and tight bounds need.

The ZMP rows use the bilinear structure of eq. 3 rather than dense n-by-n matrices. With the
affine forms :math:`a_j = x_j - x^{sup}_j`, :math:`b_j = \ddot z_j + g`,
:math:`c_j = z_j - z^{sup}_j`, :math:`d_j = \ddot x_j`, eq. 3 reads

.. math::
    w_j = a_j b_j - c_j d_j, \qquad x_{min} b_j \le w_j \le x_{max} b_j ,

and :math:`\nabla w_j = b_j \nabla a_j + a_j \nabla b_j - d_j \nabla c_j - c_j \nabla d_j`, each
gradient of an affine form being one row of a prediction matrix or of the support-centre map.
Divided by :math:`b_j > 0` this is exactly eq. 1 with eq. 2.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.footsteps.support import Support
from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.layout import DecisionLayout
from vhwalkgen.terrain.base import Terrain

__all__ = ["HorizonConstraints", "RowBlock", "CONSTRAINT_FAMILIES"]

Array = NDArray[np.float64]

#: Names of the row blocks, in row order. ``max_violation`` reports each in its own unit:
#: metres for all but ``contact`` [m/s^2]; ``zmp`` is the ZMP excursion from its box [m].
CONSTRAINT_FAMILIES = (
    "committed",
    "no_slide",
    "terrain",
    "pinned",
    "constant_height",
    "zmp",
    "contact",
    "com_height",
    "foot_distance",
    "capture",
)


class RowBlock(NamedTuple):
    """Rows ``start:stop`` of the constraint matrix."""

    start: int
    stop: int

    @property
    def rows(self) -> slice:
        """The rows as a slice."""
        return slice(self.start, self.stop)


class HorizonConstraints:
    """The constraint rows of one horizon.

    Usage per tick: :meth:`set_tick`, then per SQP iterate :meth:`evaluate` and
    :meth:`linearize`; ``A``, ``lower``, ``upper`` and ``equality`` then hold the QP's rows.

    Args:
        layout: Decision layout.
        prediction: Prediction matrices.
        bounds: ZMP, foot-distance and contact bounds.
        terrain: Terrain the feet stand on.
        gravity: [m/s^2].
        constant_height: Add rows that keep the z jerk at zero.
        samples: Prediction rows at K extra times where the ZMP is also bounded (for instance
            the next control tick); ``None`` for none.
        capture_omega: Natural frequency [1/s] of the capturability rows; ``None`` for none.
    """

    def __init__(
        self,
        layout: DecisionLayout,
        prediction: PredictionMatrices,
        bounds: Bounds,
        terrain: Terrain,
        gravity: float,
        constant_height: bool = False,
        samples: PredictionMatrices | None = None,
        capture_omega: float | None = None,
    ) -> None:
        self.layout, self.prediction, self.bounds, self.terrain = layout, prediction, bounds, terrain
        self.gravity = gravity
        N, M = layout.steps, layout.phases
        K = 0 if samples is None else samples.pos_u.shape[0]
        self.extra_samples = K
        # ZMP sample rows: the N grid steps, then the K extra times.
        stack = (lambda name: np.vstack([getattr(prediction, name)] + ([getattr(samples, name)] if K else [])))
        self._zp = {name: stack(name) for name in ("pos_s", "acc_s", "pos_u", "acc_u")}
        S = N + K
        sizes = {
            "committed": 4,
            "no_slide": 4 * (M - 1),
            "terrain": 2 * M,
            "pinned": 4 * M,
            "constant_height": N if constant_height else 0,
            "zmp": 4 * S,
            "contact": N,
            "com_height": 0 if bounds.com_height is None else N,
            "foot_distance": 2 * M,
            "capture": 0 if capture_omega is None else 2,
        }
        self.capture_omega = capture_omega
        self.blocks: dict[str, RowBlock] = {}
        start = 0
        for name in CONSTRAINT_FAMILIES:
            self.blocks[name] = RowBlock(start, start + sizes[name])
            start += sizes[name]
        m, n = start, layout.size
        self.A = np.zeros((m, n))
        self.lower = np.full(m, -np.inf)
        self.upper = np.full(m, np.inf)
        self.equality = np.zeros(m, dtype=bool)
        self._write_linear_structure()
        # Foot coordinates in the order of the foot block of chi: axis, side, phase.
        sides, phases = np.meshgrid(np.arange(2), np.arange(M), indexing="ij")
        self._foot_xyz = np.stack([layout.foot(a, sides.ravel(), phases.ravel()) for a in range(3)])  # (3, 2M)
        self._terrain_rows = np.arange(*self.blocks["terrain"])
        self._zmp_rows = np.arange(*self.blocks["zmp"]).reshape(2, 2, S)  # axis, (upper, lower), sample
        self._chi = np.zeros(n)

    # ----------------------------------------------------------------------------------- setup
    def _write_linear_structure(self) -> None:
        L, P, A = self.layout, self.prediction, self.A
        N, M = L.steps, L.phases
        r = self.blocks["committed"].start
        for side in range(2):
            for axis in range(2):
                A[r, L.foot(axis, side, 0)] = 1.0
                r += 1
        r = self.blocks["no_slide"].start
        for k in range(M - 1):
            for side in range(2):
                for axis in range(2):
                    A[r, L.foot(axis, side, k + 1)] = 1.0
                    A[r, L.foot(axis, side, k)] = -1.0
                    r += 1
        r = self.blocks["pinned"].start
        for k in range(M):
            for side in range(2):
                for axis in range(2):
                    A[r, L.foot(axis, side, k)] = 1.0
                    r += 1
        for t, row in enumerate(range(*self.blocks["terrain"])):
            A[row, L.foot(2, t // M, t % M)] = 1.0
        rows = self.blocks["constant_height"].rows
        A[rows, L.jerk(2)] = np.eye(N)[: rows.stop - rows.start]
        self.lower[rows] = self.upper[rows] = 0.0
        A[self.blocks["contact"].rows, L.jerk(2)] = P.acc_u
        r = self.blocks["foot_distance"].start
        for axis in range(2):
            for k in range(M):
                A[r, L.foot(axis, 0, k)] = 1.0
                A[r, L.foot(axis, 1, k)] = -1.0
                self.lower[r], self.upper[r] = self.bounds.foot_distance[axis]
                r += 1

    def set_tick(self, horizon: HorizonInput) -> None:
        """Write the rows and bounds that depend on this tick's support sequence and state."""
        L, P = self.layout, self.prediction
        self._state = horizon.com_state
        # Committed feet (eq. 28): left x, left y, right x, right y.
        rows = self.blocks["committed"].rows
        self.lower[rows] = self.upper[rows] = horizon.feet_committed.ravel()
        # No sliding (eq. 25-27): active for the feet in contact during phase k.
        r = self.blocks["no_slide"].start
        for k in range(L.phases - 1):
            contact = horizon.support[k].contact
            for side in range(2):
                low, high = (0.0, 0.0) if contact[side] else (-np.inf, np.inf)
                self.lower[r : r + 2], self.upper[r : r + 2] = low, high
                r += 2
        # Pinned feet: equality where a value is given, the row switched off elsewhere.
        rows = self.blocks["pinned"].rows
        if horizon.feet_pinned is None:
            self.lower[rows], self.upper[rows] = -np.inf, np.inf
        else:
            pins = horizon.feet_pinned.ravel()
            given = np.isfinite(pins)
            self.lower[rows] = np.where(given, pins, -np.inf)
            self.upper[rows] = np.where(given, pins, np.inf)
        # Unilateral contact: P_as z0 + P_au u_z + g >= margin.
        rows = self.blocks["contact"].rows
        free_acc = self.gravity + P.acc_s @ horizon.com_state[2]
        self.lower[rows] = self.bounds.min_zdd_plus_g - free_acc
        if self.bounds.max_zdd_plus_g is not None:
            self.upper[rows] = self.bounds.max_zdd_plus_g - free_acc
        # Support centre at each ZMP sample (eq. 19-21): weights and foot columns.
        if len(horizon.sample_phase) != self.extra_samples:
            raise ValueError(f"horizon has {len(horizon.sample_phase)} sample phases, generator {self.extra_samples}")
        phase_of = np.concatenate([horizon.preview_phase, horizon.sample_phase])
        if horizon.centre_weights is None:
            weights = np.array([s.centre_weights for s in horizon.support])[phase_of]  # (S, 2)
        else:
            weights = horizon.centre_weights
        self._w_left, self._w_right = weights[:, 0].copy(), weights[:, 1].copy()
        self._col_left = np.stack([L.foot(a, 0, phase_of) for a in range(3)])  # (3, S)
        self._col_right = np.stack([L.foot(a, 1, phase_of) for a in range(3)])
        self.A[self.blocks["zmp"].rows, L.foot_offset :] = 0.0
        if self.bounds.com_height is not None:
            self._set_com_height(horizon, weights[: L.steps])
        if self.capture_omega is not None:
            self._set_capture(horizon, weights[L.steps - 1])
        self.support: tuple[Support, ...] = horizon.support
        self.preview_phase = horizon.preview_phase
        self.equality[:] = self.lower == self.upper
        self.equality[self.blocks["terrain"].rows] = True

    def _set_com_height(self, horizon: HorizonInput, weights: Array) -> None:
        L, P = self.layout, self.prediction
        assert self.bounds.com_height is not None
        rows = self.blocks["com_height"].rows
        r = np.arange(rows.start, rows.stop)
        self.A[rows, L.foot_offset :] = 0.0
        self.A[rows, L.jerk(2)] = P.pos_u
        self.A[r, L.foot(2, 0, horizon.preview_phase)] = -weights[:, 0]
        self.A[r, L.foot(2, 1, horizon.preview_phase)] = -weights[:, 1]
        free = P.pos_s @ horizon.com_state[2]
        low, high = self.bounds.com_height
        self.lower[rows], self.upper[rows] = low - free, high - free

    def _set_capture(self, horizon: HorizonInput, weights_n: Array) -> None:
        L, P, omega = self.layout, self.prediction, self.capture_omega
        assert omega is not None
        start = self.blocks["capture"].start
        self.A[start : start + 2, L.foot_offset :] = 0.0
        phase = int(horizon.preview_phase[-1])
        for axis in range(2):
            row = start + axis
            self.A[row, L.jerk(axis)] = P.pos_u[-1] + P.vel_u[-1] / omega
            free = (P.pos_s[-1] + P.vel_s[-1] / omega) @ horizon.com_state[axis]
            low, high = self.bounds.zmp[axis]
            if horizon.capture_point is None:
                self.A[row, L.foot(axis, 0, phase)] = -weights_n[0]
                self.A[row, L.foot(axis, 1, phase)] = -weights_n[1]
                target = 0.0
            else:
                target = float(horizon.capture_point[axis])
            self.lower[row], self.upper[row] = low + target - free, high + target - free

    # ------------------------------------------------------------------------------ evaluation
    def evaluate(self, chi: Array) -> None:
        """Evaluate the nonlinear quantities at ``chi`` (kept for :meth:`linearize`)."""
        L, Z = self.layout, self._zp
        N = L.steps
        self._chi[:] = chi
        jerks = chi[: 3 * N].reshape(3, N)
        self.position = self._state @ Z["pos_s"].T + jerks @ Z["pos_u"].T  # (3, S)
        self.acceleration = self._state @ Z["acc_s"].T + jerks @ Z["acc_u"].T  # (3, S)
        self.centre = self._w_left * chi[self._col_left] + self._w_right * chi[self._col_right]  # (3, S)
        self._a = self.position[:2] - self.centre[:2]  # (2, S)
        self._b = self.acceleration[2] + self.gravity  # (S,); the first N are the grid steps
        self._c = self.position[2] - self.centre[2]  # (S,)
        self._d = self.acceleration[:2]  # (2, S)
        self.moment = self._a * self._b - self._c * self._d  # (2, S): (zmp - centre) (zdd + g)
        fx, fy, fz = (chi[idx] for idx in self._foot_xyz)
        self._foot = (fx, fy, fz)
        self._height = self.terrain.height(fx, fy)

    def linearize(self) -> None:
        """Write the Jacobian rows and bounds of the nonlinear constraints at the evaluated iterate."""
        Z, L = self._zp, self.layout
        pos_u, acc_u = Z["pos_u"], Z["acc_u"]
        A, chi = self.A, self._chi
        b, c = self._b, self._c
        uz = L.jerk(2)
        for axis in range(2):
            up, lo = self._zmp_rows[axis]
            ue = L.jerk(axis)
            a, d = self._a[axis], self._d[axis]
            dw_de = b[:, None] * pos_u - c[:, None] * acc_u  # d w / d jerk_e
            A[up[0] : up[-1] + 1, ue] = dw_de
            A[lo[0] : lo[-1] + 1, ue] = -dw_de
            dw_dz = -d[:, None] * pos_u  # d w / d jerk_z, the a*db term added per bound below
            low, high = self.bounds.zmp[axis]
            A[up[0] : up[-1] + 1, uz] = dw_dz + (a - high)[:, None] * acc_u
            A[lo[0] : lo[-1] + 1, uz] = -dw_dz - (a - low)[:, None] * acc_u
            for rows, sign in ((up, 1.0), (lo, -1.0)):
                A[rows, self._col_left[axis]] = -sign * b * self._w_left
                A[rows, self._col_right[axis]] = -sign * b * self._w_right
                A[rows, self._col_left[2]] = sign * d * self._w_left
                A[rows, self._col_right[2]] = sign * d * self._w_right
            g_up = self.moment[axis] - high * b
            g_lo = low * b - self.moment[axis]
            self.upper[up] = A[up] @ chi - g_up
            self.upper[lo] = A[lo] @ chi - g_lo
        fx, fy, _ = self._foot
        hx, hy = self.terrain.gradient(fx, fy)
        rows = self._terrain_rows
        A[rows, self._foot_xyz[0]] = -hx
        A[rows, self._foot_xyz[1]] = -hy
        self.lower[rows] = self.upper[rows] = self._height - hx * fx - hy * fy

    # ------------------------------------------------------------------------------ violations
    def zmp_excursion(self) -> Array:
        """``(2, N + K)`` distance [m] by which the ZMP leaves its box at each sample (0 inside)."""
        b = np.maximum(self._b, 1e-12)
        offset = self.moment / b  # ZMP minus support centre, eq. 2
        out = np.empty_like(offset)
        for axis in range(2):
            low, high = self.bounds.zmp[axis]
            out[axis] = np.maximum(np.maximum(offset[axis] - high, low - offset[axis]), 0.0)
        return out

    def sample_excursion(self) -> float:
        """Worst ZMP excursion [m] at the extra sample times only (0 when there are none)."""
        if not self.extra_samples:
            return 0.0
        return float(np.max(self.zmp_excursion()[:, self.layout.steps :]))

    def violations(self) -> dict[str, float]:
        """Worst violation of each constraint family at the evaluated iterate (units in CONSTRAINT_FAMILIES)."""
        chi = self._chi
        out: dict[str, float] = {}
        for name in ("committed", "no_slide", "pinned", "constant_height", "com_height", "foot_distance", "capture"):
            rows = self.blocks[name].rows
            if rows.stop == rows.start:
                out[name] = 0.0
                continue
            r = self.A[rows] @ chi
            out[name] = float(max(0.0, np.max(self.lower[rows] - r), np.max(r - self.upper[rows])))
        out["terrain"] = float(np.max(np.abs(self._foot[2] - self._height)))
        out["zmp"] = float(np.max(self.zmp_excursion()))
        b = self._b[: self.layout.steps]
        top = np.inf if self.bounds.max_zdd_plus_g is None else self.bounds.max_zdd_plus_g
        out["contact"] = float(max(0.0, np.max(self.bounds.min_zdd_plus_g - b), np.max(b - top)))
        return out

    def l1_residual(self) -> float:
        """Sum of all constraint violations at the evaluated iterate, in the rows' own units.

        This is the infeasibility term of the SQP's l1 merit function.
        """
        chi, total = self._chi, 0.0
        for name in _LINEAR_BLOCKS:
            rows = self.blocks[name].rows
            if rows.stop > rows.start:
                r = self.A[rows] @ chi
                total += float(np.sum(np.maximum(self.lower[rows] - r, 0.0) + np.maximum(r - self.upper[rows], 0.0)))
        total += float(np.sum(np.abs(self._foot[2] - self._height)))
        b = self._b
        for axis in range(2):
            low, high = self.bounds.zmp[axis]
            w = self.moment[axis]
            total += float(np.sum(np.maximum(w - high * b, 0.0) + np.maximum(low * b - w, 0.0)))
        return total


#: Blocks whose rows are linear in chi (their rows in A never change within a tick).
_LINEAR_BLOCKS = ("committed", "no_slide", "pinned", "constant_height", "contact", "com_height", "foot_distance", "capture")
