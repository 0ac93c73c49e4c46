"""Pinned feet: x, y of chosen feet in chosen phases held where the caller says (others off)."""

from __future__ import annotations

import numpy as np

from vhwalkgen.mpc.families.base import Array, RowFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["Pinned"]


class Pinned(RowFamily):
    """4 M rows (phase, side, axis): equality where ``HorizonInput.feet_pinned`` gives a value."""

    name = "pinned"

    def __init__(self, layout: DecisionLayout) -> None:
        super().__init__(layout)
        self.size = 4 * layout.phases
        self._pins: Array | None = None  # the last tick's (the rows start switched off)

    def write_structure(self, rows: Rows) -> None:
        L, r = self.layout, 0
        for k in range(L.phases):
            for side in range(2):
                for axis in range(2):
                    rows.A[r, L.foot(axis, side, k)] = 1.0
                    r += 1

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        pinned = tick.horizon.feet_pinned
        if pinned is None:
            if self._pins is not None:
                rows.lower[:], rows.upper[:] = -np.inf, np.inf
        else:
            pins = pinned.ravel()
            given = np.isfinite(pins)
            rows.lower[:] = np.where(given, pins, -np.inf)
            rows.upper[:] = np.where(given, pins, np.inf)
        self._pins = pinned
