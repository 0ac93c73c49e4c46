r"""Eliminating the equality-tied foot coordinates from the least-distance QP.

Most of a horizon's foot coordinates are not free: the feet of phase 0 are committed (eq. 28), a
foot in contact keeps its x, y into the next phase (no-slide, eq. 25-27), pinned feet are fixed,
and every foot's z is the terrain height at its x, y (eq. 29, linearised at each iterate). At
N = 16 these are some 26 equality rows over the 30 foot coordinates; a dual active-set solver
keeps them all in its working set and refactors them at every QP. Solving for them beforehand
leaves a QP in the jerks and one or two coordinates per free foothold (n = 78 -> about 52, and
26 fewer rows), with the same solution.

**The reduction.** Per foot and horizontal axis, the phases tied by no-slide rows form *runs*;
a run is either fixed (one committed or pinned row gives its value) or free (one unknown
:math:`\xi`). Every foot z follows from its x, y by its terrain row,
:math:`z = b - a_x x - a_y y`. So the foot coordinates are :math:`\chi_F = c + T \xi`, and in the
goal's factored coordinates (:mod:`vhwalkgen.mpc.factor`: the foot part of :math:`R^{-1}` is the
diagonal ``f``) :math:`y_F = y_0 + U \xi` with :math:`y_0 = c / f`, :math:`U = T / f`. The
columns of U of different runs touch different coordinates, except the x and y runs of one foot
over the same phases, which share the z entries; orthonormalising each such pair (Gram-Schmidt)
gives :math:`y_F = y_0 + Q \zeta` with :math:`Q^T Q = I`. Then

.. math::
    \tfrac12 |y|^2 + v^T y = \tfrac12 |y_J|^2 + \tfrac12 |\zeta|^2 + v_J^T y_J
    + (Q^T (v_F + y_0))^T \zeta + \text{const},

again a least-distance problem (identity Hessian), with the kept rows :math:`[M_J\ \ M_F Q]` and
their bounds shifted by :math:`-M_F y_0`. Rows left on fixed coordinates only (the foot
distance of phase 0) are constants: checked at each QP, not passed. A run with two fixing rows
(a pin on a committed foot) or x and y runs over different phases leave the QP as it is
(:meth:`FootElimination.reduce` returns ``None``), as does a constant row outside its bounds (the
backend then reports the full QP infeasible, as without the reduction).

**The multipliers** of the eliminated rows follow from stationarity on the foot coordinates,
:math:`y_F + v_F + M_F^T \lambda = 0`: each z column holds only its terrain row; then along a
run the no-slide rows' multipliers are prefix sums of the remaining residual, and a fixing row's
multiplier is the run's total. The merit function's penalty and the reported multipliers are
therefore those of the full QP (tests/test_elimination.py compares both with DAQP on the full QP).

The per-QP work (building the reduced rows, mapping the solution and multipliers back) is one
compiled loop each (Numba).

Shapes: N preview steps, M phases, n = 3 N + 6 M, m rows; ``F = 2 M`` foot-phases, indexed
``q = side * M + phase``; foot coordinate ``axis * F + q`` of the foot block of chi.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._compiled import KernelSet
from vhwalkgen.qp.base import QPResult, QPStatus

__all__ = ["FootElimination", "ReducedQP"]

Array = NDArray[np.float64]
Ints = NDArray[np.int64]

# Columns of the run table (one row per run of one foot's x or y over consecutive tied phases).
_AXIS, _FIRST, _LENGTH, _FIX_ROW, _FIX_AT, _COLUMN, _PARTNER = range(7)
_RUN_FIELDS = 7
_INFINITY = 1e30  # a bound beyond this is no bound (DAQP's own infinity)
_CACHED_PATTERNS = 32  # structures kept (a walk's patterns repeat every two steps)
_CONSTANT_ROW_TOLERANCE = 1e-9  # [m] a constant row further out than this: leave the QP whole


class ReducedQP(NamedTuple):
    """The reduced least-distance QP: ``min 1/2 |z|^2 + v'z`` s.t. ``lower <= M z <= upper``.

    Attributes:
        v: ``(n_r,)`` linear term (jerks in factored coordinates, then the free footholds).
        M: ``(m_r, n_r)`` rows.
        lower: ``(m_r,)`` lower bounds.
        upper: ``(m_r,)`` upper bounds.
        equality: ``(m_r,)`` rows to hold as equalities (those the reduction did not remove).
    """

    v: Array
    M: Array
    lower: Array
    upper: Array
    equality: NDArray[np.bool_]


class FootElimination:
    """Removes the foot equalities of a constraint set's least-distance QPs and restores them.

    Args:
        constraints: A :class:`~vhwalkgen.mpc.constraints.HorizonConstraints` with a goal factor.

    Use per QP, after ``constraints.linearize()``: :meth:`reduce` with the QP's linear term, the
    backend on the returned problem, then :meth:`expand` on its result.
    """

    def __init__(self, constraints: Any) -> None:
        assert constraints.factor is not None and constraints.M is not None
        self._cons = constraints
        layout = constraints.layout
        self._N3 = 3 * layout.steps
        self._M = layout.phases
        self._F = 2 * layout.phases
        self._offset = layout.foot_offset
        blocks = constraints.blocks
        self._starts = np.array(
            [blocks[name].start for name in ("committed", "no_slide", "pinned", "terrain")], dtype=np.int64
        )
        self._foot_inverse = np.ascontiguousarray(constraints.factor.foot_inverse, dtype=float)
        self._jerk_inverse = np.ascontiguousarray(constraints.factor.jerk_inverse, dtype=float)  # (3, N, N)
        self._key = b""
        self._free = np.zeros(0, dtype=bool)
        self._tick = -1
        #: Structures of the patterns seen, most recent last (a walk cycles through a few).
        self._cache: OrderedDict[bytes, _Structure | None] = OrderedDict()
        self._structure: _Structure | None = None
        self._kernels = _KERNEL_SET.load()

    def reduce(self, v: Array) -> ReducedQP | None:
        """The reduced QP of the constraint set's current rows and linear term ``v`` ``(n,)``.

        ``None``: nothing to gain or no clean reduction (see the module docstring); pass the full QP.
        """
        cons = self._cons
        lower, upper = cons.lower, cons.upper
        if cons.tick_count != self._tick:  # the rows' pattern is the same for the whole tick
            self._tick = cons.tick_count
            free = (lower == -np.inf) & (upper == np.inf)
            key = cons.equality.tobytes() + free.tobytes()
            if key != self._key:
                self._key, self._free = key, free
                self._structure = self._lookup(key, cons.equality, free)
        s = self._structure
        if s is None:
            return None
        assert cons.M is not None
        worst = self._run_reduce(s, v)
        if worst == np.inf:  # a row taken for a constant has changed (a foot-distance row turned)
            s = self._structure = self._cache[self._key] = self._analyse(cons.equality, self._free)
            if s is None:
                return None
            worst = self._run_reduce(s, v)
        if worst > _CONSTANT_ROW_TOLERANCE:
            return None  # the fixed feet alone break a row: the full QP reports it infeasible
        self._v = v
        return ReducedQP(s.v, s.M, s.lower, s.upper, s.equality)

    def _run_reduce(self, s: _Structure, v: Array) -> float:
        """The reduction kernel on structure ``s``: the constant rows' worst violation, or inf (stale)."""
        cons = self._cons
        assert cons.M is not None
        return float(
            self._kernels.reduce(
                cons.M,
                cons.A,
                cons.lower,
                cons.upper,
                v,
                self._foot_inverse,
                self._starts,
                s.kept,
                s.runs,
                s.y0,
                s.Q,
                s.M,
                s.v,
                s.lower,
                s.upper,
                s.constant,
                s.variable,
            )
        )

    def expand(self, result: QPResult) -> QPResult:
        """The full QP's solution ``y`` ``(n,)`` and multipliers ``(m,)`` from the reduced one's.

        A result that is not solved keeps its status (infeasible, iteration limit, ...) with a NaN
        ``y`` of the full size.
        """
        return self._expand_both(result)[0]

    def expand_to_decision(self, result: QPResult) -> QPResult:
        """As :meth:`expand`, with the solution as the decision vector ``chi = R^{-1} y`` ``(n,)``.

        (The same loop maps y back through the goal's factor: what the SQP steps to.)
        """
        return self._expand_both(result)[1]

    def _expand_both(self, result: QPResult) -> tuple[QPResult, QPResult]:
        s, cons = self._structure, self._cons
        assert s is not None and cons.M is not None
        solved = result.status is QPStatus.SOLVED and result.multipliers is not None
        if not solved or result.x.shape != s.v.shape:
            failed = QPResult(np.full(cons.M.shape[1], np.nan), result.status, result.iterations)
            return failed, failed
        y, chi = np.empty(cons.M.shape[1]), np.empty(cons.M.shape[1])
        multipliers = np.empty(cons.M.shape[0])
        self._kernels.expand(
            result.x,
            result.multipliers,
            cons.M,
            self._v,
            self._foot_inverse,
            self._jerk_inverse,
            self._starts,
            s.kept,
            s.runs,
            s.y0,
            s.Q,
            y,
            chi,
            multipliers,
        )
        return (
            QPResult(y, result.status, result.iterations, multipliers),
            QPResult(chi, result.status, result.iterations, multipliers),
        )

    # ----------------------------------------------------------------------------- structure
    def _lookup(self, key: bytes, equality: NDArray[np.bool_], free: NDArray[np.bool_]) -> _Structure | None:
        """The structure of a pattern: from the cache when seen before (its buffers are reused)."""
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        structure = self._analyse(equality, free)
        self._cache[key] = structure
        if len(self._cache) > _CACHED_PATTERNS:
            self._cache.popitem(last=False)
        return structure

    def _analyse(self, equality: NDArray[np.bool_], free: NDArray[np.bool_]) -> _Structure | None:
        """Runs, kept rows and buffers for one pattern of equality and free rows."""
        M, F = self._M, self._F
        committed, no_slide, pinned, terrain = (int(x) for x in self._starts)
        eliminated = np.zeros(len(equality), dtype=bool)
        eliminated[terrain : terrain + F] = True
        runs: list[list[int]] = []
        for axis in range(2):
            for side in range(2):
                phase = 0
                while phase < M:
                    first = phase
                    while phase < M - 1 and equality[no_slide + (phase * 2 + side) * 2 + axis]:
                        eliminated[no_slide + (phase * 2 + side) * 2 + axis] = True
                        phase += 1
                    fixes = []
                    if first == 0 and equality[committed + side * 2 + axis]:
                        fixes.append((committed + side * 2 + axis, 0))
                    for p in range(first, phase + 1):
                        row = pinned + (p * 2 + side) * 2 + axis
                        if equality[row]:
                            fixes.append((row, p - first))
                    if len(fixes) > 1:
                        return None  # redundant equalities: leave the QP whole
                    fix_row, fix_at = fixes[0] if fixes else (-1, -1)
                    if fix_row >= 0:
                        eliminated[fix_row] = True
                    runs.append([axis, side * M + first, phase - first + 1, fix_row, fix_at, -1, -1])
                    phase += 1
        column = 0
        for run in runs:
            if run[_FIX_ROW] < 0:
                run[_COLUMN] = column
                column += 1
        # A free y run shares its z entries with the free x run of the same foot over the same phases.
        x_runs = {(r[_FIRST], r[_LENGTH]): i for i, r in enumerate(runs) if r[_AXIS] == 0}
        for run in runs:
            if run[_AXIS] != 1 or run[_COLUMN] < 0:
                continue
            partner = x_runs.get((run[_FIRST], run[_LENGTH]))
            if partner is None:
                end = run[_FIRST] + run[_LENGTH]
                overlaps = any(
                    r[_AXIS] == 0 and r[_FIRST] < end and run[_FIRST] < r[_FIRST] + r[_LENGTH] for r in runs
                )
                if overlaps:
                    return None  # x and y tied over different phases: their columns would overlap
                continue
            if runs[partner][_COLUMN] >= 0:
                run[_PARTNER] = runs[partner][_COLUMN]
        # Rows on fixed coordinates only (the foot distance of phase 0) are constants once reduced:
        # checked per QP, not passed.
        fixed = np.zeros(3 * F, dtype=bool)  # foot coordinates (foot block order) that are fixed
        for run in runs:
            if run[_FIX_ROW] >= 0:
                fixed[run[_AXIS] * F + run[_FIRST] : run[_AXIS] * F + run[_FIRST] + run[_LENGTH]] = True
        fixed[2 * F :] = fixed[:F] & fixed[F : 2 * F]
        variable = np.ones(self._offset + 3 * F, dtype=bool)
        variable[self._offset :] = ~fixed
        rows = np.flatnonzero(~eliminated & ~free)
        constant = ~self._cons.A[rows][:, variable].any(axis=1)
        kept = rows[~constant]
        n_reduced = self._N3 + column
        return _Structure(
            constant=rows[constant].astype(np.int64),
            variable=variable,
            kept=kept.astype(np.int64),
            runs=np.array(runs, dtype=np.int64).reshape(-1, _RUN_FIELDS),
            equality=np.ascontiguousarray(equality[kept]),
            y0=np.zeros(6 * M),
            Q=np.zeros((6 * M, max(column, 1))),
            M=np.zeros((len(kept), n_reduced)),
            v=np.zeros(n_reduced),
            lower=np.zeros(len(kept)),
            upper=np.zeros(len(kept)),
        )


