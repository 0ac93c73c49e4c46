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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.families.base import Array, RowFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["Zmp"]


class Zmp(RowFamily):
    """4 S rows (box axis, upper/lower, sample): x upper, x lower, y upper, y lower.

    Args:
        layout: Decision layout.
        bounds: The ZMP box.
        samples: S, the grid steps and the extra sample times.
        rho: ``(2, 2, S)`` view into the kernels' per-sample data where the box rotation
            ``rho[box axis, world axis, sample]`` is written (the identity without yaw).
    """

    name = "zmp"
    linear = False
    soft = True
    reported = False

    def __init__(self, layout: DecisionLayout, bounds: Bounds, samples: int, rho: Array) -> None:
        super().__init__(layout)
        self.size = 4 * samples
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
        L, n, S = self.layout, rows.A.shape[1], self.size // 4
        local = np.arange(self.size).reshape(2, 2, S)
        entries = np.array([L.foot(axis, side, 0) for axis in range(3) for side in range(2)])
        self._flat_base = local[:, :, None, :] * n + entries[None, None, :, None]

    def set_tick(self, rows: Rows, tick: Tick) -> None:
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

    @property
    def foot_entries(self) -> NDArray[np.int64]:
        """Flat indices (in the family's rows) of this tick's foot entries, axis, bound, entry, sample."""
        return self._flat
