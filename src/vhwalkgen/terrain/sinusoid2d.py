"""Waves along x and along y."""

from __future__ import annotations

from dataclasses import dataclass

from vhwalkgen.terrain.base import ClosedForm, ClosedFormTerrain

__all__ = ["Sine2DTerrain"]


@dataclass(frozen=True)
class Sine2DTerrain(ClosedFormTerrain):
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

    def closed_form(self) -> ClosedForm:
        """The offset, no slope, and both sines (see :meth:`Terrain.closed_form`)."""
        return (
            self.offset,
            0.0,
            0.0,
            self.amplitude_x,
            self.wavenumber_x,
            self.amplitude_y,
            self.wavenumber_y,
        )
