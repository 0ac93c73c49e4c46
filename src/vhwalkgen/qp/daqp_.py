"""DAQP, a dual active-set solver (Arnström, Bemporad, Axehill), through its reusable workspace.

The workspace keeps H's factorisation from ``setup``; later solves only update the vector, the
constraint rows and the bounds, and DAQP starts from the previous working set (a warm start).
"""

from __future__ import annotations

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
        self._model = None
        self._shape: tuple[int, int] | None = None
        self._equality: NDArray[np.bool_] | None = None

    def setup(self, hessian: Array) -> None:
        """Store H; the workspace is allocated at the first solve, when the rows are known."""
        self._hessian = np.ascontiguousarray(hessian, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Drop the workspace and its working set."""
        self._model = None
        self._shape = None
        self._equality = None

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve, warm-started from the previous working set."""
        assert self._hessian is not None, "setup() first"
        up = np.minimum(upper, _INF)
        lo = np.maximum(lower, -_INF)
        if self._model is None or self._shape != A.shape:
            self._model = self._daqp.Model()
            self._model.settings = self._settings
            sense = np.where(equality, _EQUALITY, _FREE).astype(np.int32)
            self._model.setup(self._hessian, g, A, up, lo, sense)
            self._shape = A.shape
            self._equality = equality.copy()
        elif self._equality is not None and np.array_equal(self._equality, equality):
            self._model.update(f=g, A=A, bupper=up, blower=lo)
        else:
            self._model.update(f=g, A=A, bupper=up, blower=lo, sense=np.where(equality, _EQUALITY, _FREE).astype(np.int32))
            self._equality = equality.copy()
        try:
            x, _, exitflag, info = self._model.solve()
        except Exception:  # noqa: BLE001 - a backend failure is a status
            self.reset()
            return QPResult(np.full(A.shape[1], np.nan), QPStatus.FAILED, 0)
        if exitflag > 0:
            return QPResult(np.asarray(x, dtype=float), QPStatus.SOLVED, int(info["iterations"]), np.asarray(info["lam"]))
        self.reset()
        status = {-1: QPStatus.INFEASIBLE, -4: QPStatus.ITERATION_LIMIT}.get(int(exitflag), QPStatus.FAILED)
        return QPResult(np.asarray(x, dtype=float), status, int(info.get("iterations", 0)))