class _Structure(NamedTuple):
    """One pattern's reduction: rows kept, runs, and the buffers the loops write."""

    constant: NDArray[np.int64]  # rows on fixed coordinates only, checked rather than passed
    variable: NDArray[np.bool_]  # (n,) the columns that are not fixed (jerks, free foot coordinates)
    kept: NDArray[np.int64]  # (m_r,) rows of the full QP kept, in order
    runs: NDArray[np.int64]  # (runs, 7): axis, first q, length, fixing row (-1), its place, column, partner
    equality: NDArray[np.bool_]  # (m_r,)
    y0: Array  # (6 M,) foot part of the particular solution, in factored coordinates
    Q: Array  # (6 M, columns) orthonormal columns of the free footholds
    M: Array  # (m_r, n_r)
    v: Array  # (n_r,)
    lower: Array  # (m_r,)
    upper: Array  # (m_r,)


# ------------------------------------------------------------------------------------ kernels
# Plain Python written for Numba (nopython mode), jitted by _KERNEL_SET.


def _reduce(
    M: Array,
    A: Array,
    lower: Array,
    upper: Array,
    v: Array,
    f: Array,
    starts: Ints,
    kept: Ints,
    runs: Ints,
    y0: Array,
    Q: Array,
    out_M: Array,
    out_v: Array,
    out_lo: Array,
    out_up: Array,
    constant: Ints,
    variable: NDArray[np.bool_],
) -> float:
    """Write the reduced QP (see the module docstring) into ``out_*``, and ``y0``, ``Q``.

    Returns how far the ``constant`` rows (those on fixed coordinates only) are outside their
    bounds at the fixed values (<= 0: inside), or inf when one of them has an entry in a
    ``variable`` column after all (a row's coefficients changed: the structure is stale).

    ``M``, ``A`` ``(m, n)`` the full rows, ``lower``, ``upper`` ``(m,)``, ``v`` ``(n,)``, ``f``
    ``(6 M,)`` the foot part of ``R^{-1}``, ``starts`` the first committed, no-slide, pinned and
    terrain row; ``kept``, ``runs`` from :meth:`FootElimination._analyse`.
    """
    n = M.shape[1]
    F = f.shape[0] // 3
    offset = n - 3 * F  # (the 3 N jerks come first, in the reduced QP too)
    terrain = starts[3]
    # Particular solution: fixed runs at their value, free ones at 0, z from the terrain rows.
    for j in range(3 * F):
        y0[j] = 0.0
    for r in range(runs.shape[0]):
        if runs[r, 3] >= 0:
            value = lower[runs[r, 3]]
            for i in range(runs[r, 2]):
                y0[runs[r, 0] * F + runs[r, 1] + i] = value
    for q in range(F):
        row = terrain + q
        y0[2 * F + q] = lower[row] - A[row, offset + q] * y0[q] - A[row, offset + F + q] * y0[F + q]
    for j in range(3 * F):
        y0[j] /= f[j]
    # The kept rows: jerk columns as they are, bounds shifted by the fixed coordinates.
    columns = out_M.shape[1] - offset
    for k in range(kept.shape[0]):
        row = kept[k]
        for j in range(offset):
            out_M[k, j] = M[row, j]
        for c in range(columns):
            out_M[k, offset + c] = 0.0
        shift = 0.0
        for j in range(3 * F):
            shift += M[row, offset + j] * y0[j]
        # (clipped to DAQP's infinity, so that the backend's own clipping changes nothing)
        out_lo[k] = max(lower[row] - shift, -_INFINITY)
        out_up[k] = min(upper[row] - shift, _INFINITY)
    # Each free run's orthonormal column of Q (x runs first, so a y run's partner is done), then
    # the kept rows' foot columns times it, entry by entry with the rows innermost (independent sums).
    Q[:, :] = 0.0
    for r in range(runs.shape[0]):
        c = runs[r, 5]
        if c < 0:
            continue
        axis, first, length, partner = runs[r, 0], runs[r, 1], runs[r, 2], runs[r, 6]
        for i in range(length):
            q = first + i
            Q[axis * F + q, c] = 1.0 / f[axis * F + q]
            Q[2 * F + q, c] = -A[terrain + q, offset + axis * F + q] / f[2 * F + q]
        if partner >= 0:
            dot = 0.0
            for i in range(length):
                dot += Q[2 * F + first + i, partner] * Q[2 * F + first + i, c]
            for i in range(length):
                q = first + i
                Q[q, c] -= dot * Q[q, partner]
                Q[2 * F + q, c] -= dot * Q[2 * F + q, partner]
        norm = 0.0
        for i in range(length):
            q = first + i
            norm += Q[axis * F + q, c] ** 2 + Q[2 * F + q, c] ** 2
            if partner >= 0:
                norm += Q[q, c] ** 2
        norm = 1.0 / np.sqrt(norm)
        for i in range(length):
            q = first + i
            ja, jz = axis * F + q, 2 * F + q
            Q[ja, c] *= norm
            Q[jz, c] *= norm
            if partner >= 0:
                Q[q, c] *= norm
            qa, qz, qp = Q[ja, c], Q[jz, c], Q[q, c]
            for k in range(kept.shape[0]):
                row = kept[k]
                total = out_M[k, offset + c] + M[row, offset + ja] * qa
                total += M[row, offset + jz] * qz
                if partner >= 0:
                    total += M[row, offset + q] * qp
                out_M[k, offset + c] = total
    for j in range(offset):
        out_v[j] = v[j]
    for c in range(columns):
        total = 0.0
        for j in range(3 * F):
            total += Q[j, c] * (v[offset + j] + y0[j])
        out_v[offset + c] = total
    worst = -np.inf
    for k in range(constant.shape[0]):
        row = constant[k]
        for j in range(n):
            if variable[j] and M[row, j] != 0.0:
                return np.inf
        value = 0.0
        for j in range(3 * F):
            value += M[row, offset + j] * y0[j]
        worst = max(worst, lower[row] - value, value - upper[row])
    return worst


