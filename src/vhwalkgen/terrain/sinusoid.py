r"""The paper's sinusoidal floor (eq. 29): :math:`z = a \sin(k x) + z_0`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from vhwalkgen.terrain.base import Array, ClosedForm, Terrain, as_arrays

__all__ = ["SineTerrain"]


@dataclass(frozen=True)
class SineTerrain(Terrain):
    """Waves along x: ``z = amplitude * sin(wavenumber * x) + offset``.

    The paper uses ``amplitude = 0.3`` m and ``wavenumber = 1`` rad/m (eq. 29).

    Attributes:
        amplitude: [m].
        wavenumber: [rad/m].
        offset: Mean height [m].
    """

    amplitude: float = 0.3
    wavenumber: float = 1.0
    offset: float = 0.0
    kind = "sine"

    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Height [m]."""
        xa, _ = as_arrays(x, y)
        return self.amplitude * np.sin(self.wavenumber * xa) + self.offset

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """``(a k cos(k x), 0)``."""
        xa, _ = as_arrays(x, y)
        return self.amplitude * self.wavenumber * np.cos(self.wavenumber * xa), np.zeros(xa.shape)

    def height_and_gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, Array]:
        """Height [m] and ``(a k cos(k x), 0)``, the sine's argument computed once."""
        xa, _ = as_arrays(x, y)
        phase = self.wavenumber * xa
        height = self.amplitude * np.sin(phase) + self.offset
        return height, self.amplitude * self.wavenumber * np.cos(phase), np.zeros(xa.shape)

    def closed_form(self) -> ClosedForm:
        """``(offset, 0, 0, amplitude, wavenumber, 0, 0)`` (see :meth:`Terrain.closed_form`)."""
        return (self.offset, 0.0, 0.0, self.amplitude, self.wavenumber, 0.0, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "sine", "amplitude": a, "wavenumber": k, "offset": z0}``."""
        return {
            "kind": "sine",
            "amplitude": self.amplitude,
            "wavenumber": self.wavenumber,
            "offset": self.offset,
        }
