"""A humanoid's description as the walking generator needs it: plain numbers, no model library.

:class:`RobotDescription` is what :func:`vhwalkgen.robot.load_robot` reads from a URDF with
Pinocchio (the ``robot`` extra); it is a frozen dataclass of numbers and names, so that a scenario,
a summary or a test can use it without Pinocchio. Frames: the sole frame has its origin on the
sole's contact plane, z up out of the sole, x towards the toes; the pelvis (root) frame is the
URDF's free-flyer root link. SI units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError

__all__ = ["RobotDescription", "JointLimits"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class JointLimits:
    """Limits of the actuated joints, in the URDF's order (one entry per joint).

    Attributes:
        names: Joint names exactly as in the URDF.
        lower: ``(J,)`` lower position limits [rad].
        upper: ``(J,)`` upper position limits [rad].
        velocity: ``(J,)`` velocity limits [rad/s].
        torque: ``(J,)`` torque limits [N m].
    """

    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    velocity: tuple[float, ...]
    torque: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.names)
        if n == 0 or len(set(self.names)) != n:
            raise ConfigError("joints.names", self.names, "one or more distinct joint names")
        for name in ("lower", "upper", "velocity", "torque"):
            values = v.array(f"joints.{name}", list(getattr(self, name)), (n,))
            object.__setattr__(self, name, tuple(float(x) for x in values))
        if np.any(np.array(self.lower) > np.array(self.upper)):
            raise ConfigError("joints.lower", self.lower, "lower limits <= upper limits")
        if np.any(np.array(self.velocity) <= 0) or np.any(np.array(self.torque) <= 0):
            raise ConfigError("joints.velocity", self.velocity, "positive velocity and torque limits")

    def index(self, name: str) -> int:
        """Position of joint ``name`` in these arrays."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ConfigError("joint", name, f"one of {list(self.names)}") from None


@dataclass(frozen=True)
class RobotDescription:
    """A biped's numbers for the walking generator and the whole-body check.

    Attributes:
        name: Short name (``"talos"``).
        mass: Total mass [kg] (the URDF's links summed).
        standing_com_height: COM height above the soles with straight legs [m].
        knee_bend: How much lower the walking COM is than ``standing_com_height`` [m] (a
            crouch the legs can reach: straight legs are singular and leave no reach for steps).
        sole_frames: Names of the left and right sole frames in the URDF.
        sole_polygon: ``(K, 2)`` corners of the sole's contact patch in the sole frame [m],
            counter-clockwise (measured from the sole's collision geometry).
        hip_positions: ``(2, 3)`` left and right hip (first leg joint) in the pelvis frame [m].
        leg_reach: ``(min, max)`` distance from the hip joint to the sole frame [m]: the knee
            at its flexion limit, and straight.
        joints: Limits of the actuated joints.
        knee_joints: Names of the left and right knee joints.
        root_frame: The free-flyer root link (the base of ``joints.csv``).
        source: Where the model comes from (``"example-robot-data"`` or the URDF's file name).
        version: The model's version (the package version, or ``""``).
        step_width: The lateral distance between the feet the robot walks with [m], replacing the
            scenario's gait's; ``None``: the scenario's.
    """

    name: str
    mass: float
    standing_com_height: float
    knee_bend: float
    sole_frames: tuple[str, str]
    sole_polygon: tuple[tuple[float, float], ...]
    hip_positions: tuple[tuple[float, float, float], tuple[float, float, float]]
    leg_reach: tuple[float, float]
    joints: JointLimits
    knee_joints: tuple[str, str]
    root_frame: str
    source: str
    version: str = ""
    step_width: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("robot.name", self.name, "a non-empty name")
        v.real("robot.mass", self.mass, minimum=0.0, exclusive=True)
        v.real("robot.standing_com_height", self.standing_com_height, minimum=0.0, exclusive=True)
        v.real("robot.knee_bend", self.knee_bend, minimum=0.0, maximum=0.5 * self.standing_com_height)
        for field_name in ("sole_frames", "knee_joints"):
            pair = getattr(self, field_name)
            if len(pair) != 2 or not all(isinstance(s, str) and s for s in pair):
                raise ConfigError(f"robot.{field_name}", pair, "two names: left, right")
            object.__setattr__(self, field_name, (pair[0], pair[1]))
        polygon = np.asarray(self.sole_polygon, dtype=float)
        if polygon.ndim != 2 or polygon.shape[1] != 2 or polygon.shape[0] < 3:
            raise ConfigError("robot.sole_polygon", self.sole_polygon, "three or more (x, y) corners [m]")
        polygon = v.array("robot.sole_polygon", polygon.tolist(), polygon.shape)
        box = polygon.min(axis=0), polygon.max(axis=0)
        if not (box[0] < 0).all() or not (box[1] > 0).all():
            raise ConfigError(
                "robot.sole_polygon", self.sole_polygon, "a polygon around the sole frame's origin"
            )
        object.__setattr__(self, "sole_polygon", tuple((float(x), float(y)) for x, y in polygon))
        hips = v.array("robot.hip_positions", np.asarray(self.hip_positions, dtype=float).tolist(), (2, 3))
        object.__setattr__(self, "hip_positions", tuple(tuple(float(c) for c in h) for h in hips))
        low, high = v.interval("robot.leg_reach", list(self.leg_reach))
        if not 0 < low < high:
            raise ConfigError("robot.leg_reach", self.leg_reach, "0 < min < max [m]")
        object.__setattr__(self, "leg_reach", (low, high))
        if self.step_width is not None:
            object.__setattr__(
                self, "step_width", v.real("robot.step_width", self.step_width, minimum=0.0, exclusive=True)
            )

    @property
    def nominal_com_height(self) -> float:
        """The walking COM height above the support [m]: ``standing_com_height - knee_bend``."""
        return self.standing_com_height - self.knee_bend

    @property
    def sole_box(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((x_min, x_max), (y_min, y_max))`` of the sole polygon in the sole frame [m]."""
        p = np.asarray(self.sole_polygon)
        return (float(p[:, 0].min()), float(p[:, 0].max())), (float(p[:, 1].min()), float(p[:, 1].max()))

    @property
    def sole_size(self) -> tuple[float, float]:
        """Length and width of the sole patch [m]."""
        (x0, x1), (y0, y1) = self.sole_box
        return x1 - x0, y1 - y0

    @property
    def sole_centre(self) -> tuple[float, float]:
        """Centre of the sole patch's box in the sole frame [m]."""
        (x0, x1), (y0, y1) = self.sole_box
        return 0.5 * (x0 + x1), 0.5 * (y0 + y1)

    @property
    def model(self) -> str:
        """``"source version"``: where the model comes from."""
        return f"{self.source} {self.version}".strip()

    def to_dict(self) -> dict[str, Any]:
        """The description as plain data (``summary.json``)."""
        return {
            "name": self.name,
            "model": self.model,
            "mass_kg": self.mass,
            "standing_com_height_m": self.standing_com_height,
            "knee_bend_m": self.knee_bend,
            "nominal_com_height_m": self.nominal_com_height,
            "sole_frames": list(self.sole_frames),
            "sole_polygon_m": [list(c) for c in self.sole_polygon],
            "sole_size_m": list(self.sole_size),
            "hip_positions_m": [list(h) for h in self.hip_positions],
            "leg_reach_m": list(self.leg_reach),
            "step_width_m": self.step_width,
            "root_frame": self.root_frame,
        }
