"""proxsuite's dense ProxQP (an augmented-Lagrangian method), warm-started from its last result."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.qp.base import Array, QPBackend, QPResult, QPStatus

__all__ = ["ProxsuiteBackend"]

_INF = 1e20


class ProxsuiteBackend(QPBackend):
    """ProxQP (dense), all rows as two-sided constraints; equalities have equal bounds."""

    name = "proxsuite"

    def __init__(self, eps_abs: float = 1e-9, max_iter: int = 10000) -> None:
        import proxsuite

        self._proxsuite = proxsuite
        self._eps_abs = eps_abs
        self._max_iter = max_iter
        self._hessian: Array | None = None
        self._qp: Any = None
        self._shape: tuple[int, int] | None = None

    def setup(self, hessian: Array) -> None:
        """Store H; the workspace is built at the first solve, when the rows are known."""
        self._hessian = np.asarray(hessian, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Start the next solve cold."""
        self._qp = None
        self._shape = None

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve, warm-started from the previous result when the sizes match."""
        px = self._proxsuite.proxqp
        lo, up = np.maximum(lower, -_INF), np.minimum(upper, _INF)
        n, m = A.shape[1], A.shape[0]
        warm = self._qp is not None and self._shape == A.shape
        if not warm:
            self._qp = px.dense.QP(n, 0, m)
            self._qp.settings.eps_abs = self._eps_abs
            self._qp.settings.eps_rel = 0.0
            self._qp.settings.max_iter = self._max_iter
            self._qp.settings.verbose = False
            self._qp.init(self._hessian, g, None, None, A, lo, up)
            self._qp.solve()  # cold: warm-starting before a first result crashes proxsuite
            self._qp.settings.initial_guess = px.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            self._shape = A.shape
        else:
            self._qp.update(g=g, C=A, l=lo, u=up)
            self._qp.solve()
        results = self._qp.results
        status = results.info.status
        if status == px.QPSolverOutput.PROXQP_SOLVED:
            return QPResult(np.array(results.x), QPStatus.SOLVED, int(results.info.iter), np.array(results.z))
        self.reset()
        if warm:
            # A warm start after ``update`` can end in a false "primal infeasible" on a feasible
            # QP (seen with proxsuite 0.8 when the rows change much between SQP iterations);
            # only a cold solve's verdict is reported.
            return self.solve(g, A, lower, upper, equality)
        mapped = {
            px.QPSolverOutput.PROXQP_PRIMAL_INFEASIBLE: QPStatus.INFEASIBLE,
            px.QPSolverOutput.PROXQP_MAX_ITER_REACHED: QPStatus.ITERATION_LIMIT,
        }.get(status, QPStatus.FAILED)
        return QPResult(np.array(results.x), mapped, int(results.info.iter))
