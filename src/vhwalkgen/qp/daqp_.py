"""DAQP, a dual active-set solver (Arnström, Bemporad, Axehill), through its reusable workspace.

DAQP works on the least-distance form of a QP: given H it factorises ``H = R^T R`` once and, at
every update of the constraint matrix, forms ``M = A R^{-1}``, a dense O(m n^2) product that
dominates its time on our problems. Two entry points:

* :meth:`DaqpBackend.solve`: the general QP; DAQP keeps H's factorisation from ``setup`` and
  forms ``A R^{-1}`` itself at each solve.
* :meth:`DaqpBackend.solve_least_distance`: the caller passes ``M = A R^{-1}`` and
  ``v = R^{-T} g`` (the SQP builds them from the rows' structure in O(m n)). DAQP gets the
  identity as Hessian, recognises it as diagonal and skips its own factor: an update then costs
  O(m n) (copying and normalising the rows) plus refactoring the working set.

Both keep a workspace each and warm-start from the previous working set.

Accuracy: DAQP refines its solution on the active rows (one step, in x) only when its own error
estimate exceeds ``primal_tol``. In the least-distance form it cannot see that the caller's
``x = R^{-1} y`` amplifies the error of y (by up to the condition number of R, about 1e4 at
N = 16); with the general form's tolerance the active rows of a plan then held to about 1e-12
instead of 1e-15, and the SQP could not converge below 1e-11. The least-distance workspace
therefore asks for ``primal_tol * 1e-2``, which makes DAQP refine: the rows then hold as in the
general form, in the same number of iterations (tests/test_least_distance.py).

Rows with both bounds infinite (no-slide rows of a swinging foot, pins that are off; bounds are
clipped to DAQP's infinity, 1e30, first) constrain nothing and are not passed to DAQP, whose
update cost grows with the rows it holds. They can never be active, so leaving them out changes
neither the iterations nor the solution; their multipliers are reported as 0. A workspace is set
up again only when that set of rows changes (at a change of support phase, when the equality rows
change too). The rows passed are gathered into a buffer of the workspace (DAQP copies them).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.qp.base import Array, QPBackend, QPResult, QPStatus

__all__ = ["DaqpBackend"]

_INF = 1e30  # DAQP's own infinity
_LEAST_DISTANCE_TIGHTENING = 1e-2  # primal_tol factor of the least-distance workspace (see above)
_EQUALITY, _FREE = 5, 0


class _Workspace:
    """One DAQP workspace for a fixed Hessian, set up again only when its rows change.

    Args:
        daqp: The ``daqp`` module.
        settings: DAQP settings.
        hessian: ``(n, n)`` Hessian, or ``None`` for the identity (of the size of the first ``A``).
    """

    def __init__(self, daqp: Any, settings: dict[str, Any], hessian: Array | None) -> None:
        self._daqp, self._settings, self._hessian = daqp, settings, hessian
        self.reset()

    def reset(self) -> None:
        """Drop the workspace and its working set."""
        self._model: Any = None
        self._shape: tuple[int, int] | None = None
        self._equality = b""  # the equality mask of the last solve, as bytes (cheap to compare)
        self._free = b""  # the rows left out (both bounds infinite), as bytes
        self._rows: NDArray[np.intp] = np.zeros(0, dtype=np.intp)  # rows passed to DAQP
        self._all_rows = False  # whether that is every row
        self._rows_A = np.zeros((0, 0))  # those rows of A, gathered here at each solve (DAQP copies them)

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve, warm-started from the previous working set."""
        A = np.asarray(A, dtype=float)
        up, lo = np.minimum(upper, _INF), np.maximum(lower, -_INF)  # DAQP's infinity
        free = (up - lo == 2 * _INF).tobytes()  # both bounds infinite
        rebuild = self._model is None or self._shape != A.shape or free != self._free
        if rebuild:
            self._rows = np.flatnonzero(np.frombuffer(free, dtype=bool) == 0)
            self._all_rows = len(self._rows) == A.shape[0]
            self._rows_A = np.empty((0 if self._all_rows else len(self._rows), A.shape[1]))
            self._free = free
        rows = self._rows
        if self._all_rows:  # nothing to leave out (the reduced QPs): the caller's arrays as they are
            rows_A = A
        else:
            up, lo = up[rows], lo[rows]
            rows_A = np.take(A, rows, axis=0, out=self._rows_A, mode="clip")  # (the rows are in range)
        same_equality = equality.tobytes() == self._equality
        if rebuild:
            if self._model is None:
                self._model = self._daqp.Model()
                self._model.settings = self._settings
            sense = np.where(equality[rows], _EQUALITY, _FREE).astype(np.int32)
            hessian = np.eye(A.shape[1]) if self._hessian is None else self._hessian
            self._model.setup(hessian, g, rows_A, up, lo, sense)
            self._shape = A.shape
        elif same_equality:
            self._model.update(f=g, A=rows_A, bupper=up, blower=lo)
        else:
            sense = np.where(equality[rows], _EQUALITY, _FREE).astype(np.int32)
            self._model.update(f=g, A=rows_A, bupper=up, blower=lo, sense=sense)
        if not same_equality:
            self._equality = equality.tobytes()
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


class DaqpBackend(QPBackend):
    """DAQP with H factorised once and the working set carried over from solve to solve.

    Args:
        primal_tol: DAQP's primal feasibility tolerance.
        iter_limit: DAQP's cap on active-set changes per solve.
    """

    name = "daqp"
    solves_least_distance = True

    def __init__(self, primal_tol: float = 1e-9, iter_limit: int = 2000) -> None:
        import daqp

        self._daqp = daqp
        self._settings = {"primal_tol": primal_tol, "iter_limit": iter_limit}
        self._general: _Workspace | None = None
        tight = {"primal_tol": primal_tol * _LEAST_DISTANCE_TIGHTENING, "iter_limit": iter_limit}
        self._least_distance = _Workspace(daqp, tight, None)

    def setup(self, hessian: Array) -> None:
        """Store H; the workspace is allocated at the first solve, when the rows are known."""
        self._general = _Workspace(self._daqp, self._settings, np.ascontiguousarray(hessian, dtype=float))
        self._least_distance.reset()

    def reset(self) -> None:
        """Drop both workspaces' working sets."""
        if self._general is not None:
            self._general.reset()
        self._least_distance.reset()

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve the general QP (DAQP forms ``A R^{-1}``), warm-started from the previous working set."""
        assert self._general is not None, "setup() first"
        return self._general.solve(g, A, lower, upper, equality)

    def solve_least_distance(
        self, v: Array, M: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]
    ) -> QPResult:
        """Solve ``min 1/2 |y|^2 + v'y`` s.t. ``lower <= M y <= upper`` (identity Hessian, warm-started)."""
        return self._least_distance.solve(v, M, lower, upper, equality)
