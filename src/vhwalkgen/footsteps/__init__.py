"""Support phases: which foot carries the robot, and where the support centre is."""

from vhwalkgen.footsteps.support import FOOT_NAMES, Support

__all__ = ["Support", "FOOT_NAMES"]