def _expand(
    z: Array,
    lam: Array,
    M: Array,
    v: Array,
    f: Array,
    jerk_inverse: Array,
    starts: Ints,
    kept: Ints,
    runs: Ints,
    y0: Array,
    Q: Array,
    out_y: Array,
    out_chi: Array,
    out_lam: Array,
) -> None:
    """The full QP's ``y`` ``(n,)``, ``chi = R^{-1} y`` and multipliers ``(m,)`` from ``z``, ``lam``.

    ``z`` and ``lam`` are the reduced QP's solution and multipliers; ``jerk_inverse`` ``(3, N, N)``
    the jerk blocks of ``R^{-1}`` (upper triangular), ``f`` its foot diagonal.
    """
    n = M.shape[1]
    F = f.shape[0] // 3
    offset = n - 3 * F
    no_slide, terrain = starts[1], starts[3]
    for j in range(offset):
        out_y[j] = z[j]
    columns = z.shape[0] - offset  # (Q keeps one column even when there are none)
    for j in range(3 * F):
        total = y0[j]
        for c in range(columns):
            total += Q[j, c] * z[offset + c]
        out_y[offset + j] = total
        out_chi[offset + j] = total * f[j]
    N = jerk_inverse.shape[1]
    for e in range(3):
        for i in range(N):
            total = 0.0
            for j in range(i, N):  # (upper triangular)
                total += jerk_inverse[e, i, j] * out_y[e * N + j]
            out_chi[e * N + i] = total
    for i in range(out_lam.shape[0]):
        out_lam[i] = 0.0
    for k in range(kept.shape[0]):
        out_lam[kept[k]] = lam[k]
    # Stationarity on the foot coordinates: residual r = -(y + v + M_kept^T lam) left to the
    # eliminated rows.
    r = np.empty(3 * F)
    for j in range(3 * F):
        r[j] = -(out_y[offset + j] + v[offset + j])
    for k in range(kept.shape[0]):
        if lam[k] != 0.0:
            row = kept[k]
            for j in range(3 * F):
                r[j] -= M[row, offset + j] * lam[k]
    for q in range(F):
        row = terrain + q
        mu = r[2 * F + q] / M[row, offset + 2 * F + q]
        out_lam[row] = mu
        r[q] -= M[row, offset + q] * mu
        r[F + q] -= M[row, offset + F + q] * mu
    M_phases = F // 2
    for rr in range(runs.shape[0]):
        axis, first, length, fix_row, fix_at = runs[rr, 0], runs[rr, 1], runs[rr, 2], runs[rr, 3], runs[rr, 4]
        total = 0.0
        for i in range(length):
            total += r[axis * F + first + i] / f[axis * F + first + i]
        side, phase = first // M_phases, first % M_phases
        prefix = 0.0
        for i in range(length - 1):
            prefix += r[axis * F + first + i] / f[axis * F + first + i]
            row = no_slide + ((phase + i) * 2 + side) * 2 + axis
            out_lam[row] = total - prefix if (fix_row >= 0 and i >= fix_at) else -prefix
        if fix_row >= 0:
            out_lam[fix_row] = total


