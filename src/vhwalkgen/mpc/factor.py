r"""The goal Hessian's Cholesky factor :math:`H = R^T R`, kept in the Hessian's block structure.

With :math:`y = R \chi` the QP of every SQP iteration becomes a least-distance problem,

.. math::
    \min_y \tfrac12 |y|^2 + (R^{-T} q)^T y \quad\text{s.t.}\quad l \le (A R^{-1})\, y \le u ,

which is what a dual active-set solver such as DAQP works on internally. Handing it this form
directly spares it the dense :math:`O(m n^2)` product :math:`A R^{-1}` of every QP: the caller
builds :math:`A R^{-1}` from the rows' structure in :math:`O(m n)` instead
(:meth:`vhwalkgen.mpc.constraints.HorizonConstraints.linearize`). The rows, and so the
multipliers, are the same in both coordinates.

The goal (:mod:`vhwalkgen.mpc.goal`) does not couple the axes, nor the feet with anything, so H is
block diagonal: one dense N x N block per jerk axis and a diagonal over the 6 M foot coordinates.
R and :math:`R^{-1}` have the same blocks (upper triangular for the jerks, a diagonal for the
feet); nothing here forms an n x n matrix except :meth:`GoalFactor.dense_inverse` (for tests).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["GoalFactor"]

Array = NDArray[np.float64]


class GoalFactor:
    """``H = R^T R`` for the goal's block-diagonal Hessian, and the maps between ``chi`` and ``y = R chi``.

    Args:
        layout: Decision layout (n = 3 N + 6 M).
        hessian: ``(n, n)`` goal Hessian: symmetric positive definite, block diagonal by jerk axis,
            diagonal over the feet.

    Raises:
        ValueError: ``hessian`` couples the blocks (it is not the goal's structure).

    Attributes:
        jerk_factor: ``(3, N, N)`` upper-triangular ``R_e`` of each jerk axis e (x, y, z).
        jerk_inverse: ``(3, N, N)`` upper-triangular ``R_e^{-1}``.
        foot_inverse: ``(6 M,)`` the diagonal of ``R^{-1}`` over the foot coordinates
            (``1 / sqrt(H_ii)``), in the order of the foot block of chi.
    """

    def __init__(self, layout: DecisionLayout, hessian: Array) -> None:
        N, n, offset = layout.steps, layout.size, layout.foot_offset
        hessian = np.asarray(hessian, dtype=float)
        structure = np.zeros((n, n), dtype=bool)
        for axis in range(3):
            structure[layout.jerk(axis), layout.jerk(axis)] = True
        structure[np.arange(offset, n), np.arange(offset, n)] = True
        if np.any(hessian[~structure]):
            raise ValueError("the Hessian couples jerk axes or feet; GoalFactor needs the goal's structure")
        self.layout = layout
        self.jerk_factor = np.stack(
            [scipy.linalg.cholesky(hessian[layout.jerk(e), layout.jerk(e)], lower=False) for e in range(3)]
        )
        eye = np.eye(N)
        self.jerk_inverse = np.stack(
            [scipy.linalg.solve_triangular(self.jerk_factor[e], eye, lower=False) for e in range(3)]
        )
        self.foot_inverse = 1.0 / np.sqrt(np.diag(hessian)[offset:])

    # -------------------------------------------------------------------------------- vectors
    def to_factored(self, chi: Array) -> Array:
        """``(n,)`` ``y = R chi``."""
        N, offset = self.layout.steps, self.layout.foot_offset
        y = np.empty_like(chi)
        np.matmul(self.jerk_factor, chi[:offset].reshape(3, N, 1), out=y[:offset].reshape(3, N, 1))
        y[offset:] = chi[offset:] / self.foot_inverse
        return y

    def from_factored(self, y: Array) -> Array:
        """``(n,)`` ``chi = R^{-1} y`` (a new array)."""
        N, offset = self.layout.steps, self.layout.foot_offset
        chi = np.empty_like(y)
        np.matmul(self.jerk_inverse, y[:offset].reshape(3, N, 1), out=chi[:offset].reshape(3, N, 1))
        np.multiply(y[offset:], self.foot_inverse, out=chi[offset:])
        return chi

    def linear(self, q: Array) -> Array:
        """``(n,)`` the linear term in ``y``: ``R^{-T} q``."""
        N, offset = self.layout.steps, self.layout.foot_offset
        v = np.empty_like(q)
        np.matmul(q[:offset].reshape(3, 1, N), self.jerk_inverse, out=v[:offset].reshape(3, 1, N))
        np.multiply(q[offset:], self.foot_inverse, out=v[offset:])
        return v

    # ----------------------------------------------------------------------------------- rows
    def jerk_rows(self, rows: Array) -> Array:
        """``(3, k, N)``: ``(k, N)`` rows on one axis's jerks (prediction rows) times each ``R_e^{-1}``."""
        return np.matmul(rows, self.jerk_inverse)

    def transform_rows(self, A: Array, out: Array | None = None) -> Array:
        """``A R^{-1}`` for any ``(k, n)`` rows, block by block (``O(k N^2)``; ``out`` may be given)."""
        N, offset = self.layout.steps, self.layout.foot_offset
        if out is None:
            out = np.empty_like(A)
        for e in range(3):
            block = slice(e * N, (e + 1) * N)
            np.matmul(A[:, block], self.jerk_inverse[e], out=out[:, block])
        np.multiply(A[:, offset:], self.foot_inverse, out=out[:, offset:])
        return out

    def dense_inverse(self) -> Array:
        """``(n, n)`` ``R^{-1}`` as one matrix (for tests and checks; never on the hot path)."""
        n, N, offset = self.layout.size, self.layout.steps, self.layout.foot_offset
        out = np.zeros((n, n))
        for e in range(3):
            out[e * N : (e + 1) * N, e * N : (e + 1) * N] = self.jerk_inverse[e]
        out[np.arange(offset, n), np.arange(offset, n)] = self.foot_inverse
        return out
