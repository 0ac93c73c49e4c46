"""An interactive 3D viewer in the browser (viser, the ``view`` extra).

* :class:`RunViewer`: a run folder replayed, with a time slider, play/pause and speed
  (``vhwalkgen view RUN_DIR``).
* :class:`vhwalkgen.viz.live.LiveViewer`: the same scene fed by a running controller, one
  ``update`` per tick from the user's loop (drawn by a process of its own).

Both draw the terrain as a mesh, the COM (path and ball), the ZMP trace, the support region of
each phase, the footholds planned (outlines) and landed (filled), the pushes as arrows, and the
horizon's plan at the current tick (COM over the next N dt and the planned footholds); a run with a
robot (``joints.csv``) adds the robot's meshes posed at each tick (:mod:`vhwalkgen.viz.robot_view`). Text from
scenario files only goes into text fields and labels, never into markup.
"""

from __future__ import annotations

import contextlib
import errno
import math
import socket
import sys
import threading
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._extras import require
from vhwalkgen.errors import ConfigError
from vhwalkgen.viz import scene
from vhwalkgen.viz.scene import FOOT_SIZE, RunData

__all__ = ["RunViewer", "open_server", "stop_server", "url_of", "require_viser", "PortInUseError", "COLOURS"]

Array = NDArray[np.float64]

COLOURS: dict[str, tuple[int, int, int]] = {
    "terrain": (160, 175, 150),
    "com": (25, 25, 25),
    "com_ref": (140, 140, 140),
    "zmp": (40, 160, 60),
    "left": (31, 119, 180),
    "right": (214, 39, 40),
    "double": (148, 103, 189),
    "horizon": (255, 140, 0),
    "push": (230, 0, 120),
    "region_now": (255, 200, 0),
}
SPEEDS = ("0.1x", "0.25x", "0.5x", "1x", "2x", "4x")


class PortInUseError(ConfigError):
    """The viewer's port is taken by another program."""

    def __init__(self, host: str, port: int) -> None:
        super().__init__("--port", port, f"a free port on {host} (this one is in use)")


def require_viser() -> Any:
    """Import viser, or explain how to install it."""
    return require("viser", "view", "view")


def _check_port(host: str, port: int) -> None:
    """Raise :class:`PortInUseError` when ``port`` cannot be bound on ``host`` (0: any port)."""
    if port == 0:
        return
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server will bind
        try:
            probe.bind((host, port))
        except OSError as error:
            if error.errno in (errno.EADDRINUSE, errno.EACCES):
                raise PortInUseError(host, port) from None
            raise ConfigError("--host", host, f"an address of this machine ({error.strerror})") from None


def open_server(host: str = "127.0.0.1", port: int = 8080) -> Any:
    """A viser server bound to exactly ``host:port`` (viser alone would move to the next free port).

    Raises:
        PortInUseError: The port is taken.
        ConfigError: viser is missing, or ``host`` is not an address of this machine.
    """
    viser = require_viser()
    _check_port(host, port)
    with contextlib.redirect_stdout(sys.stderr):  # viser's own banner: stdout is ours (the URL line)
        server = viser.ViserServer(host=host, port=port, label="vhwalkgen", verbose=False)
    if port and server.get_port() != port:  # taken between the check and the bind
        stop_server(server)
        raise PortInUseError(host, port)
    server.scene.set_up_direction("+z")
    return server


def stop_server(server: Any) -> None:
    """Stop a viser server (its goodbye line goes to stderr)."""
    with contextlib.redirect_stdout(sys.stderr):
        server.stop()


def url_of(server: Any) -> str:
    """``http://host:port/`` of a viser server (``localhost`` for the wildcard address)."""
    host = server.get_host()
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else ("[::1]" if host == "::" else host)
    if ":" in shown and not shown.startswith("["):
        shown = f"[{shown}]"
    return f"http://{shown}:{server.get_port()}/"


def _yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """``(w, x, y, z)`` of a turn by ``yaw`` [rad] about z."""
    return (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))


def _segments(polyline: Array) -> Array:
    """``(K - 1, 2, 3)`` segments joining the ``(K, 3)`` points of a polyline."""
    p = np.asarray(polyline, dtype=np.float32)
    return np.stack([p[:-1], p[1:]], axis=1)


