"""quadprog: the Goldfarb-Idnani dual method the paper uses (ref. [13]).

H is factorised once (``H = R^T R``) and quadprog is given ``R^{-1}`` with ``factorized=True``,
as the paper stores its Cholesky factor. quadprog keeps no state between solves (no warm start).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from vhwalkgen.qp.base import Array, QPBackend, QPResult, QPStatus

__all__ = ["QuadprogBackend"]


class QuadprogBackend(QPBackend):
    """Goldfarb-Idnani through quadprog, with the inverse Cholesky factor reused."""

    name = "quadprog"

    def __init__(self) -> None:
        import quadprog

        self._quadprog = quadprog
        self._r_inverse: Array | None = None

    def setup(self, hessian: Array) -> None:
        """Factorise ``H = R^T R`` and keep ``R^{-1}``."""
        upper = scipy.linalg.cholesky(hessian, lower=False)
        self._r_inverse = scipy.linalg.solve_triangular(upper, np.eye(len(hessian)), lower=False)

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve (quadprog form: ``min 1/2 x'Gx - a'x`` s.t. ``C'x >= b``, equalities first)."""
        assert self._r_inverse is not None, "setup() first"
        has_upper = ~equality & np.isfinite(upper)
        has_lower = ~equality & np.isfinite(lower)
        C = np.concatenate([A[equality], -A[has_upper], A[has_lower]])
        b = np.concatenate([upper[equality], -upper[has_upper], lower[has_lower]])
        try:
            x, _, _, iterations, lagrangian, _ = self._quadprog.solve_qp(
                self._r_inverse, -g, C.T, b, int(equality.sum()), True
            )
        except ValueError as error:
            status = QPStatus.INFEASIBLE if "inconsistent" in str(error) else QPStatus.FAILED
            return QPResult(np.full(A.shape[1], np.nan), status, 0)
        n_eq, n_up = int(equality.sum()), int(has_upper.sum())
        multipliers = np.zeros(A.shape[0])
        multipliers[equality] = -lagrangian[:n_eq]
        multipliers[has_upper] += lagrangian[n_eq : n_eq + n_up]
        multipliers[has_lower] -= lagrangian[n_eq + n_up :]
        return QPResult(np.asarray(x, dtype=float), QPStatus.SOLVED, int(iterations[0]), multipliers)
