r"""Where each quantity lives in the decision vector :math:`\chi` (eq. 14).

.. math::
    \chi = [\dddot X^T\ \dddot Y^T\ \dddot Z^T\ L_x^T\ L_y^T\ L_z^T]^T, \qquad
    L_e = [e_{left}(0..M-1)^T\ e_{right}(0..M-1)^T]^T

so ``n = 3 N + 6 M``: the jerks of each axis over the N preview intervals [m/s^3], then the
foot coordinates [m] of both feet in each of the M support phases, axis by axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["DecisionLayout"]


@dataclass(frozen=True)
class DecisionLayout:
    """Index arithmetic for ``chi``.

    Attributes:
        steps: Preview steps N.
        phases: Support phases M.
    """

    steps: int
    phases: int

    @property
    def size(self) -> int:
        """Length n of the decision vector."""
        return 3 * self.steps + 6 * self.phases

    @property
    def foot_offset(self) -> int:
        """Index of the first foot coordinate."""
        return 3 * self.steps

    def jerk(self, axis: int) -> slice:
        """Slice of the N jerks of ``axis`` (0 = x, 1 = y, 2 = z)."""
        return slice(axis * self.steps, (axis + 1) * self.steps)

    def foot(self, axis: int, side: Any, phase: Any) -> Any:
        """Index of coordinate ``axis`` of foot ``side`` (0 left, 1 right) in ``phase``."""
        return self.foot_offset + axis * 2 * self.phases + side * self.phases + phase

    def jerks_of(self, chi: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(N, 3)`` jerks [m/s^3] of ``chi``."""
        return chi[: 3 * self.steps].reshape(3, self.steps).T

    def feet_of(self, chi: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(M, 2, 3)`` foot positions [m] of ``chi``: phase, foot (left, right), axis."""
        return chi[self.foot_offset :].reshape(3, 2, self.phases).transpose(2, 1, 0)

    def pack(self, jerks: NDArray[np.float64], feet: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inverse of :meth:`jerks_of` and :meth:`feet_of`."""
        return np.concatenate(
            [np.asarray(jerks, float).T.ravel(), np.asarray(feet, float).transpose(2, 1, 0).ravel()]
        )
