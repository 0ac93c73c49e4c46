"""The 3D viewer attached to a running controller (viser, the ``view`` extra).

:class:`LiveViewer` starts a drawing process (``python -m vhwalkgen.viz.live``) that serves the
viewer; the user's loop calls :meth:`LiveViewer.update` once per tick. At most ``rate`` times per
second of wall time, and only when the drawing process has finished the previous frame, that
call sends a small snapshot of the tick (the COM state, the feet, the support, the plan's COM
over the horizon and its footholds) over a socket; every other call only appends the COM to the
trail. No drawing, no serving and no JSON work happens in the control process, so it neither
slows the tick nor competes with it for the GIL; the cost per call is in docs/viewing.md.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import socket
import subprocess
import sys
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.errors import ConfigError
from vhwalkgen.sqp.status import SolveStatus

if TYPE_CHECKING:  # pragma: no cover
    from vhwalkgen.sim.controller import TickOutcome, WalkingController

__all__ = ["LiveViewer"]

Array = NDArray[np.float64]

_SUPPORTS = ("left", "right", "double")
_STATUSES = tuple(s.value for s in SolveStatus)


def _unpack(data: bytes, steps: int, phases: int) -> tuple[Any, ...]:
    """A frame sent by :meth:`LiveViewer._send`, back into its parts."""
    v = np.frombuffer(data, dtype=np.float64, offset=1)
    t, support, status, yaw = v[:4]
    k = 4
    parts = []
    for size in (9, 3, 6, 2, 3 * steps, 6 * phases):
        parts.append(v[k : k + size])
        k += size
    state, centre, feet, feet_yaw, com_plan, feet_plan = parts
    return (
        float(t),
        state.reshape(3, 3),
        _SUPPORTS[int(support)],
        centre,
        float(yaw),
        feet.reshape(2, 3),
        feet_yaw,
        com_plan.reshape(steps, 3),
        feet_plan.reshape(phases, 2, 3),
        _STATUSES[int(status)],
        v[k:].reshape(-1, 3),
    )


class LiveViewer:
    """A live view of a controller, served by a process of its own.

    Args:
        controller: The controller (its terrain, ZMP box, horizon and footstep plan are drawn).
        host: Address to listen on.
        port: Port (0: any free one; see :attr:`url`).
        rate: Largest number of redraws per second of wall time.
        trail: Ticks of COM trail kept.
        timeout: Seconds to wait for the drawing process to serve.

    Raises:
        PortInUseError: The port is taken.
        ConfigError: viser is missing, or the drawing process did not start.
    """

    def __init__(
        self,
        controller: WalkingController,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        rate: float = 20.0,
        trail: int = 100_000,
        timeout: float = 60.0,
    ) -> None:
        from vhwalkgen.viz.scene import planned_footholds, terrain_mesh
        from vhwalkgen.viz.viewer import require_viser

        require_viser()
        config = controller.generator.config
        self._controller = controller
        self._footsteps = controller.footsteps
        plan = controller.footsteps.to_dict()
        footholds = planned_footholds({"plan": plan})
        xy = np.array([f.position[:2] for f in footholds]) if footholds else np.zeros((1, 2))
        low, high = xy.min(axis=0) - 1.5, xy.max(axis=0) + 1.5
        vertices, faces = terrain_mesh(config.terrain, (low[0], high[0]), (low[1], high[1]))
        spec = {
            "host": host,
            "port": port,
            "vertices": vertices,
            "faces": faces,
            "plan": plan,
            "bounds": tuple(tuple(float(v) for v in b) for b in config.bounds.zmp),
            "gravity": float(config.gravity),
            "steps": int(config.steps),
            "phases": int(config.phases),
        }
        # Frames go over a datagram socket: each send is one whole frame or nothing (a full
        # buffer drops the frame instead of blocking the loop). The setup goes over stdin.
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
        self._process = subprocess.Popen(
            [sys.executable, "-m", "vhwalkgen.viz.live", str(theirs.fileno())],
            pass_fds=(theirs.fileno(),),
            stdin=subprocess.PIPE,
        )
        theirs.close()
        self._sock = ours
        assert self._process.stdin is not None
        try:
            pickle.dump(spec, self._process.stdin)
            self._process.stdin.close()
        except OSError:
            pass
        ours.settimeout(timeout)
        try:
            reply = pickle.loads(ours.recv(1 << 16))
        except (TimeoutError, OSError, EOFError, pickle.UnpicklingError):
            self._kill()
            raise ConfigError(
                "live viewer", "drawing process", f"one that serves within {timeout:g} s"
            ) from None
        ours.setblocking(False)
        if reply[0] == "error":
            self._kill()
            _, field, value, allowed, in_use = reply
            if in_use:
                from vhwalkgen.viz.viewer import PortInUseError

                raise PortInUseError(host, port)
            raise ConfigError(field, value, allowed)
        self.url: str = reply[1]
        self._period = 1.0 / rate
        self._last = -np.inf
        self._waiting = False  # a frame sent and not yet drawn
        self._trail = np.zeros((trail, 3))
        self._size = self._sent = 0
        self._alive = True
        self.calls = self.redraws = self.skipped = 0
        self.call_seconds: list[float] = []

    def update(self, t: float, state: Array, outcome: TickOutcome) -> None:
        """Report one tick: time ``t`` [s], COM ``state`` ``(3, 3)`` (rows x, y, z; columns p, v, a).

        Never raises for the viewer's sake: if the drawing process has gone, updates are ignored.
        """
        start = time.perf_counter()
        k = self._size
        if k < len(self._trail):
            self._trail[k] = state[:, 0]
            self._size = k + 1
        if self._alive and start - self._last >= self._period:
            try:
                if self._waiting:
                    with contextlib.suppress(BlockingIOError):
                        self._sock.recv(64)  # the ack of the frame drawn
                        self._waiting = False
                if self._waiting:
                    self.skipped += 1  # the previous frame is still being drawn: drop this one
                else:
                    self._send(t, state, outcome)
                    self._last = start
            except BlockingIOError:
                self.skipped += 1  # (a full socket buffer: the frame is dropped)
            except OSError:
                self._alive = False
        self.calls += 1
        self.call_seconds.append(time.perf_counter() - start)

    def _send(self, t: float, state: Array, outcome: TickOutcome) -> None:
        footsteps = self._controller.footsteps
        if footsteps is not self._footsteps:  # an online planner's new plan (rare: pickled)
            self._footsteps = footsteps
            self._sock.send(pickle.dumps(("plan", footsteps.to_dict())))
        plan = outcome.plan
        feet_yaw = (0.0, 0.0) if outcome.feet_yaw is None else outcome.feet_yaw
        trail = self._trail[self._sent : self._size]
        # One flat float64 frame (see _unpack): a few microseconds, where pickling would take ~100.
        head = (
            t,
            _SUPPORTS.index(outcome.support.value),
            _STATUSES.index(plan.status.value),
            outcome.support_yaw,
        )
        parts = (state, outcome.support_centre, outcome.feet, feet_yaw, plan.com_position, plan.feet, trail)
        frame = np.concatenate([head, *map(np.ravel, parts)])
        self._sock.send(b"F" + frame.tobytes())
        self._sent = self._size
        self._waiting = True
        self.redraws += 1

    def cost(self) -> dict[str, float]:
        """Cost of :meth:`update` [us] over the calls so far: mean, median, p99, max; and counts."""
        values = 1e6 * np.asarray(self.call_seconds or [0.0])
        return {
            "calls": float(self.calls),
            "redraws": float(self.redraws),
            "skipped": float(self.skipped),
            "mean_us": float(values.mean()),
            "median_us": float(np.median(values)),
            "p99_us": float(np.percentile(values, 99)),
            "max_us": float(values.max()),
        }

    def close(self, timeout: float = 10.0) -> None:
        """Stop the drawing process (and its server)."""
        if self._alive:
            with contextlib.suppress(OSError):
                self._sock.setblocking(True)
                self._sock.send(pickle.dumps(None))
        self._alive = False
        try:
            self._process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self._kill()
        self._sock.close()

    def _kill(self) -> None:
        if self._process.poll() is None:
            self._process.kill()
            self._process.wait()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _LiveScene:
    """The drawing process's scene."""

    def __init__(self, server: Any, spec: dict[str, Any]) -> None:
        from vhwalkgen.viz.scene import planned_footholds
        from vhwalkgen.viz.viewer import _Scene

        self.server = server
        self.scene = _Scene(server)
        self.bounds, self.gravity = spec["bounds"], spec["gravity"]
        self.scene.add_terrain(spec["vertices"], spec["faces"])
        self.scene.add_footholds(
            "/footholds/planned", planned_footholds({"plan": spec["plan"]}), filled=False
        )
        self.scene.add_dynamic(spec["steps"], spec["phases"])
        self.status = server.gui.add_text("now", "waiting for the first tick", multiline=True, disabled=True)
        self.trail: list[Array] = []
        self.drawn_trail = 0
        first = spec["plan"][0] if spec["plan"] else {"left": (0.0, 0.0, 0.0), "right": (0.0, 0.0, 0.0)}
        start = 0.5 * (np.asarray(first["left"]) + np.asarray(first["right"])) + (0.0, 0.0, 0.8)
        server.initial_camera.look_at = tuple(float(v) for v in start)
        server.initial_camera.position = (float(start[0]) - 1.6, float(start[1]) - 2.0, float(start[2]) + 0.9)

    def replan(self, plan: list[dict[str, Any]]) -> None:
        from vhwalkgen.viz.scene import planned_footholds

        self.scene.add_footholds("/footholds/planned", planned_footholds({"plan": plan}), filled=False)

    def draw(self, frame: tuple[Any, ...]) -> None:
        from vhwalkgen.model.zmp import zmp_from_state
        from vhwalkgen.viz.scene import region_outline
        from vhwalkgen.viz.viewer import COLOURS

        t, state, support, centre, yaw, feet, feet_yaw, com_plan, feet_plan, status, trail = frame
        zmp = np.append(zmp_from_state(state[:, 0], state[:, 2], centre[2], self.gravity), centre[2] + 0.003)
        region = region_outline(support, centre, yaw, feet, feet_yaw, self.bounds)
        horizon_com = np.vstack([state[:, 0], com_plan])
        horizon_feet = feet_plan.reshape(-1, 3) + np.array([0.0, 0.0, 0.02], dtype=np.float32)
        self.scene.draw(state[:, 0], zmp, feet, feet_yaw, region, horizon_com, horizon_feet)
        if len(trail):
            self.trail.append(trail)
        points = np.concatenate(self.trail) if self.trail else np.zeros((0, 3))
        if len(points) - self.drawn_trail >= 10:
            self.scene.add_path("/com/path", points[::2] if len(points) > 400 else points, COLOURS["com"])
            self.drawn_trail = len(points)
        self.status.value = f"t = {t:.3f} s\nsupport {support}, status {status}"


