r"""Compiled kernels (Numba) for the SQP's per-iteration work: one fused loop each.

:class:`~vhwalkgen.mpc.constraints.HorizonConstraints` evaluates, linearises and checks its
nonlinear rows at every SQP iterate: each is one loop over the ZMP samples here, compiled by
Numba. Likewise :func:`goal_tick` and :func:`goal_value_gradient` for
:class:`vhwalkgen.mpc.goal.QuadraticGoal` (the line search's goal at each trial point), using the
Hessian's block structure. A NumPy reference of the same quantities lives in the test suite
(``tests/numpy_reference.py``), which checks the kernels against it to rounding
(``tests/test_kernels.py``), and the Jacobians against finite differences.

:func:`load` compiles the kernels once per machine (``cache=True``: the machine code is kept
beside this file, or in the user's cache directory when that is not writable); where no cache
location is writable it compiles them per process, silently (:class:`vhwalkgen._compiled.KernelSet`).

Shared array layouts (S = N + K ZMP samples, N preview steps, M phases, n = 3 N + 6 M):

* ``tick`` ``(12, S)`` float, per tick: the samples' position (rows 0-2, x y z) and acceleration
  (rows 3-5) with zero jerk [m, m/s^2], the left and right foot's weight in the support centre
  (rows 6, 7), and the box rotation ``rho[box axis i, world axis j]`` at row ``8 + 2 i + j``.
* ``cols`` ``(6, S)`` int64, per tick: the index in chi of the left foot's x, y, z (rows 0-2) and
  the right foot's (rows 3-5) in each sample's phase.
* ``rows`` ``(2, K_M, 3, S, N)`` float, fixed: ``rows[0, k, e]`` maps the N jerks of axis e to the
  samples' position, ``rows[1, k, e]`` to their acceleration; ``k = 0`` the prediction rows (the
  same for every e), ``k = 1`` (with a goal factor) those times ``R_e^{-1}``.
* ``const`` ``(7,)`` float: gravity [m/s^2], ZMP box x min, y min, x max, y max [m], contact
  margin and maximum of ``z'' + g`` [m/s^2] (``inf`` without a maximum).
* ``ev`` ``(19, S)`` float, written by :func:`evaluate`: rows ``EV_*`` below.
* ``region`` ``(S, 6, R)`` float, per tick, with the soles' hull (:mod:`vhwalkgen.mpc.hull`):
  at each sample, each of the R region rows' normal x, y [1], left and right weight [1], bound
  [m], on (1) or off (0); ``hv`` ``(4, R, S)`` float, written by :func:`hull_evaluate`.
* ``ground_form`` ``(7,)`` float: a terrain's closed form ``(z0, sx, sy, ax, kx, ay, ky)``
  (:meth:`vhwalkgen.terrain.Terrain.closed_form`), or empty when it has none.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._compiled import KernelSet

__all__ = ["load", "EV_ROWS"]

#: Rows of the evaluation buffer ``ev``: position (3), acceleration (3), support centre (3),
#: a = x - x_sup (2), b = z'' + g (1), c = z - z_sup (1), d = x'' (2), moment w = a b - c d (2),
#: the moment in the box frame (2).
EV_POSITION, EV_ACCELERATION, EV_CENTRE, EV_A, EV_B, EV_C, EV_D, EV_MOMENT, EV_MOMENT_BOX = (
    0,
    3,
    6,
    9,
    11,
    12,
    13,
    15,
    17,
)
EV_ROWS = 19

# ------------------------------------------------------------------------------------ kernels
# Plain Python, written for Numba (nopython mode): jitted by load(), never called uncompiled on
# the hot path. Each writes into arrays it is given and allocates at most one small vector.


def evaluate(
    chi: NDArray[np.float64],
    tick: NDArray[np.float64],
    cols: NDArray[np.int64],
    rows: NDArray[np.float64],
    const: NDArray[np.float64],
    foot_xyz: NDArray[np.int64],
    ev: NDArray[np.float64],
    foot: NDArray[np.float64],
    ground_form: NDArray[np.float64],
    ground: NDArray[np.float64],
) -> None:
    """The ZMP rows' quantities at ``chi`` into ``ev`` ``(19, S)``, the feet into ``foot``.

    With a closed-form terrain, also its height and slopes under the feet into ``ground``.

    Args:
        chi: ``(n,)`` iterate.
        tick: ``(12, S)`` the tick's per-sample data (module's layouts).
        cols: ``(6, S)`` the feet's columns in chi per sample (module's layouts).
        rows: ``(2, K_M, 3, S, N)`` the jerks' position and acceleration rows (module's layouts).
        const: ``(7,)`` gravity, ZMP box, contact limits (module's layouts).
        foot_xyz: ``(3, 2 M)`` index in chi of each foot coordinate (axis; side, phase).
        ev: ``(19, S)`` output, rows ``EV_*``.
        foot: ``(3, 2 M)`` output, the foot coordinates [m].
        ground_form: ``(7,)`` the terrain's :meth:`~vhwalkgen.terrain.Terrain.closed_form`
            ``(z0, sx, sy, ax, kx, ay, ky)``, or ``(0,)``: the caller evaluates the terrain itself.
        ground: ``(3, 2 M)`` output with a closed form: the height [m] under each foot and its
            slopes dz/dx, dz/dy [m/m].
    """
    S = tick.shape[1]
    N = rows.shape[4]
    g = const[0]
    for s in range(S):
        for e in range(3):
            p = 0.0
            a = 0.0
            for t in range(N):
                u = chi[e * N + t]
                p += rows[0, 0, e, s, t] * u
                a += rows[1, 0, e, s, t] * u
            ev[EV_POSITION + e, s] = tick[e, s] + p
            ev[EV_ACCELERATION + e, s] = tick[3 + e, s] + a
            ev[EV_CENTRE + e, s] = tick[6, s] * chi[cols[e, s]] + tick[7, s] * chi[cols[3 + e, s]]
        b = ev[EV_ACCELERATION + 2, s] + g
        c = ev[EV_POSITION + 2, s] - ev[EV_CENTRE + 2, s]
        ev[EV_B, s] = b
        ev[EV_C, s] = c
        for i in range(2):
            ai = ev[EV_POSITION + i, s] - ev[EV_CENTRE + i, s]
            di = ev[EV_ACCELERATION + i, s]
            ev[EV_A + i, s] = ai
            ev[EV_D + i, s] = di
            ev[EV_MOMENT + i, s] = ai * b - c * di
        w0 = ev[EV_MOMENT, s]
        w1 = ev[EV_MOMENT + 1, s]
        for i in range(2):
            ev[EV_MOMENT_BOX + i, s] = tick[8 + 2 * i, s] * w0 + tick[9 + 2 * i, s] * w1
    for r in range(foot_xyz.shape[0]):
        for q in range(foot_xyz.shape[1]):
            foot[r, q] = chi[foot_xyz[r, q]]
    if ground_form.shape[0] == 0:
        return
    # The terms in the terrain classes' own order, zero terms left out (equal values, bit for bit).
    z0, sx, sy, ax = ground_form[0], ground_form[1], ground_form[2], ground_form[3]
    kx, ay, ky = ground_form[4], ground_form[5], ground_form[6]
    for q in range(foot.shape[1]):
        x, y = foot[0, q], foot[1, q]
        height, dx, dy = z0, sx, sy
        if sx != 0.0:
            height += sx * x
        if sy != 0.0:
            height += sy * y
        waves = 0.0
        if ax != 0.0:
            waves = ax * np.sin(kx * x)
            dx += ax * kx * np.cos(kx * x)
        if ay != 0.0:
            waves += ay * np.sin(ky * y)
            dy += ay * ky * np.cos(ky * y)
        ground[0, q] = height + waves if (ax != 0.0 or ay != 0.0) else height
        ground[1, q] = dx
        ground[2, q] = dy


def linearize(
    AM: NDArray[np.float64],
    upper: NDArray[np.float64],
    lower: NDArray[np.float64],
    chi: NDArray[np.float64],
    ev: NDArray[np.float64],
    tick: NDArray[np.float64],
    cols: NDArray[np.int64],
    rows: NDArray[np.float64],
    const: NDArray[np.float64],
    starts: NDArray[np.int64],
    foot: NDArray[np.float64],
    hx: NDArray[np.float64],
    hy: NDArray[np.float64],
    height: NDArray[np.float64],
    foot_inverse: NDArray[np.float64],
) -> None:
    r"""The ZMP and terrain rows' Jacobian and bounds at the evaluated iterate, in ``A`` (and ``M``).

    ZMP row (box axis i, bound, sample s) at rows ``starts[0] + (2 i + bound) S + s``: the jerk
    columns of every row of ``AM`` (``k = 0`` is ``A``, ``k = 1`` is ``M = A R^{-1}``), the six foot
    entries of ``A`` (x, y, z of the left and right foot of the sample's phase; the other foot
    columns of these rows are zero), and ``upper = J chi - g(chi)``. Terrain row q (foot q) at
    ``starts[1] + q``: ``-hx``, ``-hy`` in its foot's x, y columns and the equality bound
    ``height - hx x - hy y``. With ``M``, the foot columns of all these rows, and of the linear
    rows that follow the tick (rows ``starts[3]`` to ``starts[4]``), are then ``A``'s times
    ``foot_inverse``.

    Args:
        AM: ``(K_M, m, n)`` ``A``, then ``M`` when ``K_M = 2``.
        upper: ``(m,)`` upper row bounds (written: ZMP and terrain rows).
        lower: ``(m,)`` lower row bounds (written: terrain rows).
        chi: ``(n,)`` the evaluated iterate.
        ev: ``(19, S)`` :func:`evaluate`'s output at ``chi``.
        tick: ``(12, S)`` the tick's per-sample data (module's layouts).
        cols: ``(6, S)`` the feet's columns in chi per sample (module's layouts).
        rows: ``(2, K_M, 3, S, N)`` the jerks' position and acceleration rows (module's layouts).
        const: ``(7,)`` gravity, ZMP box, contact limits (module's layouts).
        starts: ``(5,)`` first ZMP row, first terrain row, index of the first foot coordinate,
            first and last-plus-one of the linear rows whose foot columns follow the tick.
        foot: ``(3, 2 M)`` the feet at ``chi`` (:func:`evaluate`).
        hx: ``(2 M,)`` terrain slope dz/dx [m/m] at each foot.
        hy: ``(2 M,)`` terrain slope dz/dy [m/m] at each foot.
        height: ``(2 M,)`` terrain height [m] at each foot.
        foot_inverse: ``(6 M,)`` the diagonal of ``R^{-1}`` over the feet (unused when ``K_M = 1``).
    """
    K = AM.shape[0]
    n = AM.shape[2]
    S = tick.shape[1]
    N = rows.shape[4]
    zmp0, terrain0, offset = starts[0], starts[1], starts[2]
    for s in range(S):
        b = ev[EV_B, s]
        c = ev[EV_C, s]
        a0, a1 = ev[EV_A, s], ev[EV_A + 1, s]
        d0, d1 = ev[EV_D, s], ev[EV_D + 1, s]
        wl, wr = tick[6, s], tick[7, s]
        r00, r01, r10, r11 = tick[8, s], tick[9, s], tick[10, s], tick[11, s]  # rho[box axis, world axis]
        a_box0, a_box1 = r00 * a0 + r01 * a1, r10 * a0 + r11 * a1
        d_box0, d_box1 = r00 * d0 + r01 * d1, r10 * d0 + r11 * d1
        up0 = zmp0 + s  # rows: box axis 0 upper, lower, box axis 1 upper, lower
        lo0, up1, lo1 = up0 + S, up0 + 2 * S, up0 + 3 * S
        for k in range(K):
            # x and y jerks: d w_e / d jerk_e, turned into the box axes by rho.
            for e in range(2):
                q0 = r00 if e == 0 else r01
                q1 = r10 if e == 0 else r11
                for t in range(N):
                    dw = b * rows[0, k, e, s, t] - c * rows[1, k, e, s, t]
                    v0, v1 = q0 * dw, q1 * dw
                    j = e * N + t
                    AM[k, up0, j] = v0
                    AM[k, lo0, j] = -v0
                    AM[k, up1, j] = v1
                    AM[k, lo1, j] = -v1
            # z jerks: -d_box db/du + (a_box - bound) dc/du.
            for t in range(N):
                p, q = rows[0, k, 2, s, t], rows[1, k, 2, s, t]
                dz0, dz1 = -d_box0 * p, -d_box1 * p
                j = 2 * N + t
                AM[k, up0, j] = dz0 + (a_box0 - const[3]) * q
                AM[k, lo0, j] = -dz0 - (a_box0 - const[1]) * q
                AM[k, up1, j] = dz1 + (a_box1 - const[4]) * q
                AM[k, lo1, j] = -dz1 - (a_box1 - const[2]) * q
        # J chi over the jerk columns of A, then the six foot entries of each row (x left, x right,
        # y left, y right, z left, z right; the lower bound's are the upper's negatives).
        u0 = l0 = u1 = l1 = 0.0
        for j in range(3 * N):
            x = chi[j]
            u0 += AM[0, up0, j] * x
            l0 += AM[0, lo0, j] * x
            u1 += AM[0, up1, j] * x
            l1 += AM[0, lo1, j] * x
        for entry in range(6):
            side, axis = entry % 2, entry // 2
            col = cols[3 * side + axis, s]
            weight = wl if side == 0 else wr
            if axis == 2:
                v0, v1 = d_box0 * weight, d_box1 * weight
            else:
                bw = b * weight
                v0 = -(r00 if axis == 0 else r01) * bw
                v1 = -(r10 if axis == 0 else r11) * bw
            AM[0, up0, col] = v0
            AM[0, lo0, col] = -v0
            AM[0, up1, col] = v1
            AM[0, lo1, col] = -v1
            x = chi[col]
            u0 += v0 * x
            l0 -= v0 * x
            u1 += v1 * x
            l1 -= v1 * x
        w0, w1 = ev[EV_MOMENT_BOX, s], ev[EV_MOMENT_BOX + 1, s]
        upper[up0] = u0 - (w0 - const[3] * b)
        upper[lo0] = l0 - (const[1] * b - w0)
        upper[up1] = u1 - (w1 - const[4] * b)
        upper[lo1] = l1 - (const[2] * b - w1)
    F = foot.shape[1]
    for q in range(F):
        row = terrain0 + q
        AM[0, row, offset + q] = -hx[q]  # x of foot q (foot coordinates in chi: x block, y, z)
        AM[0, row, offset + F + q] = -hy[q]
        bound = height[q] - hx[q] * foot[0, q] - hy[q] * foot[1, q]
        lower[row] = bound
        upper[row] = bound
    if K > 1:
        for block in range(3):
            first = zmp0 if block == 0 else terrain0 if block == 1 else starts[3]
            count = 4 * S if block == 0 else F if block == 1 else starts[4] - starts[3]
            for row in range(first, first + count):
                for j in range(offset, n):
                    AM[1, row, j] = AM[0, row, j] * foot_inverse[j - offset]


def residuals(
    chi: NDArray[np.float64],
    A_lin: NDArray[np.float64],
    lower_lin: NDArray[np.float64],
    upper_lin: NDArray[np.float64],
    lin_starts: NDArray[np.int64],
    foot: NDArray[np.float64],
    height: NDArray[np.float64],
    ev: NDArray[np.float64],
    const: NDArray[np.float64],
    steps: int,
    zmp_samples: int,
    out: NDArray[np.float64],
) -> None:
    """Every violation check at the evaluated iterate in one pass, into ``out`` ``(F + 5,)``.

    ``out[f]``: worst ``max(lower - A chi, A chi - upper)`` over the linear rows of family f (its
    rows start at ``lin_starts[f]`` and run to the next start; F families); then the worst
    ``|z - height|`` of the feet [m], the worst ZMP excursion from its box [m], the worst
    ``margin - (z'' + g)`` and ``(z'' + g) - maximum`` over the N grid steps [m/s^2] (not clipped
    at 0), and the l1 residual: the sum of every row's violation in its own unit. NaN propagates
    into the maxima and the sum as in NumPy.

    Args:
        chi: ``(n,)`` the evaluated iterate.
        A_lin: ``(L, n)`` the tick's linear rows.
        lower_lin: ``(L,)`` their lower bounds.
        upper_lin: ``(L,)`` their upper bounds.
        lin_starts: ``(F,)`` first row of each linear family with rows, increasing.
        foot: ``(3, 2 M)`` the feet [m].
        height: ``(2 M,)`` the terrain under them [m].
        ev: ``(19, S)`` :func:`evaluate`'s output.
        const: ``(7,)`` gravity, ZMP box, contact limits (module's layouts).
        steps: N, the grid steps among the S samples (the first N).
        zmp_samples: The samples whose box rows to check: S, or 0 with the soles' hull (whose
            rows :func:`hull_residuals` checks; the ZMP entries of ``out`` are then 0).
        out: ``(F + 5,)`` output.
    """
    r = A_lin @ chi
    F = lin_starts.shape[0]
    total = 0.0
    # Maxima as np.maximum (NaN wins): ``if v != v or v > worst: worst = v`` keeps a NaN once taken.
    for f in range(F):
        stop = r.shape[0] if f + 1 == F else lin_starts[f + 1]
        worst = -np.inf
        for row in range(lin_starts[f], stop):
            below, above = lower_lin[row] - r[row], r[row] - upper_lin[row]
            v = below if (below != below or below > above) else above
            if above != above:
                v = above
            if v != v or v > worst:
                worst = v
            if v != v or v > 0.0:
                total += v
        out[f] = worst
    worst = -np.inf
    for q in range(height.shape[0]):
        v = abs(foot[2, q] - height[q])
        if v != v or v > worst:
            worst = v
        total += v
    out[F] = worst
    S = zmp_samples
    worst = -np.inf
    for i in range(2):
        low, high = const[1 + i], const[3 + i]
        for s in range(S):
            w = ev[EV_MOMENT_BOX + i, s]
            b = ev[EV_B, s]
            offset = w / (b if b > 1e-12 else 1e-12)
            v = offset - high if offset - high > low - offset else low - offset
            if v != v or v > worst:
                worst = v
            over, under = w - high * b, low * b - w
            if over != over or over > 0.0:
                total += over
            if under != under or under > 0.0:
                total += under
    out[F + 1] = 0.0 if worst < 0.0 else worst
    below_worst = -np.inf
    above_worst = -np.inf
    for s in range(steps):
        b = ev[EV_B, s]
        v = const[5] - b
        if v != v or v > below_worst:
            below_worst = v
        v = b - const[6]
        if v != v or v > above_worst:
            above_worst = v
    out[F + 2] = below_worst
    out[F + 3] = above_worst
    out[F + 4] = total


def hull_evaluate(
    chi: NDArray[np.float64],
    ev: NDArray[np.float64],
    region: NDArray[np.float64],
    cols: NDArray[np.int64],
    hv: NDArray[np.float64],
) -> None:
    r"""The soles' hull rows' quantities at ``chi`` into ``hv`` ``(4, R, S)``, after :func:`evaluate`.

    Per region row r and sample s, with the row's centre ``w_L f_L + w_R f_R``:
    ``hv[0]`` the row's function :math:`g = n^T a\, b - c\, n^T d - h b` [m^2/s^2] (``<= 0``),
    ``hv[1]`` :math:`n^T a` [m], ``hv[2]`` :math:`c` [m], ``hv[3]`` :math:`n^T d` [m/s^2]; zero for
    a row that is off.

    Args:
        chi: ``(n,)`` iterate.
        ev: ``(19, S)`` :func:`evaluate`'s output at ``chi`` (position, acceleration, ``b``).
        region: ``(S, 6, R)`` the rows: normal x, y, left and right weight, bound h [m], on.
        cols: ``(6, S)`` the feet's columns in chi per sample (module's layouts).
        hv: ``(4, R, S)`` output.
    """
    S, R = region.shape[0], region.shape[2]
    for s in range(S):
        b = ev[EV_B, s]
        px, py, pz = ev[EV_POSITION, s], ev[EV_POSITION + 1, s], ev[EV_POSITION + 2, s]
        ddx, ddy = ev[EV_ACCELERATION, s], ev[EV_ACCELERATION + 1, s]
        lx, ly, lz = chi[cols[0, s]], chi[cols[1, s]], chi[cols[2, s]]
        rx, ry, rz = chi[cols[3, s]], chi[cols[4, s]], chi[cols[5, s]]
        for r in range(R):
            if region[s, 5, r] == 0.0:
                hv[0, r, s] = hv[1, r, s] = hv[2, r, s] = hv[3, r, s] = 0.0
                continue
            nx, ny, wl, wr = region[s, 0, r], region[s, 1, r], region[s, 2, r], region[s, 3, r]
            an = nx * (px - (wl * lx + wr * rx)) + ny * (py - (wl * ly + wr * ry))
            c = pz - (wl * lz + wr * rz)
            dn = nx * ddx + ny * ddy
            hv[0, r, s] = an * b - c * dn - region[s, 4, r] * b
            hv[1, r, s] = an
            hv[2, r, s] = c
            hv[3, r, s] = dn


def hull_linearize(
    AM: NDArray[np.float64],
    upper: NDArray[np.float64],
    chi: NDArray[np.float64],
    ev: NDArray[np.float64],
    region: NDArray[np.float64],
    hv: NDArray[np.float64],
    cols: NDArray[np.int64],
    rows: NDArray[np.float64],
    first: int,
    offset: int,
    foot_inverse: NDArray[np.float64],
) -> None:
    r"""The soles' hull rows' Jacobian and upper bounds at the evaluated iterate, in ``A`` (and ``M``).

    Row (region row r, sample s) at ``first + r S + s``:
    :math:`\nabla g = n_e (b P_{pu} - c P_{au})` on the x (e = 0) and y jerks,
    :math:`-n^T d\, P_{pu} + (n^T a - h) P_{au}` on the z jerks, :math:`-n_e b w` on a foot's x
    and y and :math:`n^T d\, w` on its z (w its weight in the row's centre), and
    ``upper = J chi - g(chi)``. A row that is off is zero, with ``upper = inf``. With ``M``, the
    rows' foot columns are ``A``'s times ``foot_inverse``.

    Args:
        AM: ``(K_M, m, n)`` ``A``, then ``M`` when ``K_M = 2``.
        upper: ``(m,)`` upper row bounds (written: the hull rows).
        chi: ``(n,)`` the evaluated iterate.
        ev: ``(19, S)`` :func:`evaluate`'s output at ``chi``.
        region: ``(S, 6, R)`` the rows (:func:`hull_evaluate`).
        hv: ``(4, R, S)`` :func:`hull_evaluate`'s output at ``chi``.
        cols: ``(6, S)`` the feet's columns in chi per sample (module's layouts).
        rows: ``(2, K_M, 3, S, N)`` the jerks' position and acceleration rows (module's layouts).
        first: The first hull row in ``A``.
        offset: Index of the first foot coordinate in chi.
        foot_inverse: ``(6 M,)`` the diagonal of ``R^{-1}`` over the feet (unused when ``K_M = 1``).
    """
    K = AM.shape[0]
    n = AM.shape[2]
    S, R = region.shape[0], region.shape[2]
    N = rows.shape[4]
    for s in range(S):
        b = ev[EV_B, s]
        for r in range(R):
            row = first + r * S + s
            on = region[s, 5, r] != 0.0
            if not on:
                for k in range(K):
                    for j in range(3 * N):
                        AM[k, row, j] = 0.0
                for entry in range(6):
                    AM[0, row, cols[entry, s]] = 0.0
                upper[row] = np.inf
            else:
                nx, ny, h = region[s, 0, r], region[s, 1, r], region[s, 4, r]
                an, c, dn = hv[1, r, s], hv[2, r, s], hv[3, r, s]
                for k in range(K):
                    for t in range(N):
                        p0, q0 = rows[0, k, 0, s, t], rows[1, k, 0, s, t]
                        p1, q1 = rows[0, k, 1, s, t], rows[1, k, 1, s, t]
                        p2, q2 = rows[0, k, 2, s, t], rows[1, k, 2, s, t]
                        AM[k, row, t] = nx * (b * p0 - c * q0)
                        AM[k, row, N + t] = ny * (b * p1 - c * q1)
                        AM[k, row, 2 * N + t] = -dn * p2 + (an - h) * q2
                total = 0.0
                for j in range(3 * N):
                    total += AM[0, row, j] * chi[j]
                for side in range(2):
                    weight = region[s, 2 + side, r]
                    for axis in range(3):
                        col = cols[3 * side + axis, s]
                        if axis == 2:
                            v = dn * weight
                        else:
                            v = -(nx if axis == 0 else ny) * b * weight
                        AM[0, row, col] = v
                        total += v * chi[col]
                upper[row] = total - hv[0, r, s]
            if K > 1:
                for j in range(offset, n):
                    AM[1, row, j] = AM[0, row, j] * foot_inverse[j - offset]


def hull_residuals(
    ev: NDArray[np.float64], region: NDArray[np.float64], hv: NDArray[np.float64], out: NDArray[np.float64]
) -> None:
    """The hull rows' worst ZMP excursion [m] (0 inside) and summed violation into ``out`` ``(2,)``.

    The excursion of a row is ``g / b`` (``b`` at least 1e-12): the distance [m] of the ZMP beyond
    the row's edge; the sum adds each row's ``max(g, 0)`` in the row's own unit [m^2/s^2], as the
    box rows' do. NaN propagates.

    Args:
        ev: ``(19, S)`` :func:`evaluate`'s output.
        region: ``(S, 6, R)`` the rows (:func:`hull_evaluate`).
        hv: ``(4, R, S)`` :func:`hull_evaluate`'s output.
        out: ``(2,)`` output: worst excursion, summed violation.
    """
    S, R = region.shape[0], region.shape[2]
    worst = 0.0
    total = 0.0
    for s in range(S):
        b = ev[EV_B, s]
        scale = b if b > 1e-12 else 1e-12
        for r in range(R):
            if region[s, 5, r] == 0.0:
                continue
            g = hv[0, r, s]
            v = g / scale
            if v != v or v > worst:
                worst = v
            if g != g or g > 0.0:
                total += g
    out[0] = worst
    out[1] = total


def goal_value_gradient(
    chi: NDArray[np.float64],
    jerk_hessian: NDArray[np.float64],
    foot_weight: NDArray[np.float64],
    linear: NDArray[np.float64],
    constant: float,
) -> tuple[float, NDArray[np.float64]]:
    """The goal ``1/2 chi' H chi + q' chi + c`` and its gradient ``H chi + q`` (a new array).

    H is block diagonal (:mod:`vhwalkgen.mpc.goal`): one N x N block per jerk axis, then a diagonal
    over the 6 M foot coordinates.

    Args:
        chi: ``(n,)`` point.
        jerk_hessian: ``(3, N, N)`` the jerk blocks of H.
        foot_weight: ``(6 M,)`` the diagonal of H over the feet.
        linear: ``(n,)`` q.
        constant: c.

    Returns:
        The value and the ``(n,)`` gradient.
    """
    N = jerk_hessian.shape[1]
    offset = 3 * N
    gradient = np.empty(chi.shape[0])
    quadratic = 0.0
    linear_part = 0.0
    for e in range(3):
        for i in range(N):
            h = 0.0
            for j in range(N):
                h += jerk_hessian[e, i, j] * chi[e * N + j]
            k = e * N + i
            quadratic += chi[k] * h
            linear_part += linear[k] * chi[k]
            gradient[k] = h + linear[k]
    for k in range(offset, chi.shape[0]):
        h = foot_weight[k - offset] * chi[k]
        quadratic += chi[k] * h
        linear_part += linear[k] * chi[k]
        gradient[k] = h + linear[k]
    return 0.5 * quadratic + linear_part + constant, gradient


def goal_tick(
    state: NDArray[np.float64],
    reference: NDArray[np.float64],
    foot_reference: NDArray[np.float64],
    free_rows: NDArray[np.float64],
    velocity_terms: NDArray[np.float64],
    position_terms: NDArray[np.float64],
    half_weights: NDArray[np.float64],
    negative_foot_weight: NDArray[np.float64],
    linear: NDArray[np.float64],
) -> float:
    """The goal's linear term q of a tick into ``linear``; returns its constant c.

    :meth:`vhwalkgen.mpc.goal.QuadraticGoal.set_tick` in one loop (the same quantities).

    Args:
        state: ``(3, 3)`` COM state (rows x, y, z; columns p, v, a).
        reference: ``(N, 3)`` COM reference [m].
        foot_reference: ``(M, 2, 3)`` foot references [m].
        free_rows: ``(3, 2 N)`` state -> free velocity and position at steps 1..N.
        velocity_terms: ``(3, N, N)`` alpha_e P_vu^T per axis.
        position_terms: ``(3, N, N)`` beta_e P_pu^T per axis.
        half_weights: ``(3, 2 N)`` half the velocity and COM weights per axis and step.
        negative_foot_weight: ``(6 M,)`` -gamma per foot coordinate (axis; side, phase).
        linear: ``(n,)`` output, q.
    """
    N = reference.shape[0]
    M = foot_reference.shape[0]
    free = np.empty(2 * N)
    motion = 0.0
    for e in range(3):
        for k in range(2 * N):
            v = state[e, 0] * free_rows[0, k] + state[e, 1] * free_rows[1, k] + state[e, 2] * free_rows[2, k]
            if k >= N:
                v -= reference[k - N, e]
            free[k] = v
            motion += half_weights[e, k] * (v * v)
        for i in range(N):
            total = 0.0
            for t in range(N):
                total += velocity_terms[e, i, t] * free[t]
            for t in range(N):
                total += position_terms[e, i, t] * free[N + t]
            linear[e * N + i] = total
    offset = 3 * N
    feet = 0.0
    for a in range(3):
        for side in range(2):
            for phase in range(M):
                j = a * 2 * M + side * M + phase
                ref = foot_reference[phase, side, a]
                q = negative_foot_weight[j] * ref
                linear[offset + j] = q
                feet += q * ref
    return motion - 0.5 * feet


# ------------------------------------------------------------------------------------ loading


def load() -> SimpleNamespace:
    """The compiled kernels (compiled or loaded from the cache on the first call)."""
    return _KERNEL_SET.load()


def _warm_up(k: SimpleNamespace) -> None:
    """Call each kernel on small arrays of the hot path's types and layouts (compiles or loads it)."""
    S, N, M, K = 2, 2, 1, 2
    n = 3 * N + 6 * M
    chi = np.zeros(n)
    tick, cols = np.zeros((12, S)), np.zeros((6, S), dtype=np.int64)
    rows = np.zeros((2, K, 3, S, N))
    const = np.array([9.81, -0.1, -0.1, 0.1, 0.1, 1.0, np.inf])
    foot_xyz = np.zeros((3, 2 * M), dtype=np.int64)
    ev, foot = np.zeros((EV_ROWS, S)), np.zeros((3, 2 * M))
    ground_form = np.array([0.0, 0.1, 0.0, 0.3, 1.0, 0.0, 0.0])  # a slope and a sine
    k.evaluate(chi, tick, cols, rows, const, foot_xyz, ev, foot, ground_form, np.zeros((3, 2 * M)))
    m = 4 * S + 2 * M
    AM, bound = np.zeros((K, m, n)), np.zeros(m)
    starts = np.array([0, 4 * S, 3 * N, m, m], dtype=np.int64)
    h, ones = np.zeros(2 * M), np.ones(6 * M)
    k.linearize(AM, bound, bound.copy(), chi, ev, tick, cols, rows, const, starts, foot, h, h, h, ones)
    A_lin = np.zeros((3, n))
    out = np.zeros(6)
    k.residuals(
        chi, A_lin, np.zeros(3), np.zeros(3), np.zeros(1, dtype=np.int64), foot, h, ev, const, N, S, out
    )
    region, hv = np.zeros((S, 6, 8)), np.zeros((4, 8, S))
    region[:, 5, :4] = 1.0  # (rows on and off)
    AM_hull, bound_hull = np.zeros((K, 8 * S, n)), np.zeros(8 * S)
    k.hull_evaluate(chi, ev, region, cols, hv)
    k.hull_linearize(AM_hull, bound_hull, chi, ev, region, hv, cols, rows, 0, 3 * N, ones)
    k.hull_residuals(ev, region, hv, np.zeros(2))
    k.goal_value_gradient(chi, np.zeros((3, N, N)), np.zeros(6 * M), chi, 0.0)
    k.goal_tick(
        np.zeros((3, 3)),
        np.zeros((N, 3)),
        np.zeros((M, 2, 3)),
        np.zeros((3, 2 * N)),
        np.zeros((3, N, N)),
        np.zeros((3, N, N)),
        np.zeros((3, 2 * N)),
        np.zeros(6 * M),
        chi.copy(),
    )


_KERNEL_SET = KernelSet(
    {
        name: globals()[name]
        for name in (
            "evaluate",
            "linearize",
            "residuals",
            "hull_evaluate",
            "hull_linearize",
            "hull_residuals",
            "goal_value_gradient",
            "goal_tick",
        )
    },
    "the constraint kernels are",
    _warm_up,
)
