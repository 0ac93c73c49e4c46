r"""Stairs along x with smooth nosings, so that the height has a gradient everywhere.

Each edge k at ``x_k`` raises the floor from the previous level to ``levels[k]`` through a quintic
smootherstep of width ``transition``: :math:`S(s) = 6s^5 - 15s^4 + 10s^3` for
:math:`s = (x - x_k)/w + 1/2 \in [0, 1]`, whose first and second derivatives vanish at both ends.
A foot should not land on a transition (the plan's footholds are where the treads are flat).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.terrain.base import Array, Terrain, as_arrays

__all__ = ["StairsTerrain"]


@dataclass(frozen=True)
class StairsTerrain(Terrain):
    """Piecewise-flat treads joined by smooth risers.

    Attributes:
        edges: Increasing x positions of the risers [m].
        levels: Tread height after each riser [m] (up or down); before the first, ``base``.
        transition: Width of each smooth riser [m], > 0 and not wider than the treads.
        base: Height before the first riser [m].
    """

    edges: tuple[float, ...] = (0.6, 0.9, 1.2, 1.8, 2.1, 2.4)
    levels: tuple[float, ...] = (0.05, 0.10, 0.15, 0.10, 0.05, 0.0)
    transition: float = 0.05
    base: float = 0.0
    kind = "stairs"

    def __post_init__(self) -> None:
        edges = tuple(float(e) for e in v.array("terrain.edges", list(self.edges), (len(self.edges),)))
        levels = tuple(float(h) for h in v.array("terrain.levels", list(self.levels), (len(self.levels),)))
        if len(edges) != len(levels) or not edges:
            raise ConfigError("terrain.levels", list(self.levels), f"{len(edges)} heights, one per edge")
        width = v.real("terrain.transition", self.transition, minimum=0.0, exclusive=True)
        gaps = np.diff(edges)
        if np.any(gaps <= width):
            raise ConfigError(
                "terrain.edges", list(edges), f"increasing x positions more than transition={width} apart"
            )
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "levels", levels)
        object.__setattr__(self, "transition", width)
        object.__setattr__(self, "base", v.real("terrain.base", self.base))

    def _parts(self, x: Array) -> tuple[Array, Array]:
        edges = np.array(self.edges)
        rises = np.diff(np.concatenate([[self.base], self.levels]))
        s = np.clip((x[..., None] - edges) / self.transition + 0.5, 0.0, 1.0)
        step = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
        slope = 30.0 * s * s * (1.0 - s) ** 2 / self.transition
        return self.base + step @ rises, slope @ rises

    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Height [m]."""
        xa, _ = as_arrays(x, y)
        return self._parts(xa)[0]

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """``(dz/dx, 0)``."""
        xa, _ = as_arrays(x, y)
        return self._parts(xa)[1], np.zeros_like(xa)

    def to_dict(self) -> dict[str, Any]:
        """The parameters, with ``"kind": "stairs"``."""
        return {
            "kind": "stairs",
            "edges": list(self.edges),
            "levels": list(self.levels),
            "transition": self.transition,
            "base": self.base,
        }

    @classmethod
    def staircase(
        cls,
        start: float,
        tread: float,
        rise: float,
        up: int,
        down: int = 0,
        landing: float = 0.6,
        transition: float = 0.05,
    ) -> StairsTerrain:
        """``up`` steps of ``rise`` [m] every ``tread`` [m] from ``start``, a landing, then ``down`` steps."""
        edges: Sequence[float] = [start + k * tread for k in range(up)]
        levels = [rise * (k + 1) for k in range(up)]
        top = start + (up - 1) * tread + landing
        edges = list(edges) + [top + k * tread for k in range(down)]
        levels += [rise * (up - k - 1) for k in range(down)]
        return cls(tuple(edges), tuple(levels), transition)
