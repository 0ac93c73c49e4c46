"""The robot of a run (``joints.csv``) in the 3D viewer: its visual meshes posed tick by tick.

The model comes from where the run's robot came from (``summary["scenario"]["robot"]``): a preset
through ``example_robot_data`` (which ships the URDFs and meshes: nothing is downloaded), or a
robot TOML file (its ``urdf`` and ``package_dirs``). Pinocchio builds the visual geometry model;
every link that carries geometry becomes a scene node ``/robot/<link>`` posed at the link's frame
(:func:`pinocchio.framesForwardKinematics` of the row of ``joints.csv``), with its meshes as
children at their fixed placements in that frame. The sole frames of the description are nodes
too (``/robot/<sole frame>``, small axes). All poses are computed once, when the viewer opens.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._extras import tomllib
from vhwalkgen.errors import ConfigError

__all__ = ["RobotView", "robot_of_run", "read_joints", "visual_model", "configurations", "JOINTS_FILE"]

Array = NDArray[np.float64]

JOINTS_FILE = "joints.csv"
BASE = ("base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw")


def read_joints(path: Path) -> tuple[list[str], Array]:
    """``joints.csv``: the joint names (after ``t`` and the base pose) and the ``(T, 8 + J)`` rows.

    Raises:
        ConfigError: Not a joints file (header or rows).
    """
    try:
        with open(path, encoding="utf-8", newline="") as handle:
            header = next(csv.reader(handle))
            rows = np.loadtxt(handle, delimiter=",", ndmin=2)
    except (OSError, StopIteration, ValueError, UnicodeDecodeError) as error:
        raise ConfigError("joints file", str(path), f"a readable joints.csv ({error})") from None
    if tuple(header[:8]) != ("t", *BASE) or rows.shape[1] != len(header):
        raise ConfigError("joints file", str(path), f"the header t,{','.join(BASE)},<joints> and full rows")
    return header[8:], rows


def visual_model(spec: str) -> tuple[Any, Any]:
    """The Pinocchio model (free-flyer root) and visual geometry model of a robot.

    Args:
        spec: A preset name (``talos``, ``g1``) or a robot TOML file, as a scenario names it.

    Raises:
        ConfigError: Pinocchio or example-robot-data missing, or a robot it cannot load.
    """
    from vhwalkgen.robot.model import PRESETS, load_preset, require_pinocchio

    pin = require_pinocchio()
    if spec in PRESETS:
        wrapper = load_preset(spec)
        return wrapper.model, wrapper.visual_model
    path = Path(spec)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        urdf = path.parent / str(data["urdf"])
        dirs = [str(path.parent / d) for d in data.get("package_dirs", ["."])]
        model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
        visual = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.VISUAL, package_dirs=dirs)
    except (
        OSError,
        KeyError,
        ValueError,
        RuntimeError,
        UnicodeDecodeError,
        tomllib.TOMLDecodeError,
    ) as error:
        raise ConfigError(
            "robot", spec, f"a preset or a robot TOML file with a loadable URDF ({error})"
        ) from None
    return model, visual


def configurations(model: Any, names: list[str], rows: Array) -> Array:
    """``(T, nq)`` Pinocchio configurations of the rows of ``joints.csv`` (joints by name).

    Joints of the model that the file does not name stay at their neutral position.

    Raises:
        ConfigError: A joint of the file that the model lacks, or one with more than one coordinate.
    """
    from vhwalkgen.robot.model import require_pinocchio

    pin = require_pinocchio()
    q = np.tile(pin.neutral(model), (len(rows), 1))
    q[:, :7] = rows[:, 1:8]
    for k, name in enumerate(names):
        if not model.existJointName(name):
            raise ConfigError("joints.csv", name, "a joint of the robot's URDF")
        j = model.getJointId(name)
        angle = rows[:, 8 + k]
        if model.nqs[j] == 1:
            q[:, model.idx_qs[j]] = angle
        elif model.nqs[j] == 2:  # continuous joint: (cos, sin)
            q[:, model.idx_qs[j]], q[:, model.idx_qs[j] + 1] = np.cos(angle), np.sin(angle)
        else:
            raise ConfigError("joints.csv", name, "a joint with one coordinate")
    return q


def _mesh(geometry: Any) -> tuple[NDArray[np.float32], NDArray[np.uint32]] | None:
    """Vertices and faces of a geometry object in its own frame (``None``: nothing to draw)."""
    import trimesh

    path = Path(geometry.meshPath)
    shape = geometry.geometry
    kind = type(shape).__name__
    if path.is_file():
        try:
            mesh = trimesh.load(str(path), force="mesh")
        except (ValueError, OSError, KeyError, IndexError):
            return None
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            return None
        vertices = np.asarray(mesh.vertices) * np.asarray(geometry.meshScale)
        return vertices.astype(np.float32), np.asarray(mesh.faces, dtype=np.uint32)
    if kind == "Box":
        mesh = trimesh.creation.box(extents=2.0 * np.asarray(shape.halfSide))
    elif kind == "Cylinder":
        mesh = trimesh.creation.cylinder(radius=shape.radius, height=2.0 * shape.halfLength)
    elif kind == "Sphere":
        mesh = trimesh.creation.icosphere(radius=shape.radius, subdivisions=2)
    else:
        return None
    return np.asarray(mesh.vertices, dtype=np.float32), np.asarray(mesh.faces, dtype=np.uint32)


def _wxyz(rotations: Array) -> Array:
    """``(N, 4)`` unit quaternions ``(w, x, y, z)`` of ``(N, 3, 3)`` rotation matrices."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(rotations).as_quat()
    return np.column_stack([xyzw[:, 3], xyzw[:, :3]])


