r"""All constraint rows of one horizon, kept in preallocated arrays and linearised in place.

Every row reads ``lower <= A chi <= upper``. Linear rows are written once (structure) or once
per tick (bounds); the nonlinear rows (ZMP, terrain) are re-linearised at each SQP iterate
:math:`\chi_k` as ``g(chi_k) + J (chi - chi_k) <= 0``, i.e. ``J chi <= J chi_k - g(chi_k)``, so
that the QP's unknown is the next iterate itself and its linear cost term stays that of the goal.

Row blocks, in order (N preview steps, M phases):

===================  ===========  =====================================================
block                rows         meaning
===================  ===========  =====================================================
``committed``        4            x, y of both feet in phase 0 equal the committed feet (eq. 28)
``no_slide``         4 (M - 1)    a foot in contact in phase k keeps x, y in phase k+1 (eq. 25-27)
``terrain``          2 M          foot z = terrain height at the foot's x, y (eq. 29, an equality)
``pinned``           4 M          x, y of chosen feet in chosen phases fixed (``feet_pinned``; others off)
``constant_height``  N or 0       z jerk = 0 (only with ``constant_height``)
``zmp``              4 (N + K)    ZMP box at N grid steps and K extra sample times, x upper,
                                 x lower, y upper, y lower (eq. 3-4, 19-24)
``contact``          N            margin :math:`\le \ddot z_j + g \le` optional maximum (unilateral contact)
``com_height``       N or 0       COM height above the support centre within limits (leg length)
``foot_distance``    2 M          left minus right in x and y within limits (eq. 30), in the
                                 frame of the feet's mean yaw when ``foot_yaw`` is given
``capture``          2 or 0       DCM at step N within the ZMP box around its target
===================  ===========  =====================================================

The ``capture`` rows (only with ``capture_omega``) bound the divergent component of motion
:math:`\xi_N = p_N + v_N / \omega` of the last preview step: ``min <= xi_N - target <= max``
with the ZMP bounds, where the target is the support centre at step N or a given point (the DCM
of the plan's tail). They make the horizon's end recoverable, which the paper's formulation
lacks and tight bounds need.

The ZMP rows use the bilinear structure of eq. 3 rather than dense n-by-n matrices. With the
affine forms :math:`a_j = x_j - x^{sup}_j`, :math:`b_j = \ddot z_j + g`,
:math:`c_j = z_j - z^{sup}_j`, :math:`d_j = \ddot x_j`, eq. 3 reads

.. math::
    w_j = a_j b_j - c_j d_j, \qquad x_{min} b_j \le w_j \le x_{max} b_j ,

and :math:`\nabla w_j = b_j \nabla a_j + a_j \nabla b_j - d_j \nabla c_j - c_j \nabla d_j`, each
gradient of an affine form being one row of a prediction matrix or of the support-centre map.
Divided by :math:`b_j > 0` this is exactly eq. 1 with eq. 2.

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
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.footsteps.support import Support
from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc import kernels as _kernels
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.factor import GoalFactor
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.layout import DecisionLayout
from vhwalkgen.terrain.base import Terrain, trusted_closed_form

__all__ = ["HorizonConstraints", "RowBlock", "CONSTRAINT_FAMILIES"]

Array = NDArray[np.float64]

#: Names of the row blocks, in row order. ``max_violation`` reports each in its own unit:
#: metres for all but ``contact`` [m/s^2]; ``zmp`` is the ZMP excursion from its box [m].
CONSTRAINT_FAMILIES = (
    "committed",
    "no_slide",
    "terrain",
    "pinned",
    "constant_height",
    "zmp",
    "contact",
    "com_height",
    "foot_distance",
    "capture",
)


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

    The nonlinear rows are evaluated, linearised and checked by the compiled loops of
    :mod:`vhwalkgen.mpc.kernels`.

    Attributes:
        A: ``(m, n)`` constraint matrix; ``lower``, ``upper`` ``(m,)`` its bounds, ``equality``
            ``(m,)`` the rows with ``lower == upper``.
        M: ``(m, n)`` ``A R^{-1}``, the rows in the goal's factored coordinates ``y = R chi``, or
            ``None`` without a factor. Valid after :meth:`set_tick` and :meth:`linearize`, like ``A``.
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
    ) -> None:
        self.layout, self.prediction, self.bounds, self.terrain = layout, prediction, bounds, terrain
        self.gravity = gravity
        N, M = layout.steps, layout.phases
        K = 0 if samples is None else samples.pos_u.shape[0]
        self.extra_samples = K

        # ZMP sample rows: the N grid steps, then the K extra times.
        def stack(name: str) -> Array:
            return np.vstack([getattr(prediction, name)] + ([getattr(samples, name)] if K else []))

        self._zp = {name: stack(name) for name in ("pos_s", "acc_s", "pos_u", "acc_u")}
        S = N + K
        sizes = {
            "committed": 4,
            "no_slide": 4 * (M - 1),
            "terrain": 2 * M,
            "pinned": 4 * M,
            "constant_height": N if constant_height else 0,
            "zmp": 4 * S,
            "contact": N,
            "com_height": 0 if bounds.com_height is None else N,
            "foot_distance": 2 * M,
            "capture": 0 if capture_omega is None else 2,
        }
        self.capture_omega = capture_omega
        self.blocks: dict[str, RowBlock] = {}
        start = 0
        for name in CONSTRAINT_FAMILIES:
            self.blocks[name] = RowBlock(start, start + sizes[name])
            start += sizes[name]
        m, n = start, layout.size
        self._slices = {name: block.rows for name, block in self.blocks.items()}
        # A, and M = A R^{-1} with a factor, in one buffer: the ZMP Jacobian is written into both at once.
        self._AM = np.zeros((1 if factor is None else 2, m, n))
        self.A = self._AM[0]
        self.lower = np.full(m, -np.inf)
        self.upper = np.full(m, np.inf)
        self.equality = np.zeros(m, dtype=bool)
        self.tick_count = 0
        self._write_linear_structure()
        # Foot coordinates in the order of the foot block of chi: axis, side, phase.
        sides, phases = np.meshgrid(np.arange(2), np.arange(M), indexing="ij")
        self._foot_xyz = np.stack(
            [layout.foot(a, sides.ravel(), phases.ravel()) for a in range(3)]
        )  # (3, 2M)
        self._zmp_rows = np.arange(*self.blocks["zmp"]).reshape(2, 2, S)  # axis, (upper, lower), sample
        self._chi = np.zeros(n)
        # Fixed views and indices of the hot path (nothing below depends on the tick).
        #: The rows that map jerk axis e to the samples' position and acceleration, (A or M, e, S, N):
        #: the prediction rows for A (extended by the factored ones for M in _setup_factored).
        self._zmp_pos_u = np.broadcast_to(self._zp["pos_u"], (1, 3, S, N))
        self._zmp_acc_u = np.broadcast_to(self._zp["acc_u"], (1, 3, S, N))
        self._zmp_low = np.array([bounds.zmp_x[0], bounds.zmp_y[0]])
        self._zmp_high = np.array([bounds.zmp_x[1], bounds.zmp_y[1]])
        #: Column of coordinate a of foot side in phase 0 (add the phase index for later phases).
        self._foot_base = np.array([[layout.foot(a, side, 0) for side in range(2)] for a in range(3)])
        # Rows linear in chi: the same in A for a whole tick, kept apart for the violation checks.
        linear = [self.blocks[name] for name in _LINEAR_BLOCKS]
        self._linear_rows = np.concatenate([np.arange(b.start, b.stop) for b in linear])
        starts, offset = {}, 0
        for name, b in zip(_LINEAR_BLOCKS, linear, strict=True):
            starts[name] = (offset, offset + b.stop - b.start)
            offset += b.stop - b.start
        #: The linear rows whose entries follow the tick (_TICK_BLOCKS): rows of A, and of A_lin.
        first = _TICK_BLOCKS[0]
        self._tick_rows = slice(self.blocks[first].start, m)
        self._tick_lin_rows = slice(starts[first][0], len(self._linear_rows))
        assert np.array_equal(self._linear_rows[self._tick_lin_rows], np.arange(m)[self._tick_rows])
        #: The linear rows of A (their tick rows refreshed by set_tick), and their bounds.
        self._A_lin = self.A[self._linear_rows]
        self._lower_lin, self._upper_lin = self.lower[self._linear_rows], self.upper[self._linear_rows]
        # The linear families that have rows, and where each starts in the linear rows.
        self._linear_present = [name for name in _LINEAR_BLOCKS if starts[name][1] > starts[name][0]]
        self._linear_starts = np.array([starts[name][0] for name in self._linear_present], dtype=np.int64)
        # Flat indices into A of the foot entries of the ZMP rows (axis, bound, entry, sample) in
        # phase 0; add the sample's phase. Entries: x of left, right; y of left, right; z of left,
        # right (a box turned by a yaw involves both horizontal coordinates).
        base = self._foot_base
        entry_columns = np.array(
            [[base[0, 0], base[0, 1], base[1, 0], base[1, 1], base[2, 0], base[2, 1]]] * 2
        )
        self._zmp_flat_base = self._zmp_rows[:, :, None, :] * n + entry_columns[:, None, :, None]
        # The tick's per-sample data, in one buffer (the kernels' ``tick`` layout): zero-jerk
        # position and acceleration, the feet's weights in the support centre, the box rotation.
        self._zmp_tick = np.zeros((12, S))
        self._free_state = self._zmp_tick[0:6].reshape(2, 3, S)  # position, acceleration; axis; sample
        assert np.shares_memory(self._free_state, self._zmp_tick)
        self._free_position, self._free_acceleration = self._free_state
        #: (2, 3, S): the state's weights in the samples' position and acceleration (state @ rows).
        self._free_rows = np.stack([self._zp["pos_s"].T, self._zp["acc_s"].T])
        self._w_left, self._w_right = self._zmp_tick[6], self._zmp_tick[7]
        #: Rotation of each ZMP sample's box: rho[box axis, world axis, sample] (identity: no yaw).
        self._rho = self._zmp_tick[8:12].reshape(2, 2, S)
        assert np.shares_memory(self._rho, self._zmp_tick)
        self._rho_identity = np.broadcast_to(np.eye(2)[:, :, None], (2, 2, S)).copy()
        self._rho[:] = self._rho_identity
        self._rho_turned = False
        #: Column in chi of each foot coordinate at each sample (left x, y, z; right x, y, z), (6, S).
        self._zmp_cols = np.zeros((6, S), dtype=np.int64)
        self._col_left, self._col_right = self._zmp_cols[0:3], self._zmp_cols[3:6]
        self._zmp_foot_flat = np.zeros(0, dtype=np.int64)  # this tick's (filled by set_tick)
        rows = self.blocks["com_height"]
        self._com_height_flat_base = np.arange(rows.start, rows.stop)[None, :] * n + base[2][:, None]
        self._com_height_flat = np.zeros(0, dtype=np.int64)
        self._phase_key = b""  # the phase of each ZMP sample at the last set_tick, as bytes
        self._no_slide_support: tuple[Support, ...] | None = None  # and its support sequence
        #: No-slide bounds (lower, upper) per support sequence seen.
        self._no_slide_bounds: dict[tuple[Support, ...], tuple[Array, Array]] = {}
        self._pinned: Array | None = None  # and its pins (the pinned rows start switched off)
        self.factor = factor
        self.M: Array | None = None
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
        # follow the tick (_TICK_BLOCKS), the foot block of R^{-1} being diagonal.
        self.M[self._linear_rows] = factor.transform_rows(self._A_lin)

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
            [self.gravity, *self._zmp_low, *self._zmp_high, self.bounds.min_zdd_plus_g, top], dtype=float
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
        #: (family, index into the residuals) of the linear families that violations() reports.
        present = self._linear_present
        self._reported = [(name, i) for i, name in enumerate(present) if name in _LINEAR_REPORTED]
        #: The residuals whose maximum is the worst reported violation (terrain, ZMP, contact after them).
        F = len(present)
        self._worst_index = np.array([i for _, i in self._reported] + [F, F + 1, F + 2, F + 3], dtype=np.intp)
        self._residual_valid = False

    def _write_linear_structure(self) -> None:
        L, P, A = self.layout, self.prediction, self.A
        N, M = L.steps, L.phases
        r = self.blocks["committed"].start
        for side in range(2):
            for axis in range(2):
                A[r, L.foot(axis, side, 0)] = 1.0
                r += 1
        r = self.blocks["no_slide"].start
        for k in range(M - 1):
            for side in range(2):
                for axis in range(2):
                    A[r, L.foot(axis, side, k + 1)] = 1.0
                    A[r, L.foot(axis, side, k)] = -1.0
                    r += 1
        r = self.blocks["pinned"].start
        for k in range(M):
            for side in range(2):
                for axis in range(2):
                    A[r, L.foot(axis, side, k)] = 1.0
                    r += 1
        for t, row in enumerate(range(*self.blocks["terrain"])):
            A[row, L.foot(2, t // M, t % M)] = 1.0
        rows = self.blocks["com_height"].rows
        if rows.stop > rows.start:
            A[rows, L.jerk(2)] = P.pos_u
        rows = self.blocks["constant_height"].rows
        A[rows, L.jerk(2)] = np.eye(N)[: rows.stop - rows.start]
        self.lower[rows] = self.upper[rows] = 0.0
        A[self.blocks["contact"].rows, L.jerk(2)] = P.acc_u
        if self.capture_omega is not None:  # the DCM at step N: jerk part here, feet per tick
            dcm = P.pos_u[-1] + P.vel_u[-1] / self.capture_omega
            for axis in range(2):
                A[self.blocks["capture"].start + axis, L.jerk(axis)] = dcm
        block = self.blocks["foot_distance"]
        for axis in range(2):
            axis_rows = slice(block.start + axis * M, block.start + (axis + 1) * M)
            self.lower[axis_rows], self.upper[axis_rows] = self.bounds.foot_distance[axis]
        self._foot_distance_frame = np.full(M, np.nan)  # the frames the rows are written in [rad]
        self._no_turn = np.zeros(M)
        self._write_foot_distance(np.zeros(M))

    def _write_foot_distance(self, frame_yaw: Array) -> None:
        """Foot-distance rows (row axis, phase) in the frames turned by ``frame_yaw`` ``(M,)`` [rad].

        Row e of phase k bounds ``R(frame_yaw[k])^T (left - right)`` along axis e: linear in the
        feet, with coefficients (cos, sin) for e = x and (-sin, cos) for e = y. Nothing is written
        when the frames are those already in place (within a phase they do not change).
        """
        if (frame_yaw == self._foot_distance_frame).all():
            return
        self._foot_distance_frame = np.array(frame_yaw, dtype=float)
        L, A = self.layout, self.A
        M = L.phases
        cos, sin = np.cos(frame_yaw), np.sin(frame_yaw)
        start = self.blocks["foot_distance"].start
        coefficients = ((cos, sin), (-sin, cos))  # [box axis][world axis]
        phases = np.arange(M)
        for axis in range(2):
            rows = start + axis * M + phases
            for world in range(2):
                value = coefficients[axis][world]
                A[rows, L.foot(world, 0, phases)] = value
                A[rows, L.foot(world, 1, phases)] = -value

    def set_tick(self, horizon: HorizonInput) -> None:
        """Write the rows and bounds that depend on this tick's support sequence and state."""
        L, slices = self.layout, self._slices
        N = L.steps
        self.tick_count += 1
        self._state = horizon.com_state
        # The ZMP samples' position and acceleration with zero jerk (fixed for the tick), (2, 3, S).
        np.matmul(self._state, self._free_rows, out=self._free_state)
        # Committed feet (eq. 28): left x, left y, right x, right y.
        rows = slices["committed"]
        self.lower[rows] = self.upper[rows] = horizon.feet_committed.ravel()
        # No sliding (eq. 25-27): active for the feet in contact during phase k (rows: phase, side, axis).
        # Their bounds are rewritten only when the support sequence changes (it stays for many ticks).
        rows = slices["no_slide"]
        if horizon.support != self._no_slide_support:
            bounds = self._no_slide_bounds.get(horizon.support)
            if bounds is None:  # (a walk cycles through a few support sequences)
                contact = np.array([s.contact for s in horizon.support[: L.phases - 1]], dtype=bool)
                held = np.repeat(contact.ravel(), 2)
                bounds = np.where(held, 0.0, -np.inf), np.where(held, 0.0, np.inf)
                if len(self._no_slide_bounds) < _CACHED_SUPPORTS:
                    self._no_slide_bounds[horizon.support] = bounds
            self.lower[rows], self.upper[rows] = bounds
            self._no_slide_support = horizon.support
        # Pinned feet: equality where a value is given, the row switched off elsewhere (as they are
        # already when the last tick had no pins either).
        rows = slices["pinned"]
        if horizon.feet_pinned is None:
            if self._pinned is not None:
                self.lower[rows], self.upper[rows] = -np.inf, np.inf
        else:
            pins = horizon.feet_pinned.ravel()
            given = np.isfinite(pins)
            self.lower[rows] = np.where(given, pins, -np.inf)
            self.upper[rows] = np.where(given, pins, np.inf)
        self._pinned = horizon.feet_pinned
        # Unilateral contact: P_as z0 + P_au u_z + g >= margin (the grid steps are the first N samples).
        rows = slices["contact"]
        free_acc = self.gravity + self._free_acceleration[2, :N]
        self.lower[rows] = self.bounds.min_zdd_plus_g - free_acc
        if self.bounds.max_zdd_plus_g is not None:
            self.upper[rows] = self.bounds.max_zdd_plus_g - free_acc
        # Support centre at each ZMP sample (eq. 19-21): weights and foot columns.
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
        if horizon.zmp_yaw is None:
            if self._rho_turned:
                self._rho[:] = self._rho_identity
                self._rho_turned = False
        else:
            cos, sin = np.cos(horizon.zmp_yaw), np.sin(horizon.zmp_yaw)
            rho = self._rho  # world offset -> box frame
            rho[0, 0], rho[0, 1], rho[1, 0], rho[1, 1] = cos, sin, -sin, cos
            self._rho_turned = True
        phases_moved = phase_of.tobytes() != self._phase_key  # (the same phases for several ticks)
        if phases_moved:
            self._phase_key = phase_of.tobytes()
            np.add(self._foot_base[:, 0, None], phase_of, out=self._col_left)  # (3, S): columns
            np.add(self._foot_base[:, 1, None], phase_of, out=self._col_right)
            # The foot entries of the ZMP rows: clear last tick's, index this tick's.
            np.put(self.A, self._zmp_foot_flat, 0.0)
            self._zmp_foot_flat = (self._zmp_flat_base + phase_of).ravel()
        if self.bounds.com_height is not None:
            self._set_com_height(horizon, weights[:N], phases_moved)
        if self.capture_omega is not None:
            self._set_capture(horizon, weights[L.steps - 1])
        if horizon.foot_yaw is not None:
            self._write_foot_distance(mean_yaw(horizon.foot_yaw[:, 0], horizon.foot_yaw[:, 1]))
        else:
            self._write_foot_distance(self._no_turn)
        self.support: tuple[Support, ...] = horizon.support
        self.preview_phase = horizon.preview_phase
        np.equal(self.lower, self.upper, out=self.equality)
        self.equality[slices["terrain"]] = True
        # The linear rows do not change until the next tick: their copy for the violation checks.
        self._A_lin[self._tick_lin_rows] = self.A[self._tick_rows]
        self._lower_lin = self.lower[self._linear_rows]
        self._upper_lin = self.upper[self._linear_rows]
        self._residual_valid = False

    def _set_com_height(self, horizon: HorizonInput, weights: Array, phases_moved: bool) -> None:
        assert self.bounds.com_height is not None
        rows = self._slices["com_height"]
        # z jerk columns: P_pu, written once (_write_linear_structure); foot z columns: -weights.
        if phases_moved:
            np.put(self.A, self._com_height_flat, 0.0)
            self._com_height_flat = (self._com_height_flat_base + horizon.preview_phase).ravel()
        np.put(self.A, self._com_height_flat, -weights.T)
        free = self._free_position[2, : self.layout.steps]  # the grid steps: the first N samples
        low, high = self.bounds.com_height
        self.lower[rows], self.upper[rows] = low - free, high - free

    def _set_capture(self, horizon: HorizonInput, weights_n: Array) -> None:
        L, P, omega = self.layout, self.prediction, self.capture_omega
        assert omega is not None
        start = self.blocks["capture"].start
        self.A[start : start + 2, L.foot_offset :] = 0.0
        phase = int(horizon.preview_phase[-1])
        for axis in range(2):
            row = start + axis  # its jerk columns are structure (_write_linear_structure)
            free = (P.pos_s[-1] + P.vel_s[-1] / omega) @ horizon.com_state[axis]
            low, high = self.bounds.zmp[axis]
            if horizon.capture_point is None:
                self.A[row, L.foot(axis, 0, phase)] = -weights_n[0]
                self.A[row, L.foot(axis, 1, phase)] = -weights_n[1]
                target = 0.0
            else:
                target = float(horizon.capture_point[axis])
            self.lower[row], self.upper[row] = low + target - free, high + target - free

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

    def _set_terrain(self, fx: Array, fy: Array) -> None:
        """The terrain's height [m] and gradient [m/m] under the footholds ``fx``, ``fy`` ``(2 M,)`` [m].

        Both in one call at each evaluation: :meth:`linearize` uses the gradient at the same iterate.
        """
        height, hx, hy = self.terrain.height_and_gradient(fx, fy)
        self._height = np.ascontiguousarray(height, dtype=float)
        self._slope = (np.ascontiguousarray(hx, dtype=float), np.ascontiguousarray(hy, dtype=float))

    def nonlinear_values(self, chi: Array) -> Array:
        """The nonlinear rows' functions at ``chi``, leaving the evaluated iterate alone.

        ZMP rows first (``g <= 0``, in the block's row order: axis, upper/lower, sample), then the
        terrain rows (``g = z - height(x, y) = 0``). For finite differences and other solvers.
        """
        Z = self._zp
        N = self.layout.steps
        jerks = chi[: 3 * N].reshape(3, N)
        position = self._free_position + jerks @ Z["pos_u"].T
        acceleration = self._free_acceleration + jerks @ Z["acc_u"].T
        centre = self._w_left * chi[self._col_left] + self._w_right * chi[self._col_right]
        b = acceleration[2] + self.gravity
        w = (position[:2] - centre[:2]) * b - (position[2] - centre[2]) * acceleration[:2]
        w = self._rho[:, 0] * w[0] + self._rho[:, 1] * w[1]  # in the box frame
        zmp = np.stack([w - self._zmp_high[:, None] * b, self._zmp_low[:, None] * b - w], axis=1)
        fx, fy, fz = chi[self._foot_xyz]
        return np.concatenate([zmp.ravel(), fz - self.terrain.height(fx, fy)])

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
            self._zmp_tick,
            self._zmp_cols,
            self._rows,
            self._const,
            self._starts,
            self._foot_values,
            hx,
            hy,
            self._height,
            self._foot_inverse,
        )

    # ------------------------------------------------------------------------------ violations
    def zmp_excursion(self) -> Array:
        """``(2, N + K)`` distance [m] by which the ZMP leaves its box at each sample (0 inside)."""
        b = np.maximum(self._b, 1e-12)
        offset = self.moment_box / b  # ZMP minus support centre (eq. 2), in the box frame
        return np.maximum(np.maximum(offset - self._zmp_high[:, None], self._zmp_low[:, None] - offset), 0.0)

    def sample_excursion(self) -> float:
        """Worst ZMP excursion [m] at the extra sample times only (0 when there are none)."""
        if not self.extra_samples:
            return 0.0
        return float(self.zmp_excursion()[:, self.layout.steps :].max())

    def violations(self) -> dict[str, float]:
        """Worst violation of each family at the evaluated iterate (units in ``CONSTRAINT_FAMILIES``)."""
        out = dict.fromkeys(_LINEAR_REPORTED, 0.0)
        r = self._residuals().tolist()
        F = len(self._linear_present)
        for name, index in self._reported:
            if r[index] > 0.0:
                out[name] = r[index]
        out["terrain"], out["zmp"] = r[F], r[F + 1]
        out["contact"] = max(0.0, r[F + 2], r[F + 3])
        return out

    def worst_violation(self) -> float:
        """The largest of :meth:`violations`' values (0 when all hold; NaN propagates), without the dict."""
        worst = float(self._residuals()[self._worst_index].max())
        return worst if worst > 0.0 or worst != worst else 0.0

    def l1_residual(self) -> float:
        """Sum of all constraint violations at the evaluated iterate, in the rows' own units.

        This is the infeasibility term of the SQP's l1 merit function (computed once per evaluation).
        """
        return float(self._residuals()[-1])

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
                self._residual,
            )
            self._residual_valid = True
        return self._residual


#: Support sequences whose no-slide bounds a constraint set keeps (a walk uses a handful).
_CACHED_SUPPORTS = 64

#: Inequality families that elastic mode may relax (``SQPSettings.soft_constraints``).
SOFT_FAMILIES = ("zmp", "contact", "com_height", "foot_distance", "capture")

#: Linear families that :meth:`HorizonConstraints.violations` reports from the linear rows, in order.
_LINEAR_REPORTED = (
    "committed",
    "no_slide",
    "pinned",
    "constant_height",
    "com_height",
    "foot_distance",
    "capture",
)

#: Blocks whose rows are linear in chi (their rows in A never change within a tick).
_LINEAR_BLOCKS = (
    "committed",
    "no_slide",
    "pinned",
    "constant_height",
    "contact",
    "com_height",
    "foot_distance",
    "capture",
)

#: The linear blocks whose entries in A follow the tick (foot columns: the support centre's weights,
#: the feet's frames, the capture target's phase); the others' entries are structure. They are the
#: last rows of A, in this order.
_TICK_BLOCKS = ("com_height", "foot_distance", "capture")
