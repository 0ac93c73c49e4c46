"""DAQP, a dual active-set solver (Arnström, Bemporad, Axehill), through its reusable workspace.

DAQP works on the least-distance form of a QP: given H it factorises ``H = R^T R`` once and, at
every update of the constraint matrix, forms ``M = A R^{-1}``, a dense O(m n^2) product that
dominates its time on our problems. Two entry points:

* :meth:`DaqpBackend.solve`: the general QP; DAQP keeps H's factorisation from ``setup`` and
  forms ``A R^{-1}`` itself at each solve.
* :meth:`DaqpBackend.solve_least_distance`: the caller passes ``M = A R^{-1}`` and
  ``v = R^{-T} g`` (the SQP builds them from the rows' structure in O(m n)). DAQP gets the
  identity as Hessian; its Python model has no identity-Hessian mode (``H = None`` means an LP
  there), so an update still multiplies the rows by ``R^{-1} = I``: it grows with n^2, though at
  a fraction of the cost with a dense R (``python benchmarks/daqp_split.py`` splits the time).

Both keep a workspace each and warm-start from the previous working set of the same rows.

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
neither the iterations nor the solution; their multipliers are reported as 0. That set of rows
changes at a change of support phase (the equality rows too); each set gets its own DAQP model,
kept while the walk cycles through a few such sets, so a model is set up only for a set not seen
recently. The rows passed are gathered into a buffer of the model's (DAQP copies them).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.qp.base import Array, QPBackend, QPResult, QPStatus

__all__ = ["DaqpBackend"]

_INF = 1e30  # DAQP's own infinity
_LEAST_DISTANCE_TIGHTENING = 1e-2  # primal_tol factor of the least-distance workspace (see above)
_EQUALITY, _FREE = 5, 0
_CACHED_PATTERNS = 16  # DAQP models kept, one per set of rows passed (see _Workspace)


class _Pattern:
    """One DAQP model for one set of rows passed (a shape and the rows left out), and its state."""

    def __init__(self, model: Any, shape: tuple[int, int], free: bytes) -> None:
        self.model, self.shape, self.free = model, shape, free
        self.rows = np.flatnonzero(np.frombuffer(free, dtype=bool) == 0)  # rows passed to DAQP
        self.all_rows = len(self.rows) == shape[0]  # whether that is every row
        # Those rows of A, gathered here at each solve (DAQP copies them); unused with all rows.
        self.rows_A = np.empty((0 if self.all_rows else len(self.rows), shape[1]))
        self.equality = b""  # the equality mask of the last solve, as bytes (cheap to compare)
        self.ready = False  # set up (a model that is not has never been given its rows)


class _Workspace:
    """DAQP models for a fixed Hessian, one per set of rows passed, each warm-started from its last solve.

    The set of rows passed changes at a change of support phase; a walk cycles through a few such
    patterns (left stance, double support, right stance, ...), so one model is kept per pattern
    (the most recent ``_CACHED_PATTERNS``): returning to a pattern updates its model, warm-started
    from that pattern's last working set, instead of setting one up cold (several times cheaper;
    the same solutions).

    Args:
        daqp: The ``daqp`` module.
        settings: DAQP settings.
        hessian: ``(n, n)`` Hessian, or ``None`` for the identity (of the size of the first ``A``).
    """

    def __init__(self, daqp: Any, settings: dict[str, Any], hessian: Array | None) -> None:
        self._daqp, self._settings, self._hessian = daqp, settings, hessian
        self.reset()

    def reset(self) -> None:
        """Drop every model and working set."""
        self._patterns: OrderedDict[tuple[tuple[int, int], bytes], _Pattern] = OrderedDict()
        self._active: _Pattern | None = None

    def _pattern(self, shape: tuple[int, int], free: bytes) -> _Pattern:
        """The model for these rows: the active one, one kept from before, or a new one."""
        active = self._active
        if active is not None and active.shape == shape and active.free == free:
            return active
        key = (shape, free)
        pattern = self._patterns.get(key)
        if pattern is None:
            model = self._daqp.Model()
            model.settings = self._settings
            pattern = self._patterns[key] = _Pattern(model, shape, free)
            if len(self._patterns) > _CACHED_PATTERNS:
                self._patterns.popitem(last=False)
        else:
            self._patterns.move_to_end(key)
        self._active = pattern
        return pattern

    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve, warm-started from the last working set of these rows."""
        A = np.asarray(A, dtype=float)
        up, lo = np.minimum(upper, _INF), np.maximum(lower, -_INF)  # DAQP's infinity
        free = (up - lo == 2 * _INF).tobytes()  # both bounds infinite
        p = self._pattern(A.shape, free)
        rows = p.rows
        if p.all_rows:  # nothing to leave out (the reduced QPs): the caller's arrays as they are
            rows_A = A
        else:
            up, lo = up[rows], lo[rows]
            rows_A = np.take(A, rows, axis=0, out=p.rows_A, mode="clip")  # (the rows are in range)
        same_equality = equality.tobytes() == p.equality
        if not p.ready:
            sense = np.where(equality[rows], _EQUALITY, _FREE).astype(np.int32)
            hessian = np.eye(A.shape[1]) if self._hessian is None else self._hessian
            p.model.setup(hessian, g, rows_A, up, lo, sense)
            p.ready = True
        elif same_equality:
            p.model.update(f=g, A=rows_A, bupper=up, blower=lo)
        else:
            sense = np.where(equality[rows], _EQUALITY, _FREE).astype(np.int32)
            p.model.update(f=g, A=rows_A, bupper=up, blower=lo, sense=sense)
        if not same_equality:
            p.equality = equality.tobytes()
        try:
            x, _, exitflag, info = p.model.solve()
        except Exception:  # noqa: BLE001 - a backend failure is a status
            self.reset()
            return QPResult(np.full(A.shape[1], np.nan), QPStatus.FAILED, 0)
        if exitflag > 0:
            if p.all_rows:
                multipliers = info["lam"]  # (DAQP's own copy)
            else:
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
