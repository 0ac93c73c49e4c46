"""A robot's MuJoCo model, built from its URDF with ``mujoco.MjSpec`` (the ``physics`` extra).

What :func:`build_model` makes of a :class:`~vhwalkgen.robot.model.RobotModel`:

* the kinematic tree, masses and inertias from the URDF (MuJoCo's own URDF import, every
  ``<visual>`` and ``<collision>`` removed first, fixed joints kept as bodies so that the sole
  frames stay bodies of their own), a free joint on the root link; each joint's armature (rotor
  inertia) that of the Pinocchio model, and no joint damping or dry friction, so that MuJoCo's
  dynamics are the ones the controller's inverse dynamics computes;
* one box per sole, the real contact patch (the description's sole polygon, in the sole frame)
  with its bottom face on the sole frame's plane (inside the foot): the only geometry that collides, and only
  with the terrain (:mod:`vhwalkgen.physics.terrain`);
* the model package's meshes as display-only geometry (``meshes=True``; group 1, no contact,
  no mass);
* per joint, a ``position`` actuator (stiffness ``kp``, damping ``kv``: integrated implicitly by
  the ``implicitfast`` integrator, stable at the 1 ms step however light the link) and a
  ``motor`` (the inverse-dynamics feed-forward and ``kv`` times the reference velocity), their
  sum clamped at the URDF's effort limit (``actuatorfrcrange`` of the joint): the torque the
  joint feels is ``clip(tau_ff + kp (q_ref - q) + kv (v_ref - v), -limit, limit)``.

:class:`PhysicsModel` holds the compiled model and the maps between MuJoCo's ``qpos``/``qvel``
and Pinocchio's ``q``/``v`` (free flyer: MuJoCo ``[x y z qw qx qy qz]`` and world linear
velocity, Pinocchio ``[x y z qx qy qz qw]`` and the linear velocity in the base frame; joints
matched by name).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._extras import require
from vhwalkgen.errors import ConfigError
from vhwalkgen.robot.model import RobotModel
from vhwalkgen.terrain.base import Terrain

__all__ = ["Gains", "PhysicsModel", "build_model", "require_mujoco", "SOLE_THICKNESS"]

Array = NDArray[np.float64]

#: Thickness of the collision box of a sole [m] (its bottom face on the sole frame's plane).
SOLE_THICKNESS = 0.01


def require_mujoco() -> Any:
    """The ``mujoco`` module, or a :class:`ConfigError` saying which extra installs it."""
    return require("mujoco", "physics", "plant", "mujoco")


@dataclass(frozen=True)
class Gains:
    """Joint impedance of the whole-body controller.

    Attributes:
        leg_kp: Leg joints' stiffness [N m/rad].
        leg_kd: Leg joints' damping [N m s/rad].
        upper_kp: Torso, arm, head and gripper joints' stiffness [N m/rad].
        upper_kd: Their damping [N m s/rad].
    """

    leg_kp: float = 2000.0
    leg_kd: float = 80.0
    upper_kp: float = 300.0
    upper_kd: float = 6.0


class PhysicsModel:
    """A compiled MuJoCo model of a robot and the maps to its Pinocchio model.

    Attributes:
        mujoco: The ``mujoco`` module.
        model: ``mujoco.MjModel``.
        robot: The robot (Pinocchio).
        qpos_index: ``(nq - 7,)`` MuJoCo ``qpos`` address of each Pinocchio joint coordinate.
        dof_index: ``(nv - 6,)`` MuJoCo ``qvel`` address of each Pinocchio joint velocity.
        position_actuators: ``(nv - 6,)`` index of each joint's position actuator, Pinocchio order.
        motor_actuators: ``(nv - 6,)`` index of each joint's motor, Pinocchio order.
        sole_geoms: Left and right sole box geom ids.
        sole_bodies: Left and right bodies carrying them.
        root_body: The free-floating root body's id.
        effort: ``(nv - 6,)`` torque limits [N m], Pinocchio order.
        kp, kd: ``(nv - 6,)`` the joint impedance, Pinocchio order.
        legs: ``(nv - 6,)`` whether each joint is a leg joint.
    """

    def __init__(self, mujoco: Any, model: Any, robot: RobotModel, gains: Gains) -> None:
        self.mujoco, self.model, self.robot = mujoco, model, robot
        pm = robot.model
        names = [pm.names[j] for j in range(2, pm.njoints)]
        self.qpos_index = np.array([model.jnt_qposadr[model.joint(n).id] for n in names])
        self.dof_index = np.array([model.jnt_dofadr[model.joint(n).id] for n in names])
        self.position_actuators = np.array([model.actuator(f"{n}_position").id for n in names])
        self.motor_actuators = np.array([model.actuator(f"{n}_motor").id for n in names])
        self.sole_geoms = (model.geom("left_sole_box").id, model.geom("right_sole_box").id)
        self.sole_bodies = tuple(int(model.geom_bodyid[g]) for g in self.sole_geoms)
        self.root_body = model.body(robot.description.root_frame).id
        self.effort = np.array(robot.description.joints.torque, dtype=float)
        legs = {pm.idx_vs[j] - 6 for chain in robot.leg_joints for j in chain}
        self.legs = np.array([i in legs for i in range(pm.nv - 6)])
        self.kp = np.where(self.legs, gains.leg_kp, gains.upper_kp)
        self.kd = np.where(self.legs, gains.leg_kd, gains.upper_kd)

    def to_pinocchio(self, qpos: Array, qvel: Array) -> tuple[Array, Array]:
        """MuJoCo ``qpos``, ``qvel`` to Pinocchio ``q`` ``(nq,)``, ``v`` ``(nv,)``."""
        pm = self.robot.model
        q = np.empty(pm.nq)
        v = np.empty(pm.nv)
        q[:3] = qpos[:3]
        w, x, y, z = qpos[3:7]
        q[3:7] = (x, y, z, w)
        q[7:] = qpos[self.qpos_index]
        rotation = _rotation(qpos[3:7])
        v[:3] = rotation.T @ qvel[:3]
        v[3:6] = qvel[3:6]
        v[6:] = qvel[self.dof_index]
        return q, v

    def to_mujoco(self, q: Array, v: Array | None = None) -> tuple[Array, Array]:
        """Pinocchio ``q`` (and ``v``) to MuJoCo ``qpos`` ``(nq,)``, ``qvel`` ``(nv,)``."""
        qpos = np.zeros(self.model.nq)
        qvel = np.zeros(self.model.nv)
        qpos[:3] = q[:3]
        x, y, z, w = q[3:7]
        qpos[3:7] = (w, x, y, z)
        qpos[self.qpos_index] = q[7:]
        if v is not None:
            qvel[:3] = _rotation(qpos[3:7]) @ v[:3]
            qvel[3:6] = v[3:6]
            qvel[self.dof_index] = v[6:]
        return qpos, qvel


def _rotation(quat_wxyz: Array) -> Array:
    w, x, y, z = np.asarray(quat_wxyz, dtype=float).tolist()  # (Python floats: the same arithmetic, faster)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _urdf_path(robot: RobotModel) -> Path:
    path = getattr(robot, "urdf", None)
    if path is None:
        raise ConfigError("plant", "mujoco", f"a robot whose URDF file is known ({robot.description.name})")
    return Path(path)


def _package_root(urdf: Path) -> Path:
    """The folder that ``package://NAME/...`` resolves against (the parent holding NAME)."""
    for parent in urdf.parents:
        if (parent / "robots").is_dir() and parent.name.endswith("-data"):
            return parent.parent
    return urdf.parent.parent.parent.parent


