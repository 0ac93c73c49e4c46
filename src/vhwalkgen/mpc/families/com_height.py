"""COM height above the support centre within limits (a leg's length; not in the paper)."""

from __future__ import annotations

import numpy as np

from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc.families.base import RowFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["ComHeight"]


class ComHeight(RowFamily):
    """N rows (or none): ``low <= z_j - z_sup_j <= high`` at the grid steps j = 1..N.

    ``z_j = P_ps z0 + P_pu u_z`` and ``z_sup_j`` is the support centre's height, the feet's z
    in the step's phase weighted by the centre weights: the foot columns follow the tick.
    """

    name = "com_height"
    follows_tick = True
    soft = True

    def __init__(
        self, layout: DecisionLayout, prediction: PredictionMatrices, band: tuple[float, float] | None
    ) -> None:
        super().__init__(layout)
        self.size = 0 if band is None else layout.steps
        self.prediction, self.band = prediction, band
        self._flat = np.zeros(0, dtype=np.int64)  # this tick's foot z entries (flat, in the rows)

    def write_structure(self, rows: Rows) -> None:
        rows.A[:, self.layout.jerk(2)] = self.prediction.pos_u
        n = rows.A.shape[1]
        left, right = (self.layout.foot(2, side, 0) for side in range(2))
        self._flat_base = np.arange(self.size)[None, :] * n + np.array([left, right])[:, None]

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        assert self.band is not None
        N = self.layout.steps
        if tick.phases_moved:
            np.put(rows.A, self._flat, 0.0)
            self._flat = (self._flat_base + tick.horizon.preview_phase).ravel()
        np.put(rows.A, self._flat, -tick.weights[:N].T)
        free = tick.free_position[2, :N]
        low, high = self.band
        rows.lower[:], rows.upper[:] = low - free, high - free
