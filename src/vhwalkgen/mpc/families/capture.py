r"""Capturability: the DCM at step N within the ZMP box around its target (not in the paper).

:math:`\xi_N = p_N + v_N / \omega` of the last preview step is bounded by
``min <= xi_N - target <= max`` with the ZMP bounds, the target being the support centre at step N
or a given point (``HorizonInput.capture_point``, the DCM of the plan's tail). It makes the
horizon's end recoverable, which the paper's formulation lacks and tight bounds need.
"""

from __future__ import annotations

from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.families.base import RowFamily, Rows, Tick
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["Capture"]


class Capture(RowFamily):
    """2 rows (x, y), or none without ``omega``."""

    name = "capture"
    follows_tick = True
    soft = True

    def __init__(
        self, layout: DecisionLayout, prediction: PredictionMatrices, bounds: Bounds, omega: float | None
    ) -> None:
        super().__init__(layout)
        self.size = 0 if omega is None else 2
        self.prediction, self.bounds, self.omega = prediction, bounds, omega

    def write_structure(self, rows: Rows) -> None:
        assert self.omega is not None
        P = self.prediction
        dcm = P.pos_u[-1] + P.vel_u[-1] / self.omega
        for axis in range(2):
            rows.A[axis, self.layout.jerk(axis)] = dcm

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        L, P, omega, horizon = self.layout, self.prediction, self.omega, tick.horizon
        assert omega is not None
        rows.A[:, L.foot_offset :] = 0.0
        phase = int(horizon.preview_phase[-1])
        weights = tick.weights[L.steps - 1]
        for axis in range(2):
            free = (P.pos_s[-1] + P.vel_s[-1] / omega) @ horizon.com_state[axis]
            low, high = self.bounds.zmp[axis]
            if horizon.capture_point is None:
                rows.A[axis, L.foot(axis, 0, phase)] = -weights[0]
                rows.A[axis, L.foot(axis, 1, phase)] = -weights[1]
                target = 0.0
            else:
                target = float(horizon.capture_point[axis])
            rows.lower[axis], rows.upper[axis] = low + target - free, high + target - free