def _resolve(filename: str, urdf: Path) -> Path:
    if filename.startswith("package://"):
        return _package_root(urdf) / filename[len("package://") :]
    path = Path(filename)
    return path if path.is_absolute() else urdf.parent / path


def _stripped_urdf(text: str) -> tuple[str, list[tuple[str, str, str, str]]]:
    """The URDF without visuals, collisions, transmissions and gazebo tags, and its visual meshes.

    Returns:
        The URDF text, with a ``<mujoco>`` compiler tag, and ``(link, file, xyz, rpy)`` per
        visual mesh.
    """
    root = ET.fromstring(text)
    meshes = []
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            origin = visual.find("origin")
            if mesh is not None:
                xyz = origin.get("xyz", "0 0 0") if origin is not None else "0 0 0"
                rpy = origin.get("rpy", "0 0 0") if origin is not None else "0 0 0"
                meshes.append((link.get("name", ""), mesh.get("filename", ""), xyz, rpy))
            link.remove(visual)
        for collision in link.findall("collision"):
            link.remove(collision)
    for tag in ("transmission", "gazebo"):
        for element in root.findall(tag):
            root.remove(element)
    compiler = ET.SubElement(ET.SubElement(root, "mujoco"), "compiler")
    compiler.attrib.update(
        {"fusestatic": "false", "discardvisual": "false", "balanceinertia": "true", "angle": "radian"}
    )
    return ET.tostring(root, encoding="unicode"), meshes


