"""The terrain interface: a height field with its analytic gradient."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Terrain", "ClosedFormTerrain", "ClosedForm", "as_arrays", "trusted_closed_form"]

Array = NDArray[np.float64]

#: ``(z0, sx, sy, ax, kx, ay, ky)``: see :meth:`Terrain.closed_form`.
ClosedForm = tuple[float, float, float, float, float, float, float]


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

    def height_and_gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, Array]:
        """Height [m] and partial derivatives ``(dz/dx, dz/dy)`` [m/m] at ``x``, ``y`` [m] in one call.

        The generator needs both at every SQP iterate; terrains whose two share work (the sines'
        argument) override this. Equal to :meth:`height` and :meth:`gradient` (tested).
        """
        dzdx, dzdy = self.gradient(x, y)
        return self.height(x, y), dzdx, dzdy

    def closed_form(self) -> ClosedForm | None:
        r"""Coefficients ``(z0, sx, sy, ax, kx, ay, ky)`` when the terrain is a plane plus two sines.

        That is :math:`z = z_0 + s_x x + s_y y + a_x \sin(k_x x) + a_y \sin(k_y y)` [m] (flat,
        slope, the paper's sine and its 2-D variant), which the compiled constraint path evaluates
        inside its own loop instead of calling :meth:`height_and_gradient`. ``None`` (the default):
        the terrain is evaluated through its methods. A terrain that gives coefficients must equal
        them exactly (tested for the built-in ones); a subclass that overrides ``height``,
        ``gradient`` or ``height_and_gradient`` of a class with a closed form loses it
        (:func:`trusted_closed_form`), so that its own methods are the ones used.
        """
        return None

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The dictionary that :func:`vhwalkgen.terrain.terrain_from_dict` turns back into this terrain."""


class ClosedFormTerrain(Terrain):
    """A plane plus two sines (flat, slope, sine, 2-D sine): every method evaluates :meth:`closed_form`.

    The terms are added in the compiled kernel's order with zero terms left out, so the methods and
    the kernel give the same values bit for bit (tested); each sine's argument is computed once.
    """

    @abstractmethod
    def closed_form(self) -> ClosedForm:
        """Coefficients ``(z0, sx, sy, ax, kx, ay, ky)`` (see :meth:`Terrain.closed_form`)."""

    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Height [m]."""
        return self._evaluate(x, y)[0]

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """``(sx + ax kx cos(kx x), sy + ay ky cos(ky y))`` [m/m]."""
        _, dzdx, dzdy = self._evaluate(x, y)
        return dzdx, dzdy

    def height_and_gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, Array]:
        """Height [m] and partial derivatives ``(dz/dx, dz/dy)`` [m/m]."""
        return self._evaluate(x, y)

    def _evaluate(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, Array]:
        z0, sx, sy, ax, kx, ay, ky = self.closed_form()
        if isinstance(x, (float, int)) and isinstance(y, (float, int)):
            # One point (the loops' scalar queries): NumPy scalars, the same operations in the
            # same order as the arrays below (equal values bit for bit), without their set-up.
            xa, ya = np.float64(x), np.float64(y)
            height, dzdx, dzdy = np.float64(z0), np.float64(sx), np.float64(sy)
        else:
            xa, ya = as_arrays(x, y)
            height, dzdx, dzdy = np.full(xa.shape, z0), np.full(xa.shape, sx), np.full(xa.shape, sy)
        if sx != 0.0:
            height = height + sx * xa
        if sy != 0.0:
            height = height + sy * ya
        waves = None
        if ax != 0.0:
            phase = kx * xa
            waves = ax * np.sin(phase)
            dzdx = dzdx + ax * kx * np.cos(phase)
        if ay != 0.0:
            phase = ky * ya
            waves = ay * np.sin(phase) if waves is None else waves + ay * np.sin(phase)
            dzdy = dzdy + ay * ky * np.cos(phase)
        return (height if waves is None else height + waves), dzdx, dzdy

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": kind, field: value, ...}`` with the dataclass's fields in their order."""
        return {"kind": self.kind, **{f.name: getattr(self, f.name) for f in fields(self)}}  # type: ignore[arg-type]


def trusted_closed_form(terrain: Terrain) -> ClosedForm | None:
    """``terrain.closed_form()``, or ``None`` when a subclass changed the methods it stands for.

    The coefficients describe the class that defines ``closed_form``; a subclass below it that
    redefines ``height``, ``gradient`` or ``height_and_gradient`` is another surface.
    """
    mro = type(terrain).__mro__
    owner = next(c for c in mro if "closed_form" in c.__dict__)
    for name in ("height", "gradient", "height_and_gradient"):
        definer = next(c for c in mro if name in c.__dict__)
        if definer is not owner and issubclass(definer, owner):
            return None
    return terrain.closed_form()


def as_arrays(x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
    """Broadcast ``x`` and ``y`` to float arrays of one shape."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if xa.shape == ya.shape:  # the generator's case, every SQP iterate: nothing to broadcast
        return xa, ya
    xa, ya = np.broadcast_arrays(xa, ya)
    return xa, ya
