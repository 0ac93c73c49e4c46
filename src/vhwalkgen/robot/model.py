"""Robot models read from a URDF with Pinocchio (the ``robot`` extra), and their descriptions.

:func:`load_robot` gives a :class:`RobotModel`: the Pinocchio model with a free-flyer root, its
reference posture, and the :class:`~vhwalkgen.robot.description.RobotDescription` measured from
it. Presets (:data:`PRESETS`) come from ``example-robot-data`` (the ``example-robot-data-loaders``
wheel, which ships the URDFs and meshes; nothing is downloaded at run time): ``talos`` and ``g1``
(Unitree G1, 29 DoF). A user's own robot is a short TOML file naming what a URDF does not say
(see :func:`load_robot` and docs/robot.md).

What is measured, and how:

* mass: the links' masses summed;
* sole patch: the collision geometry attached to the sole frame's link, expressed in the sole
  frame, its points within 2 mm of the lowest one, and their bounding box (a rectangle);
  when that lowest point is more than 1 mm below the frame (a sole frame at the ankle, as on
  the G1), a frame ``<frame>_sole`` parallel to it on the contact plane is added to the model
  and used as the sole frame;
* standing COM height: the reference posture with every leg joint at 0 (straight legs), COM
  height above the mean of the soles;
* hips: the first joint of each leg (the root-to-sole chain) in the root frame, straight legs;
* leg reach: hip joint to sole frame, straight (max) and with the knee at its flexion limit (min).
"""

from __future__ import annotations

import functools
import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._extras import require
from vhwalkgen.errors import ConfigError
from vhwalkgen.robot.description import JointLimits, RobotDescription

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["RobotModel", "load_robot", "load_preset", "PRESETS", "require_pinocchio", "Preset"]

Array = NDArray[np.float64]

#: Points of the sole's collision geometry within this height of its lowest point form the patch [m].
PATCH_TOLERANCE = 0.002
#: A lowest point farther than this below the sole frame gets a frame on the contact plane [m].
SOLE_PLANE_TOLERANCE = 0.001


@dataclass(frozen=True)
class Preset:
    """A robot of ``example-robot-data`` and what its URDF does not say.

    Attributes:
        loader: The name ``example_robot_data.load`` takes.
        sole_frames: Left and right sole frames (or the ankle link whose geometry is the sole).
        knee_joints: Left and right knee joints.
        knee_bend: The walking COM's drop below the straight-leg standing height [m].
        step_width: The lateral distance between the feet it walks with [m], or ``None`` for
            the scenario's.
    """

    loader: str
    sole_frames: tuple[str, str]
    knee_joints: tuple[str, str]
    knee_bend: float
    step_width: float | None = None


#: The shipped robots. Talos: knee bend 0.10 m (COM 0.831 m above the soles, between its
#: half-sitting pose, 0.877 m, and the paper's 0.8 m, where its knees near their torque limit;
#: with less bend the rear leg straightens to ~9 deg on the sine floor's rising steps and its
#: near-singular swing moves the multibody ZMP out of the sole, docs/robot.md), the scenario's
#: step width. G1: 0.06 m, step width 0.13 m (its hips are 0.129 m apart and its sole 0.06 m
#: wide: with the scenarios' 0.2 m the point mass cannot carry its ZMP from sole to sole,
#: docs/robot.md).
PRESETS: dict[str, Preset] = {
    "talos": Preset(
        "talos", ("left_sole_link", "right_sole_link"), ("leg_left_4_joint", "leg_right_4_joint"), 0.10
    ),
    "g1": Preset(
        "g1",
        ("left_ankle_roll_link", "right_ankle_roll_link"),
        ("left_knee_joint", "right_knee_joint"),
        0.06,
        step_width=0.13,
    ),
}


def load_preset(spec: str) -> Any:
    """``example_robot_data``'s robot wrapper of preset ``spec`` (ConfigError: the extra missing)."""
    try:
        import example_robot_data
    except ImportError:
        raise ConfigError(
            "robot", spec, "the robot extra installed: pip install 'vhwalkgen[robot]'"
        ) from None
    return example_robot_data.load(PRESETS[spec].loader)


