"""A height field sampled on a grid, from a NumPy file or a greyscale image, interpolated bicubically."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.terrain.base import Array, Terrain, as_arrays

__all__ = ["HeightmapTerrain"]


@dataclass(frozen=True)
class HeightmapTerrain(Terrain):
    """Heights on a regular grid, a bicubic spline in between (with its exact gradient).

    ``heights[i, j]`` is the height at ``x = origin[0] + i * resolution``,
    ``y = origin[1] + j * resolution``. Outside the grid the spline is evaluated at the nearest
    border point (the terrain continues flat-ish; keep the walk inside the map).

    Attributes:
        heights: ``(nx, ny)`` heights [m], nx, ny >= 4.
        resolution: Grid spacing [m].
        origin: ``(x, y)`` of ``heights[0, 0]`` [m].
        source: Where the heights came from (for ``to_dict``), or ``None``.
    """

    heights: Array
    resolution: float = 0.05
    origin: tuple[float, float] = (0.0, 0.0)
    source: str | None = None
    scale: float = 1.0
    _spline: Any = field(init=False, repr=False, compare=False)
    kind = "heightmap"

    def __post_init__(self) -> None:
        grid = np.array(self.heights, dtype=float)
        if grid.ndim != 2 or min(grid.shape) < 4 or not np.all(np.isfinite(grid)):
            raise ConfigError("terrain.heights", grid.shape, "a finite 2-D array of at least 4 x 4 heights")
        res = v.real("terrain.resolution", self.resolution, minimum=0.0, exclusive=True)
        origin = v.array("terrain.origin", self.origin, (2,))
        object.__setattr__(self, "heights", grid)
        object.__setattr__(self, "resolution", res)
        object.__setattr__(self, "origin", (float(origin[0]), float(origin[1])))
        xs = origin[0] + res * np.arange(grid.shape[0])
        ys = origin[1] + res * np.arange(grid.shape[1])
        from scipy.interpolate import RectBivariateSpline  # here: importing it costs 0.6 s

        object.__setattr__(self, "_spline", RectBivariateSpline(xs, ys, grid, kx=3, ky=3, s=0))
        object.__setattr__(self, "_box", (xs[0], xs[-1], ys[0], ys[-1]))

    def _clip(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, Array]:
        xa, ya = as_arrays(x, y)
        x0, x1, y0, y1 = self._box  # type: ignore[attr-defined]
        inside = (xa >= x0) & (xa <= x1) & (ya >= y0) & (ya <= y1)
        return np.clip(xa, x0, x1), np.clip(ya, y0, y1), inside

    def height(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Height [m]."""
        xc, yc, _ = self._clip(x, y)
        return np.asarray(self._spline.ev(xc, yc), dtype=float).reshape(xc.shape)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
        """Spline derivatives (zero across a clipped border)."""
        xc, yc, inside = self._clip(x, y)
        gx = np.asarray(self._spline.ev(xc, yc, dx=1), dtype=float).reshape(xc.shape)
        gy = np.asarray(self._spline.ev(xc, yc, dy=1), dtype=float).reshape(xc.shape)
        return np.where(inside, gx, 0.0), np.where(inside, gy, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "heightmap", "file": .., "resolution": .., "origin": .., "scale": ..}``."""
        out: dict[str, Any] = {
            "kind": "heightmap",
            "resolution": self.resolution,
            "origin": list(self.origin),
            "scale": self.scale,
        }
        out["file"] = self.source if self.source is not None else self.heights.tolist()
        return out

    @classmethod
    def from_file(
        cls, path: str | Path, resolution: float, origin: tuple[float, float] = (0.0, 0.0), scale: float = 1.0
    ) -> HeightmapTerrain:
        """Load ``.npy`` (heights in metres, times ``scale``) or a greyscale image (0..1 times ``scale``).

        Image rows run along -y from the top of the picture and columns along +x, as a map is drawn.
        """
        path = Path(path)
        if not path.is_file():
            raise ConfigError("terrain.file", str(path), "an existing .npy or image file")
        if path.suffix == ".npy":
            grid = np.load(path, allow_pickle=False)
        else:
            try:
                import matplotlib.image as mpimg
            except ImportError:
                raise ConfigError(
                    "terrain.file", str(path), "a .npy file, or the plot extra for images"
                ) from None
            image = np.asarray(mpimg.imread(path), dtype=float)
            if image.ndim == 3:
                image = image[..., :3].mean(axis=2)
            if image.max() > 1.0:
                image = image / 255.0
            grid = image[::-1].T  # (x, y): columns are x, rows from the bottom are y
        return cls(np.asarray(grid, dtype=float) * scale, resolution, origin, str(path), scale)
