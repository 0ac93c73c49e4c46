"""No sliding (eq. 25-27): a foot in contact during phase k keeps its x and y in phase k + 1."""

from __future__ import annotations

import numpy as np

from vhwalkgen.footsteps.support import Support
from vhwalkgen.mpc.families.base import Array, RowFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["NoSlide"]

#: Support sequences whose bounds are kept (a walk cycles through a handful).
_CACHED_SUPPORTS = 64


class NoSlide(RowFamily):
    """4 (M - 1) rows (phase k, side, axis): ``foot[k + 1] - foot[k] = 0`` while the foot is in contact.

    The rows of a foot in the air are switched off (infinite bounds). The bounds change only with
    the support sequence, which stays for many ticks; those of the sequences seen are kept.
    """

    name = "no_slide"

    def __init__(self, layout: DecisionLayout) -> None:
        super().__init__(layout)
        self.size = 4 * (layout.phases - 1)
        self._support: tuple[Support, ...] | None = None
        self._bounds: dict[tuple[Support, ...], tuple[Array, Array]] = {}

    def write_structure(self, rows: Rows) -> None:
        L, r = self.layout, 0
        for k in range(L.phases - 1):
            for side in range(2):
                for axis in range(2):
                    rows.A[r, L.foot(axis, side, k + 1)] = 1.0
                    rows.A[r, L.foot(axis, side, k)] = -1.0
                    r += 1

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        support = tick.horizon.support
        if support == self._support:
            return
        bounds = self._bounds.get(support)
        if bounds is None:
            contact = np.array([s.contact for s in support[: self.layout.phases - 1]], dtype=bool)
            held = np.repeat(contact.ravel(), 2)
            bounds = np.where(held, 0.0, -np.inf), np.where(held, 0.0, np.inf)
            if len(self._bounds) < _CACHED_SUPPORTS:
                self._bounds[support] = bounds
        rows.lower[:], rows.upper[:] = bounds
        self._support = support
