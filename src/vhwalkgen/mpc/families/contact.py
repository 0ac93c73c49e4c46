r"""Unilateral contact: :math:`\text{margin} \le \ddot z_j + g \le` an optional maximum, j = 1..N."""

from __future__ import annotations

from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.families.base import RowFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["Contact"]


class Contact(RowFamily):
    """N rows ``P_au u_z`` within ``[margin, maximum] - g - P_as z0`` (the feet push, never pull).

    Its violation is reported in m/s^2, from the evaluated ``z'' + g`` (not from the rows).
    """

    name = "contact"
    soft = True
    reported = False

    def __init__(
        self, layout: DecisionLayout, prediction: PredictionMatrices, bounds: Bounds, gravity: float
    ) -> None:
        super().__init__(layout)
        self.size = layout.steps
        self.prediction, self.bounds, self.gravity = prediction, bounds, gravity

    def write_structure(self, rows: Rows) -> None:
        rows.A[:, self.layout.jerk(2)] = self.prediction.acc_u

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        free = self.gravity + tick.free_acceleration[2, : self.layout.steps]
        rows.lower[:] = self.bounds.min_zdd_plus_g - free
        if self.bounds.max_zdd_plus_g is not None:
            rows.upper[:] = self.bounds.max_zdd_plus_g - free
