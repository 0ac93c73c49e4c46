"""Weights of the quadratic goal (eq. 17), each for all axes or per axis."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError

__all__ = ["Weights"]

Axes = tuple[float, float, float]


@dataclass(frozen=True)
class Weights:
    r"""Weights of the goal, per axis ``(x, y, z)``; a single number applies to all three.

    The goal (eq. 17, with the squares the print lost) is, per axis and preview step j = 1..N,

    .. math::
        \frac{R}{2} \dddot e_{j-1}^2 + \frac{\alpha}{2} \dot e_j^2
        + \frac{\beta}{2} (e_j - e^{ref}_j)^2
        + \frac{\gamma}{2} \sum_{\text{phase, foot}} (L_e - L_e^{ref})^2 .

    Defaults are Table I: R, alpha, beta, gamma = 1e-6, 5, 1e3, 1e2.

    Attributes:
        jerk: R [1/(m/s^3)^2 scale]. ``>= 0``.
        velocity: alpha, pulls the COM velocity to zero. ``>= 0``.
        com: beta, COM position tracking. ``>= 0``.
        foot: gamma, foot position tracking. ``> 0`` (it makes the goal strictly convex in the feet).
    """

    jerk: Axes | float = 1e-6
    velocity: Axes | float = 5.0
    com: Axes | float = 1e3
    foot: Axes | float = 1e2

    def __post_init__(self) -> None:
        for name in ("jerk", "velocity", "com"):
            object.__setattr__(self, name, v.per_axis(f"weights.{name}", getattr(self, name)))
        foot = v.per_axis("weights.foot", self.foot)
        if min(foot) <= 0:
            raise ConfigError(
                "weights.foot", self.foot, "a number > 0 (or three), so the goal is strictly convex"
            )
        object.__setattr__(self, "foot", foot)
        for axis, name in enumerate("xyz"):
            if max(self.axis(axis)[:3]) <= 0:
                raise ConfigError(
                    f"weights ({name} axis)",
                    self.axis(axis),
                    "jerk, velocity or com weight > 0 on every axis",
                )

    def axis(self, axis: int) -> tuple[float, float, float, float]:
        """``(jerk, velocity, com, foot)`` of ``axis`` (0 = x, 1 = y, 2 = z)."""
        return (self.jerk[axis], self.velocity[axis], self.com[axis], self.foot[axis])  # type: ignore[index]

    def to_dict(self) -> dict[str, list[float]]:
        """Per-axis lists, a form the file loaders read."""
        return {f.name: list(getattr(self, f.name)) for f in dataclasses.fields(self)}