def require_pinocchio() -> Any:
    """The ``pinocchio`` module, or a :class:`ConfigError` saying which extra installs it."""
    return require("pinocchio", "robot", "robot", "pin, example-robot-data-loaders")


class RobotModel:
    """A Pinocchio model with a free-flyer root, its reference posture and its description.

    Args:
        model: The Pinocchio model (free-flyer root joint first).
        collision: Its collision geometry model (for the sole patch), or ``None``.
        reference: ``(nq,)`` reference posture (arms and torso of the whole-body IK).
        name: Robot name.
        sole_frames: Left and right sole frame (see the module's notes on the contact plane).
        knee_joints: Left and right knee joints.
        knee_bend: See :class:`RobotDescription` [m].
        step_width: See :class:`RobotDescription` [m].
        source: Where the model comes from.
        version: Its version.
        sole_polygon: ``(K, 2)`` sole patch in the sole frame [m], when the collision geometry
            does not give it.
        urdf: The URDF file it was read from (the physics plant reads it again), if known.
    """

    def __init__(
        self,
        model: Any,
        collision: Any,
        reference: Array,
        *,
        name: str,
        sole_frames: tuple[str, str],
        knee_joints: tuple[str, str],
        knee_bend: float,
        step_width: float | None = None,
        source: str,
        version: str = "",
        sole_polygon: Array | None = None,
        urdf: str | None = None,
    ) -> None:
        pin = require_pinocchio()
        self.urdf = urdf
        self.pin = pin
        self.model = model
        for frame in sole_frames:
            if not model.existFrame(frame):
                raise ConfigError("robot.sole_frames", frame, "a frame of the URDF")
        for joint in knee_joints:
            if not model.existJointName(joint):
                raise ConfigError("robot.knee_joints", joint, "a joint of the URDF")
        if model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ConfigError("robot", name, "a model with a free-flyer root joint")
        self.reference = np.array(reference, dtype=float)
        if self.reference.shape != (model.nq,):
            raise ConfigError("robot.reference", self.reference.shape, f"({model.nq},) joint positions")
        frames = list(sole_frames)
        polygons = []
        for k, frame in enumerate(sole_frames):
            points = _sole_points(pin, model, collision, frame)
            if points is None:
                if sole_polygon is None:
                    raise ConfigError(
                        "robot.sole_polygon", None, f"the sole's corners: {frame} has no collision geometry"
                    )
                polygons.append(np.asarray(sole_polygon, dtype=float))
                continue
            low = float(points[:, 2].min())
            patch = points[points[:, 2] <= low + PATCH_TOLERANCE]
            if low < -SOLE_PLANE_TOLERANCE:  # the frame is above the sole: add one on the contact plane
                fid = model.getFrameId(frame)
                placement = model.frames[fid].placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, low]))
                frames[k] = f"{frame}_sole"
                model.addFrame(
                    pin.Frame(
                        frames[k], model.frames[fid].parentJoint, fid, placement, pin.FrameType.OP_FRAME
                    )
                )
            (x0, y0), (x1, y1) = patch[:, :2].min(axis=0), patch[:, :2].max(axis=0)
            polygons.append(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
        self.data = model.createData()
        self.sole_ids = tuple(model.getFrameId(f) for f in frames)
        self.knee_q = tuple(model.idx_qs[model.getJointId(j)] for j in knee_joints)
        # Leg chains: joints between the root and each sole.
        self.leg_joints = tuple(
            [j for j in model.supports[model.frames[i].parentJoint] if j > 1] for i in self.sole_ids
        )
        # Symmetric patch (the two soles are mirror images): the box that both soles contain.
        left, right = polygons
        x0 = max(left[:, 0].min(), right[:, 0].min())
        x1 = min(left[:, 0].max(), right[:, 0].max())
        half = min(left[:, 1].max(), -left[:, 1].min(), right[:, 1].max(), -right[:, 1].min())
        polygon = ((x0, -half), (x1, -half), (x1, half), (x0, half))
        names = tuple(model.names[j] for j in range(2, model.njoints))
        iq = [model.idx_qs[j] for j in range(2, model.njoints)]
        iv = [model.idx_vs[j] for j in range(2, model.njoints)]
        limits = JointLimits(
            names,
            tuple(model.lowerPositionLimit[iq]),
            tuple(model.upperPositionLimit[iq]),
            tuple(model.velocityLimit[iv]),
            tuple(model.effortLimit[iv]),
        )
        straight = self.straight_legs()
        com = pin.centerOfMass(model, self.data, straight)
        pin.framesForwardKinematics(model, self.data, straight)
        soles = [self.data.oMf[i].translation.copy() for i in self.sole_ids]
        standing = float(com[2] - 0.5 * (soles[0][2] + soles[1][2]))
        root = self.data.oMi[1]
        hips = [root.actInv(self.data.oMi[chain[0]].translation) for chain in self.leg_joints]
        longest = min(
            float(np.linalg.norm(self.data.oMi[c[0]].translation - s))
            for c, s in zip(self.leg_joints, soles, strict=True)
        )
        bent = straight.copy()
        for qk in self.knee_q:  # the knee at its flexion limit
            bent[qk] = self.knee_flexion_limit(qk)
        pin.framesForwardKinematics(model, self.data, bent)
        shortest = max(
            float(np.linalg.norm(self.data.oMi[c[0]].translation - self.data.oMf[i].translation))
            for c, i in zip(self.leg_joints, self.sole_ids, strict=True)
        )
        self.description = RobotDescription(
            name=name,
            mass=float(sum(inertia.mass for inertia in model.inertias)),
            standing_com_height=standing,
            knee_bend=knee_bend,
            step_width=step_width,
            sole_frames=(frames[0], frames[1]),
            sole_polygon=polygon,
            hip_positions=(tuple(hips[0]), tuple(hips[1])),
            leg_reach=(shortest, longest),
            joints=limits,
            knee_joints=knee_joints,
            root_frame=_root_link(model),
            source=source,
            version=version,
        )

    def knee_flexion_limit(self, qk: int) -> float:
        """The flexion limit [rad] of the knee at configuration index ``qk``.

        Its limit of the larger magnitude (knees bend one way; the other limit is near straight).
        """
        low, high = self.model.lowerPositionLimit[qk], self.model.upperPositionLimit[qk]
        return float(high if abs(high) >= abs(low) else low)

    def straight_legs(self) -> Array:
        """The reference posture with every leg joint at 0, the root at the origin."""
        q = self.reference.copy()
        q[:7] = [0, 0, 0, 0, 0, 0, 1]
        for chain in self.leg_joints:
            for j in chain:
                q[self.model.idx_qs[j]] = 0.0
        return q

    @property
    def actuated_q(self) -> slice:
        """The actuated joints' entries of a configuration (after the free flyer's 7)."""
        return slice(7, self.model.nq)


def _root_link(model: Any) -> str:
    """The link the free-flyer joint moves (the first body frame on joint 1)."""
    for frame in model.frames:
        if frame.parentJoint == 1 and frame.type == frame.type.BODY:
            return str(frame.name)
    return str(model.names[1])


def _sole_points(pin: Any, model: Any, collision: Any, frame: str) -> Array | None:
    """``(P, 3)`` points of the collision geometry on the sole frame's joint, in the sole frame."""
    if collision is None:
        return None
    fid = model.getFrameId(frame)
    joint = model.frames[fid].parentJoint
    sole = model.frames[fid].placement  # in the joint's frame
    out = []
    for geom in collision.geometryObjects:
        if geom.parentJoint != joint:
            continue
        shape = geom.geometry
        local: Array
        if hasattr(shape, "vertices"):
            local = np.asarray(shape.vertices(), dtype=float)
        elif hasattr(shape, "radius") and not hasattr(shape, "halfLength"):  # a sphere: its bottom
            local = np.zeros((1, 3))
        elif hasattr(shape, "halfSide"):
            h = np.asarray(shape.halfSide)
            local = np.array(
                [[sx * h[0], sy * h[1], sz * h[2]] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
            )
        else:
            continue
        placement = sole.actInv(geom.placement)  # geometry in the sole frame
        points = local @ placement.rotation.T + placement.translation
        if hasattr(shape, "radius") and not hasattr(shape, "vertices") and not hasattr(shape, "halfLength"):
            points = points - np.array([0.0, 0.0, float(shape.radius)])
        out.append(points)
    return np.vstack(out) if out else None


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return ""


@functools.lru_cache(maxsize=8)
def load_robot(spec: str) -> RobotModel:
    """A robot by preset name (:data:`PRESETS`: ``talos``, ``g1``) or from a TOML file.

    The TOML file names the URDF and what it does not say::

        name = "mybot"
        urdf = "mybot.urdf"                 # relative to the TOML file
        sole_frames = ["l_sole", "r_sole"]  # frames on (or links above) the soles
        knee_joints = ["l_knee", "r_knee"]
        knee_bend = 0.06                    # [m] walking COM below the straight-leg height
        step_width = 0.15                   # optional [m]: the feet's distance (default: the scenario's)
        # optional:
        package_dirs = ["."]                # where the URDF's package:// meshes are
        sole_polygon = [[-0.1, -0.05], [0.1, -0.05], [0.1, 0.05], [-0.1, 0.05]]  # [m], sole frame
        reference = { l_knee = 0.3 }        # joint positions [rad] of the reference posture

    Raises:
        ConfigError: Unknown preset, unreadable file, a missing key or frame, or the ``robot``
            extra not installed.
    """
    pin = require_pinocchio()
    if spec in PRESETS:
        preset = PRESETS[spec]
        wrapper = load_preset(spec)
        return RobotModel(
            wrapper.model,
            wrapper.collision_model,
            np.asarray(wrapper.q0, dtype=float),
            name=spec,
            sole_frames=preset.sole_frames,
            knee_joints=preset.knee_joints,
            knee_bend=preset.knee_bend,
            step_width=preset.step_width,
            source="example-robot-data",
            version=_version("example-robot-data"),
            urdf=str(wrapper.urdf),
        )
    path = Path(spec)
    if path.suffix != ".toml" or not path.is_file():
        raise ConfigError("robot", spec, f"a preset ({', '.join(sorted(PRESETS))}) or a robot TOML file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ConfigError("robot", spec, f"a readable robot TOML file ({error})") from None
    known = {
        "name",
        "urdf",
        "sole_frames",
        "knee_joints",
        "knee_bend",
        "step_width",
        "package_dirs",
        "sole_polygon",
        "reference",
    }
    for key in sorted(set(data) - known):
        raise ConfigError(f"robot.{key}", data[key], f"one of {sorted(known)}")
    for key in ("urdf", "sole_frames", "knee_joints", "knee_bend"):
        if key not in data:
            raise ConfigError(f"robot.{key}", None, f"a value (robot file {path.name})")
    urdf = path.parent / str(data["urdf"])
    if not urdf.is_file():
        raise ConfigError("robot.urdf", str(data["urdf"]), "a URDF file (relative to the robot file)")
    dirs = [str(path.parent / d) for d in data.get("package_dirs", ["."])]
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    try:
        collision = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION, package_dirs=dirs)
    except (ValueError, RuntimeError, OSError) as error:  # (then sole_polygon must be given)
        collision, why = None, str(error)
    else:
        why = ""
    if collision is None and "sole_polygon" not in data:
        raise ConfigError(
            "robot.sole_polygon", None, f"the sole's corners: the collision geometry did not load ({why})"
        )
    reference = pin.neutral(model)
    for joint, value in dict(data.get("reference", {})).items():
        if not model.existJointName(joint):
            raise ConfigError(f"robot.reference.{joint}", value, "a joint of the URDF")
        reference[model.idx_qs[model.getJointId(joint)]] = float(value)
    return RobotModel(
        model,
        collision,
        reference,
        name=str(data.get("name", path.stem)),
        sole_frames=tuple(data["sole_frames"]),
        knee_joints=tuple(data["knee_joints"]),
        knee_bend=float(data["knee_bend"]),
        step_width=data.get("step_width"),
        source=urdf.name,
        version="",
        sole_polygon=None if "sole_polygon" not in data else np.asarray(data["sole_polygon"], dtype=float),
        urdf=str(urdf),
    )