def build_model(
    robot: RobotModel,
    terrain: Terrain,
    *,
    area: tuple[float, float, float, float] = (-1.0, 6.0, -2.0, 2.0),
    timestep: float = 0.001,
    friction: float = 1.0,
    payload: float = 0.0,
    meshes: bool = False,
    gains: Gains | None = None,
) -> PhysicsModel:
    """The MuJoCo model of ``robot`` on ``terrain`` (see the module's notes).

    Args:
        robot: The robot (its URDF is read again, by MuJoCo).
        terrain: The floor (:func:`vhwalkgen.physics.terrain.add_terrain`).
        area: ``(x_min, x_max, y_min, y_max)`` [m] the terrain geometry covers.
        timestep: Physics step [s].
        friction: Sliding friction coefficient of the soles on the floor.
        payload: An unmodelled mass on the torso [kg] (a box on the root link's top; 0: none).
        meshes: Add the model package's meshes for display.
        gains: The joint impedance (default :class:`Gains`).
    """
    from vhwalkgen.physics.terrain import add_terrain

    mujoco = require_mujoco()
    gains = gains or Gains()
    urdf = _urdf_path(robot)
    text, visuals = _stripped_urdf(urdf.read_text(encoding="utf-8"))
    spec = mujoco.MjSpec.from_string(text)
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    description = robot.description
    root = spec.body(description.root_frame)
    root.add_freejoint(name="root")
    pm = robot.model
    for k, side in enumerate(("left", "right")):
        frame = pm.frames[robot.sole_ids[k]]
        body, placement = _sole_body(spec, robot, frame)
        polygon = np.asarray(description.sole_polygon)
        (x0, y0), (x1, y1) = polygon.min(axis=0), polygon.max(axis=0)
        centre = placement.act(np.array([(x0 + x1) / 2, (y0 + y1) / 2, SOLE_THICKNESS / 2]))
        quat = _quat_wxyz(placement.rotation)
        body.add_geom(
            name=f"{side}_sole_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[(x1 - x0) / 2, (y1 - y0) / 2, SOLE_THICKNESS / 2],
            pos=centre,
            quat=quat,
            friction=[friction, 0.005, 0.0001],
            contype=1,
            conaffinity=0,
            condim=3,
            mass=0.0,
            group=2,
            rgba=[0.9, 0.4, 0.1, 1.0],
        )
    if payload > 0.0:  # a 0.2 x 0.2 x 0.1 m box of uniform density, welded on top of the root link
        half = np.array([0.1, 0.1, 0.05])
        load = root.add_body(name="payload", pos=[0.0, 0.0, 0.25])
        load.mass = payload
        load.inertia = (payload / 3.0) * np.array(
            [half[1] ** 2 + half[2] ** 2, half[0] ** 2 + half[2] ** 2, half[0] ** 2 + half[1] ** 2]
        )
        load.explicitinertial = True
        load.add_geom(
            name="payload",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=half,
            contype=0,
            conaffinity=0,
            mass=0.0,
            rgba=[0.8, 0.1, 0.1, 1.0],
        )
    if meshes:
        for index, (link, filename, xyz, rpy) in enumerate(visuals):
            path = _resolve(filename, urdf)
            if not path.is_file() or path.suffix.lower() not in (".stl", ".obj"):
                continue
            mesh = spec.add_mesh(name=f"visual_{index}", file=str(path))
            mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
            r, p, y = (float(a) for a in rpy.split())
            spec.body(link).add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"visual_{index}",
                pos=[float(a) for a in xyz.split()],
                quat=_quat_wxyz(_rpy(r, p, y)),
                contype=0,
                conaffinity=0,
                group=1,
                mass=0.0,
                density=0.0,
            )
    for j in range(2, pm.njoints):
        name = pm.names[j]
        index = pm.idx_vs[j] - 6
        joint = spec.joint(name)
        joint.damping, joint.frictionloss = (
            [0.0, 0.0, 0.0],
            0.0,
        )  # (the URDF's <dynamics>: not in the model's ID)
        joint.armature = float(pm.armature[pm.idx_vs[j]])  # the rotor inertia Pinocchio's model carries
        limit = float(description.joints.torque[index])
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.actfrcrange = [-limit, limit]
        leg = any(j in chain for chain in robot.leg_joints)
        kp = gains.leg_kp if leg else gains.upper_kp
        kd = gains.leg_kd if leg else gains.upper_kd
        joint_trn = mujoco.mjtTrn.mjTRN_JOINT
        position = spec.add_actuator(name=f"{name}_position", target=name, trntype=joint_trn)
        position.set_to_position(kp=kp, kv=kd)
        spec.add_actuator(name=f"{name}_motor", target=name, trntype=joint_trn)
    add_terrain(spec, mujoco, terrain, area, friction)
    model = spec.compile()
    return PhysicsModel(mujoco, model, robot, gains)


def _sole_body(spec: Any, robot: RobotModel, frame: Any) -> tuple[Any, Any]:
    """The MuJoCo body a sole frame lives on and the frame's placement in that body.

    A sole frame that is a URDF link is a body of its own (fixed joints are kept); a frame the
    robot model added on the contact plane (``<link>_sole``) lives on its link's body.
    """
    if _has_body(spec, frame.name):
        return spec.body(frame.name), robot.pin.SE3.Identity()
    link = re.sub(r"_sole$", "", frame.name)
    if not _has_body(spec, link):
        raise ConfigError("robot.sole_frames", frame.name, "a link of the URDF (or a frame on one)")
    parent = robot.model.frames[robot.model.getFrameId(link)]
    return spec.body(link), parent.placement.actInv(frame.placement)


def _has_body(spec: Any, name: str) -> bool:
    return any(b.name == name for b in spec.bodies)


def _rpy(r: float, p: float, y: float) -> Array:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _quat_wxyz(rotation: Array) -> list[float]:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(rotation)).as_quat()
    return [float(w), float(x), float(y), float(z)]
