r"""The one interface every QP backend implements.

A backend solves, many times over with one constant Hessian,

.. math::
    \\min_x \\tfrac12 x^T H x + g^T x \\quad \\text{s.t.} \\quad l \\le A x \\le u,

where rows with ``l == u`` are equalities and infinite bounds are absent. ``setup`` receives H
once (the backend factorises it there); ``solve`` receives everything that changes.

A backend may also solve the least-distance form that a factor ``H = R^T R`` gives with
``y = R x`` (:attr:`QPBackend.solves_least_distance`, :meth:`QPBackend.solve_least_distance`):

.. math::
    \\min_y \\tfrac12 |y|^2 + v^T y \\quad \\text{s.t.} \\quad l \\le M y \\le u,
    \\qquad v = R^{-T} g, \\ M = A R^{-1},

for callers that can build ``M`` more cheaply than the backend could (the SQP does, from the rows'
structure). Its rows, bounds and multipliers are those of the original QP.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import Enum
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["QPBackend", "QPResult", "QPStatus"]

Array = NDArray[np.float64]


class QPStatus(str, Enum):
    """Outcome of one QP solve."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    ITERATION_LIMIT = "iteration_limit"
    FAILED = "failed"


class QPResult(NamedTuple):
    """One QP solve.

    Attributes:
        x: ``(n,)`` solution (undefined unless ``status`` is SOLVED).
        status: Outcome.
        iterations: Backend iterations (active-set changes, ADMM steps, ...).
        multipliers: ``(m,)`` constraint multipliers (positive on an active upper bound, negative on
            an active lower bound), or ``None`` when the backend does not give them.
    """

    x: Array
    status: QPStatus
    iterations: int
    multipliers: Array | None = None


class QPBackend(ABC):
    """A QP solver behind vhwalkgen's interface. Instances keep their workspace between solves."""

    #: Registry key, e.g. ``"daqp"``.
    name: str = ""

    @abstractmethod
    def setup(self, hessian: Array) -> None:
        """Take the constant ``(n, n)`` Hessian (symmetric positive definite) and factorise it."""

    @abstractmethod
    def solve(self, g: Array, A: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]) -> QPResult:
        """Solve with linear term ``g`` ``(n,)`` and rows ``lower <= A x <= upper`` (``A``: ``(m, n)``).

        ``equality`` ``(m,)`` marks the rows with ``lower == upper``. The arrays belong to the caller
        and are reused: a backend copies what it keeps. Numerical failure is a status, not an error.
        """

    #: Whether :meth:`solve_least_distance` is implemented.
    solves_least_distance: bool = False

    def solve_least_distance(
        self, v: Array, M: Array, lower: Array, upper: Array, equality: NDArray[np.bool_]
    ) -> QPResult:
        """Solve ``min 1/2 |y|^2 + v'y`` s.t. ``lower <= M y <= upper``; the result's ``x`` is ``y`` ``(n,)``.

        Same conventions as :meth:`solve`, with the identity for the Hessian. Only backends with
        ``solves_least_distance`` implement it.
        """
        raise NotImplementedError(f"{type(self).__name__} does not solve least-distance problems")

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Forget any warm-start information (the next solve starts cold)."""
