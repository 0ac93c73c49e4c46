r"""The ZMP box (eq. 3-4, 19-24) at the N grid steps and K extra sample times: the nonlinear rows.

With the affine forms :math:`a_j = x_j - x^{sup}_j`, :math:`b_j = \ddot z_j + g`,
:math:`c_j = z_j - z^{sup}_j`, :math:`d_j = \ddot x_j`, eq. 3 reads

.. math::
    w_j = a_j b_j - c_j d_j, \qquad x_{min} b_j \le w_j \le x_{max} b_j ,

and :math:`\nabla w_j = b_j \nabla a_j + a_j \nabla b_j - d_j \nabla c_j - c_j \nabla d_j`, each
gradient of an affine form being one row of a prediction matrix or of the support-centre map.
Divided by :math:`b_j > 0` this is exactly eq. 1 with eq. 2. With a turned box (foot yaw), the
world offsets are first turned into the box's frame by ``rho``. The rows' values and Jacobian
are the compiled loops of :mod:`vhwalkgen.mpc.kernels` (``evaluate``, ``linearize``); this family
keeps the per-tick structure they read: the box's rotation at each sample and which foot
columns its rows touch.

**The soles' hull** (``Bounds.double_support`` ``"hull"`` or ``"hull-preview"``):
:data:`~vhwalkgen.mpc.hull.HULL_ROWS` rows per sample instead of 4, each with its own normal
``n``, centre weights ``w_L``, ``w_R`` and bound ``h`` (:mod:`vhwalkgen.mpc.hull`: the stance
sole in single support, the convex hull of both soles in the current double support, and with
``"hull"`` the box around the sample's support centre in the preview's later double supports,
written as rows of the same form):

.. math::
    n^T (a_r b - c_r d) \le h\, b, \qquad a_r = x - (w_L f_L + w_R f_R),\;
    c_r = z - (w_L f_L + w_R f_R)_z ,

which divided by ``b`` is ``n^T (zmp - centre_r) <= h``. The rows' normals, weights and bounds are
fixed per tick from each phase's feet (:meth:`Zmp.region_feet`); the kernels ``hull_evaluate``
and ``hull_linearize`` evaluate and linearise them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.footsteps.support import Support
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.families.base import Array, RowFamily, Rows, Tick
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.hull import HULL_ROWS, RegionCache
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["Zmp"]


class Zmp(RowFamily):
    """4 S rows (box axis, upper/lower, sample): x upper, x lower, y upper, y lower.

    With the hull (``bounds.hull``), ``HULL_ROWS`` S rows instead (region row, sample).

    Args:
        layout: Decision layout.
        bounds: The ZMP box (and ``double_support``: the box or the soles' hull).
        samples: S, the grid steps and the extra sample times.
        rho: ``(2, 2, S)`` view into the kernels' per-sample data where the box rotation
            ``rho[box axis, world axis, sample]`` is written (the identity without yaw).

    Attributes:
        hull: Whether the rows are the soles' hull.
        region: ``(6, HULL_ROWS, S)`` with the hull, this tick's rows at each sample: normal x,
            normal y [1], left and right weight [1], bound h [m], on (1) or off (0)
            (:func:`vhwalkgen.mpc.hull.support_rows`); ``(6, HULL_ROWS, 0)`` without. A view of
            ``table``, the same numbers ``(S, 6, HULL_ROWS)`` as the kernels read them.
    """

    name = "zmp"
    linear = False
    soft = True
    reported = False

    def __init__(self, layout: DecisionLayout, bounds: Bounds, samples: int, rho: Array) -> None:
        super().__init__(layout)
        self.hull, self.preview = bounds.hull, bounds.hull_preview
        self.rows_per_sample = HULL_ROWS if self.hull else 4
        self.size = self.rows_per_sample * samples
        self.box = (bounds.zmp_x, bounds.zmp_y)
        self.table = np.zeros((samples if self.hull else 0, 6, HULL_ROWS))
        self.region = self.table.transpose(1, 2, 0)
        self._cache = RegionCache(self.box)
        (x0, x1), (y0, y1) = self.box
        self._extents = np.array([x1, -x0, y1, -y0])  # [m] the box rows' bounds (+x, -x, +y, -y)
        self._table_key = b""
        self._later = np.zeros(0, dtype=np.int64)  # the samples of the preview's later double supports
        self._box_normals = np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0]])  # (x, y; row), unturned
        self.low = np.array([bounds.zmp_x[0], bounds.zmp_y[0]])
        self.high = np.array([bounds.zmp_x[1], bounds.zmp_y[1]])
        self.rho = rho
        self._identity = np.broadcast_to(np.eye(2)[:, :, None], rho.shape).copy()
        rho[:] = self._identity
        self._turned = False
        self._flat = np.zeros(0, dtype=np.int64)  # this tick's foot entries (flat, in the rows)

    def write_structure(self, rows: Rows) -> None:
        # Flat indices of the foot entries (axis, bound, entry, sample) in phase 0; add the
        # sample's phase. Entries: x of left, right; y of left, right; z of left, right (a box
        # turned by a yaw involves both horizontal coordinates).
        # With the hull: (region row, entry, sample).
        L, n, S = self.layout, rows.A.shape[1], self.size // self.rows_per_sample
        entries = np.array([L.foot(axis, side, 0) for axis in range(3) for side in range(2)])
        if self.hull:
            hull = np.arange(self.size).reshape(HULL_ROWS, S)
            self._flat_base: NDArray[np.int64] = hull[:, None, :] * n + entries[None, :, None]
        else:
            box = np.arange(self.size).reshape(2, 2, S)
            self._flat_base = box[:, :, None, :] * n + entries[None, None, :, None]

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        if self.hull:
            self._set_region(tick)
        yaw = tick.horizon.zmp_yaw
        if yaw is None:
            if self._turned:
                self.rho[:] = self._identity
                self._turned = False
        else:
            cos, sin = np.cos(yaw), np.sin(yaw)
            rho = self.rho  # world offset -> box frame
            rho[0, 0], rho[0, 1], rho[1, 0], rho[1, 1] = cos, sin, -sin, cos
            self._turned = True
        if tick.phases_moved:  # the foot entries: clear last tick's (the kernel writes this tick's)
            np.put(rows.A, self._flat, 0.0)
            self._flat = (self._flat_base + tick.phase_of).ravel()

    @staticmethod
    def region_feet(horizon: HorizonInput) -> tuple[Array, Array]:
        """``(M, 2, 2)`` x, y [m] and ``(M, 2)`` yaw [rad] of the feet that place each phase's region.

        Phase 0's feet are the committed ones; a foot in contact in phase k - 1 keeps its place
        in phase k (no-slide); any other foot is at ``region_feet`` (the controller's previous
        plan), else at its reference (``foot_reference``), or at its pin (``feet_pinned``) where
        it has one. Yaws are ``foot_yaw`` (zero without).
        """
        M = horizon.phases
        given = horizon.foot_reference[:, :, :2] if horizon.region_feet is None else horizon.region_feet
        feet = np.array(given, dtype=float)
        pins = horizon.feet_pinned
        if pins is not None:
            feet = np.where(np.isnan(pins), feet, pins)
        feet[0] = horizon.feet_committed
        for k in range(1, M):
            for side, held in enumerate(horizon.support[k - 1].contact):
                if held:
                    feet[k, side] = feet[k - 1, side]
        yaw = np.zeros((M, 2)) if horizon.foot_yaw is None else np.asarray(horizon.foot_yaw, dtype=float)
        return feet, yaw

    def _set_region(self, tick: Tick) -> None:
        """This tick's region rows at every sample (each phase's computed once, and cached)."""
        horizon = tick.horizon
        table = self.table
        # What the rows depend on (the same for most consecutive ticks: then the table stands).
        given = horizon.foot_reference if horizon.region_feet is None else horizon.region_feet
        key = b"".join(
            [
                tick.phase_of.tobytes(),
                "".join(support.value[0] for support in horizon.support).encode(),
                given.tobytes(),
                horizon.feet_committed.tobytes(),
                b"" if horizon.feet_pinned is None else horizon.feet_pinned.tobytes(),
                b"" if horizon.foot_yaw is None else horizon.foot_yaw.tobytes(),
            ]
        )
        fresh = key != self._table_key
        if fresh:
            feet, yaw = self.region_feet(horizon)
            rows = self._cache.rows
            per_phase = np.stack(
                [rows(support, feet[k], yaw[k]) for k, support in enumerate(horizon.support)]
            )
            np.take(per_phase, tick.phase_of, axis=0, out=table)
            self._table_key = key
            double = np.array([support is Support.DOUBLE for support in horizon.support])
            self._later = np.flatnonzero((tick.phase_of > 0) & double[tick.phase_of])
        later = self._later
        if self.preview or not later.size:
            return
        # The preview's later double supports: the box around the moving centre, turned by zmp_yaw
        # (the rows' normals and bounds written when the key changed; the centre every tick).
        if fresh or horizon.zmp_yaw is not None:
            box = np.zeros((later.size, 6, HULL_ROWS))
            if horizon.zmp_yaw is None:
                box[:, 0, :4] = self._box_normals[0]
                box[:, 1, :4] = self._box_normals[1]
            else:
                c, s = np.cos(horizon.zmp_yaw[later])[:, None], np.sin(horizon.zmp_yaw[later])[:, None]
                box[:, 0, :4] = c * self._box_normals[0] - s * self._box_normals[1]
                box[:, 1, :4] = s * self._box_normals[0] + c * self._box_normals[1]
            box[:, 4, :4] = self._extents
            box[:, 5, :4] = 1.0
            table[later] = box
        table[later, 2:4, :4] = tick.weights[later][:, :, None]

    @property
    def foot_entries(self) -> NDArray[np.int64]:
        """Flat indices (in the family's rows) of this tick's foot entries.

        Box axis, bound, entry, sample; with the hull, region row, entry, sample.
        """
        return self._flat