def _loop(outline: Array) -> Array:
    """``(K, 2, 3)`` segments of a closed outline ``(K, 3)``."""
    p = np.asarray(outline, dtype=np.float32)
    return np.stack([p, np.roll(p, -1, axis=0)], axis=1)


class _Scene:
    """The scene objects both viewers draw, on one viser server."""

    def __init__(self, server: Any) -> None:
        self.server = server
        self.scene = server.scene
        self.scene.configure_default_lights(cast_shadow=False)  # shadows: slow in software WebGL
        self.scene.configure_environment_map(hdri=None)
        self.dynamic: dict[str, Any] = {}

    def add_terrain(self, vertices: NDArray[np.float32], faces: NDArray[np.uint32]) -> None:
        self.scene.add_mesh_simple(
            "/terrain", vertices, faces, color=COLOURS["terrain"], side="double", cast_shadow=False
        )

    def add_path(
        self, name: str, points: Array, colour: tuple[int, int, int], thickness: float = 0.008
    ) -> None:
        if len(points) >= 2:
            self.scene.add_line_segments(name, _segments(points), colour, thickness=thickness)

    def add_outlines(
        self, name: str, outlines: list[Array], colours: list[tuple[int, int, int]], thickness: float = 0.006
    ) -> None:
        if not outlines:
            return
        segments = np.concatenate([_loop(o) for o in outlines])
        rgb = [
            np.tile(np.array(c, dtype=np.uint8), (len(o), 2, 1))
            for o, c in zip(outlines, colours, strict=True)
        ]
        self.scene.add_line_segments(name, segments, np.concatenate(rgb), thickness=thickness)

    def add_footholds(self, name: str, footholds: list[Any], filled: bool) -> None:
        self.add_outlines(
            name,
            [scene.foot_outline(f.position, f.yaw) for f in footholds],
            [COLOURS[f.side] for f in footholds],
            thickness=0.012 if filled else 0.005,
        )
        if filled:
            length, width = FOOT_SIZE
            for k, f in enumerate(footholds):
                position = (float(f.position[0]), float(f.position[1]), float(f.position[2]) + 0.005)
                pose = {"position": position, "wxyz": _yaw_quaternion(f.yaw)}
                self.scene.add_box(f"{name}/{k}", COLOURS[f.side], (length, width, 0.01), opacity=0.5, **pose)

    def add_pushes(self, items: list[Any]) -> None:
        for k, push in enumerate(items):
            points = np.array([[push.origin, push.origin + push.vector]], dtype=np.float32)
            shape = {"shaft_radius": 0.012, "head_radius": 0.035, "head_length": 0.08}
            self.scene.add_arrows(f"/pushes/{k}", points, COLOURS["push"], **shape)
            self.scene.add_label(f"/pushes/{k}/label", push.label, position=tuple(push.origin + push.vector))

    def add_dynamic(self, steps: int, phases: int) -> None:
        s = self.scene
        length, width = FOOT_SIZE
        self.dynamic["com"] = s.add_icosphere("/now/com", radius=0.05, color=COLOURS["com"])
        self.dynamic["zmp"] = s.add_icosphere("/now/zmp", radius=0.02, color=COLOURS["zmp"])
        for side in ("left", "right"):
            self.dynamic[side] = s.add_box(f"/now/{side}_foot", COLOURS[side], (length, width, 0.03))
        for key, name, count, colour, thickness in (
            ("region", "/now/support_region", 4, COLOURS["region_now"], 0.015),
            ("horizon_com", "/now/horizon/com", max(steps, 1), COLOURS["horizon"], 0.012),
        ):
            segments = np.zeros((count, 2, 3), dtype=np.float32)
            self.dynamic[key] = s.add_line_segments(name, segments, colour, thickness=thickness)
        feet = 2 * max(phases, 1)
        rgb = np.tile(np.array(COLOURS["horizon"], dtype=np.uint8), (feet, 1))
        style = {"point_size": 0.05, "point_shape": "circle", "precision": "float32"}
        points = np.zeros((feet, 3), dtype=np.float32)
        self.dynamic["horizon_feet"] = s.add_point_cloud("/now/horizon/footholds", points, rgb, **style)

    def draw(
        self,
        com: Array,
        zmp: Array,
        feet: Array,
        feet_yaw: Array,
        region: Array,
        horizon_com: Array | None,
        horizon_feet: Array | None,
    ) -> None:
        """Move the dynamic objects (one atomic update for the clients)."""
        d = self.dynamic
        with self.server.atomic():
            d["com"].position = tuple(float(v) for v in com)
            d["zmp"].position = tuple(float(v) for v in zmp)
            for s, side in enumerate(("left", "right")):
                d[side].position = (float(feet[s, 0]), float(feet[s, 1]), float(feet[s, 2]) + 0.015)
                d[side].wxyz = _yaw_quaternion(float(feet_yaw[s]))
            d["region"].points = _loop(region + np.array([0.0, 0.0, 0.006]))
            if horizon_com is not None:
                d["horizon_com"].points = _segments(horizon_com)
            if horizon_feet is not None:
                d["horizon_feet"].points = np.asarray(horizon_feet, dtype=np.float32).reshape(-1, 3)
            d["horizon_com"].visible = horizon_com is not None
            d["horizon_feet"].visible = horizon_feet is not None


