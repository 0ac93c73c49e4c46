"""DAQP, a dual active-set solver (Arnström, Bemporad, Axehill), through its reusable workspace.

The workspace keeps H's factorisation from ``setup``; later solves only update the vector, the
constraint rows and the bounds, and DAQP starts from the previous working set (a warm start).

Rows with both bounds infinite (no-slide rows of a swinging foot, pins that are off) constrain
nothing and are not passed to DAQP: its update costs O(m n^2) in the rows it holds. They can
never be active, so leaving them out changes neither the iterations nor the solution; their
multipliers are reported as 0. The workspace is set up again only when that set of rows changes
(at a change of support phase, when the equality rows change too).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.qp.base import Array, QPBackend, QPResult, QPStatus

__all__ = ["DaqpBackend"]

_INF = 1e30  # DAQP's own infinity
_EQUALITY, _ACTIVE, _FREE = 5, 1, 0


class DaqpBackend(QPBackend):
    """DAQP with H factorised once and the working set carried over from solve to solve."""

    name = "daqp"

    def __init__(self, primal_tol: float = 1e-9, iter_limit: int = 2000) -> None:
        import daqp

        self._daqp = daqp
        self._settings = {"primal_tol": primal_tol, "iter_limit": iter_limit}
        self._hessian: Array | None = None
        self._model: Any = None
        self._shape: tuple[int, int] | None = None
        self._equality: NDArray[np.bool_] | None = None
        self._free: NDArray[np.bool_] | None = None  # rows left out (both bounds infinite)
        self._rows: NDArray[np.intp] = np.zeros(0, dtype=np.intp)  # rows passed to DAQP

    def setup(self, hessian: Array) -> None:
        """Store H; the workspace is allocated at the first solve, when the rows are known."""
        self._hessian = np.ascontiguousarray(hessian, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Drop the workspace and its working set."""
        self._model = None
        self._shape = None
        self._equality = None
        self._free = None

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve, warm-started from the previous working set."""
        assert self._hessian is not None, "setup() first"
        free = np.isneginf(lower) & np.isposinf(upper)
        same_rows = self._free is not None and self._shape == A.shape and np.array_equal(free, self._free)
        rebuild = self._model is None or not same_rows
        if rebuild:
            self._rows = np.flatnonzero(~free)
            self._free = free
        rows = self._rows
        up = np.minimum(upper[rows], _INF)
        lo = np.maximum(lower[rows], -_INF)
        rows_A = A[rows]
        if rebuild:
            if self._model is None:
                self._model = self._daqp.Model()
                self._model.settings = self._settings
            sense = np.where(equality[rows], _EQUALITY, _FREE).astype(np.int32)
            self._model.setup(self._hessian, g, rows_A, up, lo, sense)
            self._shape = A.shape
            self._equality = equality.copy()
        elif self._equality is not None and np.array_equal(self._equality, equality):
            self._model.update(f=g, A=rows_A, bupper=up, blower=lo)
        else:
            sense = np.where(equality[rows], _EQUALITY, _FREE).astype(np.int32)
            self._model.update(f=g, A=rows_A, bupper=up, blower=lo, sense=sense)
            self._equality = equality.copy()
        try:
            x, _, exitflag, info = self._model.solve()
        except Exception:  # noqa: BLE001 - a backend failure is a status
            self.reset()
            return QPResult(np.full(A.shape[1], np.nan), QPStatus.FAILED, 0)
        if exitflag > 0:
            multipliers = np.zeros(A.shape[0])
            multipliers[rows] = info["lam"]
            return QPResult(np.asarray(x, dtype=float), QPStatus.SOLVED, int(info["iterations"]), multipliers)
        self.reset()
        status = {-1: QPStatus.INFEASIBLE, -4: QPStatus.ITERATION_LIMIT}.get(int(exitflag), QPStatus.FAILED)
        return QPResult(np.asarray(x, dtype=float), status, int(info.get("iterations", 0)))
