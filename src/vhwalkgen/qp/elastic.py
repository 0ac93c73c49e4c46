r"""Elastic mode: a QP whose chosen inequality rows may be violated, at an exact l1 price.

Each soft row i gets a slack :math:`s_i \ge 0` and reads :math:`l_i - s_i \le A_i x \le u_i + s_i`;
the cost gains :math:`\rho \sum_i s_i + \tfrac{\epsilon}{2} \sum_i s_i^2`. With :math:`\rho` above
the rows' multipliers this is an exact penalty: a feasible QP keeps its solution, and an
infeasible one gets the least-violating plan instead of none.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.qp.base import Array, QPBackend, QPResult

__all__ = ["ElasticBackend"]


class ElasticBackend(QPBackend):
    """Wraps another backend, adding one slack per soft row.

    Args:
        inner: The backend that solves the enlarged QP (its own instance).
        soft: ``(m,)`` which rows may be relaxed (equality rows never are).
        penalty: rho, the price of a unit of violation (in the row's units).
        regularization: epsilon, keeps the enlarged Hessian positive definite.
    """

    name = "elastic"

    def __init__(
        self, inner: QPBackend, soft: NDArray[np.bool_], penalty: float = 1e5, regularization: float = 1.0
    ) -> None:
        self.inner, self.soft = inner, np.asarray(soft, dtype=bool)
        self.penalty, self.regularization = penalty, regularization
        self._n = 0

    def setup(self, hessian: Array) -> None:
        """Factorise the enlarged Hessian ``blockdiag(H, epsilon I)`` once."""
        n, k = hessian.shape[0], int(self.soft.sum())
        big = np.zeros((n + k, n + k))
        big[:n, :n] = hessian
        big[n:, n:] = self.regularization * np.eye(k)
        self._n = n
        self.inner.setup(big)

    def reset(self) -> None:
        """Forget the inner backend's warm start."""
        self.inner.reset()

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve the enlarged QP and return its plan part (the slacks are dropped)."""
        n, soft = self._n, self.soft & ~equality
        k = int(self.soft.sum())
        index = np.flatnonzero(self.soft)
        m = A.shape[0]
        # Rows: the original ones (soft rows get -s on their upper and +s on their lower side),
        # split into two when a soft row has both bounds; then s >= 0.
        columns = np.zeros((m, k))
        slot = {row: j for j, row in enumerate(index)}
        upper_rows = A.copy()
        extra_rows, extra_low, extra_up = [], [], []
        for row in np.flatnonzero(soft):
            j = slot[row]
            if np.isfinite(upper[row]) and np.isfinite(lower[row]):
                columns[row, j] = -1.0  # A x - s <= u
                extra = np.zeros(n + k)
                extra[:n], extra[n + j] = A[row], 1.0  # A x + s >= l
                extra_rows.append(extra)
                extra_low.append(lower[row])
                extra_up.append(np.inf)
            elif np.isfinite(upper[row]):
                columns[row, j] = -1.0
            else:
                columns[row, j] = 1.0
        lower_out = np.where(soft & np.isfinite(upper) & np.isfinite(lower), -np.inf, lower)
        rows = [np.hstack([upper_rows, columns])]
        lows, ups = [lower_out], [upper]
        if extra_rows:
            rows.append(np.array(extra_rows))
            lows.append(np.array(extra_low))
            ups.append(np.array(extra_up))
        rows.append(np.hstack([np.zeros((k, n)), np.eye(k)]))
        lows.append(np.zeros(k))
        ups.append(np.full(k, np.inf))
        big_A = np.vstack(rows)
        big_lower, big_upper = np.concatenate(lows), np.concatenate(ups)
        big_g = np.concatenate([g, np.full(k, self.penalty)])
        result = self.inner.solve(big_g, big_A, big_lower, big_upper, big_lower == big_upper)
        multipliers = None if result.multipliers is None else result.multipliers[:m]
        return QPResult(result.x[:n], result.status, result.iterations, multipliers)
