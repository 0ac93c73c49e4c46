"""An inclined plane, rising along any direction."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from vhwalkgen.terrain.base import Array, ClosedForm, Terrain, as_arrays

__all__ = ["SlopeTerrain"]


@dataclass(frozen=True)
class SlopeTerrain(Terrain):
    """A plane rising ``grade`` metres per metre along ``d``: ``z = offset + grade (x cos d + y sin d)``.

    Attributes:
        grade: Rise per metre along ``direction_deg`` [m/m] (0.1 is a 10 % slope).
        direction_deg: Direction of steepest ascent [deg], 0 along +x, 90 along +y.
        offset: Height at the origin [m].
    """

    grade: float = 0.1
    direction_deg: float = 0.0
    offset: float = 0.0
    kind = "slope"

    @property
    def _slopes(self) -> tuple[float, float]:
        angle = math.radians(self.direction_deg)
        return self.grade * math.cos(angle), self.grade * math.sin(angle)

    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Height [m]."""
        xa, ya = as_arrays(x, y)
        sx, sy = self._slopes
        return self.offset + sx * xa + sy * ya

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """Constant ``(grade cos d, grade sin d)``."""
        xa, _ = as_arrays(x, y)
        sx, sy = self._slopes
        return np.full_like(xa, sx), np.full_like(xa, sy)

    def closed_form(self) -> ClosedForm:
        """``(offset, grade cos d, grade sin d, 0, ...)`` (see :meth:`Terrain.closed_form`)."""
        sx, sy = self._slopes
        return (self.offset, sx, sy, 0.0, 0.0, 0.0, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "slope", "grade": .., "direction_deg": .., "offset": ..}``."""
        return {
            "kind": "slope",
            "grade": self.grade,
            "direction_deg": self.direction_deg,
            "offset": self.offset,
        }
