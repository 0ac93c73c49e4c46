"""Level ground at a constant height."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from vhwalkgen.terrain.base import Array, ClosedForm, Terrain, as_arrays

__all__ = ["FlatTerrain"]


@dataclass(frozen=True)
class FlatTerrain(Terrain):
    """``z = height`` everywhere.

    Attributes:
        height: Ground height [m].
    """

    height_m: float = 0.0
    kind = "flat"

    def __init__(self, height: float = 0.0) -> None:
        object.__setattr__(self, "height_m", float(height))

    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Ground height [m]."""
        xa, _ = as_arrays(x, y)
        return np.full_like(xa, self.height_m)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """Zero slope."""
        xa, _ = as_arrays(x, y)
        return np.zeros(xa.shape), np.zeros(xa.shape)

    def height_and_gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, Array]:
        """Ground height [m] and zero slope."""
        xa, _ = as_arrays(x, y)
        return np.full(xa.shape, self.height_m), np.zeros(xa.shape), np.zeros(xa.shape)

    def closed_form(self) -> ClosedForm:
        """``(height, 0, ...)`` (see :meth:`Terrain.closed_form`)."""
        return (self.height_m, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "flat", "height": h}``."""
        return {"kind": "flat", "height": self.height_m}
