"""Real robots: descriptions read from URDFs (the ``robot`` extra: Pinocchio and example-robot-data).

:class:`RobotDescription` (plain numbers) needs nothing; :func:`load_robot` and
:class:`RobotModel` need the ``robot`` extra (``pip install 'vhwalkgen[robot]'``) and import
Pinocchio only when called. See docs/robot.md.
"""

from __future__ import annotations

from typing import Any

from vhwalkgen.robot.description import JointLimits, RobotDescription

__all__ = ["RobotDescription", "JointLimits", "load_robot", "PRESETS"]

#: Names of the shipped robots (see :data:`vhwalkgen.robot.model.PRESETS`).
PRESETS = ("talos", "g1")


def load_robot(spec: str) -> Any:
    """A :class:`~vhwalkgen.robot.model.RobotModel` by preset name or robot TOML file (needs Pinocchio)."""
    from vhwalkgen.robot.model import load_robot as load

    return load(spec)
