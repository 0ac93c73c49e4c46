"""Level ground at a constant height."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from vhwalkgen.terrain.base import ClosedForm, ClosedFormTerrain

__all__ = ["FlatTerrain"]


@dataclass(frozen=True)
class FlatTerrain(ClosedFormTerrain):
    """``z = height`` everywhere.

    Attributes:
        height: Ground height [m].
    """

    height_m: float = 0.0
    kind = "flat"

    def __init__(self, height: float = 0.0) -> None:
        object.__setattr__(self, "height_m", float(height))

    def closed_form(self) -> ClosedForm:
        """``(height, 0, ...)`` (see :meth:`Terrain.closed_form`)."""
        return (self.height_m, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "flat", "height": h}``."""
        return {"kind": "flat", "height": self.height_m}
