r"""The paper's sinusoidal floor (eq. 29): :math:`z = a \sin(k x) + z_0`."""

from __future__ import annotations

from dataclasses import dataclass

from vhwalkgen.terrain.base import ClosedForm, ClosedFormTerrain

__all__ = ["SineTerrain"]


@dataclass(frozen=True)
class SineTerrain(ClosedFormTerrain):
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

    def closed_form(self) -> ClosedForm:
        """``(offset, 0, 0, amplitude, wavenumber, 0, 0)`` (see :meth:`Terrain.closed_form`)."""
        return (self.offset, 0.0, 0.0, self.amplitude, self.wavenumber, 0.0, 0.0)