class RunViewer:
    """A run folder in the browser: the scene, a time slider, play/pause and speed.

    Args:
        data: The run (:func:`vhwalkgen.run_folder.load_run_data`).
        server: A viser server (:func:`open_server`).
    """

    def __init__(self, data: RunData, server: Any) -> None:
        self.data, self.server = data, server
        log = data.log
        self._ticks = log.size
        self._tick = data.tick
        self._scene = _Scene(server)
        self._drawing = threading.Lock()
        self.current = 0
        self._com = com = scene.points(log, "com_")
        self._zmp = np.column_stack([log["zmp_x"], log["zmp_y"], log["support_z"] + 0.003])
        self._feet = np.stack([scene.points(log, f"{s}_") for s in ("left", "right")], axis=1)
        self._feet_yaw = np.column_stack([log["left_yaw"], log["right_yaw"]])
        self._scene.add_terrain(*scene.terrain_mesh(data.terrain, *scene.extent(data)))
        self._scene.add_path("/com/path", com, COLOURS["com"])
        self._scene.add_path(
            "/com/reference", scene.points(log, "com_ref_"), COLOURS["com_ref"], thickness=0.004
        )
        self._scene.add_path("/zmp/trace", self._zmp, COLOURS["zmp"], thickness=0.005)
        self.regions = regions = scene.support_regions(data)
        outlines = [r.outline + [0.0, 0.0, 0.002] for r in regions]
        self._scene.add_outlines("/support_regions", outlines, [COLOURS[r.support] for r in regions])
        self._scene.add_footholds("/footholds/planned", scene.planned_footholds(data.summary), filled=False)
        self._scene.add_footholds("/footholds/landed", scene.landed_footholds(log), filled=True)
        self._scene.add_pushes(scene.pushes(data))
        plans = data.plans
        steps, phases = (plans.com.shape[1], plans.feet.shape[1]) if plans is not None else (1, 1)
        self._scene.add_dynamic(steps, phases)
        from vhwalkgen.viz.robot_view import robot_of_run

        self.robot, self.robot_error = None, ""
        try:
            self.robot = robot_of_run(data.folder, data.summary, server)
        except ConfigError as error:  # the rest of the run is still worth seeing
            self.robot_error = f"robot not drawn: {error}"
            print(self.robot_error, file=sys.stderr)
        self._build_gui()
        start = com[0] if len(com) else np.zeros(3)
        server.initial_camera.look_at = tuple(float(v) for v in start)
        server.initial_camera.position = (float(start[0]) - 1.3, float(start[1]) - 1.7, float(start[2]) + 0.8)
        self._playing = False
        self._closed = threading.Event()
        self.show(0)
        self._player = threading.Thread(target=self._play_loop, name="vhwalkgen-view-player", daemon=True)
        self._player.start()

    # -- GUI -----------------------------------------------------------------------------------

    def _build_gui(self) -> None:
        gui, data = self.server.gui, self.data
        with gui.add_folder("Scenario"):
            gui.add_text("name", data.name, disabled=True)
            gui.add_text("description", data.description, multiline=True, disabled=True)
            gui.add_text("folder", data.folder.name, disabled=True)
            outcome = data.summary.get("outcome")
            if outcome is not None:  # the run verdict, when the run has one
                fall = data.summary.get("fall") or {}
                line = str(outcome)
                if fall:
                    line += f" at {fall.get('time')} s ({fall.get('criterion')})"
                gui.add_text("verdict", line, disabled=True)
        end = float(self.data.log["t"][-1]) if self._ticks else 0.0
        with gui.add_folder("Time"):
            self.slider = gui.add_slider("time [s]", 0.0, max(end, self._tick), self._tick, 0.0)
            self.play_button = gui.add_button("Play", icon=None)
            self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1x")
            self.readout = gui.add_text("now", "", multiline=True, disabled=True)
            self.show_horizon = gui.add_checkbox("horizon plan", True)
            self.show_robot = gui.add_checkbox("robot", True, visible=self.robot is not None)
            if self.robot_error:
                gui.add_text("robot", self.robot_error, multiline=True, disabled=True)
        self.slider.on_update(lambda _event: self.show(self.tick_at(float(self.slider.value))))
        self.play_button.on_click(lambda _event: self.toggle())
        self.show_horizon.on_update(lambda _event: self.show(self.current))
        self.show_robot.on_update(lambda _event: self._robot_visible(bool(self.show_robot.value)))

    def _robot_visible(self, visible: bool) -> None:
        if self.robot is not None:
            self.robot.visible = visible

    def tick_at(self, t: float) -> int:
        """Index of the tick at time ``t`` [s] (clipped to the run)."""
        return int(np.clip(round(t / self._tick), 0, max(self._ticks - 1, 0)))

    def toggle(self) -> None:
        """Play or pause."""
        self._playing = not self._playing
        if self._playing and self.current >= self._ticks - 1:
            self.slider.value = 0.0
        self.play_button.label = "Pause" if self._playing else "Play"

    @property
    def playing(self) -> bool:
        """Whether the run is playing."""
        return self._playing

    def set_time(self, t: float) -> None:
        """Show time ``t`` [s] (moves the slider, which redraws)."""
        self.slider.value = float(self.tick_at(t) * self._tick)

    # -- drawing -------------------------------------------------------------------------------

    def com_at(self, tick: int) -> Array:
        """``(3,)`` COM at ``tick`` [m]."""
        return np.asarray(self._com[tick], dtype=float)

    def show(self, tick: int) -> None:
        """Draw the run at ``tick`` (from the slider's callbacks and the player thread alike)."""
        if self._ticks == 0:
            return
        with self._drawing:
            self._show(tick)

    def _show(self, tick: int) -> None:
        self.current = tick
        log, plans = self.data.log, self.data.plans
        horizon_com = horizon_feet = None
        if plans is not None and self.show_horizon.value and tick < plans.ticks:
            horizon_com = np.vstack([self._com[tick], plans.com[tick]])
            horizon_feet = plans.feet[tick].reshape(-1, 3) + np.array([0.0, 0.0, 0.02], dtype=np.float32)
        now = (self._com[tick], self._zmp[tick], self._feet[tick], self._feet_yaw[tick])
        self._scene.draw(*now, scene.region_at(self.data, tick), horizon_com, horizon_feet)
        if self.robot is not None:
            self.robot.show(tick)
        tick_ms = log["build_ms"][tick] + log["solve_ms"][tick]
        self.readout.value = (
            f"t = {log['t'][tick]:.3f} s (tick {tick}/{self._ticks - 1})\n"
            f"support {log['support'][tick]}, status {log['status'][tick]}\n"
            f"COM z {self._com[tick][2]:.3f} m, tick {tick_ms:.2f} ms"
        )

    def _play_loop(self) -> None:
        last = time.perf_counter()
        while not self._closed.wait(1.0 / 30.0):
            now = time.perf_counter()
            elapsed, last = now - last, now
            if not self._playing:
                continue
            speed = float(str(self.speed.value).rstrip("x"))
            t = float(self.slider.value) + speed * elapsed
            end = float(self.data.log["t"][-1])
            if t >= end:
                t, self._playing = end, False
                self.play_button.label = "Play"
            self.slider.value = float(self.tick_at(t) * self._tick)

    def close(self) -> None:
        """Stop the player thread (the server is the caller's to stop)."""
        self._closed.set()
        self._player.join(timeout=1.0)
