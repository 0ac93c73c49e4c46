"""The constraint families of one horizon, one module each, in the order their rows are stacked.

=====================  ===========  ====================================================
family                 rows         meaning
=====================  ===========  ====================================================
``committed``          4            x, y of both feet in phase 0 equal the committed feet (eq. 28)
``no_slide``           4 (M - 1)    a foot in contact in phase k keeps x, y in phase k+1 (eq. 25-27)
``terrain``            2 M          foot z = terrain height at the foot's x, y (eq. 29, an equality)
``pinned``             4 M          x, y of chosen feet in chosen phases fixed (others off)
``constant_height``    N or 0       z jerk = 0 (only with ``constant_height``)
``zmp``                4 (N + K)    ZMP box at N grid steps and K extra sample times (eq. 3-4, 19-24)
``contact``            N            margin <= z'' + g <= optional maximum (unilateral contact)
``reach``              2 N or 0     hip-to-foot distance of each supporting foot within the leg's
                                    reach (nonlinear, only with ``GeneratorConfig.reach``)
``com_height``         N or 0       COM height above the support centre within limits
``foot_distance``      2 M          left minus right within limits in the feet's frame (eq. 30)
``capture``            2 or 0       DCM at step N within the ZMP box around its target
=====================  ===========  ====================================================

A new family is one module here with a :class:`~vhwalkgen.mpc.families.base.RowFamily`
subclass, one entry in :func:`build_families` and one test file.
"""

from __future__ import annotations

from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.families.base import Array, RowFamily, Rows, Tick
from vhwalkgen.mpc.families.capture import Capture
from vhwalkgen.mpc.families.com_height import ComHeight
from vhwalkgen.mpc.families.committed import Committed
from vhwalkgen.mpc.families.constant_height import ConstantHeight
from vhwalkgen.mpc.families.contact import Contact
from vhwalkgen.mpc.families.foot_distance import FootDistance
from vhwalkgen.mpc.families.no_slide import NoSlide
from vhwalkgen.mpc.families.pinned import Pinned
from vhwalkgen.mpc.families.reach import LegReach, Reach
from vhwalkgen.mpc.families.terrain import TerrainContact
from vhwalkgen.mpc.families.zmp import Zmp
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["RowFamily", "Rows", "Tick", "build_families", "FAMILY_NAMES"]

#: The families' names, in row order.
FAMILY_NAMES = (
    "committed",
    "no_slide",
    "terrain",
    "pinned",
    "constant_height",
    "zmp",
    "contact",
    "reach",
    "com_height",
    "foot_distance",
    "capture",
)


def build_families(
    layout: DecisionLayout,
    prediction: PredictionMatrices,
    bounds: Bounds,
    gravity: float,
    *,
    constant_height: bool,
    samples: int,
    rho: Array,
    capture_omega: float | None,
    reach: LegReach | None = None,
) -> list[RowFamily]:
    """Every family of a horizon, in row order (those whose entries follow the tick last)."""
    families: list[RowFamily] = [
        Committed(layout),
        NoSlide(layout),
        TerrainContact(layout),
        Pinned(layout),
        ConstantHeight(layout, constant_height),
        Zmp(layout, bounds, samples, rho),
        Contact(layout, prediction, bounds, gravity),
        Reach(layout, prediction, reach),
        ComHeight(layout, prediction, bounds.com_height),
        FootDistance(layout, bounds),
        Capture(layout, prediction, bounds, capture_omega),
    ]
    assert tuple(f.name for f in families) == FAMILY_NAMES
    return families