def _warm_up(k: Any) -> None:
    """Call both loops on one jerk and one foothold (one terrain row, one kept row): compiles them."""
    M, A = np.zeros((2, 6)), np.zeros((2, 6))
    M[0, 5] = A[0, 5] = 1.0  # the terrain row's z entry
    bounds, f, ints = np.zeros(2), np.ones(3), np.zeros(4, dtype=np.int64)
    kept, none = np.ones(1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    runs = np.zeros((0, 7), dtype=np.int64)
    y0, Q = np.zeros(3), np.zeros((3, 1))
    out_M, out_v, out_bound = np.zeros((1, 4)), np.zeros(4), np.zeros(1)
    k.reduce(
        M,
        A,
        bounds,
        bounds.copy(),
        np.zeros(6),
        f,
        ints,
        kept,
        runs,
        y0,
        Q,
        out_M,
        out_v,
        out_bound,
        out_bound.copy(),
        none,
        np.zeros(6, dtype=np.bool_),
    )
    k.expand(
        out_v,
        out_bound,
        M,
        np.zeros(6),
        f,
        np.ones((3, 1, 1)),
        ints,
        kept,
        runs,
        y0,
        Q,
        np.zeros(6),
        np.zeros(6),
        np.zeros(2),
    )


_KERNEL_SET = KernelSet({"reduce": _reduce, "expand": _expand}, "the foot elimination is", _warm_up)
