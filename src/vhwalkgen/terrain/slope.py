"""An inclined plane, rising along any direction."""

from __future__ import annotations

import math
from dataclasses import dataclass

from vhwalkgen.terrain.base import ClosedForm, ClosedFormTerrain

__all__ = ["SlopeTerrain"]


@dataclass(frozen=True)
class SlopeTerrain(ClosedFormTerrain):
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

    def closed_form(self) -> ClosedForm:
        """``(offset, grade cos d, grade sin d, 0, ...)`` (see :meth:`Terrain.closed_form`)."""
        angle = math.radians(self.direction_deg)
        return (self.offset, self.grade * math.cos(angle), self.grade * math.sin(angle), 0.0, 0.0, 0.0, 0.0)
