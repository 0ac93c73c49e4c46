"""The geometry a run is drawn with, shared by the 3D viewer, the HTML report and the MCAP export.

Plain NumPy (no drawing library): the terrain as a triangle mesh, each phase's support region
(the ZMP box around the support centre turned by ``support_yaw``; in double support the hull of
both feet's boxes), the footholds planned and landed, and the pushes as arrows.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.sim.log import TrajectoryLog
from vhwalkgen.sim.plans import PlanRecord
from vhwalkgen.terrain.base import Terrain

__all__ = [
    "RunData",
    "Region",
    "Foothold",
    "Push",
    "terrain_mesh",
    "box_outline",
    "foot_outline",
    "points",
    "convex_hull",
    "region_outline",
    "region_at",
    "extent",
    "summary_text",
    "support_regions",
    "planned_footholds",
    "landed_footholds",
    "pushes",
    "FOOT_SIZE",
]

Array = NDArray[np.float64]

#: Drawn footprint: length along the foot's heading and width [m] (cosmetic).
FOOT_SIZE = (0.2, 0.1)


@dataclass
class Region:
    """The support region of one phase.

    Attributes:
        start: Phase start [s] (first tick's time).
        end: Phase end [s] (last tick's time plus one tick).
        support: ``"left"``, ``"right"`` or ``"double"``.
        outline: ``(K, 3)`` corners of the region, counter-clockwise [m] (z: the support centre's
            height at the phase's first tick).
        first: Index of the phase's first tick.
        last: Index of its last tick (inclusive).
    """

    start: float
    end: float
    support: str
    outline: Array
    first: int
    last: int


@dataclass
class Foothold:
    """One foot placement.

    Attributes:
        side: ``"left"`` or ``"right"``.
        position: ``(3,)`` [m].
        yaw: [rad].
        time: When the foot is (or was planned to be) placed there [s].
    """

    side: str
    position: Array
    yaw: float
    time: float


@dataclass
class Push:
    """A disturbance drawn as an arrow at the COM.

    Attributes:
        start: [s].
        end: [s] (``start`` for an impulse).
        origin: ``(3,)`` COM position at ``start`` [m].
        vector: ``(3,)`` the arrow [m]: the velocity change's direction, ``clip(|dv| * 1 s, 0.15, 1)``
            long (``dv``: the impulse's velocity change, or force / mass * duration).
        label: Text such as ``"push 0.3 m/s at 5 s"``.
    """

    start: float
    end: float
    origin: Array
    vector: Array
    label: str


@dataclass
class RunData:
    """A run folder read for drawing.

    Attributes:
        folder: Where it was read from.
        log: The per-tick log.
        summary: ``summary.json``.
        terrain: The terrain rebuilt from ``summary["scenario"]["terrain"]``.
        plans: Each tick's plan (``plans.npz``), or ``None`` for older run folders.
    """

    folder: Path
    log: TrajectoryLog
    summary: dict[str, Any]
    terrain: Terrain
    plans: PlanRecord | None = field(default=None)

    @property
    def name(self) -> str:
        """The scenario's name (text from a file: escape it before it goes into markup)."""
        return str(self.summary.get("scenario", {}).get("name", self.folder.name))

    @property
    def description(self) -> str:
        """The scenario's description (text from a file: escape it before it goes into markup)."""
        return str(self.summary.get("scenario", {}).get("description", ""))

    @property
    def tick(self) -> float:
        """Control period [s]."""
        t = self.log["t"]
        return float(t[1] - t[0]) if len(t) > 1 else float(self.summary["scenario"].get("tick", 0.005))

    @property
    def zmp_bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The ZMP box ``((x_min, x_max), (y_min, y_max))`` around a support centre [m]."""
        b = self.summary["scenario"]["bounds"]
        return (tuple(b["zmp_x"]), tuple(b["zmp_y"]))


def summary_text(summary: dict[str, Any]) -> str:
    """``summary`` as indented JSON (for showing it as text)."""
    return json.dumps(summary, indent=2, default=str)


def extent(data: RunData, margin: float = 0.6) -> tuple[tuple[float, float], tuple[float, float]]:
    """``((x_min, x_max), (y_min, y_max))`` [m] covering the COM, the feet and the planned footholds."""
    log = data.log
    xs = [log["com_x"], log["left_x"], log["right_x"]]
    ys = [log["com_y"], log["left_y"], log["right_y"]]
    for phase in data.summary.get("plan", []):
        for side in ("left", "right"):
            xs.append(np.array([phase[side][0]]))
            ys.append(np.array([phase[side][1]]))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return (float(x.min()) - margin, float(x.max()) + margin), (
        float(y.min()) - margin,
        float(y.max()) + margin,
    )


def terrain_mesh(
    terrain: Terrain,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    spacing: float = 0.05,
    max_vertices: int = 40_000,
) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """The terrain over a rectangle as a triangle mesh.

    Args:
        terrain: The height field.
        x_range: ``(min, max)`` [m].
        y_range: ``(min, max)`` [m].
        spacing: Grid spacing [m] (widened when the grid would exceed ``max_vertices``).
        max_vertices: Upper bound on the vertex count.

    Returns:
        ``(V, 3)`` vertices [m] and ``(F, 3)`` faces (vertex indices, counter-clockwise seen from
        above).
    """
    width, depth = x_range[1] - x_range[0], y_range[1] - y_range[0]
    spacing = max(spacing, float(np.sqrt(width * depth / max_vertices)))
    nx = max(2, int(np.ceil(width / spacing)) + 1)
    ny = max(2, int(np.ceil(depth / spacing)) + 1)
    gx, gy = np.meshgrid(np.linspace(*x_range, nx), np.linspace(*y_range, ny), indexing="ij")
    gz = np.asarray(terrain.height(gx.ravel(), gy.ravel()), dtype=float).reshape(gx.shape)
    vertices = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()]).astype(np.float32)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    a = (i * ny + j).ravel()
    b, c, d = a + ny, a + ny + 1, a + 1  # (i+1, j), (i+1, j+1), (i, j+1)
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.uint32)
    return vertices, faces


def box_outline(
    centre: Array, yaw: Any, x_bounds: tuple[float, float], y_bounds: tuple[float, float]
) -> Array:
    """``(..., 4, 2)`` corners [m], counter-clockwise, of boxes turned by ``yaw`` ``(...)`` [rad].

    Each box spans ``x_bounds`` x ``y_bounds`` [m] around its centre (``centre[..., :2]``) in its
    own frame: one box for a ``(2,)`` centre and a scalar yaw, one per row for ``(K, 2)`` and ``(K,)``.
    """
    (x0, x1), (y0, y1) = x_bounds, y_bounds
    lx, ly = np.array([x0, x1, x1, x0], dtype=float), np.array([y0, y0, y1, y1], dtype=float)
    c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    centre = np.asarray(centre, dtype=float)[..., :2]
    return np.stack([lx * c - ly * s + centre[..., 0:1], lx * s + ly * c + centre[..., 1:2]], axis=-1)


def foot_outline(position: Array, yaw: float, lift: float = 0.004) -> Array:
    """``(4, 3)`` corners [m] of the footprint drawn at ``position`` ``(3,)``, turned by ``yaw`` [rad]."""
    length, width = FOOT_SIZE
    xy = box_outline(
        np.asarray(position)[:2], yaw, (-0.5 * length, 0.5 * length), (-0.5 * width, 0.5 * width)
    )
    return np.column_stack([xy, np.full(4, float(position[2]) + lift)])


def points(log: TrajectoryLog, prefix: str) -> Array:
    """``(ticks, 3)`` the logged columns ``{prefix}x``, ``{prefix}y``, ``{prefix}z`` [m]."""
    return np.column_stack([log[f"{prefix}{a}"] for a in "xyz"])


def convex_hull(points: Array) -> Array:
    """``(K, 2)`` convex hull, counter-clockwise, of ``(P, 2)`` points (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points)[:, :2]})
    if len(pts) <= 2:
        return np.array(pts, dtype=float)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def region_outline(
    support: str,
    centre: Array,
    yaw: float,
    feet: Array,
    feet_yaw: Array,
    bounds: tuple[tuple[float, float], tuple[float, float]],
) -> Array:
    """``(K, 3)`` outline [m], counter-clockwise, of the support region.

    Args:
        support: ``"left"``, ``"right"`` or ``"double"``.
        centre: ``(3,)`` support centre [m] (its z is the outline's height).
        yaw: The ZMP box's yaw [rad].
        feet: ``(2, 3)`` left and right foot [m].
        feet_yaw: ``(2,)`` their yaw [rad].
        bounds: The ZMP box ``((x_min, x_max), (y_min, y_max))`` around a centre [m].

    Single support: the ZMP box around the support centre, turned by ``yaw``. Double support: the
    hull of the boxes around both feet (each turned by its foot's yaw).
    """
    bx, by = bounds
    if support == "double":
        corners = np.concatenate([box_outline(feet[s, :2], float(feet_yaw[s]), bx, by) for s in (0, 1)])
        outline = convex_hull(corners)
    else:
        outline = box_outline(np.asarray(centre)[:2], yaw, bx, by)
    return np.column_stack([outline, np.full(len(outline), float(centre[2]))])


def region_at(data: RunData, tick: int) -> Array:
    """``(K, 3)`` outline of the logged support region at ``tick`` [m] (see :func:`region_outline`)."""
    log, i = data.log, tick
    feet = np.array([[log[f"{s}_{a}"][i] for a in "xyz"] for s in ("left", "right")])
    centre = np.array([log["support_x"][i], log["support_y"][i], log["support_z"][i]])
    feet_yaw = np.array([log["left_yaw"][i], log["right_yaw"][i]])
    return region_outline(
        str(log["support"][i]), centre, float(log["support_yaw"][i]), feet, feet_yaw, data.zmp_bounds
    )


def support_regions(data: RunData) -> list[Region]:
    """The support region of every phase of the log (one per run of equal ``support``)."""
    support, t = data.log["support"], data.log["t"]
    starts = [i for i in range(len(support)) if i == 0 or support[i] != support[i - 1]]
    lasts = [s - 1 for s in starts[1:]] + [len(support) - 1] * bool(starts)
    return [
        Region(float(t[a]), float(t[b]) + data.tick, str(support[a]), region_at(data, a), a, b)
        for a, b in zip(starts, lasts, strict=True)
    ]


def planned_footholds(summary: dict[str, Any]) -> list[Foothold]:
    """Each distinct foothold of the footstep plan in ``summary["plan"]`` (the reference)."""
    out: list[Foothold] = []
    last: dict[str, tuple[float, ...]] = {}
    for phase in summary.get("plan", []):
        for side in ("left", "right"):
            key = (*phase[side], phase.get(f"{side}_yaw", 0.0))
            contact = phase["support"] in (side, "double")
            if contact and last.get(side) != key:
                out.append(
                    Foothold(side, np.array(phase[side], dtype=float), float(key[3]), float(phase["start"]))
                )
                last[side] = key
    return out


def landed_footholds(log: TrajectoryLog) -> list[Foothold]:
    """Each distinct stance of each foot in the log (where the foot actually was put)."""
    out: list[Foothold] = []
    for side in ("left", "right"):
        contact = (log["support"] == side) | (log["support"] == "double")
        starts = np.flatnonzero(contact & ~np.concatenate([[False], contact[:-1]]))
        for i in starts:
            position = np.array([log[f"{side}_x"][i], log[f"{side}_y"][i], log[f"{side}_z"][i]])
            out.append(Foothold(side, position, float(log[f"{side}_yaw"][i]), float(log["t"][i])))
    return sorted(out, key=lambda f: f.time)


def pushes(data: RunData) -> list[Push]:
    """The scenario's disturbances (``summary["scenario"]["disturbance"]``) as arrows at the COM."""
    log, out = data.log, []
    t = log["t"]
    for d in data.summary.get("scenario", {}).get("disturbance", []) or []:
        if "velocity_change" in d:
            start = end = float(d["time"])
            dv = np.asarray(d["velocity_change"], dtype=float)
            label = f"push {np.linalg.norm(dv):.2g} m/s at {start:g} s"
        elif "impulse" in d:
            start = end = float(d["time"])
            dv = np.asarray(d["impulse"], dtype=float) / float(d["mass"])
            label = f"push {np.linalg.norm(d['impulse']):.3g} N s at {start:g} s"
        elif "force" in d:
            start, end = float(d["start"]), float(d["end"])
            force = np.asarray(d["force"], dtype=float)
            dv = force / float(d["mass"]) * (end - start)
            label = f"force {np.linalg.norm(force):.3g} N, {start:g}-{end:g} s"
        else:
            continue
        k = int(np.clip(np.searchsorted(t, start), 0, max(len(t) - 1, 0))) if len(t) else 0
        origin = np.array([log["com_x"][k], log["com_y"][k], log["com_z"][k]]) if len(t) else np.zeros(3)
        norm = float(np.linalg.norm(dv))
        vector = dv / norm * float(np.clip(norm, 0.15, 1.0)) if norm > 0 else np.zeros(3)
        out.append(Push(start, end, origin, vector, label))
    return out