class RobotView:
    """The robot's meshes in a viser scene, posed at a tick of ``joints.csv``.

    Args:
        server: The viser server.
        spec: The robot as the scenario names it (preset or TOML file).
        names: Joint names of ``joints.csv``.
        rows: Its ``(T, 8 + J)`` rows.
        sole_frames: Frames drawn as small axes (the description's soles), when the model has them.

    Attributes:
        links: The posed nodes' names (``/robot/<frame>``) in order.
        positions: ``(T, L, 3)`` world position of each node at each tick [m].
        wxyz: ``(T, L, 4)`` their orientations.
        handles: The viser handles of the nodes, by node name.
        meshes: The viser handles of the meshes.
    """

    def __init__(
        self, server: Any, spec: str, names: list[str], rows: Array, sole_frames: tuple[str, ...] = ()
    ) -> None:
        from vhwalkgen.robot.model import require_pinocchio

        pin = require_pinocchio()
        model, visual = visual_model(spec)
        self.model = model
        q = configurations(model, names, rows)
        self.q = q
        frames: list[int] = []
        for geometry in visual.geometryObjects:
            if geometry.parentFrame < model.nframes and geometry.parentFrame not in frames:
                frames.append(int(geometry.parentFrame))
        for name in sole_frames:
            if model.existFrame(name) and model.getFrameId(name) not in frames:
                frames.append(int(model.getFrameId(name)))
        self.links = [f"/robot/{model.frames[f].name}" for f in frames]
        data = model.createData()
        ticks, count = len(q), len(frames)
        self.positions = np.zeros((ticks, count, 3))
        rotations = np.zeros((ticks, count, 3, 3))
        for k in range(ticks):
            pin.framesForwardKinematics(model, data, q[k])
            for i, f in enumerate(frames):
                self.positions[k, i] = data.oMf[f].translation
                rotations[k, i] = data.oMf[f].rotation
        self.wxyz = _wxyz(rotations.reshape(-1, 3, 3)).reshape(ticks, count, 4)
        scene = server.scene
        self.server = server
        self.root = scene.add_frame("/robot", show_axes=False)
        self.handles: dict[str, Any] = {}
        for i, f in enumerate(frames):
            is_sole = model.frames[f].name in sole_frames
            self.handles[self.links[i]] = scene.add_frame(
                self.links[i],
                show_axes=is_sole,
                axes_length=0.08,
                axes_radius=0.004,
                position=self.positions[0, i] if ticks else (0.0, 0.0, 0.0),
                wxyz=self.wxyz[0, i] if ticks else (1.0, 0.0, 0.0, 0.0),
            )
        self.meshes: list[Any] = []
        for geometry in visual.geometryObjects:
            f = int(geometry.parentFrame)
            if f not in frames:
                continue
            drawn = _mesh(geometry)
            if drawn is None:
                continue
            # The geometry's placement is in its parent joint's frame; the node is the link frame.
            local = model.frames[f].placement.inverse() * geometry.placement
            colour = tuple(int(round(255 * float(c))) for c in np.asarray(geometry.meshColor)[:3])
            placement = {
                "position": tuple(float(x) for x in local.translation),
                "wxyz": tuple(float(x) for x in _wxyz(local.rotation[None])[0]),
            }
            name = f"{self.links[frames.index(f)]}/{geometry.name}"
            shading = {"color": colour, "cast_shadow": False, "receive_shadow": False}
            self.meshes.append(scene.add_mesh_simple(name, drawn[0], drawn[1], **shading, **placement))

    @property
    def ticks(self) -> int:
        """Rows of ``joints.csv``."""
        return len(self.q)

    def pose(self, link: str, tick: int) -> tuple[Array, Array]:
        """World position and ``(w, x, y, z)`` of node ``link`` (``/robot/<frame>``) at ``tick``."""
        i = self.links.index(link)
        return self.positions[tick, i], self.wxyz[tick, i]

    def show(self, tick: int) -> None:
        """Pose every node at ``tick`` (clipped to the file's rows)."""
        if not self.ticks:
            return
        tick = int(np.clip(tick, 0, self.ticks - 1))
        with self.server.atomic():
            for i, link in enumerate(self.links):
                handle = self.handles[link]
                handle.position = self.positions[tick, i]
                handle.wxyz = self.wxyz[tick, i]

    @property
    def visible(self) -> bool:
        """Whether the robot is shown."""
        return bool(self.root.visible)

    @visible.setter
    def visible(self, value: bool) -> None:
        self.root.visible = value


def robot_of_run(folder: Path, summary: dict[str, Any], server: Any) -> RobotView | None:
    """The robot of a run folder with ``joints.csv`` in ``server``'s scene (``None``: no joints.csv).

    Raises:
        ConfigError: A joints file or robot that cannot be read, or Pinocchio missing.
    """
    path = Path(folder) / JOINTS_FILE
    if not path.is_file():
        return None
    robot = summary.get("robot") or {}
    spec = str(summary.get("scenario", {}).get("robot") or robot.get("name") or "")
    if not spec:
        raise ConfigError("summary.robot", None, "the robot's name (a run folder with joints.csv)")
    names, rows = read_joints(path)
    soles = tuple(robot.get("description", {}).get("sole_frames", ()))
    return RobotView(server, spec, names, rows, soles)
