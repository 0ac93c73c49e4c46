"""Bounds of the inequality constraints: ZMP region, foot distance, unilateral contact."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError

__all__ = ["Bounds", "DOUBLE_SUPPORT_REGIONS"]

Interval = tuple[float, float]

#: What :attr:`Bounds.double_support` may be.
DOUBLE_SUPPORT_REGIONS = ("hull", "hull-preview", "box")


@dataclass(frozen=True)
class Bounds:
    r"""Limits on the ZMP, the feet and the vertical acceleration.

    Attributes:
        zmp_x: ``(min, max)`` of ZMP minus support centre along x [m] (eq. 1; signed, so a
            +-0.1 m box is ``(-0.1, 0.1)``).
        zmp_y: The same along y [m].
        foot_distance_x: ``(min, max)`` of left minus right foot along x, every phase [m] (eq. 30).
        foot_distance_y: The same along y [m]; positive means the left foot is on the left.
        min_zdd_plus_g: Lower bound on :math:`\ddot z + g` at every preview step [m/s^2], > 0.
            Eq. 3 is eq. 1-2 multiplied by :math:`\ddot z + g`, valid only while that is positive
            (the feet can only push); this margin keeps it so. Default 0.1 g.
        max_zdd_plus_g: Upper bound on :math:`\ddot z + g` [m/s^2] (how hard the legs may push),
            or ``None`` for none (the paper has none).
        com_height: ``(min, max)`` of the COM height above the support centre at every preview
            step [m] (leg length), or ``None`` for none (the paper has none).
        double_support: The ZMP region in double support. ``"box"``: the ``zmp_x`` x ``zmp_y``
            box around the support centre (the paper's midpoint, or the moving centre: the box
            slides from foot to foot). ``"hull"``: in the current double support (phase 0, both
            feet down and committed) the convex hull of the two feet's boxes, each the ``zmp_x`` x
            ``zmp_y`` box in its foot's frame turned by the foot's yaw (the two soles' hull,
            docs/robot.md); in the preview's later double supports, whose landing the generator
            still chooses, the box. ``"hull-preview"``: the hull in every double support of the
            preview (a later one's rows placed at ``HorizonInput.region_feet``). ``None`` (the
            default): ``"hull"`` in a scenario with a robot
            (:func:`vhwalkgen.robot.scenario.with_robot` sets it), ``"box"`` otherwise. Single
            support is the same box in all three.
    """

    zmp_x: Interval = (-0.1, 0.1)
    zmp_y: Interval = (-0.1, 0.1)
    foot_distance_x: Interval = (-0.6, 0.6)
    foot_distance_y: Interval = (0.1, 0.4)
    min_zdd_plus_g: float = field(default=0.981)
    max_zdd_plus_g: float | None = None
    com_height: Interval | None = None
    double_support: str | None = None

    def __post_init__(self) -> None:
        if self.double_support is not None and self.double_support not in DOUBLE_SUPPORT_REGIONS:
            raise ConfigError(
                "double_support",
                self.double_support,
                'one of "hull", "hull-preview", "box" (or unset: hull with a robot)',
            )
        if self.com_height is not None:
            low, high = v.interval("com_height", self.com_height)
            if low <= 0:
                raise ConfigError("com_height", self.com_height, "[min, max] with 0 < min <= max")
            object.__setattr__(self, "com_height", (low, high))
        for name in ("zmp_x", "zmp_y", "foot_distance_x", "foot_distance_y"):
            object.__setattr__(self, name, v.interval(name, getattr(self, name)))
        for name in ("zmp_x", "zmp_y"):
            low, high = getattr(self, name)
            if not low <= 0.0 <= high:
                raise ConfigError(
                    name, (low, high), "[min, max] with min <= 0 <= max (a box around the centre)"
                )
        object.__setattr__(
            self,
            "min_zdd_plus_g",
            v.real(
                "min_zdd_plus_g", self.min_zdd_plus_g, minimum=0.0, exclusive=True, maximum=v.PHYSICAL_LIMIT
            ),
        )
        if self.max_zdd_plus_g is not None:
            top = v.real("max_zdd_plus_g", self.max_zdd_plus_g, maximum=v.PHYSICAL_LIMIT)
            if top < self.min_zdd_plus_g:
                raise ConfigError(
                    "max_zdd_plus_g",
                    self.max_zdd_plus_g,
                    f"a number >= min_zdd_plus_g = {self.min_zdd_plus_g:g}",
                )
            object.__setattr__(self, "max_zdd_plus_g", top)

    @property
    def hull(self) -> bool:
        """Whether the current double support's ZMP region is the soles' hull (either hull value)."""
        return self.double_support in ("hull", "hull-preview")

    @property
    def hull_preview(self) -> bool:
        """Whether every double support of the preview is the soles' hull (``"hull-preview"``)."""
        return self.double_support == "hull-preview"

    @property
    def zmp(self) -> tuple[Interval, Interval]:
        """``(zmp_x, zmp_y)``."""
        return (self.zmp_x, self.zmp_y)

    @property
    def foot_distance(self) -> tuple[Interval, Interval]:
        """``(foot_distance_x, foot_distance_y)``."""
        return (self.foot_distance_x, self.foot_distance_y)

    @classmethod
    def symmetric(cls, zmp: float, **kwargs: Any) -> Bounds:
        """A ``+-zmp`` box in x and y [m], other bounds as given or default."""
        return cls(zmp_x=(-zmp, zmp), zmp_y=(-zmp, zmp), **kwargs)
