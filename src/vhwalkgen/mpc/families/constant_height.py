"""Constant height: the z jerk held at zero (the linear-MPC special case)."""

from __future__ import annotations

from vhwalkgen.mpc.families.base import RowFamily, Rows
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["ConstantHeight"]


class ConstantHeight(RowFamily):
    """N rows ``u_z[j] = 0`` (or none)."""

    name = "constant_height"

    def __init__(self, layout: DecisionLayout, enabled: bool) -> None:
        super().__init__(layout)
        self.size = layout.steps if enabled else 0

    def write_structure(self, rows: Rows) -> None:
        for j in range(self.size):
            rows.A[j, self.layout.jerk(2).start + j] = 1.0
        rows.lower[:] = rows.upper[:] = 0.0
