r"""The constraint rows of one horizon: the families stacked in preallocated arrays, linearised in place.

Every row reads ``lower <= A chi <= upper``. Each family of rows is one module of
:mod:`vhwalkgen.mpc.families` (its size, structure and per-tick update; the table there lists
them in row order); :class:`HorizonConstraints` stacks them, owns the buffers and runs them. The
linear rows are written once (structure) or once per tick (bounds, and the foot columns of the
families that follow the tick); the nonlinear rows (ZMP, terrain) are re-linearised at each SQP
iterate :math:`\chi_k` as ``g(chi_k) + J (chi - chi_k) <= 0``, i.e.
``J chi <= J chi_k - g(chi_k)``, so that the QP's unknown is the next iterate itself and its
linear cost term stays that of the goal; their values, Jacobian and violation checks are the
compiled loops of :mod:`vhwalkgen.mpc.kernels`.

**Rows in the goal's factored coordinates.** Given the goal's factor :math:`H = R^T R`
(:class:`~vhwalkgen.mpc.factor.GoalFactor`), the same rows are also kept as ``M = A R^{-1}``,
the constraint matrix of the least-distance form of the QP, without ever multiplying by
:math:`R^{-1}` per iteration: a ZMP row's jerk part is
:math:`b_j P_{pu}[j] - c_j P_{au}[j]` (x or y jerks) and
:math:`-d_j P_{pu}[j] + (a_j - \text{bound}) P_{au}[j]` (z jerks), so with the rows
:math:`P_{pu}[j] R_e^{-1}` and :math:`P_{au}[j] R_e^{-1}` precomputed it costs the same O(N) per
row as in ``A``; the foot columns are scaled by the diagonal of :math:`R^{-1}`. The linear rows
are transformed once, when the set is built; those whose foot entries follow the tick
(``com_height``, ``foot_distance``, ``capture``) have their foot columns rescaled with the
nonlinear rows' at each linearisation.

**Nonlinear families outside the kernels.** A family with the flag ``evaluated`` (``reach``)
evaluates and linearises itself: :meth:`HorizonConstraints.evaluate` and
:meth:`HorizonConstraints.linearize` call its ``evaluate`` and ``linearize`` (writing its rows of
``A`` and of ``M``) after the kernels, and its violation (metres) enters :meth:`violations`
under its name, :meth:`worst_violation` and :meth:`l1_residual`. Such a family with no rows
(``GeneratorConfig.reach`` unset) costs nothing and is not reported.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc import kernels as _kernels
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.factor import GoalFactor
from vhwalkgen.mpc.families import FAMILY_NAMES, RowFamily, Rows, Tick, build_families
from vhwalkgen.mpc.families.base import EvaluatedFamily
from vhwalkgen.mpc.families.reach import LegReach
from vhwalkgen.mpc.families.zmp import Zmp
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.layout import DecisionLayout
from vhwalkgen.terrain.base import Terrain, trusted_closed_form

__all__ = ["HorizonConstraints", "RowBlock", "CONSTRAINT_FAMILIES"]

Array = NDArray[np.float64]

#: Names of the row blocks, in row order. ``max_violation`` reports each in its own unit:
#: metres for all but ``contact`` [m/s^2]; ``zmp`` is the ZMP excursion from its box [m].
CONSTRAINT_FAMILIES = FAMILY_NAMES


class RowBlock(NamedTuple):
    """Rows ``start:stop`` of the constraint matrix."""

    start: int
    stop: int

    @property
    def rows(self) -> slice:
        """The rows as a slice."""
        return slice(self.start, self.stop)


class HorizonConstraints:
    """The constraint rows of one horizon.

    Usage per tick: :meth:`set_tick`, then per SQP iterate :meth:`evaluate` and
    :meth:`linearize`; ``A``, ``lower``, ``upper`` and ``equality`` then hold the QP's rows.

    Args:
        layout: Decision layout.
        prediction: Prediction matrices.
        bounds: ZMP, foot-distance and contact bounds.
        terrain: Terrain the feet stand on.
        gravity: [m/s^2].
        constant_height: Add rows that keep the z jerk at zero.
        samples: Prediction rows at K extra times where the ZMP is also bounded (for instance
            the next control tick); ``None`` for none.
        capture_omega: Natural frequency [1/s] of the capturability rows; ``None`` for none.
        factor: The goal's factor ``H = R^T R``; when given, :attr:`M` keeps ``A R^{-1}`` too.
        reach: The legs' reach: adds the ``reach`` rows; ``None`` for none.

    Attributes:
        families: The row families (:mod:`vhwalkgen.mpc.families`), in row order.
        blocks: Each family's rows, by name.
        A: ``(m, n)`` constraint matrix; ``lower``, ``upper`` ``(m,)`` its bounds, ``equality``
            ``(m,)`` the rows with ``lower == upper``.
        M: ``(m, n)`` ``A R^{-1}``, the rows in the goal's factored coordinates ``y = R chi``, or
            ``None`` without a factor. Valid after :meth:`set_tick` and :meth:`linearize`, like ``A``.
        soft_families: The families elastic mode may relax.
        tick_count: Number of :meth:`set_tick` calls so far (what users of the rows' per-tick
            pattern, such as :class:`~vhwalkgen.mpc.elimination.FootElimination`, cache on).
    """

    def __init__(
        self,
        layout: DecisionLayout,
        prediction: PredictionMatrices,
        bounds: Bounds,
        terrain: Terrain,
        gravity: float,
        constant_height: bool = False,
        samples: PredictionMatrices | None = None,
        capture_omega: float | None = None,
        factor: GoalFactor | None = None,
        reach: LegReach | None = None,
    ) -> None:
        self.layout, self.prediction, self.bounds, self.terrain = layout, prediction, bounds, terrain
        self.gravity = gravity
        N, M = layout.steps, layout.phases
        K = 0 if samples is None else samples.pos_u.shape[0]
        self.extra_samples = K
        self.capture_omega = capture_omega
        self.factor = factor

        # ZMP sample rows: the N grid steps, then the K extra times.
        def stack(name: str) -> Array:
            return np.vstack([getattr(prediction, name)] + ([getattr(samples, name)] if K else []))

        self._zp = {name: stack(name) for name in ("pos_s", "acc_s", "pos_u", "acc_u")}
        S = N + K
        # The tick's per-sample data, in one buffer (the kernels' ``tick`` layout): zero-jerk
        # position and acceleration, the feet's weights in the support centre, the box rotation.
        self._zmp_tick = np.zeros((12, S))
        self._free_state = self._zmp_tick[0:6].reshape(2, 3, S)  # position, acceleration; axis; sample
        assert np.shares_memory(self._free_state, self._zmp_tick)
        self._free_position, self._free_acceleration = self._free_state
        #: (2, 3, S): the state's weights in the samples' position and acceleration (state @ rows).
        self._free_rows = np.stack([self._zp["pos_s"].T, self._zp["acc_s"].T])
        self._w_left, self._w_right = self._zmp_tick[6], self._zmp_tick[7]
        #: Rotation of each ZMP sample's box: rho[box axis, world axis, sample] (written by the ZMP family).
        self._rho = self._zmp_tick[8:12].reshape(2, 2, S)
        assert np.shares_memory(self._rho, self._zmp_tick)
        self.families: list[RowFamily] = build_families(
            layout,
            prediction,
            bounds,
            gravity,
            constant_height=constant_height,
            samples=S,
            rho=self._rho,
            capture_omega=capture_omega,
            reach=reach,
        )
        # (a self-evaluated family without rows, reach unset, is not listed: as before it existed)
        self.soft_families = tuple(f.name for f in self.families if f.soft and (f.size or not f.evaluated))
        self.blocks: dict[str, RowBlock] = {}
        start = 0
        for family in self.families:
            self.blocks[family.name] = RowBlock(start, start + family.size)
            start += family.size
        m, n = start, layout.size
        # A, and M = A R^{-1} with a factor, in one buffer: the ZMP Jacobian is written into both at once.
        self._AM = np.zeros((1 if factor is None else 2, m, n))
        self.A = self._AM[0]
        self.lower = np.full(m, -np.inf)
        self.upper = np.full(m, np.inf)
        self.equality = np.zeros(m, dtype=bool)
        self._views = [
            Rows(self.A[b.rows], self.lower[b.rows], self.upper[b.rows], b.start)
            for b in self.blocks.values()
        ]
        for family, rows in zip(self.families, self._views, strict=True):
            if family.size:  # (a family of no rows is off for this generator)
                family.write_structure(rows)
        #: The self-evaluating nonlinear families that have rows, with their rows' views.
        self._evaluated = [
            (family, rows)
            for family, rows in zip(self.families, self._views, strict=True)
            if isinstance(family, EvaluatedFamily) and family.size
        ]
        zmp = self.families[FAMILY_NAMES.index("zmp")]
        assert isinstance(zmp, Zmp)
        self._zmp = zmp
        self._zmp_start = self.blocks["zmp"].start
        self.tick_count = 0
        # Foot coordinates in the order of the foot block of chi: axis, side, phase.
        sides, phases = np.meshgrid(np.arange(2), np.arange(M), indexing="ij")
        self._foot_xyz = np.stack(
            [layout.foot(a, sides.ravel(), phases.ravel()) for a in range(3)]
        )  # (3, 2M)
        self._chi = np.zeros(n)
        #: Column of coordinate a of foot side in phase 0 (add the phase index for later phases).
        self._foot_base = np.array([[layout.foot(a, side, 0) for side in range(2)] for a in range(3)])
        #: Column in chi of each foot coordinate at each sample (left x, y, z; right x, y, z), (6, S).
        self._zmp_cols = np.zeros((6, S), dtype=np.int64)
        self._col_left, self._col_right = self._zmp_cols[0:3], self._zmp_cols[3:6]
        self._phase_key = b""  # the phase of each ZMP sample at the last set_tick, as bytes
        # Rows linear in chi: the same in A for a whole tick, kept apart for the violation checks.
        linear = [f for f in self.families if f.linear]
        self._linear_rows = np.concatenate([np.arange(*self.blocks[f.name]) for f in linear])
        #: The linear families that have rows, and where each starts in the linear rows.
        self._linear_present = [f.name for f in linear if f.size]
        sizes = [f.size for f in linear if f.size]
        self._linear_starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        #: The rows whose entries follow the tick: the last ones, of A and of A_lin.
        ticking = [f for f in self.families if f.follows_tick]
        first = self.blocks[ticking[0].name].start
        assert all(f.follows_tick for f in self.families[self.families.index(ticking[0]) :])
        self._tick_rows = slice(first, m)
        self._tick_lin_rows = slice(len(self._linear_rows) - (m - first), len(self._linear_rows))
        assert np.array_equal(self._linear_rows[self._tick_lin_rows], np.arange(m)[self._tick_rows])
        #: The linear rows of A (their tick rows refreshed by set_tick), and their bounds.
        self._A_lin = self.A[self._linear_rows]
        self._lower_lin, self._upper_lin = self.lower[self._linear_rows], self.upper[self._linear_rows]
        self.M: Array | None = None
        self._zmp_pos_u = np.broadcast_to(self._zp["pos_u"], (1, 3, S, N))
        self._zmp_acc_u = np.broadcast_to(self._zp["acc_u"], (1, 3, S, N))
        if factor is not None:
            self._setup_factored(factor)
        self._kernels = _kernels.load()
        self._setup_kernels()

    # ----------------------------------------------------------------------------------- setup
    def _setup_factored(self, factor: GoalFactor) -> None:
        """Point ``M`` into the buffer and transform the fixed rows that the ZMP Jacobian combines."""
        self.M = self._AM[1]
        # Per jerk axis e, the (S, N) prediction rows times R_e^{-1} (position, acceleration).
        pos, acc = factor.jerk_rows(self._zp["pos_u"]), factor.jerk_rows(self._zp["acc_u"])
        self._zmp_pos_u = np.stack([self._zmp_pos_u[0], pos])
        self._zmp_acc_u = np.stack([self._zmp_acc_u[0], acc])
        # The linear rows, once and for all; linearize rescales the foot columns of those that
        # follow the tick, the foot block of R^{-1} being diagonal.
        self.M[self._linear_rows] = factor.transform_rows(self._A_lin)
        for family, _ in self._evaluated:
            family.set_factor(factor)

    def _setup_kernels(self) -> None:
        """The fixed arrays of the kernels, and the evaluation's attributes as views of their output."""
        K, (S, N) = self._AM.shape[0], self._zp["pos_u"].shape
        # rows[0 or 1, k, e]: jerks of axis e -> position or acceleration, for A (k = 0) and M (k = 1).
        shape = (K, 3, S, N)
        self._rows = np.ascontiguousarray(
            np.stack([np.broadcast_to(self._zmp_pos_u, shape), np.broadcast_to(self._zmp_acc_u, shape)])
        )
        top = np.inf if self.bounds.max_zdd_plus_g is None else self.bounds.max_zdd_plus_g
        self._const = np.array(
            [self.gravity, *self._zmp.low, *self._zmp.high, self.bounds.min_zdd_plus_g, top], dtype=float
        )
        zmp, terrain, tick = self.blocks["zmp"], self.blocks["terrain"], self._tick_rows
        self._starts = np.array(
            [zmp.start, terrain.start, self.layout.foot_offset, tick.start, tick.stop], dtype=np.int64
        )
        self._foot_inverse = (
            np.ones(self.A.shape[1] - self.layout.foot_offset)
            if self.factor is None
            else np.ascontiguousarray(self.factor.foot_inverse, dtype=float)
        )
        self._ev = np.zeros((_kernels.EV_ROWS, S))
        ev = self._ev
        self.position = ev[_kernels.EV_POSITION : _kernels.EV_POSITION + 3]
        self.acceleration = ev[_kernels.EV_ACCELERATION : _kernels.EV_ACCELERATION + 3]
        self.centre = ev[_kernels.EV_CENTRE : _kernels.EV_CENTRE + 3]
        self._a = ev[_kernels.EV_A : _kernels.EV_A + 2]
        self._b = ev[_kernels.EV_B]
        self._c = ev[_kernels.EV_C]
        self._d = ev[_kernels.EV_D : _kernels.EV_D + 2]
        self.moment = ev[_kernels.EV_MOMENT : _kernels.EV_MOMENT + 2]
        self.moment_box = ev[_kernels.EV_MOMENT_BOX : _kernels.EV_MOMENT_BOX + 2]
        self._foot_values = np.zeros(self._foot_xyz.shape)
        self._foot = (self._foot_values[0], self._foot_values[1], self._foot_values[2])
        # A terrain with a closed form is evaluated by the evaluate kernel, into _ground (height,
        # dz/dx, dz/dy per foothold); others through their methods after it (_set_terrain).
        form = trusted_closed_form(self.terrain)
        self._ground_form = np.array([] if form is None else form, dtype=float)
        self._ground = np.zeros((3, self._foot_xyz.shape[1]))
        if form is not None:
            self._height, self._slope = self._ground[0], (self._ground[1], self._ground[2])
        self._residual = np.zeros(len(self._linear_present) + 5)
        # The soles' hull (bounds.double_support == "hull"): the region rows and their evaluation;
        # the box kernels then skip the ZMP rows (no samples: empty per-sample arrays).
        self._hull = self._zmp.hull
        self._region, self._table = self._zmp.region, self._zmp.table  # (6, R, S) view, (S, 6, R)
        self._hv = np.zeros((4, *self._region.shape[1:]))
        self._hull_out = np.zeros(2)
        self._zmp_samples = 0 if self._hull else S
        self._box_tick = np.zeros((12, 0)) if self._hull else self._zmp_tick
        self._box_cols = np.zeros((6, 0), dtype=np.int64) if self._hull else self._zmp_cols
        self._box_rows = np.zeros((*self._rows.shape[:3], 0, N)) if self._hull else self._rows
        #: The families violations() reports from their rows (linear, in row order; zero-size ones too),
        #: and (family, index into the residuals) of those that have rows.
        self._reported_names = tuple(f.name for f in self.families if f.linear and f.reported)
        present = self._linear_present
        self._reported = [(name, i) for i, name in enumerate(present) if name in self._reported_names]
        #: The residuals whose maximum is the worst reported violation (terrain, ZMP, contact after them).
        F = len(present)
        self._worst_index = np.array([i for _, i in self._reported] + [F, F + 1, F + 2, F + 3], dtype=np.intp)
        self._residual_valid = False

    def set_tick(self, horizon: HorizonInput) -> None:
        """Write the rows and bounds that depend on this tick's support sequence and state."""
        self.tick_count += 1
        # The ZMP samples' position and acceleration with zero jerk (fixed for the tick), (2, 3, S).
        np.matmul(horizon.com_state, self._free_rows, out=self._free_state)
        # Support centre at each ZMP sample (eq. 19-21): the feet's weights and columns.
        if len(horizon.sample_phase) != self.extra_samples:
            raise ValueError(
                f"horizon has {len(horizon.sample_phase)} sample phases, generator {self.extra_samples}"
            )
        phase_of = np.concatenate([horizon.preview_phase, horizon.sample_phase])
        if horizon.centre_weights is None:
            weights = np.array([s.centre_weights for s in horizon.support])[phase_of]  # (S, 2)
        else:
            weights = horizon.centre_weights
        self._zmp_tick[6:8] = weights.T  # the left and right foot's weights (_w_left, _w_right)
        phases_moved = phase_of.tobytes() != self._phase_key  # (the same phases for several ticks)
        if phases_moved:
            self._phase_key = phase_of.tobytes()
            np.add(self._foot_base[:, 0, None], phase_of, out=self._col_left)  # (3, S): columns
            np.add(self._foot_base[:, 1, None], phase_of, out=self._col_right)
        tick = Tick(horizon, self._free_position, self._free_acceleration, weights, phase_of, phases_moved)
        for family, rows in zip(self.families, self._views, strict=True):
            if family.size:
                family.set_tick(rows, tick)
        np.equal(self.lower, self.upper, out=self.equality)
        self.equality[self.blocks["terrain"].rows] = True
        # The linear rows do not change until the next tick: their copy for the violation checks.
        self._A_lin[self._tick_lin_rows] = self.A[self._tick_rows]
        self._lower_lin = self.lower[self._linear_rows]
        self._upper_lin = self.upper[self._linear_rows]
        self._residual_valid = False

    @property
    def _zmp_foot_flat(self) -> NDArray[np.int64]:
        """Flat indices into ``A`` of this tick's foot entries of the ZMP rows (see the ZMP family)."""
        return self._zmp.foot_entries + self._zmp_start * self.A.shape[1]

    # ------------------------------------------------------------------------------ evaluation
    def evaluate(self, chi: Array) -> None:
        """Evaluate the nonlinear quantities at ``chi`` (kept for :meth:`linearize`)."""
        self._chi[:] = chi
        self._residual_valid = False
        self._kernels.evaluate(
            self._chi,
            self._zmp_tick,
            self._zmp_cols,
            self._rows,
            self._const,
            self._foot_xyz,
            self._ev,
            self._foot_values,
            self._ground_form,
            self._ground,
        )
        if not self._ground_form.size:
            fx, fy, _ = self._foot
            self._set_terrain(fx, fy)
        if self._hull:
            self._kernels.hull_evaluate(self._chi, self._ev, self._table, self._zmp_cols, self._hv)
        for family, _ in self._evaluated:
            family.evaluate(self._chi)

    def _set_terrain(self, fx: Array, fy: Array) -> None:
        """The terrain's height [m] and gradient [m/m] under the footholds ``fx``, ``fy`` ``(2 M,)`` [m].

        Both in one call at each evaluation: :meth:`linearize` uses the gradient at the same iterate.
        """
        height, hx, hy = self.terrain.height_and_gradient(fx, fy)
        self._height = np.ascontiguousarray(height, dtype=float)
        self._slope = (np.ascontiguousarray(hx, dtype=float), np.ascontiguousarray(hy, dtype=float))

    def nonlinear_values(self, chi: Array) -> Array:
        """The nonlinear rows' functions at ``chi``, leaving the evaluated iterate alone.

        ZMP rows first (``g <= 0``, in the block's row order: axis, upper/lower, sample; with the
        soles' hull region row, sample, 0 for a row that is off), then the
        terrain rows (``g = z - height(x, y) = 0``), then each self-evaluated family's
        (:attr:`evaluated_families`, bounds by their ``value_bounds``). For finite differences and
        other solvers.
        """
        Z = self._zp
        N = self.layout.steps
        jerks = chi[: 3 * N].reshape(3, N)
        position = self._free_position + jerks @ Z["pos_u"].T
        acceleration = self._free_acceleration + jerks @ Z["acc_u"].T
        b = acceleration[2] + self.gravity
        if self._hull:  # (R, S) rows: each its own normal, centre and bound
            nx, ny, wl, wr, h, on = self._region
            centre = wl * chi[self._col_left][:, None, :] + wr * chi[self._col_right][:, None, :]  # (3, R, S)
            a = position[:2, None, :] - centre[:2]
            c = position[2] - centre[2]
            along = nx * a[0] + ny * a[1]
            zmp = np.where(
                on != 0.0, along * b - c * (nx * acceleration[0] + ny * acceleration[1]) - h * b, 0.0
            )
        else:
            centre = self._w_left * chi[self._col_left] + self._w_right * chi[self._col_right]
            w = (position[:2] - centre[:2]) * b - (position[2] - centre[2]) * acceleration[:2]
            w = self._rho[:, 0] * w[0] + self._rho[:, 1] * w[1]  # in the box frame
            zmp = np.stack([w - self._zmp.high[:, None] * b, self._zmp.low[:, None] * b - w], axis=1)
        fx, fy, fz = chi[self._foot_xyz]
        evaluated = [family.values(chi) for family, _ in self._evaluated]
        return np.concatenate([zmp.ravel(), fz - self.terrain.height(fx, fy), *evaluated])

    @property
    def zmp_region(self) -> Array | None:
        """``(6, HULL_ROWS, N + K)`` this tick's soles' hull rows (:attr:`Zmp.region`), or ``None`` (box)."""
        return self._region if self._hull else None

    def region_centre_map(self) -> Array:
        """``(HULL_ROWS (N + K), 2 M)`` with the hull: each region row's centre map of this tick.

        Row ``r (N + K) + s``: the centre of region row r at sample s is this row times the foot
        block of one axis (feet ordered side, phase), as :meth:`support_centre_map` is per sample.
        """
        R, S = self._region.shape[1:]
        M = self.layout.phases
        out = np.zeros((R, S, 2 * M))
        samples = np.arange(S)
        base = self._foot_base[0, 0]
        for r in range(R):
            out[r, samples, self._col_left[0] - base] = self._region[2, r]
            out[r, samples, self._col_right[0] - base] += self._region[3, r]
        return out.reshape(R * S, 2 * M)

    @property
    def evaluated_families(self) -> list[tuple[EvaluatedFamily, Rows]]:
        """The self-evaluated nonlinear families with rows (``reach``), with their rows' views."""
        return self._evaluated

    def support_centre_map(self) -> Array:
        """``(N + K, 2 M)`` support-centre map W of this tick.

        The centre's axis-e coordinate at each ZMP sample is ``W @ chi[foot block of axis e]``
        (feet ordered side, phase).
        """
        S = self._w_left.shape[0]
        M = self.layout.phases
        out = np.zeros((S, 2 * M))
        samples = np.arange(S)
        base = self._foot_base[0, 0]
        out[samples, self._col_left[0] - base] = self._w_left
        out[samples, self._col_right[0] - base] += self._w_right
        return out

    def linearize(self) -> None:
        """Write the Jacobian rows and bounds of the nonlinear constraints at the evaluated iterate."""
        hx, hy = self._slope
        self._kernels.linearize(
            self._AM,
            self.upper,
            self.lower,
            self._chi,
            self._ev,
            self._box_tick,
            self._box_cols,
            self._box_rows,
            self._const,
            self._starts,
            self._foot_values,
            hx,
            hy,
            self._height,
            self._foot_inverse,
        )
        if self._hull:
            self._kernels.hull_linearize(
                self._AM,
                self.upper,
                self._chi,
                self._ev,
                self._table,
                self._hv,
                self._zmp_cols,
                self._rows,
                self._zmp_start,
                self.layout.foot_offset,
                self._foot_inverse,
            )
        for family, rows in self._evaluated:
            factored = None if self.M is None else self.M[rows.start : rows.start + family.size]
            family.linearize(rows, factored)

    # ------------------------------------------------------------------------------ violations
    def zmp_excursion(self) -> Array:
        """``(2, N + K)`` distance [m] by which the ZMP leaves its box at each sample (0 inside).

        With the soles' hull, ``(HULL_ROWS, N + K)``: the distance beyond each region row's edge.
        """
        b = np.maximum(self._b, 1e-12)
        if self._hull:
            return np.maximum(np.where(self._region[5] != 0.0, self._hv[0] / b, 0.0), 0.0)
        offset = self.moment_box / b  # ZMP minus support centre (eq. 2), in the box frame
        return np.maximum(np.maximum(offset - self._zmp.high[:, None], self._zmp.low[:, None] - offset), 0.0)

    def sample_excursion(self) -> float:
        """Worst ZMP excursion [m] at the extra sample times only (0 when there are none)."""
        if not self.extra_samples:
            return 0.0
        return float(self.zmp_excursion()[:, self.layout.steps :].max())

    def violations(self) -> dict[str, float]:
        """Worst violation of each family at the evaluated iterate (units in ``CONSTRAINT_FAMILIES``)."""
        out = dict.fromkeys(self._reported_names, 0.0)
        r = self._residuals().tolist()
        F = len(self._linear_present)
        for name, index in self._reported:
            if r[index] > 0.0:
                out[name] = r[index]
        out["terrain"], out["zmp"] = r[F], r[F + 1]
        out["contact"] = max(0.0, r[F + 2], r[F + 3])
        for family, _ in self._evaluated:
            out[family.name] = family.violation()[0]
        return out

    def worst_violation(self) -> float:
        """The largest of :meth:`violations`' values (0 when all hold; NaN propagates), without the dict."""
        worst = float(self._residuals()[self._worst_index].max())
        for family, _ in self._evaluated:
            own = family.violation()[0]
            worst = own if own != own else max(worst, own)  # (NaN propagates)
        return worst if worst > 0.0 or worst != worst else 0.0

    def l1_residual(self) -> float:
        """Sum of all constraint violations at the evaluated iterate, in the rows' own units.

        This is the infeasibility term of the SQP's l1 merit function (computed once per evaluation).
        """
        total = float(self._residuals()[-1])
        for family, _ in self._evaluated:
            total += family.violation()[1]
        return total

    def _residuals(self) -> Array:
        """The kernel's violation checks at the evaluated iterate (computed once per evaluation)."""
        if not self._residual_valid:
            self._kernels.residuals(
                self._chi,
                self._A_lin,
                self._lower_lin,
                self._upper_lin,
                self._linear_starts,
                self._foot_values,
                self._height,
                self._ev,
                self._const,
                self.layout.steps,
                self._zmp_samples,
                self._residual,
            )
            if self._hull:
                self._kernels.hull_residuals(self._ev, self._table, self._hv, self._hull_out)
                F = len(self._linear_present)
                self._residual[F + 1] = self._hull_out[0]
                self._residual[F + 4] += self._hull_out[1]
            self._residual_valid = True
        return self._residual