def _serve(fd: int) -> int:
    """The drawing process: serve the scene, draw each frame received, ack it; stop on ``None``."""
    from vhwalkgen.viz.viewer import PortInUseError, open_server, stop_server, url_of

    sock = socket.socket(fileno=fd)
    spec = pickle.load(sys.stdin.buffer)
    sys.stdout = sys.stderr  # nothing of viser's on the user's stdout
    with contextlib.suppress(OSError):
        os.nice(10)  # the control loop comes first when both want the same core
    try:
        server = open_server(spec["host"], spec["port"])
    except ConfigError as error:
        reply = ("error", error.field, error.value, error.allowed, isinstance(error, PortInUseError))
        sock.send(pickle.dumps(reply))
        return 2
    try:
        scene = _LiveScene(server, spec)
        sock.send(pickle.dumps(("ready", url_of(server))))
        while True:
            try:
                data = sock.recv(1 << 22)
            except OSError:
                break
            if not data:
                break
            if data[:1] == b"F":
                scene.draw(_unpack(data, spec["steps"], spec["phases"]))
                with contextlib.suppress(OSError):
                    sock.send(b"A")
                continue
            message = pickle.loads(data)
            if message is None:
                break
            if message[0] == "plan":
                scene.replan(message[1])
    finally:
        stop_server(server)
    return 0


if __name__ == "__main__":
    sys.exit(_serve(int(sys.argv[1])))
