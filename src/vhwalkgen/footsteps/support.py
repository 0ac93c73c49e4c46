"""The support state of a phase and what follows from it."""

from __future__ import annotations

from enum import Enum

__all__ = ["Support", "FOOT_NAMES", "LEFT", "RIGHT"]

#: Index of each foot in arrays shaped ``(..., 2, ...)``: 0 is the left foot, 1 the right.
LEFT, RIGHT = 0, 1
FOOT_NAMES = ("left", "right")


class Support(str, Enum):
    """Which feet are in contact during a support phase."""

    LEFT = "left"
    RIGHT = "right"
    DOUBLE = "double"

    @property
    def contact(self) -> tuple[bool, bool]:
        """``(left in contact, right in contact)``."""
        return (self is not Support.RIGHT, self is not Support.LEFT)

    @property
    def centre_weights(self) -> tuple[float, float]:
        """Weights of the left and right foot in the paper's support centre (eq. 20-21)."""
        if self is Support.LEFT:
            return (1.0, 0.0)
        if self is Support.RIGHT:
            return (0.0, 1.0)
        return (0.5, 0.5)
