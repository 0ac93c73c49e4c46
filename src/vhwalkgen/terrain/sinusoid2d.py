"""Waves along x and along y."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from vhwalkgen.terrain.base import Array, ClosedForm, Terrain, as_arrays

__all__ = ["Sine2DTerrain"]


@dataclass(frozen=True)
class Sine2DTerrain(Terrain):
    """``z = amplitude_x sin(wavenumber_x x) + amplitude_y sin(wavenumber_y y) + offset``.

    Attributes:
        amplitude_x: [m].
        wavenumber_x: [rad/m].
        amplitude_y: [m].
        wavenumber_y: [rad/m].
        offset: Mean height [m].
    """

    amplitude_x: float = 0.3
    wavenumber_x: float = 1.0
    amplitude_y: float = 0.05
    wavenumber_y: float = 3.0
    offset: float = 0.0
    kind = "sine2d"

    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Height [m]."""
        xa, ya = as_arrays(x, y)
        return (
            self.amplitude_x * np.sin(self.wavenumber_x * xa)
            + self.amplitude_y * np.sin(self.wavenumber_y * ya)
            + self.offset
        )

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """``(a_x k_x cos(k_x x), a_y k_y cos(k_y y))``."""
        xa, ya = as_arrays(x, y)
        return (
            self.amplitude_x * self.wavenumber_x * np.cos(self.wavenumber_x * xa),
            self.amplitude_y * self.wavenumber_y * np.cos(self.wavenumber_y * ya),
        )

    def height_and_gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, Array]:
        """Height [m] and its gradient, each sine's argument computed once."""
        xa, ya = as_arrays(x, y)
        phase_x, phase_y = self.wavenumber_x * xa, self.wavenumber_y * ya
        height = self.amplitude_x * np.sin(phase_x) + self.amplitude_y * np.sin(phase_y) + self.offset
        return (
            height,
            self.amplitude_x * self.wavenumber_x * np.cos(phase_x),
            self.amplitude_y * self.wavenumber_y * np.cos(phase_y),
        )

    def closed_form(self) -> ClosedForm:
        """The offset, no slope, and both sines (see :meth:`Terrain.closed_form`)."""
        x_wave, y_wave = (self.amplitude_x, self.wavenumber_x), (self.amplitude_y, self.wavenumber_y)
        return (self.offset, 0.0, 0.0, *x_wave, *y_wave)

    def to_dict(self) -> dict[str, Any]:
        """The parameters, with ``"kind": "sine2d"``."""
        return {
            "kind": "sine2d",
            "amplitude_x": self.amplitude_x,
            "wavenumber_x": self.wavenumber_x,
            "amplitude_y": self.amplitude_y,
            "wavenumber_y": self.wavenumber_y,
            "offset": self.offset,
        }
