"""Checks used at every boundary; each failure is one :class:`ConfigError` naming the field."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.errors import ConfigError

Array = NDArray[np.float64]


def real(
    field: str,
    value: Any,
    *,
    minimum: float | None = None,
    exclusive: bool = False,
    maximum: float | None = None,
) -> float:
    """A finite real number, optionally ``>= minimum`` (``> minimum`` when ``exclusive``), ``<= maximum``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, value, "a finite number")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range
        raise ConfigError(field, value, "a finite number") from None
    if not math.isfinite(number):
        raise ConfigError(field, value, "a finite number")
    if minimum is not None:
        if exclusive and not number > minimum:
            raise ConfigError(field, value, f"a number > {minimum:g}")
        if not exclusive and not number >= minimum:
            raise ConfigError(field, value, f"a number >= {minimum:g}")
    if maximum is not None and number > maximum:
        raise ConfigError(field, value, f"a number <= {maximum:g}")
    return number


def whole(field: str, value: Any, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """The one meaning of a whole number, in files and in Python.

    An int, or a float without a fractional part (``3.0`` is ``3``); never ``true``/``false``;
    optionally in ``minimum..maximum``.
    """
    bound = "" if minimum is None else f" >= {minimum}" if maximum is None else f" in {minimum}..{maximum}"
    allowed = "a whole number" + bound
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, value, allowed)
    if isinstance(value, (float, np.floating)) and not (math.isfinite(value) and float(value).is_integer()):
        raise ConfigError(field, value, allowed)
    number = int(value)
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        raise ConfigError(field, value, allowed)
    return number


def integer(field: str, value: Any, *, minimum: int) -> int:
    """A whole number ``>= minimum`` (:func:`whole`)."""
    return whole(field, value, minimum=minimum)


#: Largest magnitude accepted for positions, velocities and accelerations of a horizon: far beyond
#: any robot, small enough that squares and products stay far from overflow.
PHYSICAL_LIMIT = 1e6
#: Largest goal weight accepted: the paper's are at most 1e3; beyond this the goal's Hessian
#: (whose smallest weights are ~1e-6) cannot be factorised reliably in double precision.
WEIGHT_LIMIT = 1e9


def array(field: str, value: Any, shape: Sequence[int], *, limit: float | None = None) -> Array:
    """A finite float array of exactly ``shape`` (a fresh copy; the caller's data stays untouched).

    With ``limit``, every entry must also satisfy ``|x| <= limit``.
    """
    try:
        kind = np.asarray(value).dtype.kind
        out = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(field, value, f"numbers shaped {tuple(shape)}") from None
    if kind not in "iuf":  # numpy would turn "0.1" into 0.1 and True into 1.0 without a word
        raise ConfigError(field, value, f"numbers shaped {tuple(shape)} (not text, true/false or null)")
    if out.shape != tuple(shape):
        raise ConfigError(field, value, f"numbers shaped {tuple(shape)}, not {out.shape}")
    if not np.all(np.isfinite(out)):
        raise ConfigError(field, value, "finite numbers (no NaN or Inf)")
    if limit is not None and out.size and float(np.max(np.abs(out))) > limit:
        raise ConfigError(field, value, f"numbers of magnitude <= {limit:g} (SI units)")
    out.setflags(write=False)
    return out


def interval(field: str, value: Any) -> tuple[float, float]:
    """A pair ``[min, max]`` of finite numbers with ``min <= max`` and magnitudes <= ``PHYSICAL_LIMIT``."""
    pair = array(field, value, (2,), limit=PHYSICAL_LIMIT)
    if pair[0] > pair[1]:
        raise ConfigError(field, value, "[min, max] with min <= max")
    return float(pair[0]), float(pair[1])


def per_axis(field: str, value: Any, *, minimum: float = 0.0) -> tuple[float, float, float]:
    """A weight given once for all axes or as ``[x, y, z]``, each ``>= minimum`` and ``<= WEIGHT_LIMIT``."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        number = real(field, value, minimum=minimum, maximum=WEIGHT_LIMIT)
        return (number, number, number)
    values = array(field, value, (3,))
    for axis, number in zip("xyz", values, strict=True):
        real(f"{field}.{axis}", float(number), minimum=minimum, maximum=WEIGHT_LIMIT)
    return (float(values[0]), float(values[1]), float(values[2]))
