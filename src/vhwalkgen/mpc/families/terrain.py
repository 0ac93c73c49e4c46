"""Feet on the terrain (eq. 29): each foot's z equals the terrain's height under its x, y."""

from __future__ import annotations

from vhwalkgen.mpc.families.base import RowFamily, Rows
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["TerrainContact"]


class TerrainContact(RowFamily):
    """2 M rows (side, phase): ``z - height(x, y) = 0``, an equality, linearised at each iterate.

    Its ``z`` entries are structure; the ``x``, ``y`` entries (the slopes) and the bound are written
    by the compiled ``linearize`` loop (:mod:`vhwalkgen.mpc.kernels`).
    """

    name = "terrain"
    linear = False
    reported = False

    def __init__(self, layout: DecisionLayout) -> None:
        super().__init__(layout)
        self.size = 2 * layout.phases

    def write_structure(self, rows: Rows) -> None:
        M = self.layout.phases
        for q in range(self.size):
            rows.A[q, self.layout.foot(2, q // M, q % M)] = 1.0
