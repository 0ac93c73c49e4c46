"""Foot distance (eq. 30): left minus right foot within limits in every phase, in the feet's frame."""

from __future__ import annotations

import numpy as np

from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.families.base import Array, RowFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["FootDistance"]


class FootDistance(RowFamily):
    """2 M rows (axis, phase): ``R(yaw_k)^T (left_k - right_k)`` along x and y within the limits.

    ``yaw_k`` is the mean yaw of the two feet in phase k (``HorizonInput.foot_yaw``; 0 without
    it): coefficients (cos, sin) for the x row and (-sin, cos) for the y row, rewritten only when
    the frames change.
    """

    name = "foot_distance"
    follows_tick = True
    soft = True

    def __init__(self, layout: DecisionLayout, bounds: Bounds) -> None:
        super().__init__(layout)
        self.size = 2 * layout.phases
        self.bounds = bounds
        self._frame = np.full(layout.phases, np.nan)  # the frames the rows are written in [rad]
        self._no_turn = np.zeros(layout.phases)

    def write_structure(self, rows: Rows) -> None:
        M = self.layout.phases
        for axis in range(2):
            rows.lower[axis * M : (axis + 1) * M], rows.upper[axis * M : (axis + 1) * M] = (
                self.bounds.foot_distance[axis]
            )
        self._write(rows, self._no_turn)

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        yaw = tick.horizon.foot_yaw
        self._write(rows, self._no_turn if yaw is None else mean_yaw(yaw[:, 0], yaw[:, 1]))

    def _write(self, rows: Rows, frame_yaw: Array) -> None:
        if (frame_yaw == self._frame).all():
            return
        self._frame = np.array(frame_yaw, dtype=float)
        L, M = self.layout, self.layout.phases
        cos, sin = np.cos(frame_yaw), np.sin(frame_yaw)
        coefficients = ((cos, sin), (-sin, cos))  # [box axis][world axis]
        phases = np.arange(M)
        for axis in range(2):
            for world in range(2):
                value = coefficients[axis][world]
                rows.A[axis * M + phases, L.foot(world, 0, phases)] = value
                rows.A[axis * M + phases, L.foot(world, 1, phases)] = -value
