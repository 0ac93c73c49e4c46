"""The terrain interface and its construction from a dictionary (problem and scenario files)."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vhwalkgen.errors import ConfigError

__all__ = ["Terrain", "terrain_from_dict"]

Array = NDArray[np.float64]


class Terrain(ABC):
    """A height field ``z = height(x, y)`` with its analytic gradient.

    Implementations are vectorised: ``x`` and ``y`` are arrays of one shape and every method
    returns arrays of that shape. Subclasses must give a gradient that is exact (tests compare
    it with central differences).
    """

    #: Name used in problem and scenario files (``{"kind": name, ...}``).
    kind: str = ""

    @abstractmethod
    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Terrain height [m] at ``x``, ``y`` [m]."""

    @abstractmethod
    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """Partial derivatives ``(dz/dx, dz/dy)`` [m/m] at ``x``, ``y`` [m]."""

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The dictionary that :func:`terrain_from_dict` turns back into this terrain."""


def _finite(field: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(field, value, "a finite number")
    return float(value)


def terrain_from_dict(spec: Any, field: str = "terrain") -> Terrain:
    """Build a terrain from ``{"kind": "flat", "height": h}`` or ``{"kind": "sine", ...}``.

    Args:
        spec: The mapping read from a file.
        field: Name of the field, for error messages.

    Raises:
        ConfigError: Unknown kind, unknown or non-finite parameters.
    """
    from vhwalkgen.terrain.flat import FlatTerrain
    from vhwalkgen.terrain.sinusoid import SineTerrain

    kinds: dict[str, tuple[type[Terrain], dict[str, float]]] = {
        "flat": (FlatTerrain, {"height": 0.0}),
        "sine": (SineTerrain, {"amplitude": 0.3, "wavenumber": 1.0, "offset": 0.0}),
    }
    if not isinstance(spec, dict):
        raise ConfigError(field, spec, 'a table such as {"kind": "flat", "height": 0.0}')
    kind = spec.get("kind")
    if not isinstance(kind, str) or kind not in kinds:
        raise ConfigError(f"{field}.kind", kind, f"one of {sorted(kinds)}")
    cls, defaults = kinds[kind]
    unknown = sorted(set(spec) - set(defaults) - {"kind"})
    if unknown:
        raise ConfigError(f"{field}.{unknown[0]}", spec[unknown[0]], f"one of the {kind} keys {sorted(defaults)}")
    params = {k: _finite(f"{field}.{k}", spec.get(k, d)) for k, d in defaults.items()}
    return cls(**params)


def as_arrays(x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
    """Broadcast ``x`` and ``y`` to float arrays of one shape."""
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return xa, ya
