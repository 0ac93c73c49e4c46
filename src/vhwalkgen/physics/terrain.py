"""A terrain as MuJoCo geometry: a plane, boxes for stairs, a heightfield for everything else.

* :class:`~vhwalkgen.terrain.flat.FlatTerrain`: an infinite plane at its height;
* :class:`~vhwalkgen.terrain.stairs.StairsTerrain`: one box per tread, its top at the tread's
  height, its sides at the risers' centres (the smooth risers become vertical steps; the plan's
  footholds are on the flat treads);
* any other terrain (sine, 2-D sine, slope, heightmap): a heightfield sampled at
  :data:`HFIELD_SPACING` over the walking area (MuJoCo interpolates it linearly between samples).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vhwalkgen.terrain.base import Terrain
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.stairs import StairsTerrain

__all__ = ["add_terrain", "HFIELD_SPACING", "FLOOR_DEPTH"]

#: Sample spacing of a heightfield terrain [m].
HFIELD_SPACING = 0.01
#: How far below the lowest point of the terrain its geometry reaches [m].
FLOOR_DEPTH = 0.5


def add_terrain(
    spec: Any, mujoco: Any, terrain: Terrain, area: tuple[float, float, float, float], friction: float
) -> None:
    """Add ``terrain`` over ``area`` ``(x_min, x_max, y_min, y_max)`` [m] to ``spec``'s world body."""
    world = spec.worldbody
    common = {"friction": [friction, 0.005, 0.0001], "contype": 0, "conaffinity": 1, "condim": 3}
    x0, x1, y0, y1 = area
    if isinstance(terrain, FlatTerrain):
        world.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.0, 0.0, 1.0],
            pos=[0.0, 0.0, float(terrain.height(0.0, 0.0))],
            rgba=[0.6, 0.6, 0.6, 1.0],
            **common,
        )
        return
    if isinstance(terrain, StairsTerrain):
        edges = [x0, *terrain.edges, x1]
        levels = [terrain.base, *terrain.levels]
        bottom = min(levels) - FLOOR_DEPTH
        for k, level in enumerate(levels):
            a, b = edges[k], edges[k + 1]
            if b <= a:
                continue
            world.add_geom(
                name=f"tread_{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[(b - a) / 2, (y1 - y0) / 2, (level - bottom) / 2],
                pos=[(a + b) / 2, (y0 + y1) / 2, (level + bottom) / 2],
                rgba=[0.6, 0.6, 0.6, 1.0],
                **common,
            )
        return
    nx = int(np.ceil((x1 - x0) / HFIELD_SPACING)) + 1
    ny = int(np.ceil((y1 - y0) / HFIELD_SPACING)) + 1
    xs, ys = np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)
    X, Y = np.meshgrid(xs, ys)  # (ny, nx): MuJoCo's rows run along y
    heights = np.asarray(terrain.height(X, Y), dtype=float)
    low, high = float(heights.min()), float(heights.max())
    span = max(high - low, 1e-6)
    field = spec.add_hfield(
        name="terrain",
        size=[(x1 - x0) / 2, (y1 - y0) / 2, span, FLOOR_DEPTH],
        nrow=ny,
        ncol=nx,
        userdata=((heights - low) / span).ravel().tolist(),
    )
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname=field.name,
        pos=[(x0 + x1) / 2, (y0 + y1) / 2, low],
        rgba=[0.6, 0.6, 0.6, 1.0],
        **common,
    )
