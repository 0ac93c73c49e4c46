"""What a physics run changes beyond the scenario: the scenario's ``[physics]`` table.

These settings are read without MuJoCo installed (a scenario file can name them anywhere);
only a run with ``plant = "mujoco"`` uses them (:mod:`vhwalkgen.physics.run`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError

__all__ = ["PhysicsSettings", "PLANTS", "SUPPORT_TARGETS", "ESTIMATORS", "SWINGS", "CONTROLLERS"]

#: The plants a scenario can run on: the paper's point mass, or a robot in MuJoCo.
PLANTS = ("point_mass", "mujoco")
#: Where the whole-body IK holds a supporting sole (:attr:`PhysicsSettings.support_target`).
SUPPORT_TARGETS = ("measured", "loaded", "plan", "latched")
#: What the generator plans from (:attr:`PhysicsSettings.estimator`).
ESTIMATORS = ("auto", "kalman", "off")
#: How the whole-body IK's swing target moves (:attr:`PhysicsSettings.swing`).
SWINGS = ("replan", "profile")
#: The whole-body controller (:attr:`PhysicsSettings.controller`).
CONTROLLERS = ("ik", "tsid")


@dataclass(frozen=True)
class PhysicsSettings:
    """The simulated robot's world and sensors (the ``[physics]`` table).

    Attributes:
        timestep: Physics step [s] (the whole-body controller's rate).
        friction: Sliding friction coefficient between the soles and the floor.
        payload: A mass the controller does not know about, on the torso [kg].
        push_duration: An impulse disturbance (``{time, velocity_change}``) becomes a force on the
            pelvis over this long [s]: ``mass * velocity_change / push_duration``.
        noise_position: Standard deviation of the noise on the measured COM position [m].
        noise_velocity: On the measured COM velocity [m/s].
        balance_gain: The COM balance term's gain (:mod:`vhwalkgen.physics.control`).
        seed: Seed of the sensor noise.
        meshes: Load the robot's meshes (for display; the soles are what collides).
        zmp_margin: ``(x, y)`` [m] the generator's ZMP box is the sole's shrunk by this much on
            each side (the robot's ZMP differs from the point mass's: the swing leg's angular
            momentum moves it by several centimetres fore-aft, ROBOT-NOTES); the verdict still
            checks the measured ZMP against the whole sole.
        support_target: Where the whole-body IK holds a supporting sole (:data:`SUPPORT_TARGETS`):
            ``"latched"`` where it was measured when it last carried a tenth of the weight (or,
            not loaded yet, where it touched down: a sole that carries no load does not drift
            along with itself), ``"measured"`` where it is measured, ``"loaded"`` there once it
            carries a tenth of the weight and at the plan's foothold before, ``"plan"`` at the
            plan's foothold.
        estimator: What the generator plans from (:data:`ESTIMATORS`): ``"kalman"`` the COM
            state of the Kalman filter :class:`~vhwalkgen.physics.estimator.ComEstimator` (the
            plan's jerk its known input, the noisy measurement its correction), ``"off"`` the
            measured state as it is, ``"auto"`` the filter when there is sensor noise
            (``noise_position`` or ``noise_velocity`` > 0) and the measurement otherwise.
        swing: The swing foot's target (:data:`SWINGS`): ``"replan"`` horizontally a quintic
            re-planned every tick from the target's own state to the plan's landing now, at rest
            at the touchdown (:class:`~vhwalkgen.physics.swing.SwingReplanner`; a landing that
            moves late is followed without a jump), ``"profile"`` the controller's swing profile
            to the landing now (jumps when the landing moves).
        estimator_acceleration: The filter's process noise: standard deviation of the COM
            acceleration the plan does not predict, constant over a tick [m/s^2].
        controller: The whole-body controller (:data:`CONTROLLERS`): ``"tsid"`` the
            task-space inverse-dynamics QP at every physics step, joint torques only
            (:mod:`vhwalkgen.physics.tsid`); ``"ik"`` the whole-body IK, the inverse dynamics
            of its motion as feed-forward and a joint impedance (:mod:`vhwalkgen.physics.control`).
            ``balance_gain`` is the IK's only; of ``support_target``, ``"tsid"`` uses the
            orientation of a supporting sole (its contact's reference).
        tsid_steps: With ``controller = "tsid"``: the QP is solved every this many physics
            steps, its torques held in between (1: at every step).
    """

    timestep: float = 0.001
    friction: float = 1.0
    payload: float = 0.0
    push_duration: float = 0.05
    noise_position: float = 0.0
    noise_velocity: float = 0.0
    balance_gain: float = 1.0
    seed: int = 0
    meshes: bool = False
    zmp_margin: tuple[float, float] = (0.015, 0.0)
    support_target: str = "latched"
    estimator: str = "auto"
    swing: str = "replan"
    estimator_acceleration: float = 1.0
    controller: str = "tsid"
    tsid_steps: int = 1

    def __post_init__(self) -> None:
        v.real("physics.timestep", self.timestep, minimum=0.0, exclusive=True)
        v.real("physics.friction", self.friction, minimum=0.0, exclusive=True)
        v.real("physics.payload", self.payload, minimum=0.0)
        v.real("physics.push_duration", self.push_duration, minimum=0.0, exclusive=True)
        v.real("physics.noise_position", self.noise_position, minimum=0.0)
        v.real("physics.noise_velocity", self.noise_velocity, minimum=0.0)
        v.real("physics.balance_gain", self.balance_gain, minimum=0.0)
        v.whole("physics.seed", self.seed, minimum=0)
        margin = v.array("physics.zmp_margin", list(self.zmp_margin), (2,))
        if np.any(margin < 0.0):
            raise ConfigError("physics.zmp_margin", list(self.zmp_margin), "two margins >= 0 [m]")
        object.__setattr__(self, "zmp_margin", (float(margin[0]), float(margin[1])))
        if not isinstance(self.meshes, bool):
            raise ConfigError("physics.meshes", self.meshes, "true or false")
        if self.support_target not in SUPPORT_TARGETS:
            raise ConfigError(
                "physics.support_target", self.support_target, f"one of {', '.join(SUPPORT_TARGETS)}"
            )
        if self.estimator not in ESTIMATORS:
            raise ConfigError("physics.estimator", self.estimator, f"one of {', '.join(ESTIMATORS)}")
        if self.swing not in SWINGS:
            raise ConfigError("physics.swing", self.swing, f"one of {', '.join(SWINGS)}")
        if self.controller not in CONTROLLERS:
            raise ConfigError("physics.controller", self.controller, f"one of {', '.join(CONTROLLERS)}")
        object.__setattr__(self, "tsid_steps", v.whole("physics.tsid_steps", self.tsid_steps, minimum=1))
        v.real("physics.estimator_acceleration", self.estimator_acceleration, minimum=0.0, exclusive=True)

    @property
    def filtered(self) -> bool:
        """Whether the generator plans from the Kalman filter's estimate (:attr:`estimator`)."""
        noisy = self.noise_position > 0.0 or self.noise_velocity > 0.0
        return self.estimator == "kalman" or (self.estimator == "auto" and noisy)

    def to_dict(self) -> dict[str, Any]:
        """The ``[physics]`` table."""
        return asdict(self)
