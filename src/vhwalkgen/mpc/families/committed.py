"""Committed feet (eq. 28): x and y of both feet in phase 0 equal where they stand now."""

from __future__ import annotations

from vhwalkgen.mpc.families.base import RowFamily, Rows, Tick

__all__ = ["Committed"]


class Committed(RowFamily):
    """4 rows: left x, left y, right x, right y in phase 0 equal ``HorizonInput.feet_committed``."""

    name = "committed"
    size = 4

    def write_structure(self, rows: Rows) -> None:
        L, r = self.layout, 0
        for side in range(2):
            for axis in range(2):
                rows.A[r, L.foot(axis, side, 0)] = 1.0
                r += 1

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        rows.lower[:] = rows.upper[:] = tick.horizon.feet_committed.ravel()
